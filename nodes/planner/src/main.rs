//! `planner`: plans KR210 joint trajectories for the print-head reference path.
//!
//! * service `plan_path` (uv_print_msgs/srv/PlanPath): `method` "" = `default_method`;
//!   no poses in the request = the latest `reference_path` (+ `reference_path_print`);
//! * publishes every successful plan, once its reply is sent, on `planned_trajectory`
//!   (trajectory_msgs/JointTrajectory),
//!   just after its `planned_trajectory_info` (uv_print_msgs/PlanInfo: same stamp, the method
//!   and the summary), so the evaluator's `path_metrics` name the method.
//!
//! Methods, every one `uv_print plan` has, through the same registry (`uv_methods`): `move`
//! (the paper's baseline), `ga`, `pso` (the paper's metaheuristics) and `optimal` (the
//! print-grade planner), from `uv_planning`; and the learned policies `gail-sac`
//! (`policy_file`), `sac` (`sac_policy_file`) and `bc` (`bc_policy_file`; `bc-sac` is the
//! same), each loaded once at start-up and rolled out over the reference by `uv_rl::plan` —
//! the pure policy, timed like the other planners
//! (`timing`); its max position/orientation error is in the reply's `message`. A method whose
//! policy file is missing is answered `success = false` with the reason.
//! Every plan is checked by forward kinematics against its reference: one whose points are
//! off it by more than `plan.max_error_mm` (planner params), out of reach, outside the
//! joint limits or without a continuous IK branch is answered `success = false` with the
//! count, the first such point, its source line and the reason.
//!
//! Parameters: `default_method` (gail-sac), `policy_file`, `sac_policy_file`,
//! `bc_policy_file` (default: the shipped policies/windshield_*.safetensors), `planner_params_file`
//! (uv_planning YAML; empty = the shipped params/planner.yaml), `timing` (default: the planner
//! params' `common.timing`, `nominal` as shipped: the paper's timing at the print / link
//! speeds, which starts at speed and which kuka_bridge refuses; `within_limits`: every
//! method's path timed by the print-grade planner's parameterization, from rest to rest, which
//! kuka_bridge streams — `optimal` is always timed so), `robot_params`, `tcp_frame`, plus
//! `service_mapping`. `default_method` and `timing` may also be set while the node runs
//! (`ros2 param set /planner default_method optimal`): the next plan uses them; the others
//! are read at start-up and a run-time set of one is refused with that reason.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use uv_core::reference::ReferencePath;
use uv_kinematics::{FrameId, Robot};
use uv_methods::{Classical, Learned, MethodId, Registry};
use uv_planning::PlannerConfig;
use uv_print_msgs::builtin_interfaces::Time;
use uv_print_msgs::nav_msgs::Path as PathMsg;
use uv_print_msgs::trajectory_msgs::JointTrajectory as JointTrajectoryMsg;
use uv_print_msgs::{PlanInfo, PlanPath, PlanPathRequest, PlanPathResponse, PrintFlags};
use uv_ros_common::latest::LatestReference;
use uv_ros_common::node::{qos_default, qos_latched};
use uv_ros_common::{convert, CommonParams, NodeSpec, RosNode, Waiter};

/// The learned methods: (method, file parameter, shipped policy).
const LEARNED: [(MethodId, &str, &str); 3] = [
    (
        MethodId::GailSac,
        "policy_file",
        "policies/windshield_gail_sac.safetensors",
    ),
    (
        MethodId::Sac,
        "sac_policy_file",
        "policies/windshield_sac.safetensors",
    ),
    (
        MethodId::Bc,
        "bc_policy_file",
        "policies/windshield_bc_sac.safetensors",
    ),
];

struct Planner {
    robot: Robot,
    tcp: FrameId,
    params: PlannerConfig,
    default_method: String,
    /// Every method (uv_methods): the classical ones and the learned policies.
    methods: Registry,
}

