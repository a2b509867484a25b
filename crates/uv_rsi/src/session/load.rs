//! The load path: a trajectory checked against the session's configuration and pose
//! ([`LoadContext`]) into a [`PreparedLoad`] by
//! [`Session::prepare`](super::Session::prepare) (any thread; the cycle thread only commits
//! it), and the motion it streams, sampled cycle by cycle (the approach move, then the
//! trajectory's cubic).

use super::config::{ApproachConfig, SessionConfig};
use super::{StreamPoint, Trajectory};
use crate::interp::per_axis;
use crate::{RsiError, JOINT_NAMES};
use serde::Serialize;

/// Report of a successful load.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoadReport {
    /// Cycles of the approach move (0 when the trajectory starts at the commanded pose).
    pub approach_cycles: usize,
    /// Cycles of the trajectory itself.
    pub trajectory_cycles: usize,
    /// Total streaming time in seconds.
    pub duration_s: f64,
}

/// [`Session::prepare`](super::Session::prepare)'s work.
pub(super) fn prepare(
    config: &SessionConfig,
    context: &LoadContext,
    trajectory: Trajectory,
) -> Result<PreparedLoad, RsiError> {
    config.validate()?;
    let points = trajectory.points;
    let first = points.first().ok_or(RsiError::EmptyTrajectory)?;
    let t_end = check_points(&points)?;
    let first_deg = first.q_rad.map(f64::to_degrees);
    let cycle_s = config.cycle_s;
    let t0 = first.t_s;
    let approach = approach_to(config, context, &first_deg)?;

    // Refuse an over-long load before walking it (the walk below is linear in cycles).
    let approach_s = approach.as_ref().map_or(0.0, |a| a.cycles as f64 * cycle_s);
    let total_s = approach_s + (t_end - t0);
    if total_s.is_nan() || total_s > config.max_duration_s {
        return Err(RsiError::TooLong {
            duration_s: total_s,
            max_s: config.max_duration_s,
        });
    }
    let approach_len = approach.as_ref().map_or(0, |a| a.cycles);
    let inner = inner_samples(cycle_s, t0, t_end);
    let has_last = points.len() > 1 || approach_len + inner == 0;
    let motion = Motion {
        points,
        approach,
        approach_len,
        inner,
        has_last,
        t0,
        cycle_s,
    };
    validate_motion(config, context, &motion)?;
    let trajectory_cycles = motion.len() - approach_len;
    let report = LoadReport {
        approach_cycles: approach_len,
        trajectory_cycles,
        duration_s: motion.len() as f64 * cycle_s,
    };
    Ok(PreparedLoad {
        context: *context,
        motion,
        report,
    })
}

/// The session's pose when a load was checked (see
/// [`Session::load_context`](super::Session::load_context)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadContext {
    /// The start pose: corrections are measured from it.
    pub start_deg: [f64; 6],
    /// The commanded pose the motion starts from.
    pub cmd_deg: [f64; 6],
    /// The robot's actual pose (for the start tolerance).
    pub actual_deg: [f64; 6],
}

/// A checked trajectory, ready for [`Session::commit`](super::Session::commit).
#[derive(Debug, Clone, PartialEq)]
pub struct PreparedLoad {
    pub(super) context: LoadContext,
    pub(super) motion: Motion,
    pub(super) report: LoadReport,
}

impl PreparedLoad {
    /// What the load will stream.
    pub fn report(&self) -> LoadReport {
        self.report
    }
}

/// A synchronised raised-cosine move from the commanded pose to `to_deg`:
/// q(t) = q0 + Δ·(1 − cos(πt/T))/2, peak speed πΔ/(2T), peak acceleration π²Δ/(2T²), with
/// T the smallest whole number of cycles that keeps every axis within its approach limits.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Approach {
    from_deg: [f64; 6],
    to_deg: [f64; 6],
    cycles: usize,
}

impl Approach {
    fn new(
        config: &SessionConfig,
        from_deg: &[f64; 6],
        to_deg: &[f64; 6],
        a: &ApproachConfig,
    ) -> Approach {
        let accel = config.limits.accel_deg_s2();
        let pi = std::f64::consts::PI;
        let mut t_s = 0.0_f64;
        for i in 0..6 {
            let d = (to_deg[i] - from_deg[i]).abs();
            let v = config.limits.speed_deg_s[i] * a.speed_factor * config.speed_factor;
            let acc = accel[i] * a.accel_factor * config.accel_factor;
            t_s = t_s
                .max(pi * d / (2.0 * v))
                .max(pi * (d / (2.0 * acc)).sqrt());
        }
        // `as` saturates; `prepare` refuses anything longer than max_duration_s.
        let cycles = (t_s / config.cycle_s).ceil().max(1.0) as usize;
        Approach {
            from_deg: *from_deg,
            to_deg: *to_deg,
            cycles,
        }
    }

