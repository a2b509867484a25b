//! # uv_planning
//!
//! Planners turn a reference path (`ref.json`, print-head TCP frames) into a timed joint
//! trajectory (`traj.json`, [`uv_core::JointTrajectory`]). Every trajectory
//! point that sits on a reference point carries its `ref_index`.
//!
//! Methods ([`Method`], dispatched by [`plan`]):
//! * MOVE ([`plan_move`]), the paper's conventional baseline: per-point closed-form IK, the
//!   solution nearest the previous one, no optimisation — with its failure modes left
//!   visible, point by point, in the [`PointDiagnostic`]s instead of being patched over;
//! * GA and PSO ([`metaheuristic`]), the paper's metaheuristic baselines (Eq. 28–30 fitness);
//! * `optimal` ([`optimal`]), the print-grade planner: a dynamic programme over the IK
//!   branches and head rotations, timed within the joint limits ([`timing`]).
//!
//! Every plan is checked against its reference by forward kinematics ([`check_plan`]); the
//! learned policies (crate `uv_rl`) are timed and checked by the same functions.

pub mod metaheuristic;
pub mod optimal;
pub mod timing;

use std::path::Path;

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};
use uv_core::reference::ReferencePath;
use uv_core::trajectory::{JointTrajectory, TrajectoryPoint};
use uv_kinematics::{FrameId, IkOptions, Joints, Kinematics, KinematicsError, Robot, N_JOINTS};

/// Errors of the planners.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    #[error("{path}: {reason}")]
    Params { path: String, reason: String },
    /// A YAML file that cannot be read or decoded (file, line, column, field).
    #[error(transparent)]
    Yaml(#[from] uv_core::YamlError),
    #[error("reference path has no points")]
    EmptyReference,
    #[error("joint {joint} has no acceleration limit in the robot model; the print-grade planner needs one (set it in the robot parameter file)")]
    MissingAccelLimit { joint: String },
    #[error("no reference point is reachable inside the joint limits (first problem at point {index}: {reason})")]
    NothingReachable { index: usize, reason: String },
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
}

/// Planner parameters (`params/planner.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    /// TCP speed on print segments, mm/s.
    pub print_speed_mm_s: f64,
    /// TCP speed on rapid / link segments, mm/s.
    pub link_speed_mm_s: f64,
    /// TCP turning rate on link segments, °/s: a link step takes at least its rotation
    /// over this rate (a B/C reposition turns the head on the spot; at the link speed alone
    /// it would be given almost no time).
    pub link_rotation_speed_deg_s: f64,
    /// Configuration the first point's IK solution is chosen closest to, degrees.
    pub seed_joints_deg: [f64; N_JOINTS],
    /// Weights of |Δq| per joint when choosing the nearest IK solution.
    pub joint_weights: [f64; N_JOINTS],
    /// How MOVE, GA, PSO and the policies' joint paths are timed ([`Timing`]). The
    /// print-grade planner always times its path within the limits.
    pub timing: Timing,
}

/// Timing of a joint path that is not the print-grade planner's own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Timing {
    /// Each reference step at the print / link speed from the first point on
    /// ([`arc_length_times`]): the paper's comparison, but it starts at speed and changes
    /// speed in one step, so its joint accelerations exceed the limits many times over and
    /// `kuka_bridge` refuses it.
    #[default]
    Nominal,
    /// The print-grade planner's time parameterization ([`optimal::time_within_limits`]):
    /// from rest to rest, every joint within its speed limit as sampled and within its
    /// acceleration limit as the RSI bridge interpolates the samples (cubic, parabola
    /// tangents), swaths slowed where the path demands it. `uv_print stream --check` accepts
    /// the windshield's trajectories timed this way (MOVE, BC-SAC, GAIL-SAC, print-grade).
    WithinLimits,
}

impl Timing {
    /// Every variant, for parsing and messages.
    pub const ALL: [Timing; 2] = [Timing::Nominal, Timing::WithinLimits];

    /// The name in params files and ROS parameters (`nominal`, `within_limits`).
    pub fn name(self) -> &'static str {
        match self {
            Timing::Nominal => "nominal",
            Timing::WithinLimits => "within_limits",
        }
    }

    /// Parse a [`Timing::name`].
    pub fn parse(s: &str) -> Option<Timing> {
        Timing::ALL.into_iter().find(|t| t.name() == s)
    }
}

