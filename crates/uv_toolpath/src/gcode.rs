//! 5-axis G-code as NX / LinuxCNC post-processors write it, read into posted machine axes.
//!
//! Honoured: `G0`/`G1` (modal), modal `X Y Z A B C F`, `G90`/`G91`, `G20`/`G21`,
//! `G93`/`G94`/`G95` (`G93` inverse time: `F` must be on every `G1` block), `N` numbers,
//! `( )` and `;` comments, `%` tape markers, a Fanuc program number `O1234` alone on its
//! line, whitespace between letter and value, numbers like `B0.` and `-.5`. `G53` blocks
//! with axis words move in machine coordinates the importer does not know: the move is
//! skipped with a warning and the axes it names become unknown until programmed again.
//!
//! `G43.4`/`G43.5` (TCPM/RTCP) switch tool centre point management on, `G49` off: while
//! on, X Y Z are the tool tip in the workpiece frame and only A B C go through the machine
//! kinematics ([`crate::Machine::forward_tcpm`]).
//!
//! Accepted and ignored (they do not move the tool): `T M S H D`, `G4` (with `P`), `G15`,
//! `G17–G19`, `G40`, `G43` (tool length), `G50`, `G54–G59`, `G54.1`, `G59.x`,
//! `G61`/`G61.1`/`G64` (with `P`), `G69`, `G80`, `G90.1`/`G91.1`, `G96`/`G97`, `G98`/`G99`.
//!
//! Rejected with file:line:col and the word: arcs (`G2`/`G3`, `I J K R`), cutter
//! compensation (`G41`/`G42`), home returns (`G28`/`G30`), coordinate rotation and offsets
//! (`G68`, `G51`, `G52`, `G92`), canned cycles (`G73`, `G81–G89`), subprograms (`M98`,
//! `M99`), o-word control flow, `#` parameters, `[ ]` expressions, block delete `/`,
//! extra axes `U V W`, rotary axes the configured machine lacks, and anything unknown.
//!
//! Positions before every linear axis is known: a `G0` there is skipped with a warning
//! (the first positioning moves of a program often name only some axes), a `G1` is an
//! error. Rotary axes the machine has but the program has not named yet are taken as 0
//! with a warning.

use crate::error::{snippet, Result, ToolpathError, Warning};
use crate::lex::parse_number;
use crate::machine::MachineAxes;

/// One move of the program in posted machine axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GcodeMove {
    /// Axis values at the end of the move (mm for X Y Z, degrees for A B C).
    pub axes: MachineAxes,
    /// `G0` (a link move) rather than `G1` (a print move).
    pub rapid: bool,
    /// Tool centre point management (`G43.4`/`G43.5`) was on: X Y Z are the tool tip in
    /// the workpiece frame and only A B C go through the machine kinematics.
    pub tcpm: bool,
    /// Feed in mm/min where it is known (`G94`, or `G93` with a linear length); `None`
    /// for rapids, `G95` and pure rotary inverse-time moves.
    pub feed_mm_min: Option<f64>,
    /// 1-based line of the block.
    pub source_line: u32,
}

/// A parsed program.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GcodeProgram {
    /// Moves in program order.
    pub moves: Vec<GcodeMove>,
    /// Things accepted but worth telling.
    pub warnings: Vec<Warning>,
    /// Lines read.
    pub lines: u32,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Motion {
    Rapid,
    Linear,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FeedMode {
    PerMinute,
    InverseTime,
    PerRevolution,
}

/// A byte range of the current line, for messages.
#[derive(Debug, Clone, Copy, Default)]
struct Span {
    start: usize,
    end: usize,
}

#[derive(Debug, Default)]
struct Block {
    words: u32,
    motion: Option<(Motion, Span)>,
    incremental: Option<(bool, Span)>,
    inch: Option<(bool, Span)>,
    feed_mode: Option<(FeedMode, Span)>,
    machine_coords: Option<Span>,
    tcpm: Option<(bool, Span)>,
    allows_p: bool,
    p: Option<Span>,
    feed: Option<f64>,
    values: [Option<f64>; 6],
    value_spans: [Span; 6],
}

const AXIS_NAMES: [&str; 6] = ["X", "Y", "Z", "A", "B", "C"];
const MM_PER_INCH: f64 = 25.4;
const MAX_WARNINGS: usize = 200;

struct Parser<'a> {
    file: &'a str,
    bytes: &'a [u8],
    line: u32,
    line_start: usize,
    rotary_present: [bool; 3],
    warnings: Vec<Warning>,
    suppressed_warnings: usize,
}

