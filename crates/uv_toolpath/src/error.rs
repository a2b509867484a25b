//! The crate's one error type and its warnings.
//!
//! Every variant that comes from reading a file carries `file`, `line` and `col` (both
//! 1-based; `col` counts bytes) and the offending `text`, and its message is one line that
//! starts with `file:line:col:` so editors and CI logs can jump to it.

use std::fmt;

/// Everything that can go wrong while importing a tool path, loading parameters or
/// reading/writing a reference path.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ToolpathError {
    /// `ref.json` could not be read, written or checked (`uv_core`'s error, same text).
    #[error(transparent)]
    Core(#[from] uv_core::CoreError),
    /// A parameter or machine file that does not decode (file, line, column, field).
    #[error(transparent)]
    Yaml(#[from] uv_core::YamlError),
    /// Text that cannot be read: a letter without a number, a stray character, an
    /// unterminated comment, a record with the wrong number of values.
    #[error("{file}:{line}:{col}: syntax error at `{text}`: {expected}")]
    Syntax {
        /// File name as given by the caller.
        file: String,
        /// 1-based line.
        line: u32,
        /// 1-based byte column.
        col: u32,
        /// The offending text (shortened, control characters escaped).
        text: String,
        /// What was expected instead.
        expected: &'static str,
    },
    /// A word or record that would change what the motion means and that the importer
    /// does not execute (arcs, canned cycles, subprograms, parameters, expressions, ...).
    #[error("{file}:{line}:{col}: `{text}` is not supported: {why}")]
    Unsupported {
        /// File name as given by the caller.
        file: String,
        /// 1-based line.
        line: u32,
        /// 1-based byte column.
        col: u32,
        /// The offending word or record.
        text: String,
        /// Why, and what to do about it.
        why: &'static str,
    },
    /// Two words on one block that contradict each other (`G0 G1`, `X1 X2`, `G90 G91`).
    #[error("{file}:{line}:{col}: `{text}` conflicts with `{other}` in the same block")]
    Conflict {
        /// File name as given by the caller.
        file: String,
        /// 1-based line.
        line: u32,
        /// 1-based byte column of the second word.
        col: u32,
        /// The second word.
        text: String,
        /// The first word it conflicts with.
        other: String,
    },
    /// A syntactically fine value that cannot be used (zero tool vector, non-orthogonal
    /// MSYS axes, an axis that is not known yet, a non-finite number, ...).
    #[error("{file}:{line}:{col}: invalid `{text}`: {why}")]
    InvalidValue {
        /// File name as given by the caller.
        file: String,
        /// 1-based line.
        line: u32,
        /// 1-based byte column.
        col: u32,
        /// The offending text.
        text: String,
        /// Why it is invalid.
        why: String,
    },
    /// `--format auto` could not tell G-code, CLSF and CSV apart.
    #[error(
        "{file}:{line}:{col}: cannot tell the format from `{text}`; give --format gcode|clsf|csv"
    )]
    UnknownFormat {
        /// File name as given by the caller.
        file: String,
        /// 1-based line of the first significant line.
        line: u32,
        /// 1-based byte column.
        col: u32,
        /// The first significant text.
        text: String,
    },
    /// The file parsed but contains no tool position.
    #[error("{file}:{line}:{col}: no tool position found (`{text}`)")]
    EmptyPath {
        /// File name as given by the caller.
        file: String,
        /// Last line of the file.
        line: u32,
        /// Always 1.
        col: u32,
        /// What was looked for.
        text: String,
    },
    /// A JSON or YAML document (reference path, parameters) that does not decode, or a
    /// field in it that is out of range.
    #[error("{file}:{line}:{col}: `{text}`: {why}")]
    Document {
        /// File name.
        file: String,
        /// 1-based line (0 when the decoder could not tell).
        line: u32,
        /// 1-based column (0 when the decoder could not tell).
        col: u32,
        /// The field or token concerned.
        text: String,
        /// The decoder's or validator's message.
        why: String,
    },
    /// An arc (`G2`/`G3`) whose centre is not equally far from its start and its end.
    #[error(
        "{file}:{line}:{col}: arc `{text}`: radius {start_radius_mm:.4} mm at the start and {end_radius_mm:.4} mm at the end differ by more than {tolerance_mm} mm"
    )]
    ArcRadiusMismatch {
        /// File name as given by the caller.
        file: String,
        /// 1-based line.
        line: u32,
        /// 1-based byte column of the motion word.
        col: u32,
        /// The motion word.
        text: String,
        /// Distance from the centre to the start point, mm.
        start_radius_mm: f64,
        /// Distance from the centre to the end point, mm.
        end_radius_mm: f64,
        /// The largest difference accepted, mm.
        tolerance_mm: f64,
    },
    /// Input that would expand into more points than the importer allows (arcs cut into
    /// chords).
    #[error("{file}:{line}:{col}: `{text}` needs {points} {what}, more than the limit of {limit}")]
    TooManyPoints {
        /// File name as given by the caller.
        file: String,
        /// 1-based line.
        line: u32,
        /// 1-based byte column.
        col: u32,
        /// The offending word.
        text: String,
        /// How many points it would need (at least).
        points: u64,
        /// The limit.
        limit: u64,
        /// What is counted ("chord points for this arc", "arc chord points in the file").
        what: &'static str,
    },
    /// A tool-centre-point or kinematics switch the machine file does not declare, or one
    /// the importer cannot model.
    #[error("{file}:{line}:{col}: `{text}`: {why} (machine {machine})")]
    Kinematics {
        /// File name as given by the caller.
        file: String,
        /// 1-based line.
        line: u32,
        /// 1-based byte column.
        col: u32,
        /// The word.
        text: String,
        /// The machine file's name and the TCP words it declares, e.g.
        /// "`default`: TCP on G43.4 G43.5, off G49".
        machine: String,
        /// Why the word is refused.
        why: String,
    },
    /// Bytes that are not a text tool path (NUL bytes, control characters, invalid UTF-8).
    #[error("{file}:{line}:{col}: `{text}` is not text: {why}")]
    NotText {
        /// File name as given by the caller.
        file: String,
        /// 1-based line.
        line: u32,
        /// 1-based byte column.
        col: u32,
        /// The offending bytes, escaped.
        text: String,
        /// What was found.
        why: String,
    },
    /// `--machine NAME` names no file in the machine directory.
    #[error("{dir}:0:0: unknown machine `{name}`; available: {available}")]
    UnknownMachine {
        /// The machine directory.
        dir: String,
        /// The name asked for.
        name: String,
        /// The names found there, comma separated (or "none").
        available: String,
    },
    /// A file that cannot be read or written.
    #[error("{file}:0:0: cannot {action}: {os_error}")]
    Io {
        /// File name.
        file: String,
        /// "read", "write", ...
        action: &'static str,
        /// The operating system's error (in the message, not a `source()`, so that `{:#}`
        /// chains do not print it twice).
        os_error: std::io::Error,
    },
}

