//! Bad input through the public entry points: every rejection names file:line:col and the
//! offending text, and nothing panics.

#![allow(clippy::unwrap_used, clippy::field_reassign_with_default)]

use uv_toolpath::{import_bytes, import_file, Format, ImportParams, RefFrame, ToolpathError};

fn import(
    name: &str,
    text: &str,
    format: Option<Format>,
) -> Result<uv_toolpath::Imported, ToolpathError> {
    import_bytes(
        name,
        text.as_bytes(),
        format,
        &ImportParams::default(),
        RefFrame::Workpiece,
    )
}

#[test]
fn each_format_names_file_line_column_and_text() {
    let cases: &[(&str, &str, Option<Format>, &str)] = &[
        (
            "part.nc",
            "%\nG0 X0 Y0 Z0 B0 C0\nG1 X1 F100\nG3 X2 Y2 R1\n",
            None,
            "part.nc:4:10: invalid `R1`: radius 1.0000 mm is shorter than half the chord",
        ),
        (
            "part.nc",
            "G0 X0 Y0 Z0\nN20 G1 X #5\n",
            Some(Format::Gcode),
            "part.nc:2:10: `#5` is not supported",
        ),
        (
            "part.nc",
            "G0 X0 Y0 Z0\nM98 P1000\n",
            None,
            "part.nc:2:1: `M98` is not supported",
        ),
        (
            "part.cls",
            "TOOL PATH/A\nGOTO/1,2,3\nCIRCLE/1,2,3,0,0,1,5\n",
            None,
            "part.cls:3:1: `CIRCLE/1,2,3,0,0,1,5` is not supported",
        ),
        (
            "part.cls",
            "GOTO/1,2,3,0,0,0\n",
            None,
            "part.cls:1:1: invalid `GOTO/1,2,3,0,0,0`",
        ),
        (
            "part.csv",
            "x,y,z,i,j,k\n1,2,3,0,0,1\n1,2,3,0,0\n",
            None,
            "part.csv:3:10: syntax error",
        ),
        (
            "part.txt",
            "hello\n",
            None,
            "part.txt:1:1: cannot tell the format from `hello`",
        ),
        (
            "part.nc",
            "%\n(no motion)\nM30\n%\n",
            None,
            "part.nc:5:1: no tool position found",
        ),
        (
            "part.nc",
            "G20 G0 X0 Y0 Z0\nG91\nG0 X1e30\n",
            None,
            "part.nc:3:6: `e30` is not supported",
        ),
    ];
    for (name, text, format, want) in cases {
        let got = import(name, text, *format).unwrap_err().to_string();
        assert!(got.starts_with(want), "{name}: got {got:?}, want {want:?}");
        assert!(!got.contains('\n'), "{got:?}");
    }
}

#[test]
fn overflow_through_inch_scaling_is_an_error_not_infinity() {
    let big = format!("G20 G0 X1{} Y0 Z0\n", "0".repeat(307));
    let got = import("big.nc", &big, None).unwrap_err().to_string();
    assert!(got.starts_with("big.nc:1:8: invalid `X1000"), "{got}");
}

#[test]
fn missing_file_is_named() {
    let got = import_file(
        "/nonexistent/part.nc".as_ref(),
        None,
        &ImportParams::default(),
        RefFrame::Workpiece,
    )
    .unwrap_err()
    .to_string();
    assert!(
        got.starts_with("/nonexistent/part.nc:0:0: cannot read"),
        "{got}"
    );
}
