//! The check every plan gets, whatever made it: FK of each trajectory point against its
//! reference pose (`check_plan`, `off_path`), and the speed each swath is held at
//! (`swath_speeds`).

use uv_core::reference::ReferencePath;
use uv_core::trajectory::JointTrajectory;
use uv_kinematics::{FrameId, Robot};

pub use crate::params::PlanCheckParams;
use crate::{merge_diagnostics, timing, PointDiagnostic, PointIssue};

/// A print run and the speed it is held at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwathHeld {
    /// First and last point.
    pub first: usize,
    pub last: usize,
    /// The least TCP speed over the run's interior points (its ends too for runs of up
    /// to three points), mm/s; `None` when no step of it takes time.
    pub speed_mm_s: Option<f64>,
}

/// The speed each print run of `reference` is held at in `trajectory` (arc length over
/// time, central over each interior point).
pub fn swath_speeds(reference: &ReferencePath, trajectory: &JointTrajectory) -> Vec<SwathHeld> {
    let print: Vec<bool> = reference.points.iter().map(|p| p.print).collect();
    let n = trajectory.points.len().min(reference.points.len());
    timing::swath_ranges(&print)
        .into_iter()
        .filter(|&(_, b)| b < n)
        .map(|(a, b)| {
            let (ia, ib) = timing::interior(a, b);
            let mut v = f64::INFINITY;
            for k in ia..=ib {
                let (p, q) = (k.saturating_sub(1).max(a), (k + 1).min(b));
                let ds_mm = (reference.points[q].s_m - reference.points[p].s_m) * 1e3;
                let dt = trajectory.points[q].t_s - trajectory.points[p].t_s;
                if dt > 0.0 && ds_mm > 0.0 {
                    v = v.min(ds_mm / dt);
                }
            }
            SwathHeld {
                first: a,
                last: b,
                speed_mm_s: v.is_finite().then_some(v),
            }
        })
        .collect()
}

/// Every check a plan gets before it is written or answered ([`off_path`], and the swaths
/// held below `min_print_speed_mm_s`), and the worst point (index, mm off).
pub fn check_plan(
    robot: &Robot,
    tcp: FrameId,
    reference: &ReferencePath,
    trajectory: &JointTrajectory,
    check: &PlanCheckParams,
) -> (Vec<PointDiagnostic>, Option<(usize, f64)>) {
    let (mut diagnostics, worst) = off_path(robot, tcp, reference, trajectory, check.max_error_mm);
    let slow: Vec<PointDiagnostic> = swath_speeds(reference, trajectory)
        .into_iter()
        .filter_map(|sw| {
            let v = sw.speed_mm_s?;
            (v < check.min_print_speed_mm_s).then(|| PointDiagnostic {
                ref_index: sw.first,
                issues: vec![PointIssue::TooSlow {
                    swath_first: sw.first,
                    swath_last: sw.last,
                    speed_mm_s: v,
                    floor_mm_s: check.min_print_speed_mm_s,
                }],
            })
        })
        .collect();
    merge_diagnostics(&mut diagnostics, slow);
    (diagnostics, worst)
}

/// The TCP position error of every planned point against its reference point (forward
/// kinematics), mm; as many as the shorter of the two.
pub fn position_errors_mm(
    robot: &Robot,
    tcp: FrameId,
    reference: &ReferencePath,
    trajectory: &JointTrajectory,
) -> Vec<f64> {
    let targets = reference.poses_in_base();
    trajectory
        .points
        .iter()
        .zip(&targets)
        .map(|(p, target)| {
            let at = robot.fk(&p.positions_rad, tcp);
            (at.translation.vector - target.translation.vector).norm() * 1e3
        })
        .collect()
}

/// Forward kinematics of every planned point against its reference point: the points
/// farther than `max_error_mm` ([`PointIssue::OffPath`]), and the worst (index, mm).
/// The trajectory must have one point per reference point (every planner's contract).
pub fn off_path(
    robot: &Robot,
    tcp: FrameId,
    reference: &ReferencePath,
    trajectory: &JointTrajectory,
    max_error_mm: f64,
) -> (Vec<PointDiagnostic>, Option<(usize, f64)>) {
    let errors = position_errors_mm(robot, tcp, reference, trajectory);
    let mut worst: Option<(usize, f64)> = None;
    for (k, &e) in errors.iter().enumerate() {
        if worst.is_none_or(|(_, w)| e > w) {
            worst = Some((k, e));
        }
    }
    let out = errors
        .iter()
        .enumerate()
        // a non-finite error (a NaN joint) counts as off the path
        .filter(|(_, e)| e.is_nan() || **e > max_error_mm)
        .map(|(k, &error_mm)| PointDiagnostic {
            ref_index: k,
            issues: vec![PointIssue::OffPath {
                error_mm,
                limit_mm: max_error_mm,
            }],
        })
        .collect();
    (out, worst)
}
