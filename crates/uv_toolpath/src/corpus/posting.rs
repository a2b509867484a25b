//! The posting of a corpus part's files: its program as NX CLSF, CSV or LinuxCNC G-code
//! (for XYZBC or the corpus' XYZAC table, [`xyzac_machine`]), its `toolpath.yaml` files
//! ([`part_files`], [`PartFiles`], [`machine_for`]) and the corpus README ([`readme`]).

use std::fmt::Write as _;

use nalgebra::{Matrix3, Vector3};

use super::{default_placement, CorpusPart, FileKind};
use crate::error::PostError;
use crate::machine::{
    Carrier, Machine, MachineAxes, MachineConfig, RotaryAxis, RotaryLetter, TcpWord, TcpWords,
    TipAndAxis,
};
use crate::params::{ImportParams, PlacementParams};
use crate::windshield::post_number;
use crate::ToolPose;

/// Print feed, mm/min.
const FEED_MM_MIN: f64 = 3000.0;

/// The XYZAC trunnion table the corpus' AC programs are posted for: the shipped machine
/// file `params/machines/xyzac_table_table.yaml` (LinuxCNC xyzac-trt-kins; a test checks
/// that the two agree). A tilts the cradle about X and carries C, which turns the round
/// table about Z; ISO table signs. The programs never switch TCP on.
pub fn xyzac_machine() -> MachineConfig {
    MachineConfig {
        name: "LinuxCNC xyzac-trt-kins (AC trunnion table, M428 TCP / M429 identity)".into(),
        rotary_axes: vec![
            RotaryAxis {
                letter: RotaryLetter::A,
                carrier: Carrier::Table,
                direction: [1.0, 0.0, 0.0],
                sign: -1.0,
                centre_mm: [0.0, 20.0, 10.0],
            },
            RotaryAxis {
                letter: RotaryLetter::C,
                carrier: Carrier::Table,
                direction: [0.0, 0.0, 1.0],
                sign: -1.0,
                centre_mm: [0.0, 0.0, 0.0],
            },
        ],
        tcp: TcpWords {
            on: vec![TcpWord::M428],
            off: vec![TcpWord::M429],
        },
    }
}

/// Posted axes for `pose` on a machine with two rotary axes (letters `letters`), nearest
/// `previous`: the tool axis by damped Gauss–Newton from the previous angles (then from a
/// grid of starts), the linear axes by inverting the affine map the forward kinematics is
/// in them. `None` when no solution reproduces the pose to 1e-9.
fn inverse_two_rotary(
    machine: &Machine,
    letters: [usize; 2],
    pose: &TipAndAxis,
    previous: [f64; 3],
) -> Option<MachineAxes> {
    let inverse = TwoRotary {
        machine,
        letters,
        previous,
    };
    let n = pose.axis_in_workpiece.try_normalize(1e-12)?;
    let angles = inverse.nearest_angles(n)?;
    inverse.with_linear_axes(angles, pose)
}

/// The inverse kinematics of a machine with two rotary axes, around the previous axes.
struct TwoRotary<'a> {
    machine: &'a Machine,
    /// Indices (0 A, 1 B, 2 C) of the two rotary axes.
    letters: [usize; 2],
    /// Rotary axes of the previous point, degrees.
    previous: [f64; 3],
}

