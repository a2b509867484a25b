//! 5-axis G-code as NX / LinuxCNC / Fanuc / HAAS / Siemens / Heidenhain (ISO)
//! post-processors write it, read into posted machine axes.
//!
//! Honoured: `G0`/`G1` (modal), modal `X Y Z A B C F`, `G90`/`G91`, `G20`/`G21` (without
//! either, millimetres are assumed with a warning), `G93`/`G94`/`G95` (`G93` inverse time:
//! `F` must be on every `G1`/`G2`/`G3` block), `N` numbers, `( )` and `;` comments, `%` tape
//! markers, a program number `O1234` or name `O<name>` alone on its line, whitespace
//! between letter and value, numbers like `B0.` and `-.5`. `G53` blocks with axis words
//! move in machine coordinates the importer does not know: the move is skipped with a
//! warning and the axes it names become unknown until programmed again. `G28`/`G30` (home
//! returns) are skipped the same way: the axes they name (all axes when they name none)
//! become unknown; a rotary axis sent home must be programmed again before the next move.
//!
//! Arcs `G2`/`G3` (modal, print moves) in the plane of `G17`/`G18`/`G19` (X Y, Z X, Y Z;
//! `G3` turns counter-clockwise seen from the plane normal's tip), centre by `I J K`
//! (incremental from the start, `G91.1`, the default; absolute with `G90.1`) or by `R`
//! (negative: the arc longer than 180°); `I J K` with the end at the start is a full circle.
//! They are cut into chords with a sagitta of at most [`ARC_CHORD_ERROR_MM`]; the normal
//! axis and A B C are interpolated linearly along the arc. Refused with file:line:col: an R
//! arc from a point to itself, start and end radius differing by more than
//! [`ARC_RADIUS_TOLERANCE_MM`] (both radii named), no centre words, a centre word of the
//! normal axis, more than [`MAX_CHORDS_PER_ARC`] chords for one arc or
//! [`GcodeOptions::max_arc_points`] for the file.
//!
//! Tool centre point management: the machine file lists the words its control uses
//! ([`crate::machine::TcpWords`]: `G43.4`/`G43.5`/`G49` Fanuc, `G234`/`G49` HAAS,
//! `M428`/`M429` LinuxCNC switchkins, `TRAORI`/`TRAFOOF` Siemens, `M128`/`M129`
//! Heidenhain). While on, X Y Z are the tool tip in the workpiece frame and only A B C go
//! through the machine kinematics ([`crate::Machine::forward_tcpm`]). A TCP word the
//! machine file does not declare is refused, and so are switches the importer cannot
//! model (`M430`, `G12.1`/`G13.1`, `G254`/`G255`, `TRACYL`, `TRANSMIT`, `TRAANG`,
//! `CYCLE800`, `TRAORI` with vector arguments, `G43`/`G44` while `G43.4`/`G43.5` is on, an
//! undeclared `G49` while TCP is on). An undeclared `G49` with TCP off only cancels the
//! tool length offset (harmless).
//!
//! Accepted and ignored (they do not move the tool): `T M S H D`, `G4` (with `P`), `G15`,
//! `G40`, `G43`/`G44` (tool length), `G50`, `G54–G59`, `G54.1`, `G59.x`,
//! `G61`/`G61.1`/`G64` (with `P`), `G69`, `G80`, `G96`/`G97`, `G98`/`G99`.
//!
//! Rejected with file:line:col and the word: cutter compensation (`G41`/`G42`),
//! `G28.1`/`G30.1`, coordinate rotation and offsets (`G68`, `G51`, `G52`, `G92`), canned
//! cycles (`G73`, `G81–G89`), subprograms (`M98`, `M99`), o-word control flow, `#`
//! parameters, `[ ]` expressions, block delete `/`, extra axes `U V W`, rotary axes the
//! configured machine lacks, and anything unknown.
//!
//! Positions before every linear axis is known: a `G0` there is skipped with a warning
//! (the first positioning moves of a program often name only some axes), a `G1` is an
//! error. Rotary axes the machine has but the program has not named yet are taken as 0
//! with a warning.

use crate::error::{snippet, Result, ToolpathError, Warning};
use crate::lex::parse_number;
use crate::machine::{MachineAxes, TcpWord, TcpWords};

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
    /// `G2` (clockwise seen from the plane normal's tip) or `G3`.
    Arc {
        clockwise: bool,
    },
}

/// The arc plane: `(u, v, w)` axis indices, `u × v = w`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Plane {
    /// `G17`: X Y, normal Z.
    Xy,
    /// `G18`: Z X, normal Y.
    Zx,
    /// `G19`: Y Z, normal X.
    Yz,
    /// `G17.1`/`G18.1`/`G19.1`: planes of U V W, which the importer does not have.
    Uvw,
}

impl Plane {
    fn axes(self) -> Option<(usize, usize, usize)> {
        match self {
            Self::Xy => Some((0, 1, 2)),
            Self::Zx => Some((2, 0, 1)),
            Self::Yz => Some((1, 2, 0)),
            Self::Uvw => None,
        }
    }
    fn name(self) -> &'static str {
        match self {
            Self::Xy => "G17",
            Self::Zx => "G18",
            Self::Yz => "G19",
            Self::Uvw => "G17.1/G18.1/G19.1",
        }
    }
}

/// Options of [`parse_gcode_with`].
#[derive(Debug, Clone, PartialEq)]
pub struct GcodeOptions {
    /// Which of A, B, C the machine has; words for the others are rejected.
    pub rotary_present: [bool; 3],
    /// The TCP words the machine's control honours.
    pub tcp: TcpWords,
    /// The machine's name, for messages.
    pub machine_name: String,
    /// Most chord points all arcs of the file together may become
    /// ([`MAX_ARC_POINTS`] by default).
    pub max_arc_points: u64,
}