/// Time `q_path` (one joint vector per reference point) as `cfg.common.timing` says.
pub fn time_joint_path(
    robot: &Robot,
    reference: &ReferencePath,
    q_path: &[Joints],
    cfg: &PlannerConfig,
) -> Result<(JointTrajectory, Vec<String>), PlanError> {
    match cfg.common.timing {
        Timing::Nominal => {
            let times = arc_length_times(reference, &cfg.common);
            Ok((timed_trajectory(robot, q_path, &times), Vec::new()))
        }
        Timing::WithinLimits => {
            let (traj, mut notes) =
                optimal::time_within_limits(robot, reference, q_path, &cfg.common, &cfg.optimal)?;
            notes.insert(
                0,
                "timing: within_limits (the print-grade planner's time parameterization)".into(),
            );
            Ok((traj, notes))
        }
    }
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            print_speed_mm_s: 200.0,
            link_speed_mm_s: 500.0,
            link_rotation_speed_deg_s: 45.0,
            seed_joints_deg: [0.0, -90.0, 90.0, 0.0, 45.0, 0.0],
            joint_weights: [1.0; N_JOINTS],
            timing: Timing::Nominal,
        }
    }
}

impl PlannerParams {
    /// Read the planner section of a YAML file; unknown keys are errors.
    pub fn from_yaml_file(path: &Path) -> Result<Self, PlanError> {
        let err = |reason: String| PlanError::Params {
            path: path.display().to_string(),
            reason,
        };
        let p: PlannerParams = uv_core::yaml::read(path)?;
        p.validate().map_err(err)?;
        Ok(p)
    }

    /// Check ranges; the message names the field and the limit.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("print_speed_mm_s", self.print_speed_mm_s),
            ("link_speed_mm_s", self.link_speed_mm_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v} must be a positive number of mm/s"));
            }
        }
        let w = self.link_rotation_speed_deg_s;
        if !(w.is_finite() && w > 0.0) {
            return Err(format!(
                "link_rotation_speed_deg_s = {w} must be a positive number of °/s"
            ));
        }
        if let Some((i, w)) = self
            .joint_weights
            .iter()
            .enumerate()
            .find(|(_, w)| !(w.is_finite() && **w >= 0.0))
        {
            return Err(format!(
                "joint_weights[{i}] = {w} must be a non-negative number"
            ));
        }
        Ok(())
    }
}

/// What stands in the way at one reference point.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "issue", rename_all = "snake_case")]
pub enum PointIssue {
    /// No IK solution at all; the previous joint values are held.
    OutOfReach { reason: String },
    /// Solutions exist, none inside the joint limits; the previous joint values are held.
    JointLimit { reason: String },
    /// Pose at or near a singularity (measure below the warning threshold).
    NearSingular { kind: String, measure: f64 },
    /// The chosen solution is on another configuration branch than the previous point.
    BranchChange { from: String, to: String },
    /// No branch could be reached from the previous point within the joint speed limits.
    BranchJump { reason: String },
    /// The swath starting here runs slower than requested: the joints cannot follow.
    SpeedLowered {
        swath_first: usize,
        swath_last: usize,
        speed_mm_s: f64,
        requested_mm_s: f64,
    },
    /// This point of a print run (a print point, or the point the move into the swath's
    /// first drop leaves from: `timing::print_runs`) is passed below its swath speed
    /// (acceleration near the swath end).
    SpeedNotHeld { speed_mm_s: f64 },
    /// The planned joints put the TCP farther from this reference point than
    /// `plan.max_error_mm` (forward kinematics of the plan against the reference; the check
    /// every plan gets, learned ones included, before anyone streams it).
    OffPath { error_mm: f64, limit_mm: f64 },
    /// The swath starting here can only be printed slower than `plan.min_print_speed_mm_s`:
    /// a crawling plan is no plan (the notes name the joint and point that limit it).
    TooSlow {
        swath_first: usize,
        swath_last: usize,
        speed_mm_s: f64,
        floor_mm_s: f64,
    },
}

impl PointIssue {
    /// A defect of the plan: the robot would not follow the path (out of reach, joint limit,
    /// no continuous branch, off the reference) or would not hold a swath's speed at a print
    /// point. Near-singular points, branch changes and swaths printed slower than requested
    /// (with the limit named) are facts about a plan that is still right.
    pub fn is_defect(&self) -> bool {
        !matches!(
            self,
            Self::NearSingular { .. } | Self::BranchChange { .. } | Self::SpeedLowered { .. }
        )
    }
}

