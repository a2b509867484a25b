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
///
/// Long on purpose: a line-by-line scanner with the header, column-count, number and
/// flag checks of the format, each naming the line and column.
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
        let lead = line.len() - line.trim_ascii_start().len();
        let loc = |at: usize| u32::try_from(at + 1).unwrap_or(u32::MAX);
        if !seen_data && trimmed[0].is_ascii_alphabetic() {
            let header: Vec<String> = trimmed
                .split(|&b| b == b',')
                .map(|f| String::from_utf8_lossy(f.trim_ascii()).to_ascii_lowercase())
                .collect();
            let ok = header.len() >= 6
                && header.len() <= 7
                && header[..6] == ["x", "y", "z", "i", "j", "k"]
                && header.get(6).is_none_or(|h| h == "print");
            if !ok {
                return Err(ToolpathError::Syntax {
                    file: file.to_owned(),
                    line: line_no,
                    col: loc(lead),
                    text: snippet(trimmed),
                    expected: "the header x,y,z,i,j,k[,print] or numbers",
                });
            }
            seen_data = true;
            continue;
        }
        seen_data = true;
        let mut values = [0.0f64; 6];
        let mut print = true;
        let mut i = lead;
        for field in 0..7 {
            while line.get(i).is_some_and(|&b| b == b' ' || b == b'\t') {
                i += 1;
            }
            let at = i;
            let syntax = |expected| ToolpathError::Syntax {
                file: file.to_owned(),
                line: line_no,
                col: loc(at),
                text: snippet(&line[at.min(line.len())..]),
                expected,
            };
            if field < 6 {
                let Some(v) = parse_number(line, &mut i, true) else {
                    return Err(syntax("a number (columns x,y,z,i,j,k)"));
                };
                if !v.is_finite() {
                    return Err(ToolpathError::InvalidValue {
                        file: file.to_owned(),
                        line: line_no,
                        col: loc(at),
                        text: snippet(&line[at..i]),
                        why: "the number is too large".into(),
                    });
                }
                values[field] = v;
            } else {
                let end = line[i..]
                    .iter()
                    .position(|&b| b == b',')
                    .map_or(line.len(), |k| i + k);
                let word = line[i..end].trim_ascii();
                print = match word {
                    b"1" | b"true" | b"TRUE" | b"True" => true,
                    b"0" | b"false" | b"FALSE" | b"False" => false,
                    _ => return Err(syntax("print flag 1/0 or true/false")),
                };
                i = end;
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
                    let at = i;
                    return Err(ToolpathError::Syntax {
                        file: file.to_owned(),
                        line: line_no,
                        col: loc(at),
                        text: snippet(&line[at.min(line.len())..]),
                        expected: if field < 5 {
                            "`,` and the next column"
                        } else {
                            "the end of the line after 6 or 7 columns"
                        },
                    });
                }
            }
        }
        let axis = Vector3::new(values[3], values[4], values[5]);
        let norm = axis.norm();
        if !norm.is_finite() || norm <= 1e-9 {
            return Err(ToolpathError::InvalidValue {
                file: file.to_owned(),
                line: line_no,
                col: loc(lead),
                text: snippet(trimmed),
                why: "the tool axis i,j,k is a zero vector".into(),
            });
        }
        poses.push(ToolPose {
            tip_in_workpiece_mm: Vector3::new(values[0], values[1], values[2]),
            axis_in_workpiece: axis / norm,
            print,
            source_line: line_no,
        });
    }
    Ok(poses)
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