    /// Sample `k` (0-based) of the move; the last one is exactly `to_deg`.
    fn sample(&self, k: usize) -> [f64; 6] {
        let n = self.cycles;
        if k + 1 >= n {
            return self.to_deg;
        }
        let s = (1.0 - (std::f64::consts::PI * (k + 1) as f64 / n as f64).cos()) / 2.0;
        per_axis(|i| self.from_deg[i] + (self.to_deg[i] - self.from_deg[i]) * s)
    }
}

/// What a load streams, one absolute pose per cycle, computed when the cycle asks for it:
/// `approach_len` approach samples, then `inner` samples of the trajectory's cubic at
/// t0 + k·cycle (k = 1 … inner), then (`has_last`) exactly the last point.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Motion {
    pub(super) points: Vec<StreamPoint>,
    approach: Option<Approach>,
    pub(super) approach_len: usize,
    inner: usize,
    has_last: bool,
    t0: f64,
    cycle_s: f64,
}

impl Motion {
    pub(super) fn len(&self) -> usize {
        self.approach_len + self.inner + usize::from(self.has_last)
    }

    /// The last commanded pose of the motion, in degrees.
    /// Without `has_last` (a single point reached by the approach) that is the approach's end.
    pub(super) fn last_deg(&self) -> Option<[f64; 6]> {
        if self.has_last || self.inner > 0 {
            self.points.last().map(|p| p.q_rad.map(f64::to_degrees))
        } else {
            self.approach.map(|a| a.to_deg)
        }
    }

    /// Sample `k` (0-based, < `len()`) in degrees. `seg` is a cursor into the trajectory's
    /// segments that is moved to the sample's segment (either way, so a replayed cycle is
    /// right too).
    pub(super) fn sample(&self, k: usize, seg: &mut usize) -> [f64; 6] {
        if k < self.approach_len {
            return match &self.approach {
                Some(a) => a.sample(k),
                None => self
                    .points
                    .first()
                    .map_or([0.0; 6], |p| p.q_rad.map(f64::to_degrees)),
            };
        }
        let j = k - self.approach_len;
        if j >= self.inner {
            return self.last_deg().unwrap_or([0.0; 6]);
        }
        let t = self.t0 + (j + 1) as f64 * self.cycle_s;
        let pts = self.points.as_slice();
        while *seg > 0 && pts.get(*seg).is_some_and(|p| p.t_s >= t) {
            *seg -= 1;
        }
        while pts.get(*seg + 1).is_some_and(|p| p.t_s < t) {
            *seg += 1;
        }
        match crate::interp::hermite(pts, *seg, t) {
            Some(q) => q.map(f64::to_degrees),
            None => self.last_deg().unwrap_or([0.0; 6]),
        }
    }
}

/// The times of `points` are finite and strictly increasing and their joints finite;
/// returns the last point's time, s (−∞ for no points).
fn check_points(points: &[StreamPoint]) -> Result<f64, RsiError> {
    let mut prev_t = f64::NEG_INFINITY;
    for (index, p) in points.iter().enumerate() {
        if !(p.t_s.is_finite() && p.t_s > prev_t) {
            return Err(RsiError::NonIncreasingTime {
                index,
                t_s: p.t_s,
                prev_t_s: prev_t,
            });
        }
        prev_t = p.t_s;
        if let Some(j) = p.q_rad.iter().position(|v| !v.is_finite()) {
            return Err(RsiError::NonFinite {
                index,
                joint: JOINT_NAMES[j],
            });
        }
    }
    Ok(prev_t)
}

/// The approach move from `context`'s commanded pose to the trajectory's first point
/// `first_deg`, `None` when it is exactly there. Refused when the first point is farther
/// than the start tolerance from the actual pose and no approach is configured.
fn approach_to(
    config: &SessionConfig,
    context: &LoadContext,
    first_deg: &[f64; 6],
) -> Result<Option<Approach>, RsiError> {
    // Approach: needed whenever the first point is not exactly the commanded pose; only
    // allowed beyond the tolerance when configured.
    let far =
        (0..6).find(|&i| (first_deg[i] - context.actual_deg[i]).abs() > config.start_tolerance_deg);
    let approach = match (far, config.approach) {
        (Some(i), None) => {
            return Err(RsiError::StartTooFar {
                joint: JOINT_NAMES[i],
                first_deg: first_deg[i],
                actual_deg: context.actual_deg[i],
                tolerance_deg: config.start_tolerance_deg,
            })
        }
        (Some(_), Some(a)) => a,
        // Within tolerance: settle with the gentle default profile.
        (None, a) => a.unwrap_or_default(),
    };
    Ok((*first_deg != context.cmd_deg)
        .then(|| Approach::new(config, &context.cmd_deg, first_deg, &approach)))
}

