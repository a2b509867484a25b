//! The timed samples checked as the RSI bridge interpolates them (`uv_rsi::interp`): every
//! segment over a joint limit ([`sampled_over_limits`]), and the segments that do not print
//! stretched until they are within the limits ([`enforce_discrete_limits`]).

use uv_kinematics::{Joints, N_JOINTS};

use super::{TimingLimits, TimingParams};

/// Largest acceleration and speed per joint on segment k → k+1 of the cubic that the RSI
/// bridge interpolates through the samples (`uv_rsi::interp`, the same functions its
/// session resamples with), with the velocities `v` as tangents where given (else parabola
/// tangents). A cubic's acceleration is linear on the segment, so its largest magnitude is
/// at one of the two ends; its speed is a parabola (`SegmentCubic::max_speed`).
fn segment_accel_speed(
    q: &[Joints],
    t_s: &[f64],
    v: Option<&[Joints]>,
    k: usize,
) -> (Joints, Joints) {
    let s = uv_rsi::interp::Split {
        q_rad: q,
        t_s,
        v_rad_s: v,
    };
    match uv_rsi::interp::segment_cubic(&s, k) {
        Some(c) => (
            std::array::from_fn(|j| c.a_start[j].abs().max(c.a_end[j].abs())),
            c.max_speed(),
        ),
        None => ([0.0; N_JOINTS], [0.0; N_JOINTS]),
    }
}

/// Make the discrete trajectory (samples at `t_s` with velocities `v`, the tangents the
/// bridge interpolates with) respect the joint speed and acceleration limits by stretching
/// every segment that is not a print segment (one arriving at a print point,
/// [`print_runs`]) where they are exceeded (print segments keep their timing: the swath
/// speed was already chosen for them). Returns the number of segments still over a limit
/// (on print segments) after `max_iter` passes, and the largest ratio of speed or
/// acceleration to its limit among those (1 when there are none).
///
/// [`print_runs`]: super::print_runs
pub fn enforce_discrete_limits(
    q: &[Joints],
    t_s: &mut [f64],
    v: &mut [Joints],
    print: &[bool],
    lim: &TimingLimits,
    p: &TimingParams,
    max_iter: usize,
) -> (usize, f64) {
    let over = enforce_discrete_limits_detailed(q, t_s, v, print, lim, p, max_iter);
    let worst = over.iter().map(|o| o.ratio).fold(1.0, f64::max);
    (over.len(), worst)
}

/// Every segment of the samples (times `t_s`, velocities `v` where given) over a joint
/// limit as a bridge interpolates them: the cubic's accelerations and speeds
/// ([`segment_accel_speed`]) against `velocity_factor` / `acceleration_factor` of the
/// limits; the worst joint of each segment. (Before issue 19's shared tangents the speed
/// was the central difference at the segment's end, not the cubic's largest.)
pub fn sampled_over_limits(
    q: &[Joints],
    t_s: &[f64],
    v: Option<&[Joints]>,
    lim: &TimingLimits,
    p: &TimingParams,
) -> Vec<OverLimit> {
    let n = q.len().min(t_s.len());
    let (vmax, amax) = lim.scaled(p);
    let mut over = Vec::new();
    for k in 1..n {
        let (acc, speed) = segment_accel_speed(&q[..n], &t_s[..n], v, k - 1);
        let mut worst = OverLimit {
            segment: k - 1,
            joint: 0,
            ratio: 0.0,
            acceleration: true,
        };
        for j in 0..N_JOINTS {
            for (ratio, acceleration) in [(acc[j] / amax[j], true), (speed[j] / vmax[j], false)] {
                if ratio > worst.ratio {
                    worst = OverLimit {
                        segment: k - 1,
                        joint: j,
                        ratio,
                        acceleration,
                    };
                }
            }
        }
        if worst.ratio > 1.0 + 1e-9 {
            over.push(worst);
        }
    }
    over
}

/// A print segment still over a joint limit as sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverLimit {
    /// Segment k → k + 1.
    pub segment: usize,
    /// Joint index.
    pub joint: usize,
    /// Speed or acceleration over its limit (> 1).
    pub ratio: f64,
    /// `true`: the acceleration (else the speed).
    pub acceleration: bool,
}

/// [`enforce_discrete_limits`], returning each print segment still over a limit.
///
/// A stretched segment's end velocities are divided by its stretch (the larger of its two
/// neighbours' at a shared point), so that the cubic through it is the same motion slowed
/// down rather than one bent by tangents that no longer fit its duration; a point of a
/// print run keeps its velocity with its timing.
pub fn enforce_discrete_limits_detailed(
    q: &[Joints],
    t_s: &mut [f64],
    v: &mut [Joints],
    print: &[bool],
    lim: &TimingLimits,
    p: &TimingParams,
    max_iter: usize,
) -> Vec<OverLimit> {
    let n = q.len().min(t_s.len()).min(v.len());
    let mut dt: Vec<f64> = (1..n).map(|k| t_s[k] - t_s[k - 1]).collect();
    let rebuild = |dt: &[f64], t_s: &mut [f64]| {
        for k in 1..n {
            t_s[k] = t_s[k - 1] + dt[k - 1];
        }
    };
    // only segments that do not print are stretched: a print segment's time is the
    // swath's constant speed. Segment m → m + 1 prints when it arrives at a print point
    // ([`print_runs`]; before session 10 it took both ends printing, and the move into
    // each swath's first drop was stretched to ~0.5 s: the windshield's 6.3 % speed CV)
    let segments = n.saturating_sub(1);
    let stretchable = |m: usize| m < segments && !print[m + 1];
    // a point's velocity may change when no print segment touches it
    let free_point = |k: usize| (k == 0 || stretchable(k - 1)) && (k + 1 >= n || stretchable(k));
    let mut remaining: Vec<OverLimit> = Vec::new();
    for _ in 0..max_iter {
        let mut stretch = vec![1.0f64; dt.len()];
        let mut any = false;
        remaining.clear();
        for o in sampled_over_limits(&q[..n], &t_s[..n], Some(&v[..n]), lim, p) {
            let k = o.segment + 1;
            if !stretchable(o.segment) {
                remaining.push(o);
                continue;
            }
            any = true;
            let f = o.ratio.sqrt().clamp(1.01, 1.5);
            stretch[o.segment] = stretch[o.segment].max(f);
            // the tangents at k − 1 and k also shape the neighbouring segments
            for m in [k.wrapping_sub(2), k] {
                if stretchable(m) {
                    stretch[m] = stretch[m].max(f.sqrt());
                }
            }
        }
        if !any {
            break;
        }
        for k in 0..n {
            if !free_point(k) {
                continue;
            }
            let before = if k > 0 { stretch[k - 1] } else { 1.0 };
            let after = stretch.get(k).copied().unwrap_or(1.0);
            let f = before.max(after);
            for vj in v[k].iter_mut() {
                *vj /= f;
            }
        }
        for (d, s) in dt.iter_mut().zip(&stretch) {
            *d *= s;
        }
        rebuild(&dt, t_s);
    }
    remaining
}
