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

/// Detects the format of `bytes` (see the module docs).
pub fn detect_format(file: &str, bytes: &[u8]) -> Result<Format> {
    let mut first: Option<(u32, usize)> = None;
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
        if first.is_none() {
            first = Some((line_no, line_offset + lead));
        }
        if let Some(f) = classify(t) {
            return Ok(f);
        }
        if line_no > 200 {
            break;
        }
    }
    let ext = std::path::Path::new(file)
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("nc" | "ngc" | "gcode" | "tap" | "mpf" | "cnc" | "h") => return Ok(Format::Gcode),
        Some("cls" | "clsf" | "apt" | "cl") => return Ok(Format::Clsf),
        Some("csv") => return Ok(Format::Csv),
        _ => {}
    }
    let (line, at) = first.unwrap_or((1, 0));
    Err(ToolpathError::UnknownFormat {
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
    })
}

fn classify(t: &[u8]) -> Option<Format> {
    if t.starts_with(b"$$") {
        return Some(Format::Clsf);
    }
    match t[0] {
        b'%' | b'(' | b';' => return Some(Format::Gcode),
        b'#' => return None, // CSV comment (G-code parameters would be rejected anyway)
        _ => {}
    }
    if t[0].is_ascii_alphabetic() {
        let name_end = t
            .iter()
            .position(|&b| !(b.is_ascii_alphanumeric() || b == b' ' || b == b'-' || b == b'_'));
        if let Some(k) = name_end {
            if t[k] == b'/' && k > 0 {
                return Some(Format::Clsf);
            }
        }
        let word = &t[..t
            .iter()
            .position(|b| !b.is_ascii_alphanumeric() && *b != b'-')
            .unwrap_or(t.len())];
        for bare in [&b"RAPID"[..], b"END-OF-PATH", b"MULTAX", b"GOHOME"] {
            if word.eq_ignore_ascii_case(bare) {
                return Some(Format::Clsf);
            }
        }
        let lower: Vec<u8> = t.iter().take(16).map(u8::to_ascii_lowercase).collect();
        if lower.starts_with(b"x,y,z") || lower.starts_with(b"x, y, z") {
            return Some(Format::Csv);
        }
        // letter, optional blanks, then a number: a G-code word
        let mut i = 1;
        while t.get(i).is_some_and(|&b| b == b' ' || b == b'\t') {
            i += 1;
        }
        if t.get(i)
            .is_some_and(|&b| b.is_ascii_digit() || b == b'-' || b == b'+' || b == b'.')
        {
            return Some(Format::Gcode);
        }
        return None;
    }
    if (t[0].is_ascii_digit() || matches!(t[0], b'-' | b'+' | b'.')) && t.contains(&b',') {
        return Some(Format::Csv);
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
}
