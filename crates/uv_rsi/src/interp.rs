//! How the bridge moves between trajectory samples: cubic Hermite interpolation with
//! parabola tangents (C¹, exact at the samples, at rest at both ends).
//!
//! The session resamples every loaded trajectory with [`hermite`]; a planner that wants its
//! trajectory streamed as it is checks the accelerations of the same cubic with
//! [`segment_end_accels`]. One definition for both, so the planner's check cannot drift away
//! from what the bridge executes.

/// A sequence of joint samples `q_rad(i)` at strictly increasing times `t_s(i)`.
pub trait Samples {
    fn len(&self) -> usize;
    fn t_s(&self, i: usize) -> f64;
    fn q_rad(&self, i: usize) -> [f64; 6];
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Samples held as two parallel slices (joint vectors and their times).
#[derive(Debug, Clone, Copy)]
pub struct Split<'a> {
    pub q_rad: &'a [[f64; 6]],
    pub t_s: &'a [f64],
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
}

impl Samples for [crate::TrajectoryPoint] {
    fn len(&self) -> usize {
        <[crate::TrajectoryPoint]>::len(self)
    }
    fn t_s(&self, i: usize) -> f64 {
        self[i].t_s
    }
    fn q_rad(&self, i: usize) -> [f64; 6] {
        self[i].q_rad
    }
}

/// `[f(0), …, f(5)]`: one value per axis.
pub(crate) fn per_axis(f: impl Fn(usize) -> f64) -> [f64; 6] {
    [f(0), f(1), f(2), f(3), f(4), f(5)]
}

/// The tangent (rad/s) at sample `i`: zero at both ends (a trajectory starts and ends at
/// rest) and past them, else the slope at `i` of the parabola through samples `i − 1`, `i`,
/// `i + 1` (second-order accurate for uneven spacing).
pub fn tangent<S: Samples + ?Sized>(s: &S, i: usize) -> [f64; 6] {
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

/// The cubic's accelerations (rad/s²) at the start and the end of segment `seg`: its largest
/// magnitudes on the segment (the second derivative of a cubic is linear). `None` past the
/// last sample.
pub fn segment_end_accels<S: Samples + ?Sized>(s: &S, seg: usize) -> Option<([f64; 6], [f64; 6])> {
    if seg + 1 >= s.len() {
        return None;
    }
    let h = s.t_s(seg + 1) - s.t_s(seg);
    let (a, b) = (s.q_rad(seg), s.q_rad(seg + 1));
    let (m0, m1) = (tangent(s, seg), tangent(s, seg + 1));
    let at_start =
        per_axis(|j| (6.0 * (b[j] - a[j]) - 4.0 * m0[j] * h - 2.0 * m1[j] * h) / (h * h));
    let at_end = per_axis(|j| (-6.0 * (b[j] - a[j]) + 2.0 * m0[j] * h + 4.0 * m1[j] * h) / (h * h));
    Some((at_start, at_end))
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
        let s = Split { q_rad: &q, t_s: &t };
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
        let s = Split { q_rad: &q, t_s: &t };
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
        let pts: Vec<crate::TrajectoryPoint> = q
            .iter()
            .zip(&t)
            .map(|(q, t)| crate::TrajectoryPoint { t_s: *t, q_rad: *q })
            .collect();
        let s = Split { q_rad: &q, t_s: &t };
        for seg in 0..4 {
            let x = 0.5 * (t[seg] + t[seg + 1]);
            assert_eq!(hermite(pts.as_slice(), seg, x), hermite(&s, seg, x));
            assert_eq!(
                segment_end_accels(pts.as_slice(), seg),
                segment_end_accels(&s, seg)
            );
        }
    }
}