/// Result alias of this crate.
pub type Result<T, E = ToolpathError> = std::result::Result<T, E>;

/// Something accepted but worth telling the user (an ignored record, a skipped move).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Warning {
    /// File name as given by the caller.
    pub file: String,
    /// 1-based line.
    pub line: u32,
    /// 1-based byte column.
    pub col: u32,
    /// The text concerned.
    pub text: String,
    /// What was done about it.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: warning: `{}`: {}",
            self.file, self.line, self.col, self.text, self.message
        )
    }
}

/// At most this many characters of offending text are quoted in a message.
const SNIPPET_MAX_CHARS: usize = 40;

/// The offending text for a message: lossy UTF-8, cut at the end of the line and after
/// [`SNIPPET_MAX_CHARS`] characters, control characters escaped so the message stays on
/// one line.
pub(crate) fn snippet(bytes: &[u8]) -> String {
    let end = bytes
        .iter()
        .position(|&b| b == b'\n' || b == b'\r')
        .unwrap_or(bytes.len());
    let text = String::from_utf8_lossy(&bytes[..end]);
    let mut out = String::new();
    for (n, ch) in text.chars().enumerate() {
        if n == SNIPPET_MAX_CHARS {
            out.push('…');
            break;
        }
        if ch.is_control() || ch == '`' {
            out.extend(ch.escape_default());
        } else {
            out.push(ch);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snippet_stops_at_newline_and_escapes() {
        assert_eq!(snippet(b"G2 X1\nG1"), "G2 X1");
        assert_eq!(snippet(b"a\tb"), "a\\tb");
        assert_eq!(snippet(&[0xff, b'x']), "\u{fffd}x");
        assert_eq!(snippet(&[b'y'; 100]).chars().count(), SNIPPET_MAX_CHARS + 1);
    }

    #[test]
    fn messages_are_one_line_with_location() {
        let e = ToolpathError::Unsupported {
            file: "a.nc".into(),
            line: 3,
            col: 7,
            text: "G2".into(),
            why: "arcs are not implemented",
        };
        let msg = e.to_string();
        assert!(msg.starts_with("a.nc:3:7: `G2`"), "{msg}");
        assert!(!msg.contains('\n'));
    }
}

/// Why a sample program could not be posted ([`crate::windshield::sample_files`],
/// [`crate::corpus::part_files`]): the generators' own failures, each naming the part,
/// point or machine field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PostError {
    /// The machine description is unusable.
    #[error("{field}: {why}")]
    Machine {
        /// Dotted field path.
        field: String,
        /// What is wrong.
        why: String,
    },
    /// The windshield's machine has no B/C solution for a point.
    #[error("point {point}: the machine in params is not a supported BC machine")]
    NotBcMachine {
        /// Index of the tool pose.
        point: usize,
    },
    /// Unwinding C on a link move found no solution.
    #[error("point {point}: unwinding failed")]
    Unwind {
        /// Index of the tool pose.
        point: usize,
    },
    /// A posted number does not read back.
    #[error("cannot re-read posted number {text}: {reason}")]
    Reread {
        /// The number as written.
        text: String,
        /// The parser's reason.
        reason: String,
    },
    /// A corpus part's point has no axes on its machine.
    #[error("{part}: point {point} cannot be posted for {machine}")]
    NotPostable {
        /// The corpus part.
        part: String,
        /// Index of the tool pose.
        point: usize,
        /// The machine's name.
        machine: String,
    },
    /// A corpus part's machine has fewer than two rotary axes.
    #[error("{part}: the machine needs two rotary axes")]
    NeedsTwoRotary {
        /// The corpus part.
        part: String,
    },
    /// A G-code part without a machine to post it for.
    #[error("{part}: no machine posts this part's G-code")]
    NoMachine {
        /// The corpus part.
        part: String,
    },
    /// The part's parameter file could not be written as YAML.
    #[error("{part}: {reason}")]
    Yaml {
        /// The corpus part.
        part: String,
        /// serde_yaml's reason.
        reason: String,
    },
}

impl From<crate::machine::MachineConfigProblem> for PostError {
    fn from(p: crate::machine::MachineConfigProblem) -> Self {
        PostError::Machine {
            field: p.field,
            why: p.why,
        }
    }
}