impl<'a> Parser<'a> {
    fn col(&self, at: usize) -> u32 {
        u32::try_from(at.saturating_sub(self.line_start) + 1).unwrap_or(u32::MAX)
    }
    fn text(&self, span: Span) -> String {
        snippet(&self.bytes[span.start..span.end.max(span.start).min(self.bytes.len())])
    }
    fn syntax(&self, at: usize, expected: &'static str) -> ToolpathError {
        ToolpathError::Syntax {
            file: self.file.to_owned(),
            line: self.line,
            col: self.col(at),
            text: snippet(&self.bytes[at..]),
            expected,
        }
    }
    fn unsupported(&self, span: Span, why: &'static str) -> ToolpathError {
        ToolpathError::Unsupported {
            file: self.file.to_owned(),
            line: self.line,
            col: self.col(span.start),
            text: self.text(span),
            why,
        }
    }
    fn conflict(&self, span: Span, other: Span) -> ToolpathError {
        ToolpathError::Conflict {
            file: self.file.to_owned(),
            line: self.line,
            col: self.col(span.start),
            text: self.text(span),
            other: self.text(other),
        }
    }
    fn invalid(&self, span: Span, why: String) -> ToolpathError {
        ToolpathError::InvalidValue {
            file: self.file.to_owned(),
            line: self.line,
            col: self.col(span.start),
            text: self.text(span),
            why,
        }
    }
    fn warn(&mut self, span: Span, message: String) {
        if self.warnings.len() >= MAX_WARNINGS {
            self.suppressed_warnings += 1;
            return;
        }
        self.warnings.push(Warning {
            file: self.file.to_owned(),
            line: self.line,
            col: self.col(span.start),
            text: self.text(span),
            message,
        });
    }
}

/// Modal state carried from block to block.
#[derive(Debug)]
struct Modal {
    motion: Option<Motion>,
    incremental: bool,
    inch: bool,
    feed_mode: FeedMode,
    feed: Option<f64>,
    tcpm: bool,
    values: [f64; 6],
    known: [bool; 6],
}

/// Parses a G-code program. `rotary_present` says which of A, B, C the machine has;
/// words for the others are rejected.
pub fn parse_gcode(file: &str, bytes: &[u8], rotary_present: [bool; 3]) -> Result<GcodeProgram> {
    let mut p = Parser {
        file,
        bytes,
        line: 1,
        line_start: 0,
        rotary_present,
        warnings: Vec::new(),
        suppressed_warnings: 0,
    };
    let mut modal = Modal {
        motion: None,
        incremental: false,
        inch: false,
        feed_mode: FeedMode::PerMinute,
        feed: None,
        tcpm: false,
        values: [0.0; 6],
        known: [false; 6],
    };
    let mut moves = Vec::with_capacity(bytes.len() / 48 + 1);
    let mut i = 0usize;
    let n = bytes.len();
    loop {
        p.line_start = i;
        let mut block = Block::default();
        i = scan_block(&p, &mut block, i)?;
        finish_block(&mut p, &mut modal, &block, &mut moves)?;
        if i >= n {
            break;
        }
        i += 1; // past '\n'
        p.line = p.line.saturating_add(1);
    }
    if p.suppressed_warnings > 0 {
        let count = p.suppressed_warnings;
        p.warnings.push(Warning {
            file: file.to_owned(),
            line: p.line,
            col: 1,
            text: String::new(),
            message: format!("{count} further warnings not shown"),
        });
    }
    Ok(GcodeProgram {
        moves,
        warnings: p.warnings,
        lines: p.line,
    })
}

