//! The `planner` node's logic, without DDS, so that it is tested by replay (messages and
//! requests fed in-process, the reply and what it would publish checked):
//!
//! * [`PlanService::from_params`]: the node's parameters, its robot model and every method of
//!   the registry (the learned policies loaded once);
//! * [`PlannerNode`]: the latest reference path, run-time parameter sets and `plan_path`
//!   requests in; the reply and the plan to publish on `planned_trajectory_info` /
//!   `planned_trajectory` out.

use std::path::PathBuf;
use std::time::Instant;

use ros2_client::ParameterValue;
use uv_core::reference::ReferencePath;
use uv_kinematics::{FrameId, Robot};
use uv_methods::{Classical, Learned, MethodError, MethodId, Registry};
use uv_planning::{DefectSummary, PlannerConfig};
use uv_print_msgs::builtin_interfaces::Time;
use uv_print_msgs::trajectory_msgs::JointTrajectory as JointTrajectoryMsg;
use uv_print_msgs::{PlanInfo, PlanPathRequest, PlanPathResponse};
use uv_ros_common::latest::{LatestReference, ReferenceError};
use uv_ros_common::params::Declared;
use uv_ros_common::{convert, Params};

/// The learned methods and the parameter naming each one's policy file (default: the
/// method's shipped policy, [`MethodId::shipped_policy`]).
const LEARNED: [(MethodId, &str); 3] = [
    (MethodId::GailSac, "policy_file"),
    (MethodId::Sac, "sac_policy_file"),
    (MethodId::Bc, "bc_policy_file"),
];

/// The robot model, the planner parameters and every method.
#[derive(Debug)]
pub struct PlanService {
    robot: Robot,
    tcp: FrameId,
    params: PlannerConfig,
    default_method: String,
    /// Every method (uv_methods): the classical ones and the learned policies.
    methods: Registry,
}