/// Largest chord (sagitta) error of a linearised arc, mm.
pub const ARC_CHORD_ERROR_MM: f64 = 0.001;
/// Largest difference between an arc's start and end radius, mm.
pub const ARC_RADIUS_TOLERANCE_MM: f64 = 0.01;
/// Most chord points one arc may become.
pub const MAX_CHORDS_PER_ARC: u64 = 20_000;
/// Most chord points all arcs of a file together may become.
pub const MAX_ARC_POINTS: u64 = 2_000_000;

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
    tcpm: Option<((bool, TcpWord), Span)>,
    /// `G49` that the machine file does not declare as a TCP word: tool length off only.
    tool_length_off: Option<Span>,
    /// `G43`/`G44` tool length compensation.
    tool_length_on: Option<Span>,
    plane: Option<(Plane, Span)>,
    arc_centre_absolute: Option<(bool, Span)>,
    home: Option<Span>,
    /// `I J K` (arc centre), file units.
    centre: [Option<f64>; 3],
    centre_spans: [Span; 3],
    /// `R` (arc radius), file units.
    radius: Option<(f64, Span)>,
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
    tcp: &'a TcpWords,
    machine_name: &'a str,
    max_arc_points: u64,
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
    fn kinematics(&self, span: Span, why: String) -> ToolpathError {
        ToolpathError::Kinematics {
            file: self.file.to_owned(),
            line: self.line,
            col: self.col(span.start),
            text: self.text(span),
            machine: format!("`{}`: {}", self.machine_name, self.tcp.describe()),
            why,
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
    /// The word that switched TCP on.
    tcp_word: Option<TcpWord>,
    values: [f64; 6],
    known: [bool; 6],
    /// Line of the `G28`/`G30` that sent the axis home (0: none since it was programmed).
    homed_line: [u32; 6],
    plane: Plane,
    arc_centre_absolute: bool,
    /// `G20`/`G21` seen.
    units_given: bool,
    units_warned: bool,
    /// Chord points made from arcs so far.
    arc_points: u64,
}

/// Parses a G-code program with the default TCP words (`G43.4`/`G43.5` on, `G49` off).
/// `rotary_present` says which of A, B, C the machine has; words for the others are
/// rejected.
pub fn parse_gcode(file: &str, bytes: &[u8], rotary_present: [bool; 3]) -> Result<GcodeProgram> {
    parse_gcode_with(
        file,
        bytes,
        &GcodeOptions {
            rotary_present,
            tcp: TcpWords::default(),
            machine_name: "default".into(),
            max_arc_points: MAX_ARC_POINTS,
        },
    )
}

/// Parses a G-code program for a machine: its rotary axes and its TCP words.
pub fn parse_gcode_with(file: &str, bytes: &[u8], options: &GcodeOptions) -> Result<GcodeProgram> {
    let mut p = Parser {
        file,
        bytes,
        line: 1,
        line_start: 0,
        rotary_present: options.rotary_present,
        tcp: &options.tcp,
        machine_name: &options.machine_name,
        max_arc_points: options.max_arc_points,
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
        tcp_word: None,
        values: [0.0; 6],
        known: [false; 6],
        homed_line: [0; 6],
        plane: Plane::Xy,
        arc_centre_absolute: false,
        units_given: false,
        units_warned: false,
        arc_points: 0,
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

/// Reads one word (letter and value, or an expression or comment) of a block starting at
/// byte `start`; returns where the next word starts.
fn scan_word(p: &Parser<'_>, block: &mut Block, start: usize) -> Result<usize> {
    let bytes = p.bytes;
    let letter = bytes[start].to_ascii_uppercase();
    if bytes.get(start + 1).is_some_and(u8::is_ascii_alphabetic) {
        if let Some(end) = keyword(p, block, start)? {
            return Ok(end);
        }
    }
    let mut i = start + 1;
    while let Some(&(b' ' | b'\t')) = bytes.get(i) {
        i += 1;
    }
    if letter == b'O' {
        return scan_o_word(p, block, start, i);
    }
    let (value, span) = word_value(p, start, &mut i)?;
    block.words += 1;
    match letter {
        b'G' => g_word(p, block, span, value)?,
        b'M' => m_word(p, block, span, value)?,
        b'N' | b'T' | b'S' | b'H' | b'D' => {}
        b'F' => {
            if block.feed.is_some() {
                return Err(p.conflict(span, span));
            }
            block.feed = Some(value);
        }
        b'X' | b'Y' | b'Z' | b'A' | b'B' | b'C' => axis_word(p, block, letter, span, value)?,
        b'P' => block.p = Some(span),
        b'I' | b'J' | b'K' => {
            let k = usize::from(letter - b'I');
            if block.centre[k].is_some() {
                return Err(p.conflict(span, block.centre_spans[k]));
            }
            block.centre[k] = Some(value);
            block.centre_spans[k] = span;
        }
        b'R' => {
            if let Some((_, other)) = block.radius {
                return Err(p.conflict(span, other));
            }
            block.radius = Some((value, span));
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

/// The finite number of the word whose letter is at `start`, read from byte `*i` (`*i`
/// moves past it), and the word's span; `#` parameters and `[ ]` expressions in its place
/// are refused.
fn word_value(p: &Parser<'_>, start: usize, i: &mut usize) -> Result<(f64, Span)> {
    let bytes = p.bytes;
    let Some(value) = parse_number(bytes, i, false) else {
        let span = Span {
            start: *i,
            end: word_end(bytes, *i),
        };
        return Err(match bytes.get(*i) {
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
    let span = Span { start, end: *i };
    if !value.is_finite() {
        return Err(p.invalid(span, "the number is too large".into()));
    }
    Ok((value, span))
}

/// An `M` word: the TCP switches, refused subprogram calls and `M430`; every other M-code
/// (spindle, coolant, tool change, program end) does not move the tool and is accepted.
fn m_word(p: &Parser<'_>, block: &mut Block, span: Span, value: f64) -> Result<()> {
    let m = value.round();
    if (value - m).abs() > 1e-9 {
        return Err(p.unsupported(span, "M-codes are whole numbers"));
    }
    match m as i64 {
        97..=99 | 198 => {
            return Err(p.unsupported(
                span,
                "subprogram calls and returns are not executed; post the program flat",
            ))
        }
        128 => tcp_word(p, block, TcpWord::M128, span)?,
        129 => tcp_word(p, block, TcpWord::M129, span)?,
        428 => tcp_word(p, block, TcpWord::M428, span)?,
        429 => tcp_word(p, block, TcpWord::M429, span)?,
        430 => {
            return Err(p.kinematics(
                span,
                "M430 selects LinuxCNC's user-provided kinematics (switchkins type 2), which the importer cannot model".into(),
            ))
        }
        _ => {}
    }
    Ok(())
}

/// An axis word `X Y Z A B C` (`letter` upper case): refused for a rotary axis the machine
/// lacks and when the block already names the axis.
fn axis_word(p: &Parser<'_>, block: &mut Block, letter: u8, span: Span, value: f64) -> Result<()> {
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
    Ok(())
}

/// `O1234` or `O<name>` alone on its line is a program number or name; any other o-word
/// is control flow.
fn scan_o_word(p: &Parser<'_>, block: &mut Block, start: usize, mut i: usize) -> Result<usize> {
    let bytes = p.bytes;
    let number = if bytes.get(i) == Some(&b'<') {
        // `O<name>`: a program name (LinuxCNC-style angle brackets) when alone on its line
        let close = bytes[i..]
            .iter()
            .position(|&c| c == b'>' || c == b'\n')
            .filter(|&k| bytes[i + k] == b'>');
        close.map(|k| {
            i += k + 1;
            0.0
        })
    } else {
        parse_number(bytes, &mut i, false)
    };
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

/// A multi-letter word starting at `start` (Siemens `TRAORI`, `TRAFOOF`, ...). Returns
/// the end of the word when it is one the importer knows, `None` to read it as ordinary
/// letter-number words (which then fails with a syntax error as before).
fn keyword(p: &Parser<'_>, block: &mut Block, start: usize) -> Result<Option<usize>> {
    let bytes = p.bytes;
    let mut end = start;
    while bytes
        .get(end)
        .is_some_and(|b| b.is_ascii_alphanumeric() || *b == b'_')
    {
        end += 1;
    }
    let name = &bytes[start..end];
    // optional `( ... )` arguments on the same line
    let mut after = end;
    if bytes.get(end) == Some(&b'(') {
        if let Some(k) = bytes[end..]
            .iter()
            .position(|&c| c == b')' || c == b'\n')
            .filter(|&k| bytes[end + k] == b')')
        {
            after = end + k + 1;
        }
    }
    let span = Span { start, end: after };
    let is = |w: &[u8]| name.eq_ignore_ascii_case(w);
    if is(b"TRAORI") {
        // TRAORI or TRAORI(n): the n-th 5-axis transformation of the machine data
        let args = &bytes[end..after];
        let plain = args.is_empty()
            || (args.len() >= 3 && args[1..args.len() - 1].iter().all(u8::is_ascii_digit));
        if !plain {
            return Err(p.kinematics(
                span,
                "TRAORI with a base-tool or offset vector changes the kinematics; the importer models only TRAORI or TRAORI(n)".into(),
            ));
        }
        block.words += 1;
        tcp_word(p, block, TcpWord::Traori, span)?;
        return Ok(Some(after));
    }
    if is(b"TRAFOOF") {
        block.words += 1;
        tcp_word(p, block, TcpWord::Trafoof, span)?;
        return Ok(Some(end));
    }
    for other in [
        &b"TRACYL"[..],
        b"TRANSMIT",
        b"TRAANG",
        b"TRACON",
        b"CYCLE800",
    ] {
        if is(other) {
            return Err(p.kinematics(
                span,
                "this Siemens transformation or swivel cycle changes the kinematics in a way the importer cannot model; post the program with TRAORI or plain axes".into(),
            ));
        }
    }
    Ok(None)
}

/// A TCP word: honoured when the machine file declares it, refused otherwise (except
/// `G49`, which on its own only cancels the tool length offset).
fn tcp_word(p: &Parser<'_>, block: &mut Block, word: TcpWord, span: Span) -> Result<()> {
    match p.tcp.role(word) {
        Some(on) => set_once(p, &mut block.tcpm, (on, word), span),
        None if word == TcpWord::G49 => {
            block.tool_length_off = Some(span);
            Ok(())
        }
        None => Err(p.kinematics(
            span,
            format!(
                "this word switches tool centre point management {} on some controls, but the machine file does not declare it; importing it with the wrong kinematics would misplace the path",
                if word.switches_on() { "on" } else { "off" }
            ),
        )),
    }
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

/// A `G` word: the modal groups it sets in `block` (motion, plane, units, distance and
/// feed modes, arc centres, TCP, tool length, machine coordinates, home returns) or, via
/// [`refused_g_code`], why the importer refuses it.
fn g_word(p: &Parser<'_>, block: &mut Block, span: Span, value: f64) -> Result<()> {
    let tenths = (value * 10.0).round();
    if (value * 10.0 - tenths).abs() > 1e-6 || !(0.0..=10_000.0).contains(&tenths) {
        return Err(p.unsupported(span, "unknown G-code"));
    }
    let code = tenths as u32;
    if let Some(refusal) = refused_g_code(p, span, code) {
        return Err(refusal);
    }
    match code {
        0 => set_once(p, &mut block.motion, Motion::Rapid, span)?,
        10 => set_once(p, &mut block.motion, Motion::Linear, span)?,
        20 => set_once(p, &mut block.motion, Motion::Arc { clockwise: true }, span)?,
        30 => set_once(p, &mut block.motion, Motion::Arc { clockwise: false }, span)?,
        40 => block.allows_p = true,
        150 => {}
        170 => set_once(p, &mut block.plane, Plane::Xy, span)?,
        180 => set_once(p, &mut block.plane, Plane::Zx, span)?,
        190 => set_once(p, &mut block.plane, Plane::Yz, span)?,
        171 | 181 | 191 => set_once(p, &mut block.plane, Plane::Uvw, span)?,
        200 => set_once(p, &mut block.inch, true, span)?,
        210 => set_once(p, &mut block.inch, false, span)?,
        280 | 300 => {
            if let Some(other) = block.home {
                return Err(p.conflict(span, other));
            }
            block.home = Some(span);
        }
        434 => tcp_word(p, block, TcpWord::G43_4, span)?,
        435 => tcp_word(p, block, TcpWord::G43_5, span)?,
        490 => tcp_word(p, block, TcpWord::G49, span)?,
        2340 => tcp_word(p, block, TcpWord::G234, span)?,
        430 | 440 => {
            if let Some(other) = block.tool_length_on {
                return Err(p.conflict(span, other));
            }
            block.tool_length_on = Some(span);
        }
        901 => set_once(p, &mut block.arc_centre_absolute, true, span)?,
        911 => set_once(p, &mut block.arc_centre_absolute, false, span)?,
        400 | 431 | 432 | 500 | 690 | 800 | 960 | 970 | 980 | 990 => {}
        530 => block.machine_coords = Some(span),
        540 | 550 | 560 | 570 | 580 | 590 | 541 | 591 | 592 | 593 => {}
        610 | 611 => {}
        640 => block.allows_p = true,
        900 => set_once(p, &mut block.incremental, false, span)?,
        910 => set_once(p, &mut block.incremental, true, span)?,
        930 => set_once(p, &mut block.feed_mode, FeedMode::InverseTime, span)?,
        940 => set_once(p, &mut block.feed_mode, FeedMode::PerMinute, span)?,
        950 => set_once(p, &mut block.feed_mode, FeedMode::PerRevolution, span)?,
        _ => return Err(p.unsupported(span, "unknown or unsupported G-code")),
    }
    Ok(())
}

/// Why the importer refuses G-code `code` (in tenths: `G12.1` is 121), or `None` when it
/// is not one of the refused codes: kinematics it cannot model, stored positions, cutter
/// compensation, transformations of the motion and canned cycles.
fn refused_g_code(p: &Parser<'_>, span: Span, code: u32) -> Option<ToolpathError> {
    Some(match code {
        121 | 131 => p.kinematics(
                span,
                "G12.1/G13.1 select a LinuxCNC kinematics type by number (or Fanuc polar interpolation); which kinematics that is depends on the control's configuration, so the importer cannot model it".into(),
            ),
        281 | 301 => p.unsupported(
                span,
                "G28.1/G30.1 store or return to positions the importer does not know",
            ),
        2540 | 2550 => p.kinematics(
                span,
                "HAAS dynamic work offset (G254/G255) moves the work coordinates with the rotary axes; the importer cannot model it, post with TCPC (G234) instead".into(),
            ),
        410 | 411 | 420 | 421 => p.unsupported(
                span,
                "cutter radius compensation changes the path; post compensated output",
            ),
        510 | 511 | 520 | 680 | 681 | 682 | 683 | 684 | 920 | 921 | 922 | 923 => p.unsupported(
                span,
                "scaling, coordinate rotation and offsets change the motion; post without them",
            ),
        730 | 740 | 760 | 810..=890 => p.unsupported(
                span,
                "canned cycles are not executed; post them as G0/G1 moves",
            ),
        _ => return None,
    })
}

/// The effect of one parsed block: modal state, units, TCP mode, the move it makes.
///
/// Long on purpose: one arm per G/M group of the dialect, in the order the controller
/// applies them within a block; each refuses what it does not execute, naming the word.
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
        modal.units_given = true;
    }
    if let Some((incremental, _)) = block.incremental {
        modal.incremental = incremental;
    }
    if let Some((mode, _)) = block.feed_mode {
        modal.feed_mode = mode;
    }
    if let Some((plane, _)) = block.plane {
        modal.plane = plane;
    }
    if let Some((absolute, _)) = block.arc_centre_absolute {
        modal.arc_centre_absolute = absolute;
    }
    if let Some(f) = block.feed {
        modal.feed = Some(if modal.inch && modal.feed_mode != FeedMode::InverseTime {
            f * MM_PER_INCH
        } else {
            f
        });
    }
    tcp_state(p, modal, block)?;
    if let Some(home) = block.home {
        return home_return(p, modal, block, home);
    }
    if let Some((motion, _)) = block.motion {
        modal.motion = Some(motion);
    }
    let first_centre = (0..3)
        .find(|&k| block.centre[k].is_some())
        .map(|k| block.centre_spans[k])
        .or(block.radius.map(|(_, s)| s));
    let is_arc = matches!(modal.motion, Some(Motion::Arc { .. }));
    if let Some(span) = first_centre {
        if !is_arc {
            return Err(p.unsupported(
                span,
                "arc words I J K R belong to G2/G3; this block is not an arc",
            ));
        }
    }
    let first_axis = (0..6).find(|&k| block.values[k].is_some());
    let first_span = match (first_axis, first_centre) {
        (Some(k), _) => block.value_spans[k],
        (None, Some(span)) => span,
        (None, None) => return Ok(()),
    };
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
    if !modal.units_given && !modal.units_warned {
        modal.units_warned = true;
        p.warn(
            first_span,
            "no G20/G21 before the first move; millimetres (G21) assumed".into(),
        );
    }
    let scale = if modal.inch { MM_PER_INCH } else { 1.0 };
    let previous = modal.values;
    let known_before = modal.known;
    if is_arc {
        if let Some(k) = (0..3).find(|&k| !known_before[k]) {
            return Err(p.invalid(
                first_span,
                format!(
                    "arc while {} is not known yet; program the start point on an earlier G0/G1",
                    AXIS_NAMES[k]
                ),
            ));
        }
    }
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
        modal.homed_line[k] = 0;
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
            if modal.homed_line[k] != 0 {
                return Err(p.invalid(
                    first_span,
                    format!(
                        "{} was sent home by G28/G30 on line {} and not programmed since; its position is not known",
                        AXIS_NAMES[k], modal.homed_line[k]
                    ),
                ));
            }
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
    let mut start = previous;
    for k in 3..6 {
        if !known_before[k] {
            start[k] = modal.values[k];
        }
    }
    if let Motion::Arc { clockwise } = motion {
        let span = block.motion.map_or(first_span, |(_, s)| s);
        return arc(p, modal, block, span, clockwise, &start, moves);
    }
    let feed_mm_min = match (motion, modal.feed_mode) {
        (Motion::Rapid, _) | (_, FeedMode::PerRevolution) => None,
        (_, FeedMode::PerMinute) => modal.feed,
        (_, FeedMode::InverseTime) => {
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

/// TCP words of the block against the modal state.
fn tcp_state(p: &Parser<'_>, modal: &mut Modal, block: &Block) -> Result<()> {
    let fanuc_on = matches!(modal.tcp_word, Some(TcpWord::G43_4 | TcpWord::G43_5));
    if let Some(span) = block.tool_length_on {
        if let Some(((_, TcpWord::G43_4 | TcpWord::G43_5), other)) = block.tcpm {
            return Err(p.conflict(span, other));
        }
        if modal.tcpm && fanuc_on && block.tcpm.is_none() {
            return Err(p.kinematics(
                span,
                "G43/G44 share the modal group of G43.4/G43.5 and cancel TCP on Fanuc controls; post G49 before switching to plain tool length compensation".into(),
            ));
        }
    }
    if let Some(span) = block.tool_length_off {
        if modal.tcpm && block.tcpm.is_none() {
            return Err(p.kinematics(
                span,
                "G49 is not a TCP-off word of this machine file, and TCP is on: what it does to the kinematics is not known".into(),
            ));
        }
    }
    if let Some(((on, word), _)) = block.tcpm {
        modal.tcpm = on;
        modal.tcp_word = on.then_some(word);
    }
    Ok(())
}

/// `G28`/`G30`: the home return is not part of the path. The axes it names (all axes
/// when it names none) go to a machine position the importer does not know: they become
/// unknown until programmed again.
fn home_return(p: &mut Parser<'_>, modal: &mut Modal, block: &Block, home: Span) -> Result<()> {
    if let Some((_, other)) = block.motion {
        return Err(p.conflict(home, other));
    }
    if let Some(other) = block.machine_coords {
        return Err(p.conflict(home, other));
    }
    if let Some(span) = (0..3)
        .find(|&k| block.centre[k].is_some())
        .map(|k| block.centre_spans[k])
        .or(block.radius.map(|(_, s)| s))
    {
        return Err(p.unsupported(span, "arc words I J K R belong to G2/G3"));
    }
    let named = block.values.iter().any(Option::is_some);
    let mut letters = Vec::new();
    for k in 0..6 {
        let present = k < 3 || p.rotary_present[k - 3];
        if present && (!named || block.values[k].is_some()) {
            modal.known[k] = false;
            modal.homed_line[k] = p.line;
            letters.push(AXIS_NAMES[k]);
        }
    }
    p.warn(
        home,
        format!(
            "home return skipped: it is not part of the path; {} unknown until programmed again",
            letters.join(" ")
        ),
    );
    Ok(())
}

/// `G2`/`G3` from `start` to the modal position, cut into chords within
/// [`ARC_CHORD_ERROR_MM`]; the axes other than the plane's two are interpolated linearly.
///
/// Long on purpose: the arc words of every plane and format (I/J/K centres, R radii, full
/// circles, helices) resolved and checked in one place, each refusal with its word.
fn arc(
    p: &mut Parser<'_>,
    modal: &mut Modal,
    block: &Block,
    span: Span,
    clockwise: bool,
    start: &[f64; 6],
    moves: &mut Vec<GcodeMove>,
) -> Result<()> {
    use std::f64::consts::TAU;
    let Some((u, v, w)) = modal.plane.axes() else {
        return Err(p.unsupported(
            span,
            "arcs in the U V W planes (G17.1/G18.1/G19.1) are not supported",
        ));
    };
    let plane = modal.plane.name();
    let scale = if modal.inch { MM_PER_INCH } else { 1.0 };
    let end = modal.values;
    if block.centre[w].is_some() {
        return Err(p.invalid(
            block.centre_spans[w],
            format!(
                "{} is not a centre word in the {plane} plane",
                ["I", "J", "K"][w]
            ),
        ));
    }
    let (su, sv, eu, ev) = (start[u], start[v], end[u], end[v]);
    let chord_mm = (eu - su).hypot(ev - sv);
    let (cu, cv) = match (block.radius, block.centre[u], block.centre[v]) {
        (Some((_, r_span)), Some(_), _) | (Some((_, r_span)), _, Some(_)) => {
            let other = if block.centre[u].is_some() {
                block.centre_spans[u]
            } else {
                block.centre_spans[v]
            };
            return Err(p.conflict(r_span, other));
        }
        (Some((r, r_span)), None, None) => {
            let r_mm = r * scale;
            if chord_mm < 1e-9 {
                return Err(p.invalid(
                    r_span,
                    "an R arc whose start and end are the same point is undefined; program a full circle with I J K".into(),
                ));
            }
            if !(r_mm.is_finite() && r_mm.abs() > 0.0) {
                return Err(p.invalid(r_span, "the arc radius must be non-zero".into()));
            }
            let half = chord_mm / 2.0;
            if half > r_mm.abs() + ARC_RADIUS_TOLERANCE_MM {
                return Err(p.invalid(
                    r_span,
                    format!(
                        "radius {:.4} mm is shorter than half the chord ({half:.4} mm) from start to end",
                        r_mm.abs()
                    ),
                ));
            }
            let h = (r_mm * r_mm - half * half).max(0.0).sqrt();
            let (tu, tv) = ((eu - su) / chord_mm, (ev - sv) / chord_mm);
            // left of the chord for a short counter-clockwise or a long clockwise arc
            let left = (r_mm > 0.0) != clockwise;
            let side = if left { 1.0 } else { -1.0 };
            (
                (su + eu) / 2.0 - tv * h * side,
                (sv + ev) / 2.0 + tu * h * side,
            )
        }
        (None, None, None) => {
            return Err(p.invalid(
                span,
                format!(
                    "arc in the {plane} plane without centre words: give {} and/or {}, or R",
                    ["I", "J", "K"][u],
                    ["I", "J", "K"][v]
                ),
            ));
        }
        (None, iu, iv) => {
            if modal.arc_centre_absolute {
                let (Some(a), Some(b)) = (iu, iv) else {
                    return Err(p.invalid(
                        span,
                        format!(
                            "absolute arc centres (G90.1) need both {} and {}",
                            ["I", "J", "K"][u],
                            ["I", "J", "K"][v]
                        ),
                    ));
                };
                (a * scale, b * scale)
            } else {
                (
                    su + iu.unwrap_or(0.0) * scale,
                    sv + iv.unwrap_or(0.0) * scale,
                )
            }
        }
    };
    let r0_mm = (su - cu).hypot(sv - cv);
    let r1_mm = (eu - cu).hypot(ev - cv);
    if !(r0_mm.is_finite() && r1_mm.is_finite() && cu.is_finite() && cv.is_finite()) {
        return Err(p.invalid(span, "the arc centre overflows".into()));
    }
    if r0_mm < 1e-6 {
        return Err(p.invalid(span, "the arc centre is the start point (radius 0)".into()));
    }
    if (r0_mm - r1_mm).abs() > ARC_RADIUS_TOLERANCE_MM {
        return Err(ToolpathError::ArcRadiusMismatch {
            file: p.file.to_owned(),
            line: p.line,
            col: p.col(span.start),
            text: p.text(span),
            start_radius_mm: r0_mm,
            end_radius_mm: r1_mm,
            tolerance_mm: ARC_RADIUS_TOLERANCE_MM,
        });
    }
    let a0 = (sv - cv).atan2(su - cu);
    let a1 = (ev - cv).atan2(eu - cu);
    let full = chord_mm < 1e-9;
    let sweep_rad = if clockwise {
        let mut d = a1 - a0;
        if full || d >= 0.0 {
            d -= TAU;
        }
        if full {
            -TAU
        } else {
            d
        }
    } else {
        let mut d = a1 - a0;
        if full || d <= 0.0 {
            d += TAU;
        }
        if full {
            TAU
        } else {
            d
        }
    };
    let r_max_mm = r0_mm.max(r1_mm);
    let step_rad = if ARC_CHORD_ERROR_MM >= r_max_mm {
        std::f64::consts::PI
    } else {
        2.0 * (1.0 - ARC_CHORD_ERROR_MM / r_max_mm).acos()
    };
    let chords = (sweep_rad.abs() / step_rad).ceil().max(1.0);
    if !chords.is_finite() || chords > MAX_CHORDS_PER_ARC as f64 {
        return Err(ToolpathError::TooManyPoints {
            file: p.file.to_owned(),
            line: p.line,
            col: p.col(span.start),
            text: p.text(span),
            points: if chords.is_finite() {
                chords as u64
            } else {
                u64::MAX
            },
            limit: MAX_CHORDS_PER_ARC,
            what: "chord points for this arc",
        });
    }
    // Cannot truncate: 1 <= chords <= MAX_CHORDS_PER_ARC.
    let n = chords as u64;
    if modal.arc_points.saturating_add(n) > p.max_arc_points {
        return Err(ToolpathError::TooManyPoints {
            file: p.file.to_owned(),
            line: p.line,
            col: p.col(span.start),
            text: p.text(span),
            points: modal.arc_points.saturating_add(n),
            limit: p.max_arc_points,
            what: "arc chord points in the file",
        });
    }
    modal.arc_points += n;
    let feed_mm_min = match modal.feed_mode {
        FeedMode::PerRevolution => None,
        FeedMode::PerMinute => modal.feed,
        FeedMode::InverseTime => {
            let Some(f) = block.feed else {
                return Err(p.invalid(
                    span,
                    "inverse-time feed (G93) needs F on every G1/G2/G3 block".into(),
                ));
            };
            let planar_mm = sweep_rad.abs() * (r0_mm + r1_mm) / 2.0;
            let length_mm = planar_mm.hypot(end[w] - start[w]);
            (length_mm > 0.0).then_some(length_mm * f)
        }
    };
    if modal.feed_mode == FeedMode::PerMinute && modal.feed.is_none() {
        p.warn(span, "G2/G3 without any F so far; feed unknown".into());
    }
    for k in 1..=n {
        let mut values = end;
        if k < n {
            #[allow(clippy::cast_precision_loss)]
            let t = k as f64 / chords;
            let angle = a0 + sweep_rad * t;
            let r = r0_mm + (r1_mm - r0_mm) * t;
            for (j, value) in values.iter_mut().enumerate() {
                *value = start[j] + (end[j] - start[j]) * t;
            }
            values[u] = cu + r * angle.cos();
            values[v] = cv + r * angle.sin();
        }
        moves.push(GcodeMove {
            axes: MachineAxes {
                linear_mm: [values[0], values[1], values[2]],
                rotary_deg: [values[3], values[4], values[5]],
            },
            rapid: false,
            tcpm: modal.tcpm,
            feed_mm_min,
            source_line: p.line,
        });
    }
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
        let prog = parse("G21 G0 X0 Y0 Z0\nG53 G0 Z0\nG0 X1\n").unwrap();
        assert_eq!(prog.moves.len(), 1);
        // B and C taken as 0, the G53 move, and the G0 X1 while Z is unknown.
        assert_eq!(prog.warnings.len(), 4, "{:?}", prog.warnings);
        let e = err("G0 X0 Y0 Z0\nG53 Z0\nG1 X1 F100\n");
        assert!(e.starts_with("t.nc:3:4: invalid `X1`"), "{e}");
    }

    #[test]
    fn rejections_name_line_column_and_word() {
        let cases: &[(&str, &str)] = &[
            ("G0 X0 Y0 Z0\n  G2 X1 Y1", "t.nc:2:3: invalid `G2`"),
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
            "( header )\nG21 G17 G40 G64 P0.01 G61.1 G54.1 G43.4 H1\nG4 P1.5\nM3 S1000 T2 D1\n\
             g0 x0 y0 z0 b0 c0\n\t G1 X1. F100 (inline) Y2. ;tail\r\nN70G1X3Y4Z5\n",
        )
        .unwrap();
        assert_eq!(prog.moves.len(), 3);
        assert!(prog.moves[0].tcpm);
        assert_eq!(prog.moves[2].axes.linear_mm, [3.0, 4.0, 5.0]);
        assert!(prog.warnings.is_empty(), "{:?}", prog.warnings);
    }

    fn with_tcp(s: &str, on: &[TcpWord], off: &[TcpWord]) -> Result<GcodeProgram> {
        parse_gcode_with(
            "t.nc",
            s.as_bytes(),
            &GcodeOptions {
                rotary_present: BC,
                tcp: TcpWords {
                    on: on.to_vec(),
                    off: off.to_vec(),
                },
                machine_name: "m".into(),
                max_arc_points: MAX_ARC_POINTS,
            },
        )
    }

    /// Largest sagitta of the chords between consecutive points on a circle of radius `r`
    /// about `c` in the plane (u, v), and the largest distance of a point from the circle.
    fn chord_errors(
        prog: &GcodeProgram,
        start: [f64; 3],
        c: [f64; 2],
        r: f64,
        uv: (usize, usize),
    ) -> (f64, f64) {
        let mut prev = start;
        let (mut sag, mut off) = (0.0f64, 0.0f64);
        for m in &prog.moves {
            let q = m.axes.linear_mm;
            let half = ((q[uv.0] - prev[uv.0]).hypot(q[uv.1] - prev[uv.1])) / 2.0;
            sag = sag.max(r - (r * r - half * half).max(0.0).sqrt());
            off = off.max(((q[uv.0] - c[0]).hypot(q[uv.1] - c[1]) - r).abs());
            prev = q;
        }
        (sag, off)
    }

    #[test]
    fn arcs_in_each_plane_within_the_chord_error() {
        // G17: quarter circle counter-clockwise from (10,0) to (0,10) about the origin.
        let prog = parse("G21 G17 G0 X10 Y0 Z0 B0 C0\nG3 X0 Y10 I-10 J0 F100\n").unwrap();
        let arc = GcodeProgram {
            moves: prog.moves[1..].to_vec(),
            ..prog.clone()
        };
        assert!(arc.moves.len() > 10);
        assert!(arc.moves.iter().all(|m| !m.rapid && m.source_line == 2));
        assert!(arc
            .moves
            .iter()
            .all(|m| m.axes.linear_mm[0] >= -1e-9 && m.axes.linear_mm[1] >= -1e-9));
        assert_eq!(arc.moves.last().unwrap().axes.linear_mm, [0.0, 10.0, 0.0]);
        let (sag, off) = chord_errors(&arc, [10.0, 0.0, 0.0], [0.0, 0.0], 10.0, (0, 1));
        assert!(
            sag <= ARC_CHORD_ERROR_MM + 1e-12 && off < 1e-9,
            "{sag} {off}"
        );
        // G2 between the same points goes the long way round, through (0,-10).
        let prog = parse("G21 G17 G0 X10 Y0 Z0 B0 C0\nG2 X0 Y10 I-10\n").unwrap();
        assert!(prog.moves.iter().any(|m| m.axes.linear_mm[1] < -9.99));
        // G18 (Z X plane, normal Y): G3 turns Z towards X; from X10 Z0 about the origin
        // to X0 Z-10 passes (X 7.07, Z -7.07).
        let prog = parse("G21 G18 G0 X10 Y0 Z0\nG3 X0 Z-10 I-10 K0\n").unwrap();
        let mid = prog.moves[prog.moves.len() / 2 + 1].axes.linear_mm;
        assert!(mid[0] > 6.0 && mid[2] < -6.0 && mid[1] == 0.0, "{mid:?}");
        let arc = GcodeProgram {
            moves: prog.moves[1..].to_vec(),
            ..prog.clone()
        };
        let (sag, off) = chord_errors(&arc, [10.0, 0.0, 0.0], [0.0, 0.0], 10.0, (2, 0));
        assert!(
            sag <= ARC_CHORD_ERROR_MM + 1e-12 && off < 1e-9,
            "{sag} {off}"
        );
        // G19 (Y Z plane, normal X): G3 turns Y towards Z.
        let prog = parse("G21 G19 G0 X0 Y10 Z0\nG3 Y0 Z10 J-10\n").unwrap();
        let mid = prog.moves[prog.moves.len() / 2 + 1].axes.linear_mm;
        assert!(mid[1] > 6.0 && mid[2] > 6.0 && mid[0] == 0.0, "{mid:?}");
    }

    #[test]
    fn helical_arc_interpolates_other_axes_linearly() {
        let prog = parse("G21 G0 X10 Y0 Z0 B0 C0\nG3 X-10 Y0 Z5 B20 C-40 I-10 F100\n").unwrap();
        let arc = &prog.moves[1..];
        for m in arc {
            let [x, y, z] = m.axes.linear_mm;
            let fraction = y.atan2(x).rem_euclid(std::f64::consts::TAU) / std::f64::consts::PI;
            let fraction = if fraction < 1e-9 && z > 1.0 {
                1.0
            } else {
                fraction
            };
            assert!((z - 5.0 * fraction).abs() < 1e-9, "{x} {y} {z}");
            assert!((m.axes.rotary_deg[1] - 20.0 * fraction).abs() < 1e-9);
            assert!((m.axes.rotary_deg[2] + 40.0 * fraction).abs() < 1e-9);
            assert_eq!(m.feed_mm_min, Some(100.0));
        }
        assert_eq!(arc.last().unwrap().axes.rotary_deg, [0.0, 20.0, -40.0]);
    }

    #[test]
    fn r_arcs_short_and_long_and_full_circles() {
        // chord (0,0) → (10,0), R 10: the short CW arc has its centre below the chord and
        // bulges 1.34 mm above it; R-10 (the long arc) has its centre above and reaches 18.66.
        let short = parse("G21 G0 X0 Y0 Z0\nG2 X10 Y0 R10\n").unwrap();
        let long = parse("G21 G0 X0 Y0 Z0\nG2 X10 Y0 R-10\n").unwrap();
        let max_y = |p: &GcodeProgram| {
            p.moves
                .iter()
                .map(|m| m.axes.linear_mm[1])
                .fold(f64::MIN, f64::max)
        };
        let min_y = |p: &GcodeProgram| {
            p.moves
                .iter()
                .map(|m| m.axes.linear_mm[1])
                .fold(f64::MAX, f64::min)
        };
        let h = 10.0 - 75f64.sqrt();
        assert!((max_y(&short) - h).abs() < 1e-3, "{}", max_y(&short));
        assert!(min_y(&short) >= 0.0);
        assert!(
            (max_y(&long) - 10.0 - 75f64.sqrt()).abs() < 1e-3,
            "{}",
            max_y(&long)
        );
        assert!(min_y(&long) >= -1e-9);
        assert!(long.moves.len() > 2 * short.moves.len());
        // inch R and IJK
        let inch = parse("G20 G0 X0 Y0 Z0\nG2 X1 Y0 R1\n").unwrap();
        assert!((max_y(&inch) - h * 2.54).abs() < 1e-3);
        // full circle with IJK and no axis words; absolute centre (G90.1) gives the same
        let full = parse("G21 G0 X0 Y0 Z0\nG2 I5\n").unwrap();
        let absolute = parse("G21 G90.1 G0 X0 Y0 Z0\nG2 I5 J0\n").unwrap();
        assert_eq!(full.moves, absolute.moves);
        let max_x = full
            .moves
            .iter()
            .map(|m| m.axes.linear_mm[0])
            .fold(f64::MIN, f64::max);
        assert!((max_x - 10.0).abs() < 1e-3);
        assert_eq!(full.moves.last().unwrap().axes.linear_mm, [0.0, 0.0, 0.0]);
        let arc = GcodeProgram {
            moves: full.moves[1..].to_vec(),
            ..full.clone()
        };
        let (sag, off) = chord_errors(&arc, [0.0; 3], [5.0, 0.0], 5.0, (0, 1));
        assert!(
            sag <= ARC_CHORD_ERROR_MM + 1e-12 && off < 1e-9,
            "{sag} {off}"
        );
        // modal G2: the next block with only axis and centre words is an arc too
        let modal = parse("G21 G0 X0 Y0 Z0\nG2 X10 R5\nX0 R5\n").unwrap();
        assert!(modal.moves.iter().filter(|m| m.source_line == 3).count() > 10);
    }

    #[test]
    fn arc_refusals_are_located() {
        let cases: &[(&str, &str)] = &[
            ("G21 G0 X0 Y0 Z0\nG2 X0 Y0 R5\n", "t.nc:2:10: invalid `R5`: an R arc whose start and end are the same point"),
            ("G21 G0 X0 Y0 Z0\nG2 X10 Y0 I5.5\n", "t.nc:2:1: arc `G2`: radius 5.5000 mm at the start and 4.5000 mm at the end"),
            ("G21 G0 X0 Y0 Z0\nG3 X10 Y0\n", "t.nc:2:1: invalid `G3`: arc in the G17 plane without centre words: give I and/or J, or R"),
            ("G21 G18 G0 X0 Y0 Z0\nG3 X10 J5\n", "t.nc:2:8: invalid `J5`: J is not a centre word in the G18 plane"),
            ("G21 G0 X0 Y0 Z0\nG2 X10 R20 I5\n", "t.nc:2:8: `R20` conflicts with `I5`"),
            ("G21 G0 X0 Y0 Z0\nG2 X30 R5\n", "t.nc:2:8: invalid `R5`: radius 5.0000 mm is shorter than half the chord"),
            ("G21 G0 X0 Y0\nG2 X1 I1\n", "t.nc:2:4: invalid `X1`: arc while Z is not known"),
            ("G21 G0 X0 Y0 Z0\nG2 I100000\n", "t.nc:2:1: `G2` needs 22215 chord points for this arc, more than the limit of 20000"),
            ("G21 G90.1 G0 X0 Y0 Z0\nG2 I5\n", "t.nc:2:1: invalid `G2`: absolute arc centres (G90.1) need both I and J"),
            ("G21 G0 X0 Y0 Z0\nG93 G2 X10 R5\n", "t.nc:2:5: invalid `G2`: inverse-time feed (G93) needs F"),
            ("G21 G17.1 G0 X0 Y0 Z0\nG2 X10 R5\n", "t.nc:2:1: `G2` is not supported"),
        ];
        for (input, want) in cases {
            let got = parse(input).unwrap_err().to_string();
            assert!(
                got.starts_with(want),
                "input {input:?}: got {got:?}, want {want:?}"
            );
        }
        // the per-file cap
        let e = parse_gcode_with(
            "t.nc",
            b"G21 G0 X0 Y0 Z0\nG2 I5\nG2 I5\n",
            &GcodeOptions {
                rotary_present: BC,
                tcp: TcpWords::default(),
                machine_name: "m".into(),
                max_arc_points: 200,
            },
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with(
                "t.nc:3:1: `G2` needs 316 arc chord points in the file, more than the limit of 200"
            ),
            "{e}"
        );
    }

    #[test]
    fn tcp_words_follow_the_machine_file() {
        use TcpWord::*;
        let lines = "G21 G0 X0 Y0 Z0 B0 C0\n{on}\nG1 X1 F100\n{off}\nG1 X2\n";
        for (on, off) in [
            ("G43.4 H1", "G49"),
            ("G234 H1", "G49"),
            ("M428", "M429"),
            ("TRAORI", "TRAFOOF"),
            ("TRAORI(1)", "TRAFOOF"),
            ("M128", "M129"),
        ] {
            let (on_word, off_word) = match on.split(' ').next().unwrap() {
                "G43.4" => (G43_4, G49),
                "G234" => (G234, G49),
                "M428" => (M428, M429),
                "M128" => (M128, M129),
                _ => (Traori, Trafoof),
            };
            let text = lines.replace("{on}", on).replace("{off}", off);
            let prog = with_tcp(&text, &[on_word], &[off_word]).unwrap();
            let flags: Vec<bool> = prog.moves.iter().map(|m| m.tcpm).collect();
            assert_eq!(flags, [false, true, false], "{on}");
            // the same program on a machine that declares other words is refused
            let other: &[TcpWord] = if on_word == G43_4 { &[M128] } else { &[G43_4] };
            let e = with_tcp(&text, other, &[]).unwrap_err().to_string();
            assert!(
                e.starts_with("t.nc:2:1: `")
                    && e.contains("does not declare it")
                    && e.contains("(machine `m`"),
                "{e}"
            );
        }
        let cases: &[(&str, &str)] = &[
            (
                "M430\n",
                "t.nc:1:1: `M430`: M430 selects LinuxCNC's user-provided kinematics",
            ),
            ("G12.1 P1\n", "t.nc:1:1: `G12.1`: G12.1/G13.1 select"),
            ("G254\n", "t.nc:1:1: `G254`: HAAS dynamic work offset"),
            (
                "TRACYL(20)\n",
                "t.nc:1:1: `TRACYL(20)`: this Siemens transformation",
            ),
            (
                "CYCLE800(1,\"TC1\")\n",
                "t.nc:1:1: `CYCLE800(1,\"TC1\")`: this Siemens",
            ),
            (
                "TRAORI(1,0,0,1)\n",
                "t.nc:1:1: `TRAORI(1,0,0,1)`: TRAORI with a base-tool",
            ),
            (
                "G43.4 H1\nG43 H2\n",
                "t.nc:2:1: `G43`: G43/G44 share the modal group",
            ),
            ("G43.4 G43 H1\n", "t.nc:1:7: `G43` conflicts with `G43.4`"),
        ];
        for (input, want) in cases {
            let got = parse(input).unwrap_err().to_string();
            assert!(
                got.starts_with(want),
                "input {input:?}: got {got:?}, want {want:?}"
            );
        }
        // G49 undeclared: harmless while TCP is off, refused while TRAORI is on
        assert!(with_tcp("G49\nG21 G0 X0 Y0 Z0\n", &[Traori], &[Trafoof]).is_ok());
        let e = with_tcp("TRAORI\nG49\n", &[Traori], &[Trafoof])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.nc:2:1: `G49`: G49 is not a TCP-off word"),
            "{e}"
        );
        // a declared word in the wrong list is a configuration error
        assert!(crate::Machine::new(&crate::MachineConfig {
            tcp: TcpWords {
                on: vec![G49],
                off: vec![]
            },
            ..crate::MachineConfig::default()
        })
        .is_err());
    }

    #[test]
    fn program_names_home_returns_and_units() {
        // O<name> alone on its line, `%`, and G28: skipped with a warning, Z unknown after
        let prog = parse(
            "%\nO<windshield>\nG21 G0 X0 Y0 Z10 B0 C0\nG91 G28 Z0\nG90 G0 X5\nG0 Z20\nG1 X6 F100\n",
        )
        .unwrap();
        let lines: Vec<u32> = prog.moves.iter().map(|m| m.source_line).collect();
        assert_eq!(lines, [3, 6, 7]);
        assert!(
            prog.warnings[0].message.contains("home return skipped") && prog.warnings[0].line == 4
        );
        assert!(
            prog.warnings[0].message.contains("Z unknown"),
            "{:?}",
            prog.warnings
        );
        assert!(prog.warnings[1].message.contains("Z is not known"));
        assert_eq!(prog.moves[1].axes.linear_mm, [5.0, 0.0, 20.0]);
        // G28 without axis words homes every axis; a rotary must be programmed again
        let e = parse("G21 G0 X0 Y0 Z0 B0 C0\nG28\nG0 X1 Y1 Z1 C0\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.nc:3:4: invalid `X1`: B was sent home by G28/G30 on line 2"),
            "{e}"
        );
        let e = parse("G21 G0 X0 Y0 Z0\nG1 Z5 F100\nG28 G1 Z0\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.nc:3:1: `G28` conflicts with `G1`"), "{e}");
        assert!(parse("O<a> sub\n").is_err());
        // units: assumed millimetres are a warning, G21/G20 are not
        let prog = parse("G0 X0 Y0 Z0 B0 C0\n").unwrap();
        assert_eq!(prog.warnings.len(), 1);
        assert!(prog.warnings[0].message.contains("no G20/G21"));
        assert!(parse("G21\nG0 X0 Y0 Z0 B0 C0\n")
            .unwrap()
            .warnings
            .is_empty());
    }
}