/// Reads the words of one line into `block`; returns the index of its `\n` (or the end).
fn scan_block(p: &Parser<'_>, block: &mut Block, mut i: usize) -> Result<usize> {
    let bytes = p.bytes;
    while let Some(&b) = bytes.get(i) {
        match b {
            b'\n' => break,
            b' ' | b'\t' | b'\r' => i += 1,
            b'(' => {
                let close = bytes[i..]
                    .iter()
                    .position(|&c| c == b')' || c == b'\n')
                    .filter(|&k| bytes[i + k] == b')');
                match close {
                    Some(k) => i += k + 1,
                    None => return Err(p.syntax(i, "a comment closed by `)` on the same line")),
                }
            }
            b';' => {
                i = skip_to_eol(bytes, i);
            }
            b'%' => {
                if block.words != 0 {
                    return Err(p.syntax(i, "a `%` tape marker alone on its line"));
                }
                i = skip_to_eol(bytes, i);
            }
            b'#' => {
                let span = Span {
                    start: i,
                    end: word_end(bytes, i),
                };
                return Err(p.unsupported(
                    span,
                    "`#` parameters are not evaluated; post the program without variables",
                ));
            }
            b'[' => {
                let span = Span {
                    start: i,
                    end: word_end(bytes, i),
                };
                return Err(p.unsupported(
                    span,
                    "`[ ]` expressions are not evaluated; post the program with plain numbers",
                ));
            }
            b'/' if block.words == 0 => {
                let span = Span {
                    start: i,
                    end: word_end(bytes, i),
                };
                return Err(p.unsupported(span, "block delete `/` depends on an operator switch; remove the marker or the block"));
            }
            b if b.is_ascii_alphabetic() => {
                i = scan_word(p, block, i)?;
            }
            _ => return Err(p.syntax(i, "a word: a letter followed by a number")),
        }
    }
    Ok(i)
}

fn skip_to_eol(bytes: &[u8], i: usize) -> usize {
    bytes[i..]
        .iter()
        .position(|&c| c == b'\n')
        .map_or(bytes.len(), |k| i + k)
}

/// End of a run of non-blank characters, for quoting the offending word.
fn word_end(bytes: &[u8], i: usize) -> usize {
    let mut j = i + 1;
    while let Some(&b) = bytes.get(j) {
        if b.is_ascii_whitespace() {
            break;
        }
        j += 1;
    }
    j
}

fn scan_word(p: &Parser<'_>, block: &mut Block, start: usize) -> Result<usize> {
    let bytes = p.bytes;
    let letter = bytes[start].to_ascii_uppercase();
    let mut i = start + 1;
    while let Some(&(b' ' | b'\t')) = bytes.get(i) {
        i += 1;
    }
    if letter == b'O' {
        return scan_o_word(p, block, start, i);
    }
    let Some(value) = parse_number(bytes, &mut i, false) else {
        let span = Span {
            start: i,
            end: word_end(bytes, i),
        };
        return Err(match bytes.get(i) {
            Some(b'#') => p.unsupported(
                span,
                "`#` parameters are not evaluated; post the program without variables",
            ),
            Some(b'[') => p.unsupported(
                span,
                "`[ ]` expressions are not evaluated; post the program with plain numbers",
            ),
            _ => p.syntax(start, "a number after the word letter"),
        });
    };
    let span = Span { start, end: i };
    if !value.is_finite() {
        return Err(p.invalid(span, "the number is too large".into()));
    }
    block.words += 1;
    match letter {
        b'G' => g_word(p, block, span, value)?,
        b'M' => {
            let m = value.round();
            if (value - m).abs() > 1e-9 {
                return Err(p.unsupported(span, "M-codes are whole numbers"));
            }
            if matches!(m as i64, 97..=99 | 198) {
                return Err(p.unsupported(
                    span,
                    "subprogram calls and returns are not executed; post the program flat",
                ));
            }
        }
        b'N' | b'T' | b'S' | b'H' | b'D' => {}
        b'F' => {
            if block.feed.is_some() {
                return Err(p.conflict(span, span));
            }
            block.feed = Some(value);
        }
        b'X' | b'Y' | b'Z' | b'A' | b'B' | b'C' => {
            let k = match letter {
                b'X' => 0,
                b'Y' => 1,
                b'Z' => 2,
                b'A' => 3,
                b'B' => 4,
                _ => 5,
            };
            if k >= 3 && !p.rotary_present[k - 3] {
                return Err(p.unsupported(
                    span,
                    "this rotary axis is not in the machine configuration (params: machine.rotary_axes)",
                ));
            }
            if block.values[k].is_some() {
                return Err(p.conflict(span, block.value_spans[k]));
            }
            block.values[k] = Some(value);
            block.value_spans[k] = span;
        }
        b'P' => block.p = Some(span),
        b'I' | b'J' | b'K' | b'R' => {
            return Err(p.unsupported(span, "arc words I J K R belong to G2/G3, which are not implemented; post with linear moves"));
        }
        b'U' | b'V' | b'W' => {
            return Err(p.unsupported(
                span,
                "extra linear axes U V W are not part of the machine model",
            ));
        }
        _ => return Err(p.unsupported(span, "this word letter is not understood by the importer")),
    }
    Ok(i)
}