impl std::fmt::Display for PointIssue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::OutOfReach { reason } => write!(f, "out of reach: {reason}"),
            Self::JointLimit { reason } => write!(f, "joint limit: {reason}"),
            Self::NearSingular { kind, measure } => {
                write!(f, "near a {kind} singularity (measure {measure:.4})")
            }
            Self::BranchChange { from, to } => write!(f, "IK branch change {from} -> {to}"),
            Self::BranchJump { reason } => write!(f, "branch jump: {reason}"),
            Self::SpeedLowered {
                swath_first,
                swath_last,
                speed_mm_s,
                requested_mm_s,
            } => write!(
                f,
                "swath {swath_first}..{swath_last} printed at {speed_mm_s:.1} mm/s (requested {requested_mm_s:.1})"
            ),
            Self::SpeedNotHeld { speed_mm_s } => {
                write!(f, "print speed not held ({speed_mm_s:.1} mm/s)")
            }
            Self::OffPath { error_mm, limit_mm } => write!(
                f,
                "{error_mm:.3} mm off the reference, above plan.max_error_mm = {limit_mm} mm"
            ),
            Self::TooSlow {
                swath_first,
                swath_last,
                speed_mm_s,
                floor_mm_s,
            } => write!(
                f,
                "swath {swath_first}..{swath_last} can only be printed at {speed_mm_s:.1} mm/s, below plan.min_print_speed_mm_s = {floor_mm_s} mm/s (the notes name the limit)"
            ),
        }
    }
}

/// Diagnostics of one reference point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointDiagnostic {
    pub ref_index: usize,
    pub issues: Vec<PointIssue>,
}

/// A planned trajectory with its diagnostics.
#[derive(Debug, Clone)]
pub struct Plan {
    pub trajectory: JointTrajectory,
    /// Only points with at least one issue are listed.
    pub diagnostics: Vec<PointDiagnostic>,
    /// One-line facts about the run (budgets, fitness, lowered speeds).
    pub notes: Vec<String>,
}

/// Checks of every plan (`plan:` in `params/planner.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanCheckParams {
    /// A planned point whose TCP (forward kinematics) is farther than this from its
    /// reference point is an issue ([`PointIssue::OffPath`]), mm.
    pub max_error_mm: f64,
    /// A swath that can only be printed slower than this is an issue
    /// ([`PointIssue::TooSlow`]), mm/s: at 20 mm/s a 300 mm swath takes 15 s; a part
    /// that needs less is better placed otherwise (the plan names what limits it).
    pub min_print_speed_mm_s: f64,
}

impl Default for PlanCheckParams {
    fn default() -> Self {
        Self {
            max_error_mm: 1.0,
            min_print_speed_mm_s: 20.0,
        }
    }
}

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
    let targets = reference_in_base(reference);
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

/// The points of a plan with issues `counts` selects, summed up for a one-line report.
#[derive(Debug, Clone, PartialEq)]
pub struct DefectSummary {
    /// Points with at least one such issue.
    pub count: usize,
    /// The first of them.
    pub first: usize,
    /// Its source line in the CAM program (0 when unknown).
    pub source_line: u32,
    /// Its counted issues, `; `-joined.
    pub what: String,
    /// The point farthest off the reference among them, and by how much (mm).
    pub worst_off_path: Option<(usize, f64)>,
}

/// Sums up the points of `diagnostics` with an issue `counts` selects; `None` when none has.
pub fn summarize_defects(
    reference: &ReferencePath,
    diagnostics: &[PointDiagnostic],
    counts: impl Fn(&PointIssue) -> bool,
) -> Option<DefectSummary> {
    let selected: Vec<&PointDiagnostic> = diagnostics
        .iter()
        .filter(|d| d.issues.iter().any(&counts))
        .collect();
    let first = selected.first()?;
    let what = first
        .issues
        .iter()
        .filter(|i| counts(i))
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ");
    let worst_off_path = selected
        .iter()
        .flat_map(|d| d.issues.iter().map(move |i| (d.ref_index, i)))
        .filter_map(|(k, i)| match i {
            PointIssue::OffPath { error_mm, .. } => Some((k, *error_mm)),
            _ => None,
        })
        .max_by(|a, b| a.1.total_cmp(&b.1));
    Some(DefectSummary {
        count: selected.len(),
        first: first.ref_index,
        source_line: reference
            .points
            .get(first.ref_index)
            .map_or(0, |p| p.source_line),
        what,
        worst_off_path,
    })
}

