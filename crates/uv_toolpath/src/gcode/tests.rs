//! The G-code parser's unit tests, through [`parse_gcode`] and [`parse_gcode_with`]:
//! posted programs, refusals located by line and column, arcs in every plane and form,
//! TCP words per machine file, program names, home returns and units.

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
    let prog = parse("G20 G90 G0 X1 Y1 Z1 B0 C0\nG91 G1 X1 F10\nG93 G1 X-1 F2\nG21 G90 G1 X0 F3\n")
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
    assert!(prog.warnings[0].message.contains("home return skipped") && prog.warnings[0].line == 4);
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
