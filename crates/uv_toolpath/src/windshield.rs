//! The project's sample part: a motorcycle-windshield-like doubly curved shell, and its
//! print path posted as BC-table G-code, NX-style CLSF and CSV.
//!
//! # Surface (workpiece frame, mm; origin at the centre of the part's bottom, §3.1)
//!
//! `z(x, y) = h − x²/(2·R_x) − y²/(2·R_y) − k·y` over `|x| ≤ L/2`, `|y| ≤ W/2`, with the
//! defaults `L = 600`, `W = 400`, `h = 150`, `R_x = 600`, `R_y = 400`, `k = 0.1`: a dome
//! raked towards −y like a windshield, top ≈ 152 mm, corners ≈ 5–45 mm, normals tilting up
//! to ≈ 38° at the corners.
//!
//! # Path (paper Table 2: one-way, tool axis normal to the part, BC machine)
//!
//! Swaths run along +x, all in the same direction. Their centre lines are spaced by
//! `print_width − overlap` **measured along the surface** in y (at x = 0), so the printed
//! bands still overlap where the surface is steep; the swaths are centred on the part.
//! Points along a swath are equally spaced in x, at most `point_step_mm` apart. Between
//! swaths a link of rapid (non-print, ink off) moves: a lead-out of `lead_mm` along the
//! swath's tangent (room to brake after the last drop), retract along the normal by
//! `retract_mm`, rise to the clearance plane, return above the next swath's lead-in,
//! descend, and a lead-in of `lead_mm` along the tangent (room to reach the print speed
//! before the first drop). Link moves are sampled every `link_step_mm`.
//!
//! # Files
//!
//! The G-code is posted for `params.machine` with [`crate::Machine::inverse_bc`] and
//! rounded like a post-processor (5 decimals mm, 6 decimals degrees). The CLSF and CSV are
//! then written from the *posted* values through the forward kinematics (7 decimals mm,
//! 9 decimals for the tool vector), so all three files describe the same path: importing
//! them gives the same TCP frames to about 1e-7 mm.

use std::fmt::Write as _;

use nalgebra::Vector3;

use crate::error::PostError;
use crate::machine::{Machine, MachineAxes, TipAndAxis};
use crate::params::{ImportParams, SwathParams};
use crate::ToolPose;

/// Shape and path options of the sample part.
#[derive(Debug, Clone, PartialEq)]
pub struct WindshieldSpec {
    /// Extent along x, mm.
    pub length_mm: f64,
    /// Extent along y, mm.
    pub width_mm: f64,
    /// Height of the crown at x = y = 0, mm.
    pub crown_mm: f64,
    /// Curvature radius along x, mm.
    pub radius_x_mm: f64,
    /// Curvature radius along y, mm.
    pub radius_y_mm: f64,
    /// Rake: linear fall of z along +y (dimensionless slope).
    pub rake: f64,
    /// Largest distance between points along a swath (in x), mm.
    pub point_step_mm: f64,
    /// Retract/approach distance along the normal, mm.
    pub retract_mm: f64,
    /// Lead-in and lead-out along the swath's tangent, ink off, mm: room for the head to
    /// reach the print speed before the first drop and to brake after the last.
    pub lead_mm: f64,
    /// Largest distance between points on link moves, mm (so that later stages can time
    /// them; a link of one long segment has no shape to follow).
    pub link_step_mm: f64,
    /// Clearance plane above the part's top, mm.
    pub clearance_mm: f64,
    /// Print feed, mm/min.
    pub feed_mm_min: f64,
}

impl Default for WindshieldSpec {
    fn default() -> Self {
        Self {
            length_mm: 600.0,
            width_mm: 400.0,
            crown_mm: 150.0,
            radius_x_mm: 600.0,
            radius_y_mm: 400.0,
            rake: 0.1,
            point_step_mm: 2.5,
            retract_mm: 30.0,
            lead_mm: 40.0,
            link_step_mm: 10.0,
            clearance_mm: 50.0,
            feed_mm_min: 3000.0,
        }
    }
}