/// `extra` merged into `diagnostics` (sorted by point, issues of one point together).
pub fn merge_diagnostics(diagnostics: &mut Vec<PointDiagnostic>, extra: Vec<PointDiagnostic>) {
    for d in extra {
        match diagnostics.binary_search_by_key(&d.ref_index, |x| x.ref_index) {
            Ok(i) => diagnostics[i].issues.extend(d.issues),
            Err(i) => diagnostics.insert(i, d),
        }
    }
}

/// Reference poses of the TCP in the robot base frame
/// ([`ReferencePath::poses_in_base`], the one definition).
pub fn reference_in_base(reference: &ReferencePath) -> Vec<Isometry3<f64>> {
    reference.poses_in_base()
}

fn weighted_distance(a: &Joints, b: &Joints, w: &[f64; N_JOINTS]) -> f64 {
    (0..N_JOINTS).map(|j| w[j] * (a[j] - b[j]).abs()).sum()
}

/// Singularity measure below which a point is reported as near-singular.
pub const NEAR_SINGULAR_WARNING: f64 = 0.02;

/// The paper's MOVE baseline: per-point closed-form IK inside the joint limits, choosing
/// the solution nearest (weighted |Δq|) to the previous point's (the first point: nearest
/// to `seed_joints_deg`). Timing: the reference arc length at the print / link speed,
/// with no regard to joint limits; velocities are finite differences.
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
    let targets = reference_in_base(reference);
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
                let best = sols
                    .iter()
                    .min_by(|a, b| {
                        weighted_distance(&a.q_rad, &prev, &params.joint_weights)
                            .total_cmp(&weighted_distance(&b.q_rad, &prev, &params.joint_weights))
                    })
                    .copied();
                if let Some(best) = best {
                    let cfg = best.config.to_string();
                    if let Some(pc) = &prev_config {
                        if *pc != cfg {
                            issues.push(PointIssue::BranchChange {
                                from: pc.clone(),
                                to: cfg.clone(),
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
                    prev_config = Some(cfg);
                    prev = best.q_rad;
                    have_any = true;
                }
            }
            Err(e @ KinematicsError::NoSolutionWithinLimits { .. }) => {
                first_problem.get_or_insert((i, e.to_string()));
                issues.push(PointIssue::JointLimit {
                    reason: e.to_string(),
                });
            }
            Err(e) => {
                first_problem.get_or_insert((i, e.to_string()));
                issues.push(PointIssue::OutOfReach {
                    reason: e.to_string(),
                });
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
    })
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
    let turn_rad = rotation_between(&prev.rotation, &p.rotation);
    (ds_mm / params.link_speed_mm_s)
        .max(turn_rad.to_degrees() / params.link_rotation_speed_deg_s)
        .max(1e-3)
}

/// Angle between two rotation matrices (row-major), rad.
fn rotation_between(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> f64 {
    // trace(Aᵀ·B) = Σ a_ij·b_ij = 1 + 2·cos θ
    let tr: f64 = (0..3)
        .flat_map(|r| (0..3).map(move |c| (r, c)))
        .map(|(r, c)| a[r][c] * b[r][c])
        .sum();
    ((tr - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
}

/// Build `traj.json` from joint values at given times; velocities by central differences
/// (one-sided at the ends). Point k carries `ref_index = k`.
pub fn timed_trajectory(robot: &Robot, q_path: &[Joints], times: &[f64]) -> JointTrajectory {
    let n = q_path.len().min(times.len());
    let mut points = Vec::with_capacity(n);
    for k in 0..n {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        let dt = times[b] - times[a];
        let v: Joints = std::array::from_fn(|j| {
            if dt > 0.0 {
                (q_path[b][j] - q_path[a][j]) / dt
            } else {
                0.0
            }
        });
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

/// The planning methods of `uv_print plan` that live in this crate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    Move,
    Ga,
    Pso,
    Optimal,
}

impl Method {
    /// Every variant, for parsing and messages.
    pub const ALL: [Method; 4] = [Method::Move, Method::Ga, Method::Pso, Method::Optimal];

    /// Parse a [`Method::name`].
    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == s)
    }

    pub fn name(self) -> &'static str {
        match self {
            Method::Move => "move",
            Method::Ga => "ga",
            Method::Pso => "pso",
            Method::Optimal => "optimal",
        }
    }
}

/// Contents of `params/planner.yaml`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    pub common: PlannerParams,
    pub optimal: optimal::OptimalParams,
    pub fitness: metaheuristic::FitnessParams,
    pub ga: metaheuristic::GaParams,
    pub pso: metaheuristic::PsoParams,
    /// Checks of every plan.
    pub plan: PlanCheckParams,
}

impl PlannerConfig {
    /// Read `params/planner.yaml` (or another file of that shape); unknown keys are errors
    /// naming the key, invalid values name the field and the limit.
    pub fn from_yaml_file(path: &Path) -> Result<Self, PlanError> {
        let err = |reason: String| PlanError::Params {
            path: path.display().to_string(),
            reason,
        };
        let c: PlannerConfig = uv_core::yaml::read(path)?;
        c.common
            .validate()
            .map_err(|r| err(format!("common.{r}")))?;
        let m = c.plan.max_error_mm;
        if !(m.is_finite() && m > 0.0) {
            return Err(err(format!(
                "plan.max_error_mm = {m} must be a positive number of mm"
            )));
        }
        let v = c.plan.min_print_speed_mm_s;
        if !(v.is_finite() && v >= 0.0) {
            return Err(err(format!(
                "plan.min_print_speed_mm_s = {v} must be a non-negative number of mm/s"
            )));
        }
        if c.ga.population < 2 || c.pso.particles < 1 {
            return Err(err(
                "ga.population must be >= 2 and pso.particles >= 1".into()
            ));
        }
        Ok(c)
    }

    /// The shipped `params/planner.yaml`.
    pub fn default_path() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../params/planner.yaml")
    }
}

