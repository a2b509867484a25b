//! How the bridge moves between trajectory samples: cubic Hermite interpolation (C¹, exact
//! at the samples, at rest at both ends). The tangent at an inner sample is the velocity the
//! trajectory gives there (as ROS 2's joint_trajectory_controller does with positions and
//! velocities), else the slope of the parabola through it and its two neighbours.
//!
//! The session evaluates [`hermite`] at every cycle (its points are [`Samples`]); a planner that wants its
//! trajectory streamed as it is checks the accelerations and speeds of the same cubic with
//! [`segment_end_accels`] and [`segment_max_speed`]. One definition for both, so the
//! planner's check cannot drift away from what the bridge executes.
//!
//! Why given velocities (issue 19): with parabola tangents, a profile whose path
//! acceleration switches sign at a sample (a time-optimal one does, at every speed-up /
//! slow-down switch) is interpolated with accelerations of up to ~3× the profile's, since
//! the parabola mixes the two sides' accelerations into the tangent. A planner that writes
//! its profile's own velocities (q′(s)·ṡ) gets a cubic whose accelerations are the
//! profile's wherever the path acceleration is constant over a segment.
//!
//! The first and last samples are always taken at rest, whatever velocities they carry: a
//! trajectory the bridge streams starts and ends standing still.

/// A sequence of joint samples `q_rad(i)` at strictly increasing times `t_s(i)`.
pub trait Samples {
    fn len(&self) -> usize;
    fn t_s(&self, i: usize) -> f64;
    fn q_rad(&self, i: usize) -> [f64; 6];
    /// The velocity the trajectory gives at sample `i`, rad/s, if it gives one.
    fn v_rad_s(&self, _i: usize) -> Option<[f64; 6]> {
        None
    }
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Samples held as parallel slices (joint vectors, their times and, optionally, their
/// velocities).
#[derive(Debug, Clone, Copy)]
pub struct Split<'a> {
    pub q_rad: &'a [[f64; 6]],
    pub t_s: &'a [f64],
    /// One velocity per sample, or `None`: parabola tangents.
    pub v_rad_s: Option<&'a [[f64; 6]]>,
}

impl Samples for Split<'_> {
    fn len(&self) -> usize {
        self.q_rad.len().min(self.t_s.len())
    }
    fn t_s(&self, i: usize) -> f64 {
        self.t_s[i]
    }
    fn q_rad(&self, i: usize) -> [f64; 6] {
        self.q_rad[i]
    }
    fn v_rad_s(&self, i: usize) -> Option<[f64; 6]> {
        self.v_rad_s.and_then(|v| v.get(i).copied())
    }
}

/// `[f(0), …, f(5)]`: one value per axis.
pub(crate) fn per_axis(f: impl Fn(usize) -> f64) -> [f64; 6] {
    [f(0), f(1), f(2), f(3), f(4), f(5)]
}

/// The tangent (rad/s) at sample `i`: zero at both ends (a trajectory starts and ends at
/// rest) and past them; else the velocity the samples give at `i`; else the slope at `i` of
/// the parabola through samples `i − 1`, `i`, `i + 1` ([`parabola_tangent`]).
pub fn tangent<S: Samples + ?Sized>(s: &S, i: usize) -> [f64; 6] {
    if i == 0 || i + 1 >= s.len() {
        return [0.0; 6];
    }
    match s.v_rad_s(i) {
        Some(v) => v,
        None => parabola_tangent(s, i),
    }
}

/// The slope at sample `i` of the parabola through samples `i − 1`, `i`, `i + 1` (second-
/// order accurate for uneven spacing); zero at both ends and past them. What a planner
/// writes as velocities when it wants the bridge's former interpolation.
pub fn parabola_tangent<S: Samples + ?Sized>(s: &S, i: usize) -> [f64; 6] {
    if i == 0 || i + 1 >= s.len() {
        return [0.0; 6];
    }
    let (ta, tb, tc) = (s.t_s(i - 1), s.t_s(i), s.t_s(i + 1));
    let (a, b, c) = (s.q_rad(i - 1), s.q_rad(i), s.q_rad(i + 1));
    let (h0, h1) = (tb - ta, tc - tb);
    per_axis(|j| {
        let d0 = (b[j] - a[j]) / h0;
        let d1 = (c[j] - b[j]) / h1;
        (d0 * h1 + d1 * h0) / (h0 + h1)
    })
}

