//! The CL paths of the corpus parts: each shape's points and outward normals
//! ([`Shape::point`], [`Shape::normal`]), the swath layout across the surface
//! ([`CorpusPart::swath_v_mm`]) and the path in each part's pattern ([`CorpusPart::cl_path`]).

use nalgebra::Vector3;

use super::{CorpusPart, Pattern, Shape};
use crate::ToolPose;

/// Point spacing along print swaths, mm.
const POINT_STEP_MM: f64 = 2.5;
/// Point spacing on link moves, mm.
const LINK_STEP_MM: f64 = 10.0;
/// Retract and approach distance along the normal, mm.
const RETRACT_MM: f64 = 30.0;
/// Clearance above the part's top, mm.
const CLEARANCE_MM: f64 = 40.0;
/// Lift of a serpentine U-turn off the surface at its middle, mm.
const U_TURN_LIFT_MM: f64 = 5.0;

impl Shape {
    /// Surface point at `(u, v)`, mm.
    pub fn point(&self, u: f64, v: f64) -> Vector3<f64> {
        match *self {
            Self::Plate => Vector3::new(u, v, 0.0),
            Self::Cylinder { radius_mm: r } => {
                Vector3::new(u, r * (v / r).sin(), r * (v / r).cos())
            }
            Self::Trough { radius_mm: r } => {
                Vector3::new(u, r * (v / r).sin(), r * (1.0 - (v / r).cos()))
            }
            Self::Dome { radius_mm: r } => {
                let h = (r * r - u * u - v * v).max(0.0).sqrt();
                Vector3::new(u, v, h)
            }
            Self::Cap {
                radius_mm: r,
                wall_deg,
            } => {
                // the sphere up to its rim, then the tangent cone (for leads and U-turns
                // beyond the rim)
                let (sin_w, cos_w) = wall_deg.to_radians().sin_cos();
                let rim = r * sin_w;
                let rho = u.hypot(v);
                let h = if rho <= rim {
                    (r * r - rho * rho).max(0.0).sqrt()
                } else {
                    r * cos_w - (rho - rim) * sin_w / cos_w
                };
                Vector3::new(u, v, h)
            }
            Self::Saddle {
                radius_u_mm,
                radius_v_mm,
            } => Vector3::new(
                u,
                v,
                u * u / (2.0 * radius_u_mm) - v * v / (2.0 * radius_v_mm),
            ),
            Self::Panel {
                radius_u_mm,
                radius_v_mm,
                twist,
            } => Vector3::new(
                u,
                v,
                -u * u / (2.0 * radius_u_mm) - v * v / (2.0 * radius_v_mm) + twist * u * v / 1000.0,
            ),
        }
    }

    /// Outward (upward) unit normal at `(u, v)`.
    pub fn normal(&self, u: f64, v: f64) -> Vector3<f64> {
        let h = 1e-3;
        let du = self.point(u + h, v) - self.point(u - h, v);
        let dv = self.point(u, v + h) - self.point(u, v - h);
        let n = du
            .cross(&dv)
            .try_normalize(1e-15)
            .unwrap_or_else(Vector3::z);
        if n.z < 0.0 {
            -n
        } else {
            n
        }
    }
}

impl CorpusPart {
    /// u range of the swath at `v` (a cap's swaths end at its rim).
    fn u_range(&self, v: f64) -> (f64, f64) {
        match self.shape {
            Shape::Cap {
                radius_mm,
                wall_deg,
            } => {
                let rim = radius_mm * wall_deg.to_radians().sin();
                let half = (rim * rim - v * v)
                    .max(0.0)
                    .sqrt()
                    .min(self.length_mm / 2.0);
                (-half, half)
            }
            _ => (-self.length_mm / 2.0, self.length_mm / 2.0),
        }
    }