impl TwoRotary<'_> {
    /// The previous rotary axes with the two solved for set to `angles_deg`.
    fn rotary_deg(&self, angles_deg: [f64; 2]) -> [f64; 3] {
        let mut rotary_deg = self.previous;
        rotary_deg[self.letters[0]] = angles_deg[0];
        rotary_deg[self.letters[1]] = angles_deg[1];
        rotary_deg
    }

    /// Tool axis in the workpiece frame at the two angles, degrees.
    fn axis_at(&self, angles_deg: [f64; 2]) -> Vector3<f64> {
        self.machine
            .forward(&MachineAxes {
                linear_mm: [0.0; 3],
                rotary_deg: self.rotary_deg(angles_deg),
            })
            .axis_in_workpiece
    }

    /// Damped Gauss–Newton (Levenberg–Marquardt with numeric Jacobian) from `start` for
    /// the angles that turn the tool axis to the unit vector `n`; `None` when it does
    /// not converge to 1e-10.
    fn solve(&self, n: Vector3<f64>, start: [f64; 2]) -> Option<[f64; 2]> {
        let mut x = start;
        let mut lambda = 1e-3;
        for _ in 0..200 {
            let r = self.axis_at(x) - n;
            if r.norm() < 1e-13 {
                return Some(x);
            }
            let h = 1e-6;
            let j0 = (self.axis_at([x[0] + h, x[1]]) - self.axis_at([x[0] - h, x[1]])) / (2.0 * h);
            let j1 = (self.axis_at([x[0], x[1] + h]) - self.axis_at([x[0], x[1] - h])) / (2.0 * h);
            let a = [
                [j0.dot(&j0) + lambda, j0.dot(&j1)],
                [j0.dot(&j1), j1.dot(&j1) + lambda],
            ];
            let g = [j0.dot(&r), j1.dot(&r)];
            let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
            if det.abs() < 1e-300 {
                return None;
            }
            let step = [
                (a[1][1] * g[0] - a[0][1] * g[1]) / det,
                (a[0][0] * g[1] - a[1][0] * g[0]) / det,
            ];
            let cand = [x[0] - step[0], x[1] - step[1]];
            if (self.axis_at(cand) - n).norm() < r.norm() {
                x = cand;
                lambda = (lambda * 0.3).max(1e-12);
            } else {
                lambda *= 10.0;
            }
        }
        ((self.axis_at(x) - n).norm() < 1e-10).then_some(x)
    }

    /// The solution for tool axis `n` nearest the previous angles (sum of absolute
    /// changes, the second angle unwound to the nearest turn): from the previous angles,
    /// then from a grid of starts until one lands within 5°.
    fn nearest_angles(&self, n: Vector3<f64>) -> Option<[f64; 2]> {
        let prev = [
            self.previous[self.letters[0]],
            self.previous[self.letters[1]],
        ];
        let mut best: Option<([f64; 2], f64)> = None;
        let mut starts = vec![prev];
        for a in [-60.0, -20.0, 20.0, 60.0] {
            for c in [-135.0, -45.0, 45.0, 135.0] {
                starts.push([a, prev[1] + c]);
            }
        }
        for start in starts {
            if let Some(mut x) = self.solve(n, start) {
                // the second angle (C) unwound to the nearest turn of its previous value
                x[1] = prev[1] + crate::machine::wrap_deg(x[1] - prev[1]);
                let cost = (x[0] - prev[0]).abs() + (x[1] - prev[1]).abs();
                if best.is_none_or(|(_, c)| cost < c - 1e-9) {
                    best = Some((x, cost));
                }
                if cost < 5.0 {
                    break;
                }
            }
        }
        best.map(|(angles, _)| angles)
    }

    /// The full axes at the rotary angles `angles_deg`: the linear axes from the affine
    /// map tip(linear) the forward kinematics is at fixed rotary axes; `None` when that
    /// map is singular or the result does not reproduce `pose`.
    fn with_linear_axes(&self, angles_deg: [f64; 2], pose: &TipAndAxis) -> Option<MachineAxes> {
        let rotary_deg = self.rotary_deg(angles_deg);
        let tip = |linear_mm: [f64; 3]| {
            self.machine
                .forward(&MachineAxes {
                    linear_mm,
                    rotary_deg,
                })
                .tip_in_workpiece_mm
        };
        let c = tip([0.0; 3]);
        let m = Matrix3::from_columns(&[
            tip([1.0, 0.0, 0.0]) - c,
            tip([0.0, 1.0, 0.0]) - c,
            tip([0.0, 0.0, 1.0]) - c,
        ]);
        let p = m.try_inverse()? * (pose.tip_in_workpiece_mm - c);
        let axes = MachineAxes {
            linear_mm: [p.x, p.y, p.z],
            rotary_deg,
        };
        self.machine.reproduces(&axes, pose).then_some(axes)
    }
}

/// The files of one corpus part.
#[derive(Debug, Clone, PartialEq)]
pub struct PartFiles {
    /// `(file name, content)` pairs, the program first.
    pub files: Vec<(String, String)>,
    /// CL points in the program.
    pub points: usize,
}

/// MSYS origin of the inch CLSF parts, inches (≈ 103.5 mm off the part's origin), and its
/// rotation: 90° about z.
const MSYS_ORIGIN_IN: [f64; 3] = [4.075, -1.5, 0.25];

/// The machine a part's G-code is posted for.
pub fn machine_for(part: &CorpusPart) -> Option<MachineConfig> {
    match part.file {
        FileKind::GcodeXyzbc => Some(MachineConfig::default()),
        FileKind::GcodeXyzac => Some(xyzac_machine()),
        _ => None,
    }
}