impl WindshieldSpec {
    /// Surface point and outward unit normal at plan position (x, y), mm.
    pub fn surface(&self, x_mm: f64, y_mm: f64) -> (Vector3<f64>, Vector3<f64>) {
        let z = self.crown_mm
            - x_mm * x_mm / (2.0 * self.radius_x_mm)
            - y_mm * y_mm / (2.0 * self.radius_y_mm)
            - self.rake * y_mm;
        let n = Vector3::new(
            x_mm / self.radius_x_mm,
            y_mm / self.radius_y_mm + self.rake,
            1.0,
        )
        .normalize();
        (Vector3::new(x_mm, y_mm, z), n)
    }

    /// Highest point of the surface, mm (at x = 0, y = −k·R_y, if inside the part).
    pub fn top_mm(&self) -> f64 {
        let y = (-self.rake * self.radius_y_mm).clamp(-self.width_mm / 2.0, self.width_mm / 2.0);
        self.surface(0.0, y).0.z
    }

    /// Arc length along the y cross-section at x = 0 from y = 0 to `y_mm`.
    fn arc_y(&self, y_mm: f64) -> f64 {
        // ∫ sqrt(1 + u²) dy with u = y/R + k:  R/2 · [u·sqrt(1+u²) + asinh u]
        let r = self.radius_y_mm;
        let f = |u: f64| 0.5 * r * (u * (1.0 + u * u).sqrt() + u.asinh());
        f(y_mm / r + self.rake) - f(self.rake)
    }

