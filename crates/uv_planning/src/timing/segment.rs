//! One segment of the path as the RSI bridge interpolates it: the cubic's accelerations at
//! its two ends as exact functions of the speeds there ([`Segment`]), and the curvature at a
//! held speed per point.

use uv_kinematics::{Joints, N_JOINTS};

/// Segment k → k + 1 as the bridge interpolates it (`uv_rsi::interp`: a cubic in time
/// through q_k, q_{k+1} with the tangents q′_k·ṡ_k, q′_{k+1}·ṡ_{k+1}, and Δt = 2Δs/(ṡ_k +
/// ṡ_{k+1}), a constant path acceleration). Its accelerations at the two ends, per joint,
/// with a = ṡ_k, b = ṡ_{k+1}, c the chord Δq/Δs:
///   start = (a + b)(α_s a + β_s b) / (2Δs), α_s = 3c − 4q′_k, β_s = 3c − 2q′_{k+1};
///   end   = (a + b)(α_e a + β_e b) / (2Δs), α_e = 2q′_k − 3c, β_e = 4q′_{k+1} − 3c.
/// (From the cubic's second derivative, 6Δq/h² − (4v_k + 2v_{k+1})/h at the start, with
/// 1/h = (a + b)/(2Δs).) The profile is made of exactly these: what it allows is what the
/// bridge streams, at the samples; the cubic's acceleration is linear in time between them,
/// so these two ends bound it. (Before session 13 the profile bounded q′u + q″x at the
/// samples with central differences and kept 60 % of the acceleration as headroom for the
/// cubic; where the joint path bends sharply the cubic still reached twice the limit, and
/// the re-profiling that fixed that cost 20–30 % of the job time.)
#[derive(Debug, Clone)]
pub(super) struct Segment {
    pub(super) ds_mm: f64,
    pub(super) start: [(f64, f64); N_JOINTS],
    pub(super) end: [(f64, f64); N_JOINTS],
}

impl Segment {
    pub(super) fn new(q: &[Joints], s_mm: &[f64], d1: &[Joints], k: usize) -> Segment {
        let ds_mm = (s_mm[k + 1] - s_mm[k]).max(0.0);
        let chord = |j: usize| {
            if ds_mm > 1e-9 {
                (q[k + 1][j] - q[k][j]) / ds_mm
            } else {
                0.0
            }
        };
        Segment {
            ds_mm,
            start: std::array::from_fn(|j| {
                (
                    3.0 * chord(j) - 4.0 * d1[k][j],
                    3.0 * chord(j) - 2.0 * d1[k + 1][j],
                )
            }),
            end: std::array::from_fn(|j| {
                (
                    2.0 * d1[k][j] - 3.0 * chord(j),
                    4.0 * d1[k + 1][j] - 3.0 * chord(j),
                )
            }),
        }
    }

    /// The cubic's accelerations (rad/s²) at the start and the end of the segment for
    /// joint j, at speeds `a` (start) and `b` (end), mm/s.
    pub(super) fn accels(&self, j: usize, a: f64, b: f64) -> (f64, f64) {
        let f = (a + b) / (2.0 * self.ds_mm);
        let (sa, sb) = self.start[j];
        let (ea, eb) = self.end[j];
        (f * (sa * a + sb * b), f * (ea * a + eb * b))
    }

    /// The path curvature (rad/mm²) of the cubic at a held speed, at its start and end:
    /// the accelerations at a = b = v are these times v².
    pub(super) fn held(&self, j: usize) -> (f64, f64) {
        if self.ds_mm <= 1e-9 {
            return (0.0, 0.0);
        }
        let (sa, sb) = self.start[j];
        let (ea, eb) = self.end[j];
        ((sa + sb) / self.ds_mm, (ea + eb) / self.ds_mm)
    }
}

/// Per point, the curvature at a held speed of the two segment ends that meet there, the
/// larger in magnitude (0 at a path end without a segment).
pub(super) fn held_curvature(segments: &[Segment], n: usize) -> Vec<Joints> {
    let mut d2: Vec<Joints> = vec![[0.0; N_JOINTS]; n];
    for (k, sg) in segments.iter().enumerate() {
        for j in 0..N_JOINTS {
            let (start, end) = sg.held(j);
            if start.abs() > d2[k][j].abs() {
                d2[k][j] = start;
            }
            if end.abs() > d2[k + 1][j].abs() {
                d2[k + 1][j] = end;
            }
        }
    }
    d2
}
