//! MOVE, the paper's conventional baseline (§5.4): per-point closed-form IK, the solution
//! nearest the previous one, no optimisation; with the nominal timing every method without
//! its own shares (`arc_length_times`, `timed_trajectory`).

use nalgebra::Matrix3;
use uv_core::reference::ReferencePath;
use uv_core::trajectory::{JointTrajectory, TrajectoryPoint};
use uv_kinematics::{
    FrameId, IkOptions, IkSolution, Joints, Kinematics, KinematicsError, Robot, N_JOINTS,
};

use crate::{Plan, PlanError, PlannerParams, PointDiagnostic, PointIssue, NEAR_SINGULAR_WARNING};

pub(crate) fn weighted_distance(a: &Joints, b: &Joints, w: &[f64; N_JOINTS]) -> f64 {
    (0..N_JOINTS).map(|j| w[j] * (a[j] - b[j]).abs()).sum()
}

/// The paper's MOVE baseline: per-point closed-form IK inside the joint limits, choosing
/// the solution nearest (weighted |Δq|) to the previous point's (the first point: nearest
/// to `seed_joints_deg`). Timing: the reference arc length at the print / link speed,
/// with no regard to joint limits; velocities are the parabola tangents of
/// [`timed_trajectory`].
pub fn plan_move(
    robot: &Robot,
    tcp: FrameId,
    reference: &ReferencePath,
    params: &PlannerParams,
) -> Result<Plan, PlanError> {
    if reference.points.is_empty() {
        return Err(PlanError::EmptyReference);
    }
    let kin = Kinematics::new(robot)?;
    let opts = IkOptions::default();
    let targets = reference.poses_in_base();
    let mut prev: Joints = params.seed_joints_deg.map(f64::to_radians);
    let mut prev_config: Option<String> = None;
    let mut have_any = false;
    let mut first_problem: Option<(usize, String)> = None;
    let mut q_path: Vec<Joints> = Vec::with_capacity(targets.len());
    let mut diagnostics = Vec::new();
    for (i, target) in targets.iter().enumerate() {
        let mut issues = Vec::new();
        match kin.solve_within_limits(tcp, target, &opts) {
            Ok(sols) => {
                // solve_within_limits never returns an empty list (it errors instead)
                if let Some(best) = nearest_solution(&sols, &prev, &params.joint_weights) {
                    let cfg = best.config.to_string();
                    chosen_solution_issues(&best, &cfg, prev_config.as_deref(), &mut issues);
                    prev_config = Some(cfg);
                    prev = best.q_rad;
                    have_any = true;
                }
            }
            Err(e) => {
                first_problem.get_or_insert((i, e.to_string()));
                issues.push(unsolved_issue(&e));
            }
        }
        q_path.push(prev);
        if !issues.is_empty() {
            diagnostics.push(PointDiagnostic {
                ref_index: i,
                issues,
            });
        }
    }
    if !have_any {
        let (index, reason) = first_problem.unwrap_or((0, String::new()));
        return Err(PlanError::NothingReachable { index, reason });
    }
    let times = arc_length_times(reference, params);
    Ok(Plan {
        trajectory: timed_trajectory(robot, &q_path, &times),
        diagnostics,
        notes: Vec::new(),
        policy_figures: None,
    })
}

/// The solution in `sols` nearest (|Δq| weighted by `weights`) to `prev_rad`, the first of
/// equally near ones; `None` for no solutions.
fn nearest_solution(
    sols: &[IkSolution],
    prev_rad: &Joints,
    weights: &[f64; N_JOINTS],
) -> Option<IkSolution> {
    sols.iter()
        .min_by(|a, b| {
            weighted_distance(&a.q_rad, prev_rad, weights)
                .total_cmp(&weighted_distance(&b.q_rad, prev_rad, weights))
        })
        .copied()
}