fn yaml_params(part: &CorpusPart, placement: &PlacementParams) -> Result<String, PostError> {
    #[derive(serde::Serialize)]
    struct Partial<'a> {
        base_from_workpiece: &'a PlacementParams,
        #[serde(skip_serializing_if = "Option::is_none")]
        machine: Option<MachineConfig>,
    }
    let body = serde_yaml::to_string(&Partial {
        base_from_workpiece: placement,
        machine: machine_for(part),
    })
    .map_err(|e| PostError::Yaml {
        part: part.name.to_owned(),
        reason: e.to_string(),
    })?;
    Ok(format!(
        "# Import parameters for the corpus part `{}` (generated by uv_toolpath::corpus;\n# other keys: params/toolpath.yaml's defaults).\n{body}",
        part.name
    ))
}

/// Writes `part`'s program and parameter files.
pub fn part_files(part: &CorpusPart, params: &ImportParams) -> Result<PartFiles, PostError> {
    let path = part.cl_path(params.swath.spacing_mm(), params.swath.print_width_mm);
    let program = match part.file {
        FileKind::ClsfMm => write_clsf(part, &path, false),
        FileKind::ClsfInchMsys => write_clsf(part, &path, true),
        FileKind::Csv => write_csv(part, &path),
        FileKind::GcodeXyzbc | FileKind::GcodeXyzac => {
            let config = machine_for(part).ok_or_else(|| PostError::NoMachine {
                part: part.name.to_owned(),
            })?;
            write_gcode(part, &path, &config)?
        }
    };
    let mut files = vec![
        (format!("{}.{}", part.name, part.file.extension()), program),
        (
            "toolpath.yaml".to_owned(),
            yaml_params(part, &default_placement(part))?,
        ),
        (
            "toolpath_alt.yaml".to_owned(),
            yaml_params(part, &part.other_placement)?,
        ),
    ];
    if let Some(range) = part.correction_range_deg {
        files.push((
            "rsi_stream.yaml".to_owned(),
            format!(
                "# RSI stream parameters for `{}`: the path turns the wrist by more than the\n# standard ±90° correction range allows, so the RSI context's AK limits have to be\n# raised to match (other keys: params/rsi_stream.yaml's defaults).\ncorrection_range_deg: {:?}\n",
                part.name, range
            ),
        ));
    }
    Ok(PartFiles {
        files,
        points: path.len(),
    })
}

/// `part`'s CLSF program: in millimetres in the workpiece frame, or (`inch`) in inches in
/// an MSYS system off the part.
fn write_clsf(part: &CorpusPart, path: &[ToolPose], inch: bool) -> String {
    let mut s = String::with_capacity(path.len() * 64);
    let frame = ClsfFrame::new(inch);
    write_clsf_header(&mut s, part, &frame);
    write_clsf_moves(&mut s, path, &frame);
    let _ = writeln!(s, "END-OF-PATH");
    s
}

/// Units and coordinate system a CLSF program is written in.
struct ClsfFrame {
    /// Inches rather than millimetres.
    inch: bool,
    /// Millimetres per file unit.
    unit: f64,
    /// MSYS origin in the workpiece frame, mm.
    origin_mm: Vector3<f64>,
    /// MSYS axes (columns) in the workpiece frame.
    workpiece_from_msys: Matrix3<f64>,
}

impl ClsfFrame {
    /// The frame of the inch programs (MSYS off the part, turned 90° about z) or of the
    /// millimetre ones (the workpiece frame).
    fn new(inch: bool) -> Self {
        let unit = if inch { 25.4 } else { 1.0 };
        let origin_mm = if inch {
            Vector3::from(MSYS_ORIGIN_IN) * 25.4
        } else {
            Vector3::zeros()
        };
        // MSYS: X axis of the system = workpiece Y, Y axis = −workpiece X (90° about z)
        let workpiece_from_msys = if inch {
            Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)
        } else {
            Matrix3::identity()
        };
        Self {
            inch,
            unit,
            origin_mm,
            workpiece_from_msys,
        }
    }
}