    /// y of the point at arc length `s_mm` (inverse of `arc_y`, by bisection).
    fn y_at_arc(&self, s_mm: f64) -> f64 {
        let (mut lo, mut hi) = (-self.width_mm, self.width_mm);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.arc_y(mid) < s_mm {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// y of each swath centre line, ascending.
    pub fn swath_y_mm(&self, swath: &SwathParams) -> Vec<f64> {
        let (s0, s1) = (
            self.arc_y(-self.width_mm / 2.0),
            self.arc_y(self.width_mm / 2.0),
        );
        let spacing = swath.spacing_mm();
        let span = s1 - s0;
        let n = if span <= swath.print_width_mm {
            1
        } else {
            // Cannot truncate: span / spacing is a small positive number for sane params.
            ((span - swath.print_width_mm) / spacing).ceil() as usize + 1
        };
        let mid = 0.5 * (s0 + s1);
        (0..n)
            .map(|k| self.y_at_arc(mid + (k as f64 - (n as f64 - 1.0) / 2.0) * spacing))
            .collect()
    }

    /// The ideal CL path (source lines 0).
    pub fn cl_path(&self, swath: &SwathParams) -> Vec<ToolPose> {
        let pose = |p: Vector3<f64>, n: Vector3<f64>, print: bool| ToolPose {
            tip_in_workpiece_mm: p,
            axis_in_workpiece: n,
            print,
            source_line: 0,
        };
        let z_clear = self.top_mm() + self.clearance_mm;
        // Cannot truncate: a small positive count.
        let steps = (self.length_mm / self.point_step_mm).ceil().max(1.0) as usize;
        let link_step = self.link_step_mm.max(0.1);
        // straight link from the last point of `out` to `b` (inclusive), ink off
        let line = |out: &mut Vec<ToolPose>, b: Vector3<f64>, n: Vector3<f64>| {
            let a = out.last().map_or(b, |p: &ToolPose| p.tip_in_workpiece_mm);
            // Cannot truncate: a small positive count.
            let k = ((b - a).norm() / link_step).ceil().max(1.0) as usize;
            for i in 1..=k {
                out.push(pose(a + (b - a) * (i as f64 / k as f64), n, false));
            }
        };
        let mut out: Vec<ToolPose> = Vec::new();
        for y in self.swath_y_mm(swath) {
            // Lead-in and lead-out follow the surface's own continuation beyond the
            // part's edge (ink off), so position, normal and feed change smoothly into
            // and out of the print run.
            let x0 = -self.length_mm / 2.0;
            let x1 = self.length_mm / 2.0;
            let lead_steps = (self.lead_mm / self.point_step_mm).ceil().max(1.0) as usize;
            let (lead_in, n_in) = self.surface(x0 - self.lead_mm, y);
            let above = lead_in + n_in * self.retract_mm;
            let clear_in = Vector3::new(above.x, above.y, z_clear);
            if out.is_empty() {
                out.push(pose(clear_in, n_in, false));
            } else {
                line(&mut out, clear_in, n_in);
            }
            line(&mut out, above, n_in);
            line(&mut out, lead_in, n_in);
            for k in 1..=lead_steps {
                let (p, n) = self.surface(
                    x0 - self.lead_mm + self.lead_mm * k as f64 / lead_steps as f64,
                    y,
                );
                out.push(pose(p, n, false));
            }
            for k in 1..=steps {
                let x = x0 + self.length_mm * k as f64 / steps as f64;
                let (p, n) = self.surface(x, y);
                out.push(pose(p, n, true));
            }
            for k in 1..=lead_steps {
                let (p, n) = self.surface(x1 + self.lead_mm * k as f64 / lead_steps as f64, y);
                out.push(pose(p, n, false));
            }
            let (lead_out, n_end) = self.surface(x1 + self.lead_mm, y);
            let retract = lead_out + n_end * self.retract_mm;
            line(&mut out, retract, n_end);
            line(&mut out, Vector3::new(retract.x, retract.y, z_clear), n_end);
        }
        out
    }
}

/// The three sample files.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleFiles {
    /// BC-table G-code.
    pub gcode: String,
    /// NX-style CLSF.
    pub clsf: String,
    /// `x,y,z,i,j,k,print` CSV.
    pub csv: String,
    /// Number of swaths.
    pub swaths: usize,
    /// Number of CL points.
    pub points: usize,
}

/// Post-processor number format: fixed decimals, trailing zeros dropped, `B0.` style
/// (the sample part's and the corpus' posts).
pub(crate) fn post_number(v: f64, decimals: usize) -> String {
    let mut s = format!("{v:.decimals$}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
    }
    if s == "-0." {
        s = "0.".into();
    }
    s
}

/// Parses back what was written, so the CLSF follows exactly what the G-code importer reads.
fn reread(s: &str) -> Result<f64, PostError> {
    s.parse::<f64>().map_err(|e| PostError::Reread {
        text: s.to_owned(),
        reason: e.to_string(),
    })
}

/// Posts the sample part for `params.machine` (a BC machine) and writes the three files.
pub fn sample_files(
    spec: &WindshieldSpec,
    params: &ImportParams,
) -> Result<SampleFiles, PostError> {
    let machine = Machine::new(&params.machine)?;
    let posted = post_bc(&machine, &spec.cl_path(&params.swath))?;
    let swaths = spec.swath_y_mm(&params.swath).len();
    let mut out = SampleWriter::new(spec, params, swaths, posted.len());
    for (axes, print) in &posted {
        // the G-code block, then the CL data from exactly the posted values
        let words = out.gcode_block(axes, *print);
        let reread_axes = MachineAxes {
            linear_mm: [reread(&words[0])?, reread(&words[1])?, reread(&words[2])?],
            rotary_deg: [0.0, reread(&words[3])?, reread(&words[4])?],
        };
        out.cl_records(&machine.forward(&reread_axes), *print);
    }
    Ok(out.finish())
}

/// The machine axes of every tool pose on a BC machine, each from the previous one's
/// rotary values; C is unwound on link moves so a long job never winds the table up.
fn post_bc(machine: &Machine, path: &[ToolPose]) -> Result<Vec<(MachineAxes, bool)>, PostError> {
    let mut posted: Vec<(MachineAxes, bool)> = Vec::with_capacity(path.len());
    let mut previous = [0.0; 3];
    for (k, p) in path.iter().enumerate() {
        let target = TipAndAxis {
            tip_in_workpiece_mm: p.tip_in_workpiece_mm,
            axis_in_workpiece: p.axis_in_workpiece,
        };
        let mut axes = machine
            .inverse_bc(&target, previous)
            .ok_or(PostError::NotBcMachine { point: k })?;
        if !p.print && axes.rotary_deg[2].abs() > 360.0 {
            axes.rotary_deg[2] = crate::machine::wrap_deg(axes.rotary_deg[2]);
            axes = machine
                .inverse_bc(&target, axes.rotary_deg)
                .ok_or(PostError::Unwind { point: k })?;
        }
        previous = axes.rotary_deg;
        posted.push((axes, p.print));
    }
    Ok(posted)
}

/// The three sample files as they are written, with the modal state each carries from one
/// posted point to the next.
struct SampleWriter {
    gcode: String,
    clsf: String,
    csv: String,
    feed_mm_min: f64,
    /// The last block number.
    n: u32,
    /// The last X, Y, Z, B, C words written (modal: unchanged words are left out).
    last: [Option<String>; 5],
    last_print: Option<bool>,
    /// The last tool axis written to the CL data.
    last_ijk: String,
    /// Swaths of the part (in the headers and the result).
    swaths: usize,
    /// Points the posted program has (the result's count).
    points: usize,
}

impl SampleWriter {
    /// The files' headers, capacity for `points` points.
    fn new(spec: &WindshieldSpec, params: &ImportParams, swaths: usize, points: usize) -> Self {
        let mut gcode = String::with_capacity(points * 72);
        let mut clsf = String::with_capacity(points * 80);
        let mut csv = String::with_capacity(points * 76);
        let spacing = params.swath.spacing_mm();
        let _ = writeln!(gcode, "%");
        let _ = writeln!(gcode, "O0001 (UV PRINT - WINDSHIELD SAMPLE PART)");
        let _ = writeln!(gcode, "(GENERATED BY uv_toolpath::windshield - DO NOT EDIT - cargo run -p uv_toolpath --example gen_windshield)");
        let _ = writeln!(
            gcode,
            "(MACHINE: {})",
            params.machine.name.to_uppercase().replace(['(', ')'], "")
        );
        let _ = writeln!(
            gcode,
            "(PART {}X{} MM, {} SWATHS ONE-WAY +X, SPACING {:.3} MM = {:.2} WIDTH - {:.2} OVERLAP)",
            spec.length_mm,
            spec.width_mm,
            swaths,
            spacing,
            params.swath.print_width_mm,
            params.swath.overlap_mm
        );
        let _ = writeln!(gcode, "N10 G21 G90 G94 G17 G40 G49 G80");
        let _ = writeln!(gcode, "N20 G54");
        let _ = writeln!(gcode, "N30 T1 M6 (UV HEAD)");

        let _ = writeln!(clsf, "TOOL PATH/WINDSHIELD_PRINT,TOOL,UV_HEAD");
        let _ = writeln!(
            clsf,
            "TLDATA/MILL,{:.4},0.0000,0.0000,0.0000,0.0000",
            params.swath.print_width_mm
        );
        let _ = writeln!(
            clsf,
            "MSYS/0.0000,0.0000,0.0000,1.0000000,0.0000000,0.0000000,0.0000000,1.0000000,0.0000000"
        );
        let _ = writeln!(clsf, "$$ uv_toolpath windshield sample part, {swaths} swaths, one-way +x, spacing {spacing:.3} mm");
        let _ = writeln!(
            clsf,
            "$$ generated from the posted BC-table G-code (windshield.nc); do not edit"
        );
        let _ = writeln!(clsf, "PAINT/PATH");
        let _ = writeln!(clsf, "PAINT/SPEED,10");
        let _ = writeln!(clsf, "LOAD/TOOL,1");

        let _ = writeln!(
            csv,
            "# uv_toolpath windshield sample part (workpiece frame, mm); print=0 marks link moves"
        );
        let _ = writeln!(csv, "x,y,z,i,j,k,print");
        SampleWriter {
            gcode,
            clsf,
            csv,
            feed_mm_min: spec.feed_mm_min,
            n: 30,
            last: Default::default(),
            last_print: None,
            last_ijk: String::new(),
            swaths,
            points,
        }
    }

