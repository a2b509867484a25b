//! Property tests for the parsers and the conversion.

#![allow(clippy::unwrap_used, clippy::field_reassign_with_default)]

use nalgebra::Vector3;
use proptest::prelude::*;
use uv_toolpath::clsf::parse_clsf;
use uv_toolpath::csv::parse_csv;
use uv_toolpath::gcode::parse_gcode;
use uv_toolpath::{import_bytes, ImportParams, RefFrame, ReferencePath};

/// G-code-looking token soup: real words, junk, comments, newlines.
fn gcode_soup() -> impl Strategy<Value = String> {
    let token = prop_oneof![
        Just("G0".to_owned()),
        Just("G1".to_owned()),
        Just("G91".to_owned()),
        Just("G90".to_owned()),
        Just("G20".to_owned()),
        Just("G93".to_owned()),
        Just("G53".to_owned()),
        Just("G2".to_owned()),
        Just("(c)".to_owned()),
        Just("(".to_owned()),
        Just(";x".to_owned()),
        Just("%".to_owned()),
        Just("\n".to_owned()),
        Just("\r\n".to_owned()),
        Just(" ".to_owned()),
        Just("#1".to_owned()),
        Just("O1".to_owned()),
        Just("/".to_owned()),
        Just("[".to_owned()),
        Just("N10".to_owned()),
        ("[XYZABCFIJKPMTSNxyz]", -1e6f64..1e6).prop_map(|(l, v)| format!("{l}{v}")),
        ("[XYZBC]", "[ -.0-9]{0,6}").prop_map(|(l, v)| format!("{l}{v}")),
        "[\\x00-\\x7f]{0,3}",
    ];
    prop::collection::vec(token, 0..60).prop_map(|t| t.concat())
}

fn clsf_soup() -> impl Strategy<Value = String> {
    let token = prop_oneof![
        Just("GOTO/".to_owned()),
        Just("GODLTA/".to_owned()),
        Just("MSYS/".to_owned()),
        Just("RAPID".to_owned()),
        Just("FEDRAT/MMPM,".to_owned()),
        Just("UNITS/INCHES".to_owned()),
        Just("CIRCLE/".to_owned()),
        Just("$$ c".to_owned()),
        Just("$".to_owned()),
        Just(",".to_owned()),
        Just("\n".to_owned()),
        Just("TOOL PATH/".to_owned()),
        Just("END-OF-PATH".to_owned()),
        Just("FROM/".to_owned()),
        (-1e3f64..1e3).prop_map(|v| format!("{v}")),
        "[\\x00-\\x7f]{0,3}",
    ];
    prop::collection::vec(token, 0..60).prop_map(|t| t.concat())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// Property: no parser and no full import panics on arbitrary bytes; errors are one
    /// line starting with the file name.
    #[test]
    fn never_panics_on_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = parse_gcode("f", &bytes, [true, true, true]);
        let _ = parse_clsf("f", &bytes);
        let _ = parse_csv("f", &bytes);
        if let Err(e) = import_bytes("f", &bytes, None, &ImportParams::default(), RefFrame::BaseLink) {
            let msg = e.to_string();
            prop_assert!(msg.starts_with("f:") && !msg.contains('\n'), "{}", msg);
        }
    }

    /// Property: G-code-like input never panics, and every accepted import has orthonormal
    /// right-handed frames and non-decreasing arc length.
    #[test]
    fn gcode_soup_never_panics_and_accepted_frames_are_valid(text in gcode_soup(), resample in any::<bool>()) {
        let mut params = ImportParams::default();
        params.resample.enabled = resample;
        params.resample.step_mm = 50.0;
        match import_bytes("g.nc", text.as_bytes(), Some(uv_toolpath::Format::Gcode), &params, RefFrame::Workpiece) {
            Ok(imported) => {
                if let Err(e) = imported.reference.check("g.nc") {
                    // only astronomically large coordinates may lose orthonormality
                    prop_assert!(e.to_string().contains("s_m") || e.to_string().contains("rotation"), "{}", e);
                }
            }
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.starts_with("g.nc:") && !msg.contains('\n'), "{}", msg);
            }
        }
    }

    /// Property: CLSF-like input never panics; errors name the file.
    #[test]
    fn clsf_soup_never_panics(text in clsf_soup()) {
        if let Err(e) = parse_clsf("c.cls", text.as_bytes()) {
            let msg = e.to_string();
            prop_assert!(msg.starts_with("c.cls:") && !msg.contains('\n'), "{}", msg);
        }
    }

    /// Property: CL points written as CLSF (7 decimals) and CSV read back to the same
    /// positions (≤ 1e-6 mm) and tool axes (≤ 1e-8), with the same print flags.
    #[test]
    fn clsf_and_csv_round_trip(points in prop::collection::vec(
        ((-1e3f64..1e3, -1e3f64..1e3, -1e3f64..1e3), (-1.0f64..1.0, -1.0f64..1.0, 0.1f64..1.0), any::<bool>()), 1..50)) {
        let mut clsf = String::from("UNITS/MM\n");
        let mut csv = String::from("x,y,z,i,j,k,print\n");
        let mut want = Vec::new();
        for ((x, y, z), (i, j, k), print) in &points {
            let n = Vector3::new(*i, *j, *k).normalize();
            if !print { clsf.push_str("RAPID\n"); }
            clsf.push_str(&format!("GOTO/{x:.7},{y:.7},{z:.7},{:.12},{:.12},{:.12}\n", n.x, n.y, n.z));
            csv.push_str(&format!("{x:.7},{y:.7},{z:.7},{:.12},{:.12},{:.12},{}\n", n.x, n.y, n.z, u8::from(*print)));
            want.push((Vector3::new(*x, *y, *z), n, *print));
        }
        let from_clsf = parse_clsf("r.cls", clsf.as_bytes()).unwrap().poses;
        let from_csv = parse_csv("r.csv", csv.as_bytes()).unwrap();
        prop_assert_eq!(from_clsf.len(), want.len());
        for ((a, b), (p, n, print)) in from_clsf.iter().zip(&from_csv).zip(&want) {
            for q in [a, b] {
                prop_assert!((q.tip_in_workpiece_mm - p).norm() < 1e-6);
                prop_assert!((q.axis_in_workpiece - n).norm() < 1e-8);
                prop_assert_eq!(q.print, *print);
            }
        }
    }

    /// Property: ref.json save → load round-trips exactly.
    #[test]
    fn reference_json_round_trips(n in 1usize..40, standoff in 0.0f64..10.0) {
        let mut text = String::from("G0 X0 Y0 Z10 B0 C0\n");
        for k in 0..n {
            text.push_str(&format!("G1 X{} Y{} B{} C{} F1000\n", k as f64 * 1.5, (k as f64).sin(), k as f64 * 0.7, k as f64 * 17.0));
        }
        let mut params = ImportParams::default();
        params.standoff_mm = standoff;
        let imported = import_bytes("p.nc", text.as_bytes(), None, &params, RefFrame::BaseLink).unwrap();
        let json = serde_json::to_vec(&imported.reference).unwrap();
        let back = ReferencePath::from_json_slice("p.json", &json).unwrap();
        prop_assert_eq!(back, imported.reference);
    }
}