/// The records before the first motion: `TOOL PATH/`, `TLDATA/`, `MSYS/`, comments and
/// `LOAD/TOOL`.
fn write_clsf_header(s: &mut String, part: &CorpusPart, frame: &ClsfFrame) {
    let _ = writeln!(s, "TOOL PATH/{},TOOL,UV_HEAD", part.name.to_uppercase());
    let _ = writeln!(
        s,
        "TLDATA/MILL,{:.4},0.0000,0.0000,0.0000,0.0000",
        53.95 / frame.unit
    );
    let x = frame.workpiece_from_msys.column(0);
    let y = frame.workpiece_from_msys.column(1);
    let o = frame.origin_mm / frame.unit;
    let _ = writeln!(
        s,
        "MSYS/{:.4},{:.4},{:.4},{:.7},{:.7},{:.7},{:.7},{:.7},{:.7}",
        o.x, o.y, o.z, x.x, x.y, x.z, y.x, y.y, y.z
    );
    let _ = writeln!(
        s,
        "$$ uv_print corpus part {}: {}",
        part.name, part.description
    );
    let _ = writeln!(s, "$$ generated by uv_toolpath::corpus; do not edit");
    let _ = writeln!(s, "LOAD/TOOL,1");
}

/// One `GOTO/` per pose (the tool axis only where it changes), with `PAINT/COLOR` and
/// `FEDRAT/` where printing starts and `RAPID` before every link move.
fn write_clsf_moves(s: &mut String, path: &[ToolPose], frame: &ClsfFrame) {
    let (inch, unit, origin_mm) = (frame.inch, frame.unit, frame.origin_mm);
    let workpiece_from_msys = frame.workpiece_from_msys;
    let mut last_ijk = String::new();
    let mut last_print: Option<bool> = None;
    let feed = if inch {
        format!("FEDRAT/IPM,{:.4}", FEED_MM_MIN / 25.4)
    } else {
        format!("FEDRAT/MMPM,{FEED_MM_MIN:.4}")
    };
    for p in path {
        let local = workpiece_from_msys.transpose() * (p.tip_in_workpiece_mm - origin_mm) / unit;
        let a = workpiece_from_msys.transpose() * p.axis_in_workpiece;
        if p.print && last_print != Some(true) {
            let _ = writeln!(s, "PAINT/COLOR,31");
            let _ = writeln!(s, "{feed}");
        }
        if !p.print {
            if last_print != Some(false) {
                let _ = writeln!(s, "PAINT/COLOR,186");
            }
            let _ = writeln!(s, "RAPID");
        }
        let ijk = format!("{:.9},{:.9},{:.9}", a.x, a.y, a.z);
        let decimals = if inch { 6 } else { 5 };
        if ijk == last_ijk {
            let _ = writeln!(
                s,
                "GOTO/{:.d$},{:.d$},{:.d$}",
                local.x,
                local.y,
                local.z,
                d = decimals
            );
        } else {
            let _ = writeln!(
                s,
                "GOTO/{:.d$},{:.d$},{:.d$},{ijk}",
                local.x,
                local.y,
                local.z,
                d = decimals
            );
            last_ijk = ijk;
        }
        last_print = Some(p.print);
    }
}

fn write_csv(part: &CorpusPart, path: &[ToolPose]) -> String {
    let mut s = String::with_capacity(path.len() * 72);
    let _ = writeln!(
        s,
        "# uv_print corpus part {}: {} (workpiece frame, mm; print=0 marks link moves)",
        part.name, part.description
    );
    let _ = writeln!(s, "x,y,z,i,j,k,print");
    for p in path {
        let (t, a) = (p.tip_in_workpiece_mm, p.axis_in_workpiece);
        let _ = writeln!(
            s,
            "{:.5},{:.5},{:.5},{:.9},{:.9},{:.9},{}",
            t.x,
            t.y,
            t.z,
            a.x,
            a.y,
            a.z,
            u8::from(p.print)
        );
    }
    s
}

/// `part`'s G-code program for the machine `config`, posted by [`inverse_two_rotary`]
/// point by point, each word written only where it changes.
fn write_gcode(
    part: &CorpusPart,
    path: &[ToolPose],
    config: &MachineConfig,
) -> Result<String, PostError> {
    let machine = Machine::new(config)?;
    let present = machine.has_rotary();
    let letters: Vec<usize> = (0..3).filter(|&k| present[k]).collect();
    let [first, second] = letters[..] else {
        return Err(PostError::NeedsTwoRotary {
            part: part.name.to_owned(),
        });
    };
    let names = ["A", "B", "C"];
    let mut s = String::with_capacity(path.len() * 64);
    write_gcode_header(&mut s, part, config);
    let mut previous = [0.0; 3];
    let mut blocks = GcodeBlocks::default();
    let letters_here = ["X", "Y", "Z", names[first], names[second]];
    for (k, p) in path.iter().enumerate() {
        let target = TipAndAxis {
            tip_in_workpiece_mm: p.tip_in_workpiece_mm,
            axis_in_workpiece: p.axis_in_workpiece,
        };
        let axes =
            inverse_two_rotary(&machine, [first, second], &target, previous).ok_or_else(|| {
                PostError::NotPostable {
                    part: part.name.to_owned(),
                    point: k,
                    machine: config.name.clone(),
                }
            })?;
        previous = axes.rotary_deg;
        let words = [
            post_number(axes.linear_mm[0], 5),
            post_number(axes.linear_mm[1], 5),
            post_number(axes.linear_mm[2], 5),
            post_number(axes.rotary_deg[first], 6),
            post_number(axes.rotary_deg[second], 6),
        ];
        let line = blocks.block(&letters_here, &words, p.print);
        let _ = writeln!(s, "{line}");
    }
    let _ = writeln!(s, "M2");
    let _ = writeln!(s, "%");
    Ok(s)
}

