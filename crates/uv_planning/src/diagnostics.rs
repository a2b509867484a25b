//! What a plan says about itself: the issues of single points (`PointIssue`,
//! `PointDiagnostic`), the plan (`Plan`) and the summary of its defects.

use serde::Serialize;
use uv_core::reference::ReferencePath;
use uv_core::trajectory::JointTrajectory;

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

/// A planned trajectory with its diagnostics: what every method returns (MOVE, GA, PSO and
/// the print-grade planner here; the learned methods through `uv_rl::plan::plan_timed`, with
/// [`Plan::policy_figures`] set).
#[derive(Debug, Clone)]
pub struct Plan {
    /// The timed trajectory (for a learned method: the pure policy's).
    pub trajectory: JointTrajectory,
    /// Only points with at least one issue are listed.
    pub diagnostics: Vec<PointDiagnostic>,
    /// One-line facts about the run (budgets, fitness, lowered speeds).
    pub notes: Vec<String>,
    /// Learned methods only: what the policy's own rollout reached, and the `--refine`
    /// trajectory when asked for.
    pub policy_figures: Option<PolicyFigures>,
}

/// What a learned method's plan says beyond the common [`Plan`].
#[derive(Debug, Clone)]
pub struct PolicyFigures {
    /// The pure policy's largest position error over the reference, mm.
    pub max_position_error_mm: f64,
    /// Its largest orientation error, degrees: the geodesic angle of the error rotation, as
    /// `max_orientation_error_deg` everywhere.
    pub max_orientation_error_deg: f64,
    /// The bounded `--refine` correction's trajectory, reported apart from the pure one.
    pub refined: Option<JointTrajectory>,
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
