//! `--format auto`: tells G-code, CLSF/APT and CSV apart from the content.
//!
//! The first significant line decides (blank lines are skipped; so are `#` lines, which
//! only CSV allows, and `(`/`;` lines, which only G-code allows, after noting them):
//! * `$$` comment, or a record name followed by `/` (`TOOL PATH/`, `GOTO/`, `MSYS/`), or one
//!   of the bare records `RAPID`, `END-OF-PATH`, `MULTAX` → CLSF;
//! * `%`, `(`, `;`, or a letter followed by a number (`N10`, `G0`, `X1.5`, `O0001`) → G-code;
//! * a number followed by `,`, or the header `x,y,z,…` → CSV.
//!
//! The file name's extension breaks ties only when the content says nothing.
//!
//! [`detect_format_with_reason`] also says why (the deciding line and how many of the first
//! [`LINES_CHECKED`] significant lines read as the same format), for the import summary.
//! Bytes that are not text are refused with their location instead of being guessed at: a
//! NUL byte anywhere, and for a file that would be read as CSV (plain ASCII numbers) any
//! control character other than tab, CR and LF or invalid UTF-8.

use crate::error::{snippet, Result, ToolpathError};

/// A tool-path file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// 5-axis G-code.
    Gcode,
    /// NX CLSF / APT.
    Clsf,
    /// Plain `x,y,z,i,j,k` CSV.
    Csv,
}

impl Format {
    /// Lower-case name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Gcode => "gcode",
            Self::Clsf => "clsf",
            Self::Csv => "csv",
        }
    }
}

/// Significant lines counted for the reason string.
pub const LINES_CHECKED: u32 = 40;

/// A detected format and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Detected {
    /// The format.
    pub format: Format,
    /// Why, e.g. "G-code: line 1 `%` is a tape marker, `(` or `;` comment; 40 of 40
    /// significant lines checked read as G-code".
    pub reason: String,
}

/// Detects the format of `bytes` (see the module docs).
pub fn detect_format(file: &str, bytes: &[u8]) -> Result<Format> {
    detect_format_with_reason(file, bytes).map(|d| d.format)
}

fn long_name(f: Format) -> &'static str {
    match f {
        Format::Gcode => "G-code",
        Format::Clsf => "CLSF/APT",
        Format::Csv => "CSV",
    }
}