/// The issues of choosing `best` (on configuration `cfg`) after a point on `prev_config`:
/// a change of branch, and a singularity nearer than [`NEAR_SINGULAR_WARNING`].
fn chosen_solution_issues(
    best: &IkSolution,
    cfg: &str,
    prev_config: Option<&str>,
    issues: &mut Vec<PointIssue>,
) {
    if let Some(pc) = prev_config {
        if pc != cfg {
            issues.push(PointIssue::BranchChange {
                from: pc.to_string(),
                to: cfg.to_string(),
            });
        }
    }
    let (kind, measure) = best.singularity.closest(1.0);
    if measure < NEAR_SINGULAR_WARNING {
        issues.push(PointIssue::NearSingular {
            kind: kind.to_string(),
            measure,
        });
    }
}

/// The issue of a point without a solution, with the solver's reason: a joint limit where
/// the pose has solutions only outside the limits, else out of reach.
fn unsolved_issue(e: &KinematicsError) -> PointIssue {
    match e {
        KinematicsError::NoSolutionWithinLimits { .. } => PointIssue::JointLimit {
            reason: e.to_string(),
        },
        _ => PointIssue::OutOfReach {
            reason: e.to_string(),
        },
    }
}

/// Times of the reference points when the TCP moves at the print speed on print segments
/// and the link speed elsewhere (a segment counts as print when both its ends are).
pub fn arc_length_times(reference: &ReferencePath, params: &PlannerParams) -> Vec<f64> {
    let mut t = Vec::with_capacity(reference.points.len());
    let mut now = 0.0;
    for i in 0..reference.points.len() {
        if i > 0 {
            now += step_time_s(reference, i, params);
        }
        t.push(now);
    }
    t
}

/// Nominal time of the reference step arriving at point `i` (i ≥ 1): its arc length at the
/// print or link speed; a link step also takes at least its rotation over
/// `link_rotation_speed_deg_s`; never under 1 ms, so that time increases.
pub fn step_time_s(reference: &ReferencePath, i: usize, params: &PlannerParams) -> f64 {
    let (prev, p) = (&reference.points[i - 1], &reference.points[i]);
    let ds_mm = ((p.s_m - prev.s_m) * 1000.0).max(0.0);
    if p.print && prev.print {
        return (ds_mm / params.print_speed_mm_s).max(1e-3);
    }
    let turn_rad = rotation_between(&prev.frame_from_tcp, &p.frame_from_tcp);
    (ds_mm / params.link_speed_mm_s)
        .max(turn_rad.to_degrees() / params.link_rotation_speed_deg_s)
        .max(1e-3)
}

/// Angle between two rotation matrices, rad.
pub(crate) fn rotation_between(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    // trace(Aᵀ·B) = Σ a_ij·b_ij = 1 + 2·cos θ, summed row by row
    let tr: f64 = (0..3)
        .flat_map(|r| (0..3).map(move |c| (r, c)))
        .map(|(r, c)| a[(r, c)] * b[(r, c)])
        .sum();
    ((tr - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
}

/// Build `traj.json` from joint values at given times. Velocities: the slope of the
/// parabola through each point and its neighbours, zero at both ends
/// (`uv_rsi::interp::parabola_tangent`): the tangents the bridge interpolates with, so the
/// trajectory streams as the bridge has always streamed it. (Before issue 19's given
/// tangents these were central differences, one-sided at the ends, which the bridge
/// ignored.) Point k carries `ref_index = k`.
pub fn timed_trajectory(robot: &Robot, q_path: &[Joints], times: &[f64]) -> JointTrajectory {
    let n = q_path.len().min(times.len());
    let samples = uv_rsi::interp::Split {
        q_rad: &q_path[..n],
        t_s: &times[..n],
        v_rad_s: None,
    };
    let mut points = Vec::with_capacity(n);
    for k in 0..n {
        let v: Joints = uv_rsi::interp::parabola_tangent(&samples, k);
        points.push(TrajectoryPoint {
            t_s: times[k],
            positions_rad: q_path[k],
            velocities_rad_s: Some(v),
            ref_index: Some(k),
        });
    }
    JointTrajectory {
        joint_names: robot.joint_names(),
        points,
    }
}