/// `O1234` alone on its line is a Fanuc program number; any other o-word is control flow.
fn scan_o_word(p: &Parser<'_>, block: &mut Block, start: usize, mut i: usize) -> Result<usize> {
    let bytes = p.bytes;
    let number = parse_number(bytes, &mut i, false);
    let mut j = i;
    while let Some(&(b' ' | b'\t' | b'\r')) = bytes.get(j) {
        j += 1;
    }
    let rest_is_empty = matches!(bytes.get(j), None | Some(b'\n' | b'(' | b';'));
    let span = Span {
        start,
        end: word_end(bytes, start),
    };
    if number.is_none() || !rest_is_empty || block.words != 0 {
        return Err(p.unsupported(span, "o-word control flow (sub, call, if, while, ...) is not executed; post the program flat"));
    }
    Ok(i)
}

fn set_once<T: Copy>(
    p: &Parser<'_>,
    slot: &mut Option<(T, Span)>,
    value: T,
    span: Span,
) -> Result<()> {
    if let Some((_, other)) = *slot {
        return Err(p.conflict(span, other));
    }
    *slot = Some((value, span));
    Ok(())
}

fn g_word(p: &Parser<'_>, block: &mut Block, span: Span, value: f64) -> Result<()> {
    let tenths = (value * 10.0).round();
    if (value * 10.0 - tenths).abs() > 1e-6 || !(0.0..=10_000.0).contains(&tenths) {
        return Err(p.unsupported(span, "unknown G-code"));
    }
    match tenths as u32 {
        0 => set_once(p, &mut block.motion, Motion::Rapid, span)?,
        10 => set_once(p, &mut block.motion, Motion::Linear, span)?,
        20 | 30 => {
            return Err(p.unsupported(
                span,
                "arcs (G2/G3) are not implemented; post with linear moves",
            ))
        }
        40 => block.allows_p = true,
        150 | 170 | 171 | 180 | 181 | 190 | 191 => {}
        200 => set_once(p, &mut block.inch, true, span)?,
        210 => set_once(p, &mut block.inch, false, span)?,
        280 | 281 | 300 | 301 => {
            return Err(p.unsupported(
                span,
                "home returns move through machine positions the importer does not know",
            ))
        }
        434 | 435 => set_once(p, &mut block.tcpm, true, span)?,
        490 => set_once(p, &mut block.tcpm, false, span)?,
        400 | 430 | 431 | 432 | 500 | 690 | 800 | 901 | 911 | 960 | 970 | 980 | 990 => {}
        410 | 411 | 420 | 421 => {
            return Err(p.unsupported(
                span,
                "cutter radius compensation changes the path; post compensated output",
            ))
        }
        530 => block.machine_coords = Some(span),
        540 | 550 | 560 | 570 | 580 | 590 | 541 | 591 | 592 | 593 => {}
        610 | 611 => {}
        640 => block.allows_p = true,
        900 => set_once(p, &mut block.incremental, false, span)?,
        910 => set_once(p, &mut block.incremental, true, span)?,
        930 => set_once(p, &mut block.feed_mode, FeedMode::InverseTime, span)?,
        940 => set_once(p, &mut block.feed_mode, FeedMode::PerMinute, span)?,
        950 => set_once(p, &mut block.feed_mode, FeedMode::PerRevolution, span)?,
        510 | 511 | 520 | 680 | 681 | 682 | 683 | 684 | 920 | 921 | 922 | 923 => {
            return Err(p.unsupported(
                span,
                "scaling, coordinate rotation and offsets change the motion; post without them",
            ))
        }
        730 | 740 | 760 | 810..=890 => {
            return Err(p.unsupported(
                span,
                "canned cycles are not executed; post them as G0/G1 moves",
            ))
        }
        _ => return Err(p.unsupported(span, "unknown or unsupported G-code")),
    }
    Ok(())
}