    /// One G-code block for `axes`, modal like a post-processor; returns the five words as
    /// posted (X, Y, Z, B, C).
    fn gcode_block(&mut self, axes: &MachineAxes, print: bool) -> [String; 5] {
        let words = [
            post_number(axes.linear_mm[0], 5),
            post_number(axes.linear_mm[1], 5),
            post_number(axes.linear_mm[2], 5),
            post_number(axes.rotary_deg[1], 6),
            post_number(axes.rotary_deg[2], 6),
        ];
        self.n += 10;
        let mut line = format!("N{}", self.n);
        if self.last_print != Some(print) {
            line.push_str(if print { " G1" } else { " G0" });
        }
        if self.n == 40 {
            line.push_str(" G43 H1");
        }
        for (k, letter) in ["X", "Y", "Z", "B", "C"].into_iter().enumerate() {
            if self.last[k].as_deref() != Some(words[k].as_str()) {
                line.push(' ');
                line.push_str(letter);
                line.push_str(&words[k]);
                self.last[k] = Some(words[k].clone());
            }
        }
        if !line.contains(['X', 'Y', 'Z', 'B', 'C']) {
            // An unchanged position still has to be a block with a move.
            line.push_str(" X");
            line.push_str(&words[0]);
        }
        if print && self.last_print != Some(true) {
            let _ = write!(line, " F{}", post_number(self.feed_mm_min, 1));
        }
        let _ = writeln!(self.gcode, "{line}");
        words
    }