    /// Arc length along v at u = 0 from `v0` to `v1`.
    fn arc_v(&self, v0: f64, v1: f64) -> f64 {
        let steps = 2000;
        let mut s = 0.0;
        let mut prev = self.shape.point(0.0, v0);
        for k in 1..=steps {
            let p = self
                .shape
                .point(0.0, v0 + (v1 - v0) * k as f64 / steps as f64);
            s += (p - prev).norm();
            prev = p;
        }
        s
    }

    /// v of each swath centre line, ascending.
    pub fn swath_v_mm(&self, spacing_mm: f64, print_width_mm: f64) -> Vec<f64> {
        let half = self.width_mm / 2.0;
        let span = self.arc_v(-half, half);
        let n = if span <= print_width_mm {
            1
        } else {
            // Cannot truncate: a small positive count for the corpus' sizes.
            ((span - print_width_mm) / spacing_mm).ceil() as usize + 1
        };
        (0..n)
            .map(|k| {
                let target = (k as f64 - (n as f64 - 1.0) / 2.0) * spacing_mm;
                // v whose arc length from 0 is `target`, by bisection
                let (mut lo, mut hi) = (-2.0 * half - 1.0, 2.0 * half + 1.0);
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    let s = if mid >= 0.0 {
                        self.arc_v(0.0, mid)
                    } else {
                        -self.arc_v(mid, 0.0)
                    };
                    if s < target {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                0.5 * (lo + hi)
            })
            .collect()
    }

    /// Highest surface point over the part, mm.
    fn top_mm(&self) -> f64 {
        let mut top = f64::NEG_INFINITY;
        for i in 0..=20 {
            for j in 0..=20 {
                let u = -self.length_mm / 2.0 + self.length_mm * f64::from(i) / 20.0;
                let v = -self.width_mm / 2.0 + self.width_mm * f64::from(j) / 20.0;
                top = top.max(self.shape.point(u, v).z);
            }
        }
        top
    }

    /// Lowest surface point over the part, mm: the workpiece origin is put there.
    fn bottom_mm(&self) -> f64 {
        let mut bottom = f64::INFINITY;
        for j in 0..=40 {
            let v = -self.width_mm / 2.0 + self.width_mm * f64::from(j) / 40.0;
            let (u0, u1) = self.u_range(v);
            for i in 0..=40 {
                let u = u0 + (u1 - u0) * f64::from(i) / 40.0;
                bottom = bottom.min(self.shape.point(u, v).z);
            }
        }
        bottom
    }

    /// The CL path: tool tips on the surface and tool axes along the normal, with print
    /// flags (source lines 0).
    pub fn cl_path(&self, spacing_mm: f64, print_width_mm: f64) -> Vec<ToolPose> {
        let z0_mm = self.bottom_mm();
        let mut path = PathBuilder {
            part: self,
            z0_mm,
            z_clear_mm: self.top_mm() - z0_mm + CLEARANCE_MM,
            out: Vec::new(),
        };
        if self.pattern == Pattern::Spiral {
            path.spiral(spacing_mm);
            path.retract();
            return path.out;
        }
        let vs = self.swath_v_mm(spacing_mm, print_width_mm);
        for (k, &v) in vs.iter().enumerate() {
            path.swath(k, v, vs.get(k + 1).copied());
        }
        path.out
    }
}

/// A part's CL path being built, point by point, in the workpiece frame: the surface
/// shifted down so that its lowest point is at z = 0.
struct PathBuilder<'a> {
    part: &'a CorpusPart,
    /// Lowest surface point of the part in its shape's own coordinates, mm.
    z0_mm: f64,
    /// Height links travel at, workpiece frame, mm.
    z_clear_mm: f64,
    /// The path so far.
    out: Vec<ToolPose>,
}