fn finish_block(
    p: &mut Parser<'_>,
    modal: &mut Modal,
    block: &Block,
    moves: &mut Vec<GcodeMove>,
) -> Result<()> {
    if block.words == 0 {
        return Ok(());
    }
    if let Some(span) = block.p {
        if !block.allows_p {
            return Err(p.unsupported(span, "P is only accepted with G4 (dwell) or G64 (blending)"));
        }
    }
    if let Some((inch, _)) = block.inch {
        modal.inch = inch;
    }
    if let Some((incremental, _)) = block.incremental {
        modal.incremental = incremental;
    }
    if let Some((mode, _)) = block.feed_mode {
        modal.feed_mode = mode;
    }
    if let Some(f) = block.feed {
        modal.feed = Some(if modal.inch && modal.feed_mode != FeedMode::InverseTime {
            f * MM_PER_INCH
        } else {
            f
        });
    }
    if let Some((motion, _)) = block.motion {
        modal.motion = Some(motion);
    }
    if let Some((tcpm, _)) = block.tcpm {
        modal.tcpm = tcpm;
    }
    let Some(first_axis) = (0..6).find(|&k| block.values[k].is_some()) else {
        return Ok(());
    };
    let first_span = block.value_spans[first_axis];
    if let Some(g53) = block.machine_coords {
        for k in 0..6 {
            if block.values[k].is_some() {
                modal.known[k] = false;
            }
        }
        p.warn(g53, "move in machine coordinates (G53) skipped; its axes are unknown until programmed again".into());
        return Ok(());
    }
    let Some(motion) = modal.motion else {
        return Err(p.invalid(first_span, "axis words before any G0/G1 motion mode".into()));
    };
    let scale = if modal.inch { MM_PER_INCH } else { 1.0 };
    let previous = modal.values;
    for k in 0..6 {
        let Some(v) = block.values[k] else { continue };
        let v = if k < 3 { v * scale } else { v };
        if modal.incremental {
            if !modal.known[k] && k < 3 {
                return Err(p.invalid(
                    block.value_spans[k],
                    format!(
                        "incremental (G91) move while {} is not known yet",
                        AXIS_NAMES[k]
                    ),
                ));
            }
            modal.values[k] += v;
        } else {
            modal.values[k] = v;
        }
        if !modal.values[k].is_finite() {
            return Err(p.invalid(block.value_spans[k], "the position overflows".into()));
        }
        modal.known[k] = true;
    }
    if let Some(k) = (0..3).find(|&k| !modal.known[k]) {
        if motion == Motion::Rapid {
            p.warn(
                first_span,
                format!(
                    "positioning move skipped: {} is not known yet",
                    AXIS_NAMES[k]
                ),
            );
            return Ok(());
        }
        return Err(p.invalid(
            first_span,
            format!(
                "G1 move while {} is not known yet; program it on an earlier G0",
                AXIS_NAMES[k]
            ),
        ));
    }
    for k in 3..6 {
        if p.rotary_present[k - 3] && !modal.known[k] {
            modal.known[k] = true;
            modal.values[k] = 0.0;
            p.warn(
                first_span,
                format!(
                    "{} not programmed before the first move; taken as 0",
                    AXIS_NAMES[k]
                ),
            );
        }
    }
    let feed_mm_min = match (motion, modal.feed_mode) {
        (Motion::Rapid, _) | (_, FeedMode::PerRevolution) => None,
        (Motion::Linear, FeedMode::PerMinute) => modal.feed,
        (Motion::Linear, FeedMode::InverseTime) => {
            let Some(f) = block.feed else {
                return Err(p.invalid(
                    first_span,
                    "inverse-time feed (G93) needs F on every G1 block".into(),
                ));
            };
            let length_mm = ((modal.values[0] - previous[0]).powi(2)
                + (modal.values[1] - previous[1]).powi(2)
                + (modal.values[2] - previous[2]).powi(2))
            .sqrt();
            (length_mm > 0.0).then_some(length_mm * f)
        }
    };
    if motion == Motion::Linear && modal.feed_mode == FeedMode::PerMinute && modal.feed.is_none() {
        p.warn(first_span, "G1 without any F so far; feed unknown".into());
    }
    moves.push(GcodeMove {
        axes: MachineAxes {
            linear_mm: [modal.values[0], modal.values[1], modal.values[2]],
            rotary_deg: [modal.values[3], modal.values[4], modal.values[5]],
        },
        rapid: motion == Motion::Rapid,
        tcpm: modal.tcpm,
        feed_mm_min,
        source_line: p.line,
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const BC: [bool; 3] = [false, true, true];

    fn parse(s: &str) -> Result<GcodeProgram> {
        parse_gcode("t.nc", s.as_bytes(), BC)
    }

    fn err(s: &str) -> String {
        parse(s).unwrap_err().to_string()
    }

    #[test]
    fn reads_a_posted_program() {
        let prog = parse(
            "%\nO0001 (WINDSHIELD)\nN10 G21 G90 G94 G17 G40 G49 G80\nN20 T1 M6\nN30 G54 G0 X  16.339 Y-.5 B0. C0.\n\
             N40 G43 Z25. H1\nN50 G1 X17 F2000. ; print\nN60 Y1 B-12.5 C370\nM30\n%\n",
        )
        .unwrap();
        // N30 is skipped (Z unknown), N40, N50, N60 move.
        assert_eq!(prog.moves.len(), 3);
        assert_eq!(prog.warnings.len(), 1, "{:?}", prog.warnings);
        assert!(prog.warnings[0].message.contains("Z is not known"));
        let m = prog.moves[0];
        assert!(m.rapid);
        assert_eq!(m.axes.linear_mm, [16.339, -0.5, 25.0]);
        assert_eq!(m.source_line, 6);
        let m = prog.moves[2];
        assert!(!m.rapid);
        assert_eq!(m.axes.linear_mm, [17.0, 1.0, 25.0]);
        assert_eq!(m.axes.rotary_deg, [0.0, -12.5, 370.0]);
        assert_eq!(m.feed_mm_min, Some(2000.0));
    }

    #[test]
    fn incremental_inch_and_inverse_time() {
        let prog =
            parse("G20 G90 G0 X1 Y1 Z1 B0 C0\nG91 G1 X1 F10\nG93 G1 X-1 F2\nG21 G90 G1 X0 F3\n")
                .unwrap();
        assert_eq!(prog.moves[0].axes.linear_mm, [25.4, 25.4, 25.4]);
        assert_eq!(prog.moves[1].axes.linear_mm, [50.8, 25.4, 25.4]);
        assert_eq!(prog.moves[1].feed_mm_min, Some(254.0));
        assert_eq!(prog.moves[2].axes.linear_mm, [25.4, 25.4, 25.4]);
        assert!((prog.moves[2].feed_mm_min.unwrap() - 2.0 * 25.4).abs() < 1e-12);
        assert_eq!(prog.moves[3].axes.linear_mm, [0.0, 25.4, 25.4]);
    }

    #[test]
    fn g53_moves_are_skipped_and_axes_forgotten() {
        let prog = parse("G0 X0 Y0 Z0\nG53 G0 Z0\nG0 X1\n").unwrap();
        assert_eq!(prog.moves.len(), 1);
        // B and C taken as 0, the G53 move, and the G0 X1 while Z is unknown.
        assert_eq!(prog.warnings.len(), 4, "{:?}", prog.warnings);
        let e = err("G0 X0 Y0 Z0\nG53 Z0\nG1 X1 F100\n");
        assert!(e.starts_with("t.nc:3:4: invalid `X1`"), "{e}");
    }

    #[test]
    fn rejections_name_line_column_and_word() {
        let cases: &[(&str, &str)] = &[
            (
                "G0 X0 Y0 Z0\n  G2 X1 Y1 I1",
                "t.nc:2:3: `G2` is not supported",
            ),
            ("G0 X0 Y0 Z0\nG1 X1 I5", "t.nc:2:7: `I5` is not supported"),
            ("#1=5\n", "t.nc:1:1: `#1=5` is not supported"),
            ("G0 X[1+2]\n", "t.nc:1:5: `[1+2]` is not supported"),
            ("G0 X#1\n", "t.nc:1:5: `#1` is not supported"),
            ("o100 sub\n", "t.nc:1:1: `o100` is not supported"),
            ("N1 O100\n", "t.nc:1:4: `O100` is not supported"),
            ("G0 A10\n", "t.nc:1:4: `A10` is not supported"),
            ("G0 G1 X1\n", "t.nc:1:4: `G1` conflicts with `G0`"),
            ("G0 X1 X2\n", "t.nc:1:7: `X2` conflicts with `X1`"),
            ("G0 X\n", "t.nc:1:4: syntax error at `X`"),
            ("G0 X1 (open\n", "t.nc:1:7: syntax error at `(open`"),
            ("G0 X1 %\n", "t.nc:1:7: syntax error at `%`"),
            ("G0 X1 @\n", "t.nc:1:7: syntax error at `@`"),
            ("G81 X1\n", "t.nc:1:1: `G81` is not supported"),
            ("M98 P100\n", "t.nc:1:1: `M98` is not supported"),
            ("G1 X1 F1\n", "t.nc:1:4: invalid `X1`"),
            ("/G0 X1\n", "t.nc:1:1: `/G0` is not supported"),
            ("G0 X0 Y0 Z0\nG93 G1 X1\n", "t.nc:2:8: invalid `X1`"),
            ("G0 P5\n", "t.nc:1:4: `P5` is not supported"),
            ("G0 X1e400\n", "t.nc:1:6: `e400` is not supported"),
        ];
        for (input, want) in cases {
            let got = err(input);
            assert!(
                got.starts_with(want),
                "input {input:?}: got {got:?}, want {want:?}"
            );
            assert!(!got.contains('\n'));
        }
    }

    #[test]
    fn overflowing_numbers_are_rejected() {
        let input = format!("G0 X1{}\n", "0".repeat(400));
        let got = parse(&input).unwrap_err().to_string();
        assert!(got.starts_with("t.nc:1:4: invalid `X1000"), "{got}");
    }

    #[test]
    fn accepts_harmless_words_and_forms() {
        let prog = parse(
            "( header )\nG17 G40 G64 P0.01 G61.1 G54.1 G43.4 H1\nG4 P1.5\nM3 S1000 T2 D1\n\
             g0 x0 y0 z0 b0 c0\n\t G1 X1. F100 (inline) Y2. ;tail\r\nN70G1X3Y4Z5\n",
        )
        .unwrap();
        assert_eq!(prog.moves.len(), 3);
        assert!(prog.moves[0].tcpm);
        assert_eq!(prog.moves[2].axes.linear_mm, [3.0, 4.0, 5.0]);
        assert!(prog.warnings.is_empty(), "{:?}", prog.warnings);
    }
}