    /// The CLSF records and the CSV row of the tool pose `t` (the posted point, read back),
    /// then the point's print flag becomes the modal one.
    fn cl_records(&mut self, t: &TipAndAxis, print: bool) {
        let (p, a) = (t.tip_in_workpiece_mm, t.axis_in_workpiece);
        let ijk = format!("{:.9},{:.9},{:.9}", a.x, a.y, a.z);
        let clsf = &mut self.clsf;
        if print && self.last_print != Some(true) {
            let _ = writeln!(clsf, "PAINT/COLOR,31");
            let _ = writeln!(clsf, "FEDRAT/MMPM,{:.4}", self.feed_mm_min);
        }
        if !print {
            if self.last_print != Some(false) {
                let _ = writeln!(clsf, "PAINT/COLOR,186");
            }
            let _ = writeln!(clsf, "RAPID");
        }
        if ijk == self.last_ijk {
            let _ = writeln!(clsf, "GOTO/{:.7},{:.7},{:.7}", p.x, p.y, p.z);
        } else {
            let _ = writeln!(clsf, "GOTO/{:.7},{:.7},{:.7},{ijk}", p.x, p.y, p.z);
            self.last_ijk = ijk.clone();
        }
        let _ = writeln!(
            self.csv,
            "{:.7},{:.7},{:.7},{ijk},{}",
            p.x,
            p.y,
            p.z,
            u8::from(print)
        );
        self.last_print = Some(print);
    }

    /// The files' ends.
    fn finish(mut self) -> SampleFiles {
        let _ = writeln!(self.gcode, "N{} M30", self.n + 10);
        let _ = writeln!(self.gcode, "%");
        let _ = writeln!(self.clsf, "PAINT/SPEED,1");
        let _ = writeln!(self.clsf, "END-OF-PATH");
        SampleFiles {
            gcode: self.gcode,
            clsf: self.clsf,
            csv: self.csv,
            swaths: self.swaths,
            points: self.points,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_matches_the_brief() {
        let s = WindshieldSpec::default();
        let mut max_tilt: f64 = 0.0;
        for (x, y) in [
            (-300.0, -200.0),
            (300.0, 200.0),
            (-300.0, 200.0),
            (300.0, -200.0),
        ] {
            let (p, n) = s.surface(x, y);
            assert!(p.z > 0.0, "corner below the bottom: {p:?}");
            max_tilt = max_tilt.max(n.z.acos().to_degrees());
        }
        assert!((30.0..=42.0).contains(&max_tilt), "{max_tilt}");
        assert!((s.top_mm() - 152.0).abs() < 1e-9);
    }

    #[test]
    fn swaths_cover_the_part_with_overlap_on_the_surface() {
        let s = WindshieldSpec::default();
        let sw = SwathParams::default();
        let ys = s.swath_y_mm(&sw);
        for w in ys.windows(2) {
            let along = s.arc_y(w[1]) - s.arc_y(w[0]);
            assert!((along - sw.spacing_mm()).abs() < 1e-6);
        }
        let half = sw.print_width_mm / 2.0;
        assert!(s.arc_y(ys[0]) - half <= s.arc_y(-200.0));
        assert!(s.arc_y(ys[ys.len() - 1]) + half >= s.arc_y(200.0));
    }

    #[test]
    fn post_numbers_look_like_a_post() {
        assert_eq!(post_number(0.0, 5), "0.");
        assert_eq!(post_number(-0.000001, 5), "0.");
        assert_eq!(post_number(-12.5, 5), "-12.5");
        assert_eq!(post_number(3000.0, 1), "3000.");
    }
}