/// 1-based line and byte column of byte `at`.
fn locate(bytes: &[u8], at: usize) -> (u32, u32) {
    let before = &bytes[..at.min(bytes.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    (
        u32::try_from(line).unwrap_or(u32::MAX),
        u32::try_from(at - line_start + 1).unwrap_or(u32::MAX),
    )
}

fn not_text(file: &str, bytes: &[u8], at: usize, why: String) -> ToolpathError {
    let (line, col) = locate(bytes, at);
    let end = (at + 4).min(bytes.len());
    let text: String = bytes[at..end]
        .iter()
        .flat_map(|&b| std::ascii::escape_default(b))
        .map(char::from)
        .collect();
    ToolpathError::NotText {
        file: file.to_owned(),
        line,
        col,
        text,
        why,
    }
}

/// The first byte that makes `bytes` not plain text for a CSV file.
fn first_non_text(bytes: &[u8]) -> Option<(usize, String)> {
    if let Some(at) = bytes
        .iter()
        .position(|&b| b.is_ascii_control() && !matches!(b, b'\t' | b'\n' | b'\r'))
    {
        return Some((at, format!("control character 0x{:02x}", bytes[at])));
    }
    if let Err(e) = std::str::from_utf8(bytes) {
        return Some((e.valid_up_to(), "invalid UTF-8".into()));
    }
    None
}

/// [`detect_format`] with the reason, for the import summary.
pub fn detect_format_with_reason(file: &str, bytes: &[u8]) -> Result<Detected> {
    if let Some(at) = bytes.iter().position(|&b| b == 0) {
        return Err(not_text(
            file,
            bytes,
            at,
            "a NUL byte; this is a binary file, not a tool path".into(),
        ));
    }
    let scan = scan_lines(bytes);
    if let Some((format, rule, line, text)) = scan.decided {
        refuse_if_binary(file, bytes, Some(format))?;
        let name = long_name(format);
        let (agreeing, checked) = (scan.agreeing, scan.checked);
        return Ok(Detected {
            format,
            reason: format!(
                "{name}: line {line} `{text}` {rule}; {agreeing} of {checked} significant lines checked read as {name}"
            ),
        });
    }
    let ext = std::path::Path::new(file)
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let by_ext = format_of_extension(ext.as_deref());
    refuse_if_binary(file, bytes, by_ext)?;
    if let (Some(format), Some(ext)) = (by_ext, ext.as_deref()) {
        return Ok(Detected {
            format,
            reason: format!(
                "{}: no line tells the format; by the file extension `.{ext}`",
                long_name(format)
            ),
        });
    }
    Err(unknown_format(file, bytes, scan.first))
}

/// What the first significant lines say about the format.
#[derive(Debug, Default)]
struct LineScan {
    /// Line number and byte offset of the first significant line.
    first: Option<(u32, usize)>,
    /// The first line that decides: its format, the rule, its line number and text.
    decided: Option<(Format, &'static str, u32, String)>,
    /// Significant lines checked from the deciding one on (at most [`LINES_CHECKED`]).
    checked: u32,
    /// Of those, the lines that read as the decided format.
    agreeing: u32,
}

/// Classifies the significant lines of `bytes` until [`LINES_CHECKED`] have been checked
/// from the deciding one on, or past line 200 when none decides.
fn scan_lines(bytes: &[u8]) -> LineScan {
    let mut scan = LineScan::default();
    let mut line_no = 0u32;
    let mut offset = 0usize;
    for line in bytes.split(|&b| b == b'\n') {
        line_no = line_no.saturating_add(1);
        let line_offset = offset;
        offset += line.len() + 1;
        let t = line.trim_ascii();
        if t.is_empty() {
            continue;
        }
        let lead = line.len() - line.trim_ascii_start().len();
        if scan.first.is_none() {
            scan.first = Some((line_no, line_offset + lead));
        }
        let class = classify(t);
        if scan.decided.is_none() {
            if let Some((f, rule)) = class {
                scan.decided = Some((f, rule, line_no, snippet(t)));
            }
        }
        if let Some((f, ..)) = scan.decided {
            scan.checked += 1;
            if class.is_some_and(|(g, _)| g == f) {
                scan.agreeing += 1;
            }
            if scan.checked >= LINES_CHECKED {
                break;
            }
        } else if line_no > 200 {
            break;
        }
    }
    scan
}

/// Refuses bytes that are not plain text when the file would be read as CSV (`format`
/// CSV or unknown).
fn refuse_if_binary(file: &str, bytes: &[u8], format: Option<Format>) -> Result<()> {
    if matches!(format, None | Some(Format::Csv)) {
        if let Some((at, what)) = first_non_text(bytes) {
            return Err(not_text(
                file,
                bytes,
                at,
                format!("{what}; a CSV tool path is plain ASCII text"),
            ));
        }
    }
    Ok(())
}

/// The format a (lower-case) file name extension stands for.
fn format_of_extension(ext: Option<&str>) -> Option<Format> {
    match ext {
        Some("nc" | "ngc" | "gcode" | "tap" | "mpf" | "cnc" | "h") => Some(Format::Gcode),
        Some("cls" | "clsf" | "apt" | "cl") => Some(Format::Clsf),
        Some("csv") => Some(Format::Csv),
        _ => None,
    }
}

/// The error for content and name that tell no format, at the first significant line
/// (`first`: its line number and byte offset; line 1 when there is none).
fn unknown_format(file: &str, bytes: &[u8], first: Option<(u32, usize)>) -> ToolpathError {
    let (line, at) = first.unwrap_or((1, 0));
    ToolpathError::UnknownFormat {
        file: file.to_owned(),
        line,
        col: u32::try_from(
            at - bytes[..at]
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |p| p + 1)
                + 1,
        )
        .unwrap_or(1),
        text: snippet(&bytes[at.min(bytes.len())..]),
    }
}

/// The format a significant line belongs to, and the rule that says so.
fn classify(t: &[u8]) -> Option<(Format, &'static str)> {
    if t.starts_with(b"$$") {
        return Some((Format::Clsf, "is a `$$` comment"));
    }
    match t[0] {
        b'%' | b'(' | b';' => return Some((Format::Gcode, "is a tape marker, `(` or `;` comment")),
        b'#' => return None, // CSV comment (G-code parameters would be rejected anyway)
        _ => {}
    }
    if t[0].is_ascii_alphabetic() {
        let name_end = t
            .iter()
            .position(|&b| !(b.is_ascii_alphanumeric() || b == b' ' || b == b'-' || b == b'_'));
        if let Some(k) = name_end {
            if t[k] == b'/' && k > 0 {
                return Some((Format::Clsf, "is a record name followed by `/`"));
            }
        }
        let word = &t[..t
            .iter()
            .position(|b| !b.is_ascii_alphanumeric() && *b != b'-')
            .unwrap_or(t.len())];
        for bare in [&b"RAPID"[..], b"END-OF-PATH", b"MULTAX", b"GOHOME"] {
            if word.eq_ignore_ascii_case(bare) {
                return Some((Format::Clsf, "is a bare CLSF record"));
            }
        }
        let lower: Vec<u8> = t.iter().take(16).map(u8::to_ascii_lowercase).collect();
        if lower.starts_with(b"x,y,z") || lower.starts_with(b"x, y, z") {
            return Some((Format::Csv, "is the header x,y,z,…"));
        }
        // letter, optional blanks, then a number: a G-code word
        let mut i = 1;
        while t.get(i).is_some_and(|&b| b == b' ' || b == b'\t') {
            i += 1;
        }
        if t.get(i)
            .is_some_and(|&b| b.is_ascii_digit() || b == b'-' || b == b'+' || b == b'.')
        {
            return Some((Format::Gcode, "is a word: a letter followed by a number"));
        }
        return None;
    }
    if (t[0].is_ascii_digit() || matches!(t[0], b'-' | b'+' | b'.')) && t.contains(&b',') {
        return Some((Format::Csv, "is a number followed by `,`"));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detects_each_format() {
        let d = |s: &str| detect_format("f", s.as_bytes());
        assert_eq!(d("%\nO0001\n").unwrap(), Format::Gcode);
        assert_eq!(d("\n\nN10 G0 X1\n").unwrap(), Format::Gcode);
        assert_eq!(d("(comment)\n").unwrap(), Format::Gcode);
        assert_eq!(d("G 1 X1\n").unwrap(), Format::Gcode);
        assert_eq!(d("TOOL PATH/A,TOOL,B\n").unwrap(), Format::Clsf);
        assert_eq!(d("$$ header\nGOTO/1,2,3\n").unwrap(), Format::Clsf);
        assert_eq!(d("RAPID\n").unwrap(), Format::Clsf);
        assert_eq!(d("# pts\nx,y,z,i,j,k\n").unwrap(), Format::Csv);
        assert_eq!(d("1.5,2,3,0,0,1\n").unwrap(), Format::Csv);
        assert_eq!(detect_format("a.cls", b"").unwrap(), Format::Clsf);
        let e = d("\n  hello world\n").unwrap_err().to_string();
        assert!(
            e.starts_with("f:2:3: cannot tell the format from `hello world`"),
            "{e}"
        );
    }

    #[test]
    fn reasons_are_deterministic_and_say_why() {
        let text = "%\nO0001\nG21 G0 X0\n(c)\nG1 X1\nX2\n";
        let a = detect_format_with_reason("f", text.as_bytes()).unwrap();
        let b = detect_format_with_reason("f", text.as_bytes()).unwrap();
        assert_eq!(a, b);
        assert_eq!(
            a.reason,
            "G-code: line 1 `%` is a tape marker, `(` or `;` comment; 6 of 6 significant lines checked read as G-code"
        );
        let d = detect_format_with_reason("f", b"TOOL PATH/A\nGOTO/1,2,3\nFOO\n").unwrap();
        assert!(
            d.reason.starts_with(
                "CLSF/APT: line 1 `TOOL PATH/A` is a record name followed by `/`; 2 of 3"
            ),
            "{}",
            d.reason
        );
        let d = detect_format_with_reason("f.csv", b"\n").unwrap();
        assert_eq!(
            d.reason,
            "CSV: no line tells the format; by the file extension `.csv`"
        );
        let long: String = (0..100).map(|k| format!("G1 X{k}\n")).collect();
        let d = detect_format_with_reason("f", long.as_bytes()).unwrap();
        assert!(
            d.reason
                .ends_with("40 of 40 significant lines checked read as G-code"),
            "{}",
            d.reason
        );
    }

    #[test]
    fn binary_is_refused_with_its_location() {
        let e = detect_format("f", b"G0 X1\nG1\x00X2\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("f:2:3: `\\x00X2\\n` is not text: a NUL byte"),
            "{e}"
        );
        let e = detect_format("f", b"1,2,3,0,0,1\r\n1,2\x1b,3\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("f:2:4: `\\x1b,3\\n` is not text: control character 0x1b"),
            "{e}"
        );
        let e = detect_format("f.csv", b"\xc3\x28\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("f.csv:1:1:") && e.contains("invalid UTF-8"),
            "{e}"
        );
        // control characters and Latin-1 in G-code and CLSF are left to their parsers
        assert_eq!(
            detect_format("f", b"G0 X1 (\xe9)\n\x1a").unwrap(),
            Format::Gcode
        );
    }
}