/// Why `plan_path` is answered `success = false`; its text is the reply's `message`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanRefusal {
    /// No usable reference path (none received, or the latest or the request's own
    /// cannot be converted).
    #[error(transparent)]
    Reference(#[from] ReferenceError),
    /// An unknown method, a learned one without its policy, or the planner failed.
    #[error(transparent)]
    Method(#[from] MethodError),
    /// The plan does not follow the reference: it must not be streamed.
    #[error("{method}: {} points do not follow the reference, the first at point {} (source line {}): {}", .defects.count, .defects.first, .defects.source_line, .defects.what)]
    Defects {
        /// The method that planned it.
        method: &'static str,
        /// The points off the path, out of reach, outside the limits, without a
        /// continuous IK branch or too slow.
        defects: DefectSummary,
    },
}

/// A successful plan: its trajectory message, the reply's summary and the method's name.
#[derive(Debug, Clone)]
pub struct PlanOutput {
    /// The trajectory, stamped as asked.
    pub trajectory: JointTrajectoryMsg,
    /// One line: points, duration, diagnostics or policy errors, planning time.
    pub summary: String,
    /// The method that planned it (`default_method` for an empty request).
    pub method: String,
}

impl PlanService {
    /// Plans `reference` with `method` ("" = `default_method`), checks the plan against
    /// the reference and stamps its trajectory `stamp`.
    pub fn plan(
        &self,
        method: &str,
        reference: &ReferencePath,
        stamp: Time,
    ) -> Result<PlanOutput, PlanRefusal> {
        let requested = if method.is_empty() {
            self.default_method.as_str()
        } else {
            method
        };
        let planner = self.methods.get(requested)?;
        let method = planner.id().name();
        let t0 = Instant::now();
        let plan = planner.plan(&self.robot, self.tcp, reference, &self.params)?;
        // verified by forward kinematics before anyone streams it
        if let Some(defects) = blocking_defects(reference, &plan.diagnostics) {
            return Err(PlanRefusal::Defects { method, defects });
        }
        let traj = &plan.trajectory;
        let duration_s = traj.points.last().map_or(0.0, |p| p.t_s);
        let took_ms = t0.elapsed().as_secs_f64() * 1e3;
        let summary = match &plan.policy_figures {
            Some(figures) => format!(
                "{method}: {} points, {duration_s:.2} s, pure policy max position error {:.3} mm, max orientation error {:.4}°, planned in {took_ms:.1} ms",
                traj.points.len(),
                figures.max_position_error_mm,
                figures.max_orientation_error_deg,
            ),
            None => {
                let mut s = format!(
                    "{method}: {} points, {duration_s:.2} s, {} points with diagnostics, planned in {took_ms:.1} ms",
                    traj.points.len(),
                    plan.diagnostics.len(),
                );
                for n in &plan.notes {
                    s.push_str("; ");
                    s.push_str(n);
                }
                s
            }
        };
        Ok(PlanOutput {
            trajectory: convert::trajectory_to_msg(traj, stamp),
            summary,
            method: method.to_owned(),
        })
    }

    /// A run-time `ros2 param set` that passed [`check_method`] / [`parse_timing`]: the next
    /// plan uses it.
    pub fn apply(&mut self, name: &str, value: &ParameterValue) {
        let Ok(text) = uv_ros_common::params::string_value(value) else {
            return;
        };
        match name {
            "default_method" => self.default_method = text.to_owned(),
            "timing" => {
                if let Ok(t) = parse_timing(text) {
                    self.params.common.timing = t;
                }
            }
            _ => return,
        }
        log::info!("parameter {name} = {text} (from now on)");
    }
}

/// Why a plan must not be streamed: points where it does not follow the reference (off
/// the path by more than `plan.max_error_mm`, out of reach, outside the joint limits, no
/// continuous IK branch, a swath that crawls below `plan.min_print_speed_mm_s`). `None`
/// when it follows it (slower swaths are in the message).
fn blocking_defects(
    reference: &ReferencePath,
    diagnostics: &[uv_planning::PointDiagnostic],
) -> Option<DefectSummary> {
    use uv_planning::PointIssue as I;
    let blocking = |i: &I| {
        matches!(
            i,
            I::OffPath { .. }
                | I::OutOfReach { .. }
                | I::JointLimit { .. }
                | I::BranchJump { .. }
                | I::TooSlow { .. }
        )
    };
    uv_planning::summarize_defects(reference, diagnostics, blocking)
}

/// `default_method` at start-up and at run time.
pub fn check_method(m: &str) -> Result<(), String> {
    match MethodId::parse(m) {
        Some(_) => Ok(()),
        None => Err(format!("expected one of {}", MethodId::names())),
    }
}

/// `timing` at start-up and at run time.
pub fn parse_timing(t: &str) -> Result<uv_planning::TimingMode, String> {
    uv_planning::TimingMode::parse(t).ok_or_else(|| {
        let names: Vec<&str> = uv_planning::TimingMode::ALL
            .iter()
            .map(|t| t.name())
            .collect();
        format!("expected one of {}", names.join(", "))
    })
}

/// What a run-time `ros2 param set` may change: the next plan's default method and timing.
pub fn settable(declared: Declared) -> Declared {
    declared
        .settable("default_method", |v| {
            check_method(uv_ros_common::params::string_value(v)?)
        })
        .settable("timing", |v| {
            parse_timing(uv_ros_common::params::string_value(v)?).map(|_| ())
        })
}

/// `planner_params_file` (empty: the shipped params/planner.yaml, or the built-in
/// defaults where it is absent), then `timing` over its `common.timing`.
fn planner_config(params: &mut Params) -> anyhow::Result<PlannerConfig> {
    let planner_file: PathBuf = params.get("planner_params_file", PathBuf::new())?;
    let mut config = if planner_file.as_os_str().is_empty() {
        let shipped = PlannerConfig::default_path();
        if shipped.is_file() {
            PlannerConfig::from_yaml_file(&shipped)
                .map_err(|e| params.invalid("planner_params_file", e.to_string()))?
        } else {
            PlannerConfig::default()
        }
    } else {
        PlannerConfig::from_yaml_file(&planner_file)
            .map_err(|e| params.invalid("planner_params_file", e.to_string()))?
    };
    // `timing` overrides the planner params' common.timing (uv_planning::TimingMode)
    let timing: String = params.get_checked(
        "timing",
        config.common.timing.name().to_owned(),
        |t: &String| parse_timing(t).map(|_| ()),
    )?;
    if let Some(t) = uv_planning::TimingMode::parse(&timing) {
        config.common.timing = t;
    }
    Ok(config)
}

/// The learned policies of `policy_file`, `sac_policy_file` and `bc_policy_file`: a file
/// that exists but does not load is a bad parameter; a missing one is kept as the reason
/// its method answers `success = false` (logged at start-up when it is the default).
fn learned_methods(params: &mut Params, default_method: &str) -> anyhow::Result<Vec<Learned>> {
    let policy_files: Vec<(MethodId, &'static str, PathBuf)> = LEARNED
        .iter()
        .map(|(method, param)| {
            // every LEARNED method is a learned one, so it has a shipped policy
            let shipped = uv_ros_common::repo_path(method.shipped_policy().unwrap_or_default());
            params.get(param, shipped).map(|f| (*method, *param, f))
        })
        .collect::<Result<_, _>>()?;
    // batch-1 inference beside DDS threads: one libtorch thread
    uv_rl::set_torch_threads(1);
    let mut learned = Vec::new();
    for (method, param, file) in policy_files {
        learned.push(
            Learned::load_parameter(method, &file, param)
                .map_err(|e| params.invalid(param, e.to_string()))?,
        );
    }
    for l in &learned {
        match &l.policy {
            Ok(p) => log::info!(
                "{} policy {} ({})",
                l.method.name(),
                l.file.display(),
                uv_rl::plan::describe(&p.meta)
            ),
            Err(why) if MethodId::parse(default_method) == Some(l.method) => {
                log::warn!("default_method {}: {why}", l.method.name())
            }
            Err(_) => {}
        }
    }
    Ok(learned)
}

impl PlanService {
    /// `default_method`, the policy files, `planner_params_file`, `timing`, `robot_params`
    /// and `tcp_frame`, each checked, every method in the registry.
    pub fn from_params(params: &mut Params) -> anyhow::Result<PlanService> {
        let default_method: String = params.get_checked(
            "default_method",
            PlanPathRequest::METHOD_GAIL_SAC.to_owned(),
            |m: &String| check_method(m),
        )?;
        let learned = learned_methods(params, &default_method)?;
        let planner_params = planner_config(params)?;
        let robot = params.robot_model()?;
        let tcp = params.tcp_frame(&robot)?;
        let mut planners: Vec<Box<dyn uv_methods::Planner>> = uv_planning::Method::ALL
            .into_iter()
            .map(|m| Box::new(Classical(m)) as Box<dyn uv_methods::Planner>)
            .collect();
        planners.extend(
            learned
                .into_iter()
                .map(|l| Box::new(l) as Box<dyn uv_methods::Planner>),
        );
        Ok(PlanService {
            robot,
            tcp,
            params: planner_params,
            default_method,
            methods: Registry::from_planners(planners),
        })
    }
}

/// A plan to publish once its reply is out: `planned_trajectory_info` just before its
/// `planned_trajectory`, the same stamp.
#[derive(Debug, Clone)]
pub struct Publish {
    /// `planned_trajectory_info`.
    pub info: PlanInfo,
    /// `planned_trajectory`.
    pub trajectory: JointTrajectoryMsg,
}

/// The node's whole state between DDS and the planners.
#[derive(Debug)]
pub struct PlannerNode {
    /// The methods and their settings.
    pub planner: PlanService,
    /// The latest `reference_path` (+ `reference_path_print`).
    pub latest: LatestReference,
}

impl PlannerNode {
    /// No reference path yet.
    pub fn new(planner: PlanService) -> PlannerNode {
        PlannerNode {
            planner,
            latest: LatestReference::default(),
        }
    }

    /// Answers `plan_path`: the request's own path, else the latest `reference_path`,
    /// planned and checked; the trajectory stamped `stamp`. A success also says what to
    /// publish.
    pub fn on_plan_request(
        &mut self,
        req: &PlanPathRequest,
        stamp: Time,
    ) -> (PlanPathResponse, Option<Publish>) {
        let result = self
            .latest
            .for_request(&req.reference, &req.print)
            .map_err(PlanRefusal::from)
            .and_then(|r| self.planner.plan(&req.method, &r, stamp));
        match result {
            Ok(out) => {
                log::info!("plan_path: {}", out.summary);
                let publish = Publish {
                    info: PlanInfo {
                        header: out.trajectory.header.clone(),
                        method: out.method,
                        message: out.summary.clone(),
                    },
                    trajectory: out.trajectory.clone(),
                };
                let response = PlanPathResponse {
                    success: true,
                    message: out.summary,
                    trajectory: out.trajectory,
                };
                (response, Some(publish))
            }
            Err(refusal) => {
                let message = refusal.to_string();
                log::warn!("plan_path: {message}");
                let response = PlanPathResponse {
                    success: false,
                    message,
                    ..Default::default()
                };
                (response, None)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_plan_path_method_constant_names_a_registered_method() {
        let constants = [
            PlanPathRequest::METHOD_MOVE,
            PlanPathRequest::METHOD_GA,
            PlanPathRequest::METHOD_PSO,
            PlanPathRequest::METHOD_OPTIMAL,
            PlanPathRequest::METHOD_GAIL_SAC,
            PlanPathRequest::METHOD_SAC,
            PlanPathRequest::METHOD_BC,
        ];
        let ids: Vec<MethodId> = constants
            .iter()
            .map(|c| MethodId::parse(c).expect("a method"))
            .collect();
        assert_eq!(ids, MethodId::ALL);
        assert!(check_method("bc-sac").is_ok());
        let e = check_method("dance").unwrap_err();
        assert_eq!(
            e,
            "expected one of move, ga, pso, optimal, gail-sac, sac, bc"
        );
    }
}