/// How many samples of the trajectory's cubic the motion streams before its last point:
/// the number of k ≥ 1 with t0 + k·cycle_s before `t_end` (less a margin of
/// 1e-9·max(cycle_s, 1) s), sampled by `crate::interp::hermite`; the last point follows
/// exactly. The caller has refused spans longer than `max_duration_s`.
fn inner_samples(cycle_s: f64, t0: f64, t_end: f64) -> usize {
    // An estimate, then corrected by the exact test both ways.
    let end_margin = 1e-9 * cycle_s.max(1.0);
    let before_end = |k: usize| t0 + k as f64 * cycle_s < t_end - end_margin;
    let span_cycles = (t_end - end_margin - t0) / cycle_s;
    let mut inner = if span_cycles > 1.0 {
        // ≤ max_duration_s / cycle_s: checked by the caller, so the cast is in range
        span_cycles.ceil() as usize - 1
    } else {
        0
    };
    while inner > 0 && !before_end(inner) {
        inner -= 1;
    }
    while before_end(inner + 1) {
        inner += 1;
    }
    inner
}

/// Every streamed sample of `motion`, walked once as the cycle will compute it (no sample is
/// stored): joint limits, correction range, speed and acceleration, ending at rest.
fn validate_motion(
    config: &SessionConfig,
    context: &LoadContext,
    motion: &Motion,
) -> Result<(), RsiError> {
    let cycle_s = config.cycle_s;
    let n = motion.len();
    let l = &config.limits;
    let accel = l.accel_deg_s2();
    let step_max_deg = per_axis(|i| l.speed_deg_s[i] * config.speed_factor * cycle_s);
    let dstep_max_deg = per_axis(|i| accel[i] * config.accel_factor * cycle_s * cycle_s);
    let eps = 1e-9;
    let approach_len = motion.approach_len;
    let t_of = |k: usize| {
        // Time from the trajectory's first point (negative during the approach).
        (k as f64 + 1.0 - approach_len as f64) * cycle_s
    };
    let start = &context.start_deg;
    let mut prev = context.cmd_deg;
    let mut prev_step = [0.0; 6];
    let mut seg = 0usize;
    // One extra iteration for "then at rest".
    for k in 0..=n {
        let q = if k < n {
            motion.sample(k, &mut seg)
        } else {
            prev
        };
        for i in 0..6 {
            let t_s = t_of(k);
            if !q[i].is_finite() || q[i] < l.min_deg[i] - eps || q[i] > l.max_deg[i] + eps {
                return Err(RsiError::JointLimit {
                    joint: JOINT_NAMES[i],
                    q_deg: q[i],
                    min_deg: l.min_deg[i],
                    max_deg: l.max_deg[i],
                    t_s,
                });
            }
            let corr = q[i] - start[i];
            if corr.abs() > config.correction_range_deg[i] + eps {
                return Err(RsiError::CorrectionRange {
                    joint: JOINT_NAMES[i],
                    correction_deg: corr,
                    range_deg: config.correction_range_deg[i],
                    t_s,
                });
            }
            let step = q[i] - prev[i];
            if step.abs() > step_max_deg[i] * (1.0 + eps) + eps {
                return Err(RsiError::SpeedLimit {
                    joint: JOINT_NAMES[i],
                    speed_deg_s: step.abs() / cycle_s,
                    limit_deg_s: l.speed_deg_s[i] * config.speed_factor,
                    t_s,
                });
            }
            let dstep = step - prev_step[i];
            if config.check_accel && dstep.abs() > dstep_max_deg[i] * (1.0 + 1e-6) + eps {
                return Err(RsiError::AccelLimit {
                    joint: JOINT_NAMES[i],
                    accel_deg_s2: dstep.abs() / (cycle_s * cycle_s),
                    limit_deg_s2: accel[i] * config.accel_factor,
                    t_s,
                });
            }
            prev_step[i] = step;
        }
        prev = q;
    }
    Ok(())
}
