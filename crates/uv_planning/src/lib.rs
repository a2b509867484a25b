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
//!
//! Modules: [`params`] (`params/planner.yaml`), [`diagnostics`] (what a plan says of its
//! points), [`check`] (the FK check of every plan), [`conventional`] (MOVE and the nominal
//! timing), [`metaheuristic`], [`optimal`] (in parts: `branch_graph`, `orientation_smoothing`,
//! `timing_within_limits`), [`timing`] (in parts: `swaths`, `profile`, `segment`,
//! `sampled_limits`); their items are re-exported here.

pub mod check;
pub mod conventional;
pub mod diagnostics;
mod error;
pub mod metaheuristic;
pub mod optimal;
pub mod params;
pub mod timing;

pub use check::*;
pub use conventional::*;
pub use diagnostics::*;
pub use error::PlanError;
pub use params::*;

use uv_core::reference::ReferencePath;
use uv_core::trajectory::JointTrajectory;
use uv_kinematics::{FrameId, Joints, Robot};

/// Time `q_path` (one joint vector per reference point) as `cfg.common.timing` says.
pub fn time_joint_path(
    robot: &Robot,
    reference: &ReferencePath,
    q_path: &[Joints],
    cfg: &PlannerConfig,
) -> Result<(JointTrajectory, Vec<String>), PlanError> {
    match cfg.common.timing {
        TimingMode::Nominal => {
            let times = arc_length_times(reference, &cfg.common);
            Ok((timed_trajectory(robot, q_path, &times), Vec::new()))
        }
        TimingMode::WithinLimits => {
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

/// Singularity measure below which a point is reported as near-singular.
pub const NEAR_SINGULAR_WARNING: f64 = 0.02;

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
            if cfg.common.timing != TimingMode::Nominal {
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
            let targets = reference.poses_in_base();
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
                policy_figures: None,
            })
        }
    }
}