/// The lines before the first move: tape marker, comments, modal setup, tool change.
fn write_gcode_header(s: &mut String, part: &CorpusPart, config: &MachineConfig) {
    let _ = writeln!(s, "%");
    let _ = writeln!(
        s,
        "(uv_print corpus part {} - generated by uv_toolpath::corpus - do not edit)",
        part.name
    );
    let _ = writeln!(
        s,
        "(MACHINE: {})",
        config.name.to_uppercase().replace(['(', ')'], "")
    );
    let _ = writeln!(s, "G21 G90 G94 G17 G40 G49 G80");
    let _ = writeln!(s, "G54");
    let _ = writeln!(s, "T1 M6 (UV HEAD)");
}

/// The modal state of the G-code written so far: the last word of each axis and whether
/// the last move printed.
#[derive(Debug, Default)]
struct GcodeBlocks {
    /// Last value written for X, Y, Z and the two rotary axes.
    last: [Option<String>; 5],
    last_print: Option<bool>,
}

impl GcodeBlocks {
    /// The block for one move: `G1`/`G0` where printing starts or stops, the axis words
    /// (`letters`, `words`) that changed (X where none did) and the feed where printing
    /// starts.
    fn block(&mut self, letters: &[&str; 5], words: &[String; 5], print: bool) -> String {
        let mut line = String::new();
        if self.last_print != Some(print) {
            line.push_str(if print { "G1" } else { "G0" });
        }
        for (j, letter) in letters.iter().enumerate() {
            if self.last[j].as_deref() != Some(words[j].as_str()) {
                if !line.is_empty() {
                    line.push(' ');
                }
                line.push_str(letter);
                line.push_str(&words[j]);
                self.last[j] = Some(words[j].clone());
            }
        }
        if !line.contains(['X', 'Y', 'Z', 'A', 'B', 'C']) {
            if !line.is_empty() {
                line.push(' ');
            }
            line.push('X');
            line.push_str(&words[0]);
        }
        if print && self.last_print != Some(true) {
            let _ = write!(line, " F{}", post_number(FEED_MM_MIN, 1));
        }
        self.last_print = Some(print);
        line
    }
}

/// `parts/README.md`: one line per part.
pub fn readme(parts: &[CorpusPart]) -> String {
    let mut s = String::from(
        "# Parts corpus\n\nGenerated by `cargo run -p uv_toolpath --example gen_parts` \
         (uv_toolpath::corpus); do not edit. `uv_print parts` runs import → plan → evaluate → \
         stream check over every part at both placements. Each directory holds the program, \
         `toolpath.yaml` (default placement, and the machine for G-code) and \
         `toolpath_alt.yaml` (the other placement).\n\n| part | file | description |\n|---|---|---|\n\
         | windshield | crates/uv_toolpath/tests/fixtures/windshield/windshield.nc | the sample \
         part: 600 × 400 mm raked dome, one-way with leads, BC-table G-code |\n",
    );
    for p in parts {
        let _ = writeln!(
            s,
            "| {} | {}/{}.{} | {} |",
            p.name,
            p.name,
            p.name,
            p.file.extension(),
            p.description
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ac_inverse_reproduces_the_pose() {
        let m = Machine::new(&xyzac_machine()).unwrap();
        let pose = TipAndAxis {
            tip_in_workpiece_mm: Vector3::new(10.0, -20.0, 30.0),
            axis_in_workpiece: Vector3::new(0.2, -0.3, 0.9).normalize(),
        };
        let axes = inverse_two_rotary(&m, [0, 2], &pose, [0.0; 3]).unwrap();
        let back = m.forward(&axes);
        assert!((back.tip_in_workpiece_mm - pose.tip_in_workpiece_mm).norm() < 1e-9);
    }
}
