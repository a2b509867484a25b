//! A plain CSV tool path for users without CAM: one point per line,
//! `x,y,z,i,j,k` in millimetres in the workpiece frame, `i,j,k` the tool axis (the outward
//! surface normal; normalised on reading). An optional seventh column `print` (`1`/`0`,
//! `true`/`false`) marks link moves; without it every point is a print point.
//! Blank lines and lines starting with `#` are skipped; a first line of column names
//! (`x,y,z,i,j,k[,print]`, any case) is accepted.

use nalgebra::Vector3;

use crate::error::{snippet, Result, ToolpathError};
use crate::lex::parse_number;
use crate::ToolPose;

/// Parses CSV text into tool poses.
pub fn parse_csv(file: &str, bytes: &[u8]) -> Result<Vec<ToolPose>> {
    let mut poses = Vec::with_capacity(bytes.len() / 40 + 1);
    let mut line_no = 0u32;
    let mut seen_data = false;
    for line in bytes.split(|&b| b == b'\n') {
        line_no = line_no.saturating_add(1);
        let trimmed = line.trim_ascii();
        if trimmed.is_empty() || trimmed[0] == b'#' {
            continue;
        }
        let row = Row {
            file,
            line_no,
            line,
            lead: line.len() - line.trim_ascii_start().len(),
            trimmed,
        };
        if !seen_data && trimmed[0].is_ascii_alphabetic() {
            row.check_header()?;
            seen_data = true;
            continue;
        }
        seen_data = true;
        poses.push(row.pose()?);
    }
    Ok(poses)
}

/// 1-based column of byte `at` of a line.
fn col(at: usize) -> u32 {
    u32::try_from(at + 1).unwrap_or(u32::MAX)
}

/// One significant (non-blank, non-comment) line, with what its messages name.
struct Row<'a> {
    file: &'a str,
    /// 1-based line number.
    line_no: u32,
    /// The whole line, without its `\n`.
    line: &'a [u8],
    /// Blanks before the first character.
    lead: usize,
    /// The line without leading and trailing blanks.
    trimmed: &'a [u8],
}