/// Plan `reference` with `method`; every plan is checked against its reference by forward
/// kinematics and for crawling swaths ([`check_plan`], `plan:` of the planner params).
pub fn plan(
    robot: &Robot,
    tcp: FrameId,
    reference: &ReferencePath,
    method: Method,
    cfg: &PlannerConfig,
) -> Result<Plan, PlanError> {
    let mut p = plan_unchecked(robot, tcp, reference, method, cfg)?;
    let (checked, _) = check_plan(robot, tcp, reference, &p.trajectory, &cfg.plan);
    merge_diagnostics(&mut p.diagnostics, checked);
    Ok(p)
}

fn plan_unchecked(
    robot: &Robot,
    tcp: FrameId,
    reference: &ReferencePath,
    method: Method,
    cfg: &PlannerConfig,
) -> Result<Plan, PlanError> {
    match method {
        Method::Move => {
            let mut p = plan_move(robot, tcp, reference, &cfg.common)?;
            if cfg.common.timing != Timing::Nominal {
                let q: Vec<Joints> = p
                    .trajectory
                    .points
                    .iter()
                    .map(|x| x.positions_rad)
                    .collect();
                let (trajectory, notes) = time_joint_path(robot, reference, &q, cfg)?;
                p.trajectory = trajectory;
                p.notes.extend(notes);
            }
            Ok(p)
        }
        Method::Optimal => optimal::plan_optimal(robot, tcp, reference, &cfg.common, &cfg.optimal),
        Method::Ga | Method::Pso => {
            let seed = plan_move(robot, tcp, reference, &cfg.common)?;
            let q_seed: Vec<Joints> = seed
                .trajectory
                .points
                .iter()
                .map(|p| p.positions_rad)
                .collect();
            let targets = reference_in_base(reference);
            let f = metaheuristic::Fitness::new(robot, tcp, &targets, &q_seed, cfg.fitness.clone());
            let (res, budget) = if method == Method::Ga {
                (
                    metaheuristic::run_ga(&f, &cfg.ga),
                    format!(
                        "population {} × {} generations, seed {}",
                        cfg.ga.population, cfg.ga.generations, cfg.ga.seed
                    ),
                )
            } else {
                (
                    metaheuristic::run_pso(&f, &cfg.pso),
                    format!(
                        "{} particles × {} iterations, seed {}",
                        cfg.pso.particles, cfg.pso.iterations, cfg.pso.seed
                    ),
                )
            };
            let (trajectory, timing_notes) = time_joint_path(robot, reference, &res.path, cfg)?;
            let mut notes = vec![format!(
                "{}: {budget}; {} fitness evaluations; Eq. 28 fitness {:.4} (IK seed {:.4})",
                method.name(),
                res.evaluations,
                res.fitness,
                res.seed_fitness
            )];
            notes.extend(seed.notes);
            notes.extend(timing_notes);
            Ok(Plan {
                trajectory,
                diagnostics: seed.diagnostics,
                notes,
            })
        }
    }
}