impl PathBuilder<'_> {
    /// Surface point (workpiece frame, mm) and normal at `(u, v)`.
    fn surf(&self, u: f64, v: f64) -> (Vector3<f64>, Vector3<f64>) {
        let p = self.part.shape.point(u, v);
        (
            Vector3::new(p.x, p.y, p.z - self.z0_mm),
            self.part.shape.normal(u, v),
        )
    }

    /// Appends one pose.
    fn push(&mut self, (p, n): (Vector3<f64>, Vector3<f64>), print: bool) {
        self.out.push(ToolPose {
            tip_in_workpiece_mm: p,
            axis_in_workpiece: n,
            print,
            source_line: 0,
        });
    }

    /// Straight move from the last point to `b`, cut every `LINK_STEP_MM`, the tool axis
    /// blended from the last one to `n`.
    fn line(&mut self, b: Vector3<f64>, n: Vector3<f64>, print: bool) {
        let a = self.out.last().map_or(b, |p| p.tip_in_workpiece_mm);
        // Cannot truncate: a small positive count.
        let k = ((b - a).norm() / LINK_STEP_MM).ceil().max(1.0) as usize;
        let na = self.out.last().map_or(n, |p| p.axis_in_workpiece);
        for i in 1..=k {
            let t = i as f64 / k as f64;
            let axis = (na * (1.0 - t) + n * t).try_normalize(1e-12).unwrap_or(n);
            self.out.push(ToolPose {
                tip_in_workpiece_mm: a + (b - a) * t,
                axis_in_workpiece: axis,
                print,
                source_line: 0,
            });
        }
    }

    /// To the surface point `(p, n)` from above: descend at the clearance height, then
    /// approach along `n` (at feed rate, flagged as print, where the part says so).
    fn approach(&mut self, (p, n): (Vector3<f64>, Vector3<f64>)) {
        let above = p + n * RETRACT_MM;
        let clear = Vector3::new(above.x, above.y, self.z_clear_mm);
        if self.out.is_empty() {
            self.push((clear, n), false);
        } else {
            self.line(clear, n, false);
        }
        self.line(above, n, false);
        self.line(p, n, self.part.feed_approach);
    }

    /// From the last point: retract along its tool axis, then up to the clearance height.
    fn retract(&mut self) {
        if let Some(last) = self.out.last().copied() {
            let (p, n) = (last.tip_in_workpiece_mm, last.axis_in_workpiece);
            let up = p + n * RETRACT_MM;
            self.line(up, n, false);
            self.line(Vector3::new(up.x, up.y, self.z_clear_mm), n, false);
        }
    }

    /// Swath `k` at `v`: the approach where it needs one, lead-in, print run and
    /// lead-out, then the link to the swath at `v_next` (a serpentine's U-turn) or a
    /// retract.
    fn swath(&mut self, k: usize, v: f64, v_next: Option<f64>) {
        let part = self.part;
        let reverse = part.pattern == Pattern::Serpentine && k % 2 == 1;
        let (u0, u1) = part.u_range(v);
        let (ua, ub, dir) = if reverse {
            (u1, u0, -1.0)
        } else {
            (u0, u1, 1.0)
        };
        let lead_in = ua - dir * part.lead_mm;
        let first_link = k == 0 || part.pattern == Pattern::OneWay;
        if first_link {
            self.approach(self.surf(lead_in, v));
        }
        // lead-in on the surface, ink off
        let lead_steps = (part.lead_mm / POINT_STEP_MM).ceil() as usize;
        for i in 1..=lead_steps {
            let u = lead_in + dir * part.lead_mm * i as f64 / lead_steps as f64;
            self.push(self.surf(u, v), false);
        }
        // the swath
        // Cannot truncate: a small positive count.
        let steps = ((ub - ua).abs() / POINT_STEP_MM).ceil().max(1.0) as usize;
        for i in 1..=steps {
            self.push(self.surf(ua + (ub - ua) * i as f64 / steps as f64, v), true);
        }
        // lead-out
        for i in 1..=lead_steps {
            let u = ub + dir * part.lead_mm * i as f64 / lead_steps as f64;
            self.push(self.surf(u, v), false);
        }
        let u_end = ub + dir * part.lead_mm;
        match (part.pattern, v_next) {
            (Pattern::Serpentine, Some(v_next)) => self.u_turn(v, v_next, reverse, u_end),
            _ => self.retract(),
        }
    }

    /// A serpentine's U-turn on the surface (lifted a little at its middle), ink off, from
    /// `u_end` on the swath at `v` to the lead-in start of the swath at `v_next`, which
    /// runs back (`reverse`: the swath at `v` ran towards −u).
    fn u_turn(&mut self, v: f64, v_next: f64, reverse: bool, u_end: f64) {
        let part = self.part;
        let dir = if reverse { -1.0 } else { 1.0 };
        let (n0, n1) = part.u_range(v_next);
        let next_start = if reverse {
            n0 - part.lead_mm
        } else {
            n1 + part.lead_mm
        };
        let r = 0.5 * (v_next - v);
        let out_u = r.max(20.0);
        let arc_len = std::f64::consts::PI * r.abs().max(out_u);
        // Cannot truncate: a small positive count.
        let m = (arc_len / LINK_STEP_MM * 2.0).ceil().max(4.0) as usize;
        for i in 1..=m {
            let th = std::f64::consts::PI * i as f64 / m as f64;
            let u_line = u_end + (next_start - u_end) * i as f64 / m as f64;
            let u = u_line + dir * out_u * th.sin();
            let vv = v + r * (1.0 - th.cos());
            let (p, n) = self.surf(u, vv);
            self.push((p + n * U_TURN_LIFT_MM * th.sin(), n), false);
        }
    }

    /// A spiral print run around the part's centre (the radius grows by one spacing per
    /// turn), starting at r = `SPIRAL_START_MM`, with a lead-in and a lead-out of
    /// `SPIRAL_LEAD_MM` along the spiral itself (ink off).
    fn spiral(&mut self, spacing_mm: f64) {
        let r0 = SPIRAL_START_MM;
        let total = self.part.turns * std::f64::consts::TAU;
        let radius = |th: f64| r0 + spacing_mm * th / std::f64::consts::TAU;
        let lead = SPIRAL_LEAD_MM / r0;
        let at = |path: &Self, th: f64| {
            let r = radius(th);
            path.surf(r * th.cos(), r * th.sin())
        };
        self.approach(at(self, -lead));
        let mut th = -lead;
        while th < total + lead {
            th = (th + POINT_STEP_MM / radius(th)).min(total + lead);
            let (p, n) = at(self, th);
            self.out.push(ToolPose {
                tip_in_workpiece_mm: p,
                axis_in_workpiece: n,
                print: th > 0.0 && th <= total + 1e-12,
                source_line: 0,
            });
        }
    }
}