/// The cubic on segment `seg` (samples `seg`, `seg + 1`) at time `t_s` (clamped into the
/// segment); `None` past the last sample.
pub fn hermite<S: Samples + ?Sized>(s: &S, seg: usize, t_s: f64) -> Option<[f64; 6]> {
    if seg + 1 >= s.len() {
        return None;
    }
    let (ta, tb) = (s.t_s(seg), s.t_s(seg + 1));
    let (a, b) = (s.q_rad(seg), s.q_rad(seg + 1));
    let h = tb - ta;
    let u = ((t_s - ta) / h).clamp(0.0, 1.0);
    let (u2, u3) = (u * u, u * u * u);
    let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
    let h10 = u3 - 2.0 * u2 + u;
    let h01 = -2.0 * u3 + 3.0 * u2;
    let h11 = u3 - u2;
    let m0 = tangent(s, seg);
    let m1 = tangent(s, seg + 1);
    Some(per_axis(|j| {
        h00 * a[j] + h10 * h * m0[j] + h01 * b[j] + h11 * h * m1[j]
    }))
}

/// The cubic on one segment, reduced to what its limits need: its duration, its tangents
/// at both ends and its accelerations there (the second derivative of a cubic is linear, so
/// these are its largest magnitudes on the segment).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentCubic {
    pub h_s: f64,
    pub v_start: [f64; 6],
    pub v_end: [f64; 6],
    pub a_start: [f64; 6],
    pub a_end: [f64; 6],
}

impl SegmentCubic {
    /// The largest speed (rad/s, per joint) on the segment: the velocity is a parabola in
    /// time, so its largest magnitude is at an end or where the acceleration crosses zero
    /// inside.
    pub fn max_speed(&self) -> [f64; 6] {
        let (h, m0, a0, a1) = (self.h_s, self.v_start, self.a_start, self.a_end);
        per_axis(|j| {
            let mut v = m0[j].abs().max(self.v_end[j].abs());
            // a(τ) = a0 + (a1 − a0)·τ/h vanishes at τ* = h·a0 / (a0 − a1)
            if a0[j] * a1[j] < 0.0 {
                let tau = h * a0[j] / (a0[j] - a1[j]);
                v = v.max((m0[j] + a0[j] * tau + 0.5 * (a1[j] - a0[j]) / h * tau * tau).abs());
            }
            v
        })
    }
}

/// The cubic on segment `seg` (samples `seg`, `seg + 1`); `None` past the last sample.
pub fn segment_cubic<S: Samples + ?Sized>(s: &S, seg: usize) -> Option<SegmentCubic> {
    if seg + 1 >= s.len() {
        return None;
    }
    let h = s.t_s(seg + 1) - s.t_s(seg);
    let (a, b) = (s.q_rad(seg), s.q_rad(seg + 1));
    let (m0, m1) = (tangent(s, seg), tangent(s, seg + 1));
    Some(SegmentCubic {
        h_s: h,
        v_start: m0,
        v_end: m1,
        a_start: per_axis(|j| (6.0 * (b[j] - a[j]) - 4.0 * m0[j] * h - 2.0 * m1[j] * h) / (h * h)),
        a_end: per_axis(|j| (-6.0 * (b[j] - a[j]) + 2.0 * m0[j] * h + 4.0 * m1[j] * h) / (h * h)),
    })
}

/// The cubic's accelerations (rad/s²) at the start and the end of segment `seg`
/// ([`segment_cubic`]). `None` past the last sample.
pub fn segment_end_accels<S: Samples + ?Sized>(s: &S, seg: usize) -> Option<([f64; 6], [f64; 6])> {
    segment_cubic(s, seg).map(|c| (c.a_start, c.a_end))
}