impl Row<'_> {
    /// A syntax error at byte `at` of the line, quoting the line from there.
    fn syntax(&self, at: usize, expected: &'static str) -> ToolpathError {
        ToolpathError::Syntax {
            file: self.file.to_owned(),
            line: self.line_no,
            col: col(at),
            text: snippet(&self.line[at.min(self.line.len())..]),
            expected,
        }
    }

    /// Checks a line of column names: `x,y,z,i,j,k[,print]`, any case.
    fn check_header(&self) -> Result<()> {
        let header: Vec<String> = self
            .trimmed
            .split(|&b| b == b',')
            .map(|f| String::from_utf8_lossy(f.trim_ascii()).to_ascii_lowercase())
            .collect();
        let ok = header.len() >= 6
            && header.len() <= 7
            && header[..6] == ["x", "y", "z", "i", "j", "k"]
            && header.get(6).is_none_or(|h| h == "print");
        if !ok {
            return Err(ToolpathError::Syntax {
                file: self.file.to_owned(),
                line: self.line_no,
                col: col(self.lead),
                text: snippet(self.trimmed),
                expected: "the header x,y,z,i,j,k[,print] or numbers",
            });
        }
        Ok(())
    }

    /// The tool pose of a data line: its columns, the tool axis normalised.
    fn pose(&self) -> Result<ToolPose> {
        let (values, print) = self.columns()?;
        let axis = Vector3::new(values[3], values[4], values[5]);
        let norm = axis.norm();
        if !norm.is_finite() || norm <= 1e-9 {
            return Err(ToolpathError::InvalidValue {
                file: self.file.to_owned(),
                line: self.line_no,
                col: col(self.lead),
                text: snippet(self.trimmed),
                why: "the tool axis i,j,k is a zero vector".into(),
            });
        }
        Ok(ToolPose {
            tip_in_workpiece_mm: Vector3::new(values[0], values[1], values[2]),
            axis_in_workpiece: axis / norm,
            print,
            source_line: self.line_no,
        })
    }

    /// The six numbers `x,y,z,i,j,k` and the print flag (true without a seventh column).
    fn columns(&self) -> Result<([f64; 6], bool)> {
        let line = self.line;
        let mut values = [0.0f64; 6];
        let mut print = true;
        let mut i = self.lead;
        for field in 0..7 {
            while line.get(i).is_some_and(|&b| b == b' ' || b == b'\t') {
                i += 1;
            }
            if field < 6 {
                values[field] = self.number(&mut i)?;
            } else {
                print = self.print_flag(&mut i)?;
            }
            while line
                .get(i)
                .is_some_and(|&b| b == b' ' || b == b'\t' || b == b'\r')
            {
                i += 1;
            }
            match line.get(i) {
                Some(b',') if field < 6 => i += 1,
                None if field >= 5 => break,
                _ => {
                    return Err(self.syntax(
                        i,
                        if field < 5 {
                            "`,` and the next column"
                        } else {
                            "the end of the line after 6 or 7 columns"
                        },
                    ));
                }
            }
        }
        Ok((values, print))
    }

    /// A finite number starting at byte `*i`; `*i` moves past it.
    fn number(&self, i: &mut usize) -> Result<f64> {
        let at = *i;
        let Some(v) = parse_number(self.line, i, true) else {
            return Err(self.syntax(at, "a number (columns x,y,z,i,j,k)"));
        };
        if !v.is_finite() {
            return Err(ToolpathError::InvalidValue {
                file: self.file.to_owned(),
                line: self.line_no,
                col: col(at),
                text: snippet(&self.line[at..*i]),
                why: "the number is too large".into(),
            });
        }
        Ok(v)
    }

    /// The print flag `1`/`0`/`true`/`false` starting at byte `*i`, up to the next `,` or
    /// the end of the line; `*i` moves there.
    fn print_flag(&self, i: &mut usize) -> Result<bool> {
        let line = self.line;
        let at = *i;
        let end = line[at..]
            .iter()
            .position(|&b| b == b',')
            .map_or(line.len(), |k| at + k);
        let print = match line[at..end].trim_ascii() {
            b"1" | b"true" | b"TRUE" | b"True" => true,
            b"0" | b"false" | b"FALSE" | b"False" => false,
            _ => return Err(self.syntax(at, "print flag 1/0 or true/false")),
        };
        *i = end;
        Ok(print)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_with_and_without_header_and_flag() {
        let p = parse_csv(
            "c.csv",
            b"# part\nX,Y,Z,I,J,K,print\n1,2,3,0,0,2,0\n 4 , 5 ,6,0,0,1\r\n\n",
        )
        .unwrap();
        assert_eq!(p.len(), 2);
        assert!(!p[0].print && p[1].print);
        assert_eq!(p[0].axis_in_workpiece, Vector3::z());
        assert_eq!(p[1].tip_in_workpiece_mm, Vector3::new(4.0, 5.0, 6.0));
        assert_eq!(p[1].source_line, 4);
    }

    #[test]
    fn errors_name_line_and_column() {
        let cases: &[(&str, &str)] = &[
            ("1,2,3,0,0\n", "c.csv:1:10: syntax error"),
            ("1,2,3,0,0,1,2\n", "c.csv:1:13: syntax error at `2`"),
            ("1,2,3,0,0,1,1,5\n", "c.csv:1:14: syntax error"),
            ("\n1,2,x,0,0,1\n", "c.csv:2:5: syntax error at `x,0,0,1`"),
            ("1,2,3,0,0,0\n", "c.csv:1:1: invalid"),
            ("a,b\n", "c.csv:1:1: syntax error"),
        ];
        for (input, want) in cases {
            let got = parse_csv("c.csv", input.as_bytes())
                .unwrap_err()
                .to_string();
            assert!(
                got.starts_with(want),
                "input {input:?}: got {got:?}, want {want:?}"
            );
        }
    }
}
