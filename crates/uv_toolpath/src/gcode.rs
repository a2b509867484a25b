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
//!
//! The parser's parts: `scan` reads the words of a block, `execute` applies a block to the
//! modal state (and makes its move), `arc` cuts `G2`/`G3` into chords; the types they share
//! (the parser with its error helpers, a block's words, the modal state) are here.

mod arc;
mod execute;
mod scan;
#[cfg(test)]
mod tests;

use crate::error::{snippet, Result, ToolpathError, Warning};
use crate::machine::{MachineAxes, TcpWord, TcpWords};
use execute::finish_block;
use scan::scan_block;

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