/// Start radius of a spiral, mm.
const SPIRAL_START_MM: f64 = 100.0;
/// Lead-in and lead-out of a spiral along itself, mm.
const SPIRAL_LEAD_MM: f64 = 30.0;

#[cfg(test)]
mod tests {
    use super::super::corpus;
    use super::*;

    #[test]
    fn normals_point_up_and_are_unit() {
        for part in corpus() {
            for (u, v) in [(0.0, 0.0), (50.0, -40.0), (-80.0, 60.0)] {
                let n = part.shape.normal(u, v);
                assert!((n.norm() - 1.0).abs() < 1e-12, "{}", part.name);
                assert!(n.z > 0.0, "{}", part.name);
            }
        }
        // the cylinder's normal is radial
        let n = Shape::Cylinder { radius_mm: 250.0 }.normal(0.0, 100.0);
        let p = Shape::Cylinder { radius_mm: 250.0 }.point(0.0, 100.0);
        assert!((n - Vector3::new(0.0, p.y, p.z).normalize()).norm() < 1e-8);
    }

    #[test]
    fn swaths_are_spaced_along_the_surface() {
        let part = corpus()
            .into_iter()
            .find(|p| p.name == "half_pipe")
            .unwrap();
        let vs = part.swath_v_mm(50.0, 53.95);
        assert!(vs.len() >= 12, "{}", vs.len());
        for w in vs.windows(2) {
            assert!((part.arc_v(w[0], w[1]) - 50.0).abs() < 1e-3);
        }
    }
}