impl Planner {
    fn plan(
        &self,
        method: &str,
        reference: &ReferencePath,
    ) -> Result<(JointTrajectoryMsg, String, String), String> {
        let requested = if method.is_empty() {
            self.default_method.as_str()
        } else {
            method
        };
        let planner = self.methods.get(requested).map_err(|e| e.to_string())?;
        let method = planner.id().name();
        let t0 = Instant::now();
        let plan = planner
            .plan(&self.robot, self.tcp, reference, &self.params)
            .map_err(|e| e.to_string())?;
        // verified by forward kinematics before anyone streams it
        if let Some(refusal) = refusal(reference, &plan.diagnostics) {
            return Err(format!("{method}: {refusal}"));
        }
        let traj = &plan.trajectory;
        let duration_s = traj.points.last().map_or(0.0, |p| p.t_s);
        let took_ms = t0.elapsed().as_secs_f64() * 1e3;
        let summary = match plan.policy_errors {
            Some((position_mm, orientation_deg)) => format!(
                "{method}: {} points, {duration_s:.2} s, pure policy max position error {position_mm:.3} mm, max orientation error {orientation_deg:.4}°, planned in {took_ms:.1} ms",
                traj.points.len(),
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
        Ok((
            convert::trajectory_to_msg(traj, Time::now()),
            summary,
            method.to_owned(),
        ))
    }
}

/// Why a plan must not be streamed: points where it does not follow the reference (off
/// the path by more than `plan.max_error_mm`, out of reach, outside the joint limits, no
/// continuous IK branch, a swath that crawls below `plan.min_print_speed_mm_s`). `None`
/// when it follows it (slower swaths are in the message).
fn refusal(
    reference: &ReferencePath,
    diagnostics: &[uv_planning::PointDiagnostic],
) -> Option<String> {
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
    let d = uv_planning::summarize_defects(reference, diagnostics, blocking)?;
    Some(format!(
        "{} points do not follow the reference, the first at point {} (source line {}): {}",
        d.count, d.first, d.source_line, d.what
    ))
}

/// `default_method` at start-up and at run time.
fn check_method(m: &str) -> Result<(), String> {
    match MethodId::parse(m) {
        Some(_) => Ok(()),
        None => Err(format!("expected one of {}", MethodId::names())),
    }
}

/// `timing` at start-up and at run time.
fn parse_timing(t: &str) -> Result<uv_planning::TimingMode, String> {
    uv_planning::TimingMode::parse(t).ok_or_else(|| {
        let names: Vec<&str> = uv_planning::TimingMode::ALL
            .iter()
            .map(|t| t.name())
            .collect();
        format!("expected one of {}", names.join(", "))
    })
}

impl Planner {
    /// A run-time `ros2 param set` that passed [`check_method`] / [`parse_timing`]: the next
    /// plan uses it.
    fn apply(&mut self, name: &str, value: &ros2_client::ParameterValue) {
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

fn run(mut node: RosNode, mut planner: Planner) -> anyhow::Result<()> {
    let mut paths = node.subscription::<PathMsg>("reference_path", &qos_latched())?;
    let mut flags = node.subscription::<PrintFlags>("reference_path_print", &qos_latched())?;
    let info_pub = node.publisher::<PlanInfo>("planned_trajectory_info", &qos_default())?;
    let traj_pub = node.publisher::<JointTrajectoryMsg>("planned_trajectory", &qos_default())?;
    let mut server = node.server::<PlanPath>("plan_path")?;
    let mut waiter = Waiter::new(Duration::from_millis(100))?;
    waiter.register(&mut paths)?;
    waiter.register(&mut flags)?;
    waiter.register(&mut server)?;
    let mut latest = LatestReference::default();
    while !node.shutting_down() {
        waiter.wait();
        for (name, value) in node.parameter_changes() {
            planner.apply(&name, &value);
        }
        latest.poll(&paths, &flags);
        // the reply first, then the topics (the same trajectory), so the caller does not
        // wait for the topic's 0.9 MB to go out
        server.answer_pending_then(
            "plan_path",
            |req| {
                let result = latest
                    .for_request(&req.reference, &req.print)
                    .map_err(|e| e.to_string())
                    .and_then(|r| planner.plan(&req.method, &r));
                match result {
                    Ok((trajectory, message, method)) => {
                        log::info!("plan_path: {message}");
                        let info = PlanInfo {
                            header: trajectory.header.clone(),
                            method,
                            message: message.clone(),
                        };
                        let published = trajectory.clone();
                        let response = PlanPathResponse {
                            success: true,
                            message,
                            trajectory,
                        };
                        (response, Some((info, published)))
                    }
                    Err(message) => {
                        log::warn!("plan_path: {message}");
                        let response = PlanPathResponse {
                            success: false,
                            message,
                            ..Default::default()
                        };
                        (response, None)
                    }
                }
            },
            |published| {
                if let Some((info, trajectory)) = published {
                    // PlanInfo just before its trajectory, as the evaluator expects
                    if let Err(e) = info_pub.publish(info) {
                        log::warn!("publish planned_trajectory_info: {e:?}");
                    }
                    if let Err(e) = traj_pub.publish(trajectory) {
                        log::warn!("publish planned_trajectory: {e:?}");
                    }
                }
            },
        );
    }
    log::info!("shutting down");
    Ok(())
}

fn main_inner() -> anyhow::Result<()> {
    let (spec, mut params) = NodeSpec::from_args("planner", std::env::args().skip(1))?;
    let common = CommonParams::take(&mut params)?;
    let default_method: String = params.get_checked(
        "default_method",
        PlanPathRequest::METHOD_GAIL_SAC.to_owned(),
        |m: &String| check_method(m),
    )?;
    let policy_files: Vec<(MethodId, &'static str, PathBuf)> = LEARNED
        .iter()
        .map(|(method, param, shipped)| {
            params
                .get(param, uv_ros_common::repo_path(shipped))
                .map(|f| (*method, *param, f))
        })
        .collect::<Result<_, _>>()?;
    let planner_file: PathBuf = params.get("planner_params_file", PathBuf::new())?;
    let planner_params = if planner_file.as_os_str().is_empty() {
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
    let mut planner_params = planner_params;
    let timing: String = params.get_checked(
        "timing",
        planner_params.common.timing.name().to_owned(),
        |t: &String| parse_timing(t).map(|_| ()),
    )?;
    if let Some(t) = uv_planning::TimingMode::parse(&timing) {
        planner_params.common.timing = t;
    }
    let robot = params.robot_model()?;
    let tcp = params.tcp_frame(&robot)?;
    // batch-1 inference beside DDS threads: one libtorch thread
    uv_rl::set_torch_threads(1);
    // a policy file that exists but does not load is a bad parameter: refuse to start
    let mut learned = Vec::new();
    for (method, param, file) in policy_files {
        learned.push(
            Learned::load_parameter(method, &file, param)
                .map_err(|e| params.invalid(param, e.to_string()))?,
        );
    }
    // what a run-time `ros2 param set` may change: the next plan's default method and timing
    let declared = params
        .finish()?
        .settable("default_method", |v| {
            check_method(uv_ros_common::params::string_value(v)?)
        })
        .settable("timing", |v| {
            parse_timing(uv_ros_common::params::string_value(v)?).map(|_| ())
        });
    for l in &learned {
        match &l.policy {
            Ok(p) => log::info!(
                "{} policy {} ({})",
                l.method.name(),
                l.file.display(),
                uv_rl::plan::describe(&p.meta)
            ),
            Err(why) if MethodId::parse(&default_method) == Some(l.method) => {
                log::warn!("default_method {}: {why}", l.method.name())
            }
            Err(_) => {}
        }
    }
    let mut planners: Vec<Box<dyn uv_methods::Planner>> = uv_planning::Method::ALL
        .into_iter()
        .map(|m| Box::new(Classical(m)) as Box<dyn uv_methods::Planner>)
        .collect();
    planners.extend(
        learned
            .into_iter()
            .map(|l| Box::new(l) as Box<dyn uv_methods::Planner>),
    );
    let node = RosNode::start(spec, common, declared).context("start the node")?;
    run(
        node,
        Planner {
            robot,
            tcp,
            params: planner_params,
            default_method,
            methods: Registry::from_planners(planners),
        },
    )
}

fn main() -> std::process::ExitCode {
    uv_ros_common::exit_on_error("planner", main_inner())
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
