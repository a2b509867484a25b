//! Real CAM dialects end to end (issue 17, item 2): the shipped machine files in
//! `params/machines/`, TCP words per machine, arcs through the whole import, the format
//! reason in the summary.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use uv_toolpath::machine::TipAndAxis;
use uv_toolpath::{
    import_bytes, read_cl, Format, ImportParams, Machine, MachineAxes, MachineConfig, RefFrame,
    ToolpathError,
};

fn machines_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../params/machines")
}

const SHIPPED: [&str; 5] = [
    "ac_head_table",
    "bc_head_head",
    "haas_umc_bc_table_table",
    "xyzac_table_table",
    "xyzbc_table_table",
];

#[test]
fn every_shipped_machine_file_loads_and_round_trips() {
    let dir = machines_dir();
    assert_eq!(MachineConfig::available(&dir).unwrap(), SHIPPED);
    for name in SHIPPED {
        let config = MachineConfig::load_named(&dir, name).unwrap();
        assert!(
            !config.name.is_empty() && !config.tcp.on.is_empty(),
            "{name}"
        );
        let m = Machine::new(&config).unwrap();
        let present = m.has_rotary();
        let mut checked = 0;
        for (tilt_deg, az_deg) in [
            (0.0f64, 0.0f64),
            (25.0, 40.0),
            (60.0, -130.0),
            (10.0, 179.0),
        ] {
            let n = Vector3::new(
                tilt_deg.to_radians().sin() * az_deg.to_radians().cos(),
                tilt_deg.to_radians().sin() * az_deg.to_radians().sin(),
                tilt_deg.to_radians().cos(),
            );
            let pose = TipAndAxis {
                tip_in_workpiece_mm: Vector3::new(12.0, -30.0, 5.0),
                axis_in_workpiece: n,
            };
            if let Some(axes) = m.inverse_bc(&pose, [0.0; 3]) {
                let back = m.forward(&axes);
                assert!(
                    (back.tip_in_workpiece_mm - pose.tip_in_workpiece_mm).norm() < 1e-9,
                    "{name}"
                );
                assert!((back.axis_in_workpiece - n).norm() < 1e-9, "{name}");
                checked += 1;
            }
        }
        // inverse_bc exists for the B/C machines only
        assert_eq!(checked > 0, present == [false, true, true], "{name}");
        // forward and forward_tcpm agree on the tool axis; TCP keeps the programmed tip
        let axes = MachineAxes {
            linear_mm: [3.0, 4.0, 5.0],
            rotary_deg: [
                if present[0] { 20.0 } else { 0.0 },
                if present[1] { -15.0 } else { 0.0 },
                70.0,
            ],
        };
        let plain = m.forward(&axes);
        let tcp = m.forward_tcpm(&axes);
        assert!(
            (plain.axis_in_workpiece - tcp.axis_in_workpiece).norm() < 1e-12,
            "{name}"
        );
        assert_eq!(tcp.tip_in_workpiece_mm, Vector3::new(3.0, 4.0, 5.0));
        assert!((plain.axis_in_workpiece.norm() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn each_machine_imports_its_own_tcp_words_and_refuses_the_others() {
    let dir = machines_dir();
    for name in SHIPPED {
        let params = ImportParams::default()
            .with_machine_file(&dir, name)
            .unwrap();
        let m = Machine::new(&params.machine).unwrap();
        let (r1, r2) = if m.has_rotary()[0] {
            ('A', 'C')
        } else {
            ('B', 'C')
        };
        let on = params.machine.tcp.on[0];
        let off = params.machine.tcp.off[0];
        let program = format!(
            "%\nO<part>\nG21 G90 G94\nG0 X0 Y0 Z50 {r1}0 {r2}0\n{}\nG1 X10 Y5 Z0 {r1}20 {r2}30 F500\n{}\nG1 X11\nM30\n%\n",
            on.text(),
            off.text()
        );
        let cl = read_cl("p.nc", program.as_bytes(), None, &params.machine).unwrap();
        assert!(cl.warnings.is_empty(), "{name}: {:?}", cl.warnings);
        // TCP on: the programmed X Y Z is the tool tip on the part
        assert_eq!(
            cl.poses[1].tip_in_workpiece_mm,
            Vector3::new(10.0, 5.0, 0.0),
            "{name}"
        );
        // TCP off again: the machine kinematics apply to X Y Z as well
        let plain = m.forward(&cl.machine_axes[2]);
        assert_eq!(
            cl.poses[2].tip_in_workpiece_mm, plain.tip_in_workpiece_mm,
            "{name}"
        );
        // a TCP word of another control is refused, naming the word and the machine
        for other in ["G43.4", "G234", "M428", "TRAORI", "M128"] {
            if other == on.text() {
                continue;
            }
            let text = program.replace(on.text(), other);
            let e = read_cl("p.nc", text.as_bytes(), None, &params.machine).unwrap_err();
            assert!(
                matches!(
                    e,
                    ToolpathError::Kinematics {
                        line: 5,
                        col: 1,
                        ..
                    }
                ),
                "{name} {other}: {e}"
            );
            let msg = e.to_string();
            assert!(msg.starts_with(&format!("p.nc:5:1: `{other}`")), "{msg}");
            assert!(msg.contains(&params.machine.name), "{msg}");
        }
    }
}

#[test]
fn unknown_machine_names_the_available_ones() {
    let dir = machines_dir();
    for bad in ["nope", "../toolpath", ""] {
        let e = MachineConfig::load_named(&dir, bad)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!(
                "unknown machine `{bad}`; available: {}",
                SHIPPED.join(", ")
            )),
            "{e}"
        );
    }
    let e = MachineConfig::from_yaml_str(
        "m.yaml",
        "name: x\nrotary_axes: []\ntcp:\n  on:\n    - G49\n  off: []\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("m.yaml:5:") && e.contains("tcp.on[0]"), "{e}");
    let e = MachineConfig::from_yaml_str(
        "m.yaml",
        "name: x\nrotary_axes: []\ntcp: {on: [G43.9], off: []}\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("m.yaml:3:"), "{e}");
}

#[test]
fn arcs_import_as_print_moves_and_summary_gives_the_format_reason() {
    let params = ImportParams::default();
    let text =
        "%\nG21 G17 G90 G94\nG0 X0 Y0 Z10 B0 C0\nG1 Z0 F1000\nG2 X20 Y0 I10 J0\nG0 Z10\nM30\n";
    let r = import_bytes(
        "arc.nc",
        text.as_bytes(),
        None,
        &params,
        RefFrame::Workpiece,
    )
    .unwrap();
    let on_arc: Vec<_> = r
        .reference
        .points
        .iter()
        .filter(|p| p.source_line == 5 && p.print)
        .collect();
    assert!(on_arc.len() > 20);
    // the run has no lead-out of its own (a retract follows): the importer adds one, ink
    // off, on the arc's last chord and back (print.lead_mm)
    let leads = r
        .reference
        .points
        .iter()
        .filter(|p| p.source_line == 5 && !p.print)
        .count();
    assert!(leads >= 2, "{leads}");
    // the CW half circle from (0,0) to (20,0) about (10,0) passes (10, 10)
    let top = on_arc
        .iter()
        .map(|p| p.position_m[1])
        .fold(f64::MIN, f64::max);
    assert!((top - 0.010).abs() < 1e-5, "{top}");
    let s = r.summary.to_string();
    assert!(
        s.contains("format:      G-code: line 1 `%` is a tape marker"),
        "{s}"
    );
    assert!(
        r.summary
            .format_reason
            .contains("7 of 7 significant lines checked read as G-code"),
        "{}",
        r.summary.format_reason
    );
    let given = import_bytes(
        "arc.nc",
        text.as_bytes(),
        Some(Format::Gcode),
        &params,
        RefFrame::Workpiece,
    )
    .unwrap();
    assert_eq!(given.summary.format_reason, "gcode: given by the caller");
    assert_eq!(given.reference, r.reference);
}

#[test]
fn binary_garbage_is_never_taken_for_csv() {
    let params = ImportParams::default();
    for (bytes, want) in [
        (
            &b"1,2,3,0,0,1\n4,5\x00,6,0,0,1\n"[..],
            "g.bin:2:4: `\\x00,6,` is not text: a NUL byte",
        ),
        (
            &b"1,2,3,0,0,1\x07\n"[..],
            "g.bin:1:12: `\\x07\\n` is not text: control character 0x07",
        ),
        (
            &b"1,2,3,0,0,1\n\xff\xfe,1\n"[..],
            "g.bin:2:1: `\\xff\\xfe,1` is not text: invalid UTF-8",
        ),
    ] {
        let e = import_bytes("g.bin", bytes, None, &params, RefFrame::Workpiece)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(want), "{e}");
    }
    // a Latin-1 comment in G-code is still G-code
    let r = import_bytes(
        "l.nc",
        b"(Werkst\xfcck)\nG21 G0 X0 Y0 Z0 B0 C0\nG1 X1 F10\n",
        None,
        &params,
        RefFrame::Workpiece,
    );
    assert!(r.is_ok(), "{r:?}");
}