/// The largest speed (rad/s, per joint) of the cubic on segment `seg`
/// ([`SegmentCubic::max_speed`]). `None` past the last sample.
pub fn segment_max_speed<S: Samples + ?Sized>(s: &S, seg: usize) -> Option<[f64; 6]> {
    segment_cubic(s, seg).map(|c| c.max_speed())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn samples() -> (Vec<[f64; 6]>, Vec<f64>) {
        let t: Vec<f64> = vec![0.0, 0.1, 0.25, 0.3, 0.5];
        let q = t
            .iter()
            .map(|&x| per_axis(|j| (j as f64 + 1.0) * (x * 3.0).sin()))
            .collect();
        (q, t)
    }

    #[test]
    fn the_cubic_passes_through_the_samples_with_the_tangents() {
        let (q, t) = samples();
        let s = Split {
            q_rad: &q,
            t_s: &t,
            v_rad_s: None,
        };
        for seg in 0..4 {
            assert_eq!(hermite(&s, seg, t[seg]).unwrap(), q[seg]);
            let end = hermite(&s, seg, t[seg + 1]).unwrap();
            for j in 0..6 {
                assert!((end[j] - q[seg + 1][j]).abs() < 1e-12);
            }
            // numerical slope at the segment's start = the tangent
            let eps = 1e-7;
            let (p0, p1) = (
                hermite(&s, seg, t[seg]).unwrap(),
                hermite(&s, seg, t[seg] + eps).unwrap(),
            );
            let m = tangent(&s, seg);
            for j in 0..6 {
                assert!(
                    ((p1[j] - p0[j]) / eps - m[j]).abs() < 1e-4,
                    "seg {seg} axis {j}"
                );
            }
        }
        assert!(hermite(&s, 4, 0.5).is_none());
        assert_eq!(tangent(&s, 0), [0.0; 6]);
        assert_eq!(tangent(&s, 4), [0.0; 6]);
    }

    #[test]
    fn the_end_accelerations_are_the_cubics_second_derivative() {
        let (q, t) = samples();
        let s = Split {
            q_rad: &q,
            t_s: &t,
            v_rad_s: None,
        };
        for seg in 0..4 {
            let (a0, a1) = segment_end_accels(&s, seg).unwrap();
            let h = 1e-4;
            let second = |x: f64| {
                let (m, p, c) = (
                    hermite(&s, seg, x - h).unwrap(),
                    hermite(&s, seg, x + h).unwrap(),
                    hermite(&s, seg, x).unwrap(),
                );
                per_axis(|j| (m[j] - 2.0 * c[j] + p[j]) / (h * h))
            };
            let (n0, n1) = (second(t[seg] + 2.0 * h), second(t[seg + 1] - 2.0 * h));
            let dt = t[seg + 1] - t[seg];
            for j in 0..6 {
                // linear in time: the numerical value 2h inside the segment
                let e0 = a0[j] + (a1[j] - a0[j]) * 2.0 * h / dt;
                let e1 = a1[j] - (a1[j] - a0[j]) * 2.0 * h / dt;
                assert!(
                    (n0[j] - e0).abs() < 1e-3 * (1.0 + e0.abs()),
                    "{} vs {}",
                    n0[j],
                    e0
                );
                assert!(
                    (n1[j] - e1).abs() < 1e-3 * (1.0 + e1.abs()),
                    "{} vs {}",
                    n1[j],
                    e1
                );
            }
        }
    }

    #[test]
    fn trajectory_points_and_split_slices_interpolate_alike() {
        let (q, t) = samples();
        let v: Vec<[f64; 6]> = (0..q.len()).map(|k| [0.3 * k as f64; 6]).collect();
        for given in [false, true] {
            let pts: Vec<crate::StreamPoint> = q
                .iter()
                .zip(&t)
                .zip(&v)
                .map(|((q, t), v)| crate::StreamPoint {
                    t_s: *t,
                    q_rad: *q,
                    qd_rad_s: given.then_some(*v),
                })
                .collect();
            let s = Split {
                q_rad: &q,
                t_s: &t,
                v_rad_s: given.then_some(&v[..]),
            };
            for seg in 0..4 {
                let x = 0.5 * (t[seg] + t[seg + 1]);
                assert_eq!(hermite(pts.as_slice(), seg, x), hermite(&s, seg, x));
                assert_eq!(
                    segment_end_accels(pts.as_slice(), seg),
                    segment_end_accels(&s, seg)
                );
            }
            // the points' velocities reach the cubic
            assert_eq!(tangent(pts.as_slice(), 2) == v[2], given);
        }
    }

    #[test]
    fn given_velocities_are_the_inner_tangents_and_the_ends_stay_at_rest() {
        let (q, t) = samples();
        let v: Vec<[f64; 6]> = (0..q.len()).map(|k| [k as f64 + 0.5; 6]).collect();
        let s = Split {
            q_rad: &q,
            t_s: &t,
            v_rad_s: Some(&v),
        };
        assert_eq!(tangent(&s, 0), [0.0; 6]);
        assert_eq!(tangent(&s, 4), [0.0; 6]);
        for k in 1..4 {
            assert_eq!(tangent(&s, k), v[k]);
            let eps = 1e-7;
            let (p0, p1) = (
                hermite(&s, k, t[k]).unwrap(),
                hermite(&s, k, t[k] + eps).unwrap(),
            );
            assert!(((p1[0] - p0[0]) / eps - v[k][0]).abs() < 1e-4);
        }
        // without velocities: the parabola's slope, as before
        let plain = Split {
            q_rad: &q,
            t_s: &t,
            v_rad_s: None,
        };
        assert_eq!(tangent(&plain, 2), parabola_tangent(&plain, 2));
    }

    /// A straight joint path run at constant path acceleration per segment, switching sign
    /// at a sample (bang-bang): with the profile's velocities the cubic's accelerations are
    /// the profile's; with parabola tangents they overshoot.
    #[test]
    fn a_profiles_own_velocities_give_its_accelerations_back() {
        // ṡ: 0 → 1 → 2 → 1 → 0 over unit steps of s, u = ±1.5 per segment
        let sd = [0.0f64, 1.0, 2.0, 1.0, 0.0];
        let mut t = vec![0.0];
        for k in 0..4 {
            let last = t[k];
            t.push(last + 2.0 / (sd[k] + sd[k + 1]));
        }
        let c = [0.3, -0.2, 0.1, 0.5, -0.4, 0.05];
        let q: Vec<[f64; 6]> = (0..5).map(|k| per_axis(|j| c[j] * k as f64)).collect();
        let v: Vec<[f64; 6]> = (0..5).map(|k| per_axis(|j| c[j] * sd[k])).collect();
        let given = Split {
            q_rad: &q,
            t_s: &t,
            v_rad_s: Some(&v),
        };
        let plain = Split {
            q_rad: &q,
            t_s: &t,
            v_rad_s: None,
        };
        let mut plain_worst = 0.0f64;
        for seg in 0..4 {
            let u = (sd[seg + 1] * sd[seg + 1] - sd[seg] * sd[seg]) / 2.0;
            let (a0, a1) = segment_end_accels(&given, seg).unwrap();
            for j in 0..6 {
                assert!(
                    (a0[j] - c[j] * u).abs() < 1e-9,
                    "seg {seg}: {} vs {}",
                    a0[j],
                    c[j] * u
                );
                assert!((a1[j] - c[j] * u).abs() < 1e-9);
            }
            let (p0, p1) = segment_end_accels(&plain, seg).unwrap();
            plain_worst = plain_worst.max(p0[3].abs().max(p1[3].abs()) / (c[3] * u).abs());
        }
        // against each segment's own acceleration
        assert!(
            plain_worst > 1.5,
            "parabola tangents overshoot by {plain_worst}"
        );
    }

    #[test]
    fn the_segments_largest_speed_is_found_inside_too() {
        let (q, t) = samples();
        let v: Vec<[f64; 6]> = vec![[0.0; 6], [4.0; 6], [-3.0; 6], [2.0; 6], [0.0; 6]];
        let s = Split {
            q_rad: &q,
            t_s: &t,
            v_rad_s: Some(&v),
        };
        for seg in 0..4 {
            let got = segment_max_speed(&s, seg).unwrap();
            let (ta, tb) = (t[seg], t[seg + 1]);
            let mut numeric = [0.0f64; 6];
            let n = 2000;
            for i in 0..n {
                let x = ta + (tb - ta) * i as f64 / n as f64;
                let eps = 1e-7;
                let (a, b) = (
                    hermite(&s, seg, x).unwrap(),
                    hermite(&s, seg, x + eps).unwrap(),
                );
                for j in 0..6 {
                    numeric[j] = numeric[j].max(((b[j] - a[j]) / eps).abs());
                }
            }
            for j in 0..6 {
                assert!(got[j] >= numeric[j] - 1e-3, "seg {seg} axis {j}");
                assert!(got[j] <= numeric[j] * 1.01 + 1e-3, "seg {seg} axis {j}");
            }
        }
    }
}
