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

//!
//! The logic is the library's [`planner::PlannerNode`]; this loop only moves its messages,
//! requests and parameter sets over DDS.

use std::time::Duration;

use planner::{PlanService, PlannerNode, Publish};
use uv_print_msgs::builtin_interfaces::Time;
use uv_print_msgs::nav_msgs::Path as PathMsg;
use uv_print_msgs::trajectory_msgs::JointTrajectory as JointTrajectoryMsg;
use uv_print_msgs::{PlanInfo, PlanPath, PrintFlags};
use uv_ros_common::node::{qos_default, qos_latched};
use uv_ros_common::params::Declared;
use uv_ros_common::runner::NodeProgram;
use uv_ros_common::{Params, RosNode, Waiter};

struct Program(PlanService);

impl NodeProgram for Program {
    const NAME: &'static str = "planner";

    fn configure(params: &mut Params) -> anyhow::Result<Program> {
        PlanService::from_params(params).map(Program)
    }

    fn settable(declared: Declared) -> Declared {
        planner::settable(declared)
    }

    fn run(self, mut node: RosNode) -> anyhow::Result<()> {
        let mut paths = node.subscription::<PathMsg>("reference_path", &qos_latched())?;
        let mut flags = node.subscription::<PrintFlags>("reference_path_print", &qos_latched())?;
        let info_pub = node.publisher::<PlanInfo>("planned_trajectory_info", &qos_default())?;
        let traj_pub =
            node.publisher::<JointTrajectoryMsg>("planned_trajectory", &qos_default())?;
        let mut server = node.server::<PlanPath>("plan_path")?;
        let mut waiter = Waiter::new(Duration::from_millis(100))?;
        waiter.register(&mut paths)?;
        waiter.register(&mut flags)?;
        waiter.register(&mut server)?;
        let mut logic = PlannerNode::new(self.0);
        while !node.shutting_down() {
            waiter.wait();
            for (name, value) in node.parameter_changes() {
                logic.planner.apply(&name, &value);
            }
            logic.latest.poll(&paths, &flags);
            // the reply first, then the topics (the same trajectory), so the caller does not
            // wait for the topic's 0.9 MB to go out
            server.answer_pending_then(
                "plan_path",
                |req| logic.on_plan_request(&req, Time::now()),
                |published: Option<Publish>| {
                    if let Some(p) = published {
                        // PlanInfo just before its trajectory, as the evaluator expects
                        if let Err(e) = info_pub.publish(p.info) {
                            log::warn!("publish planned_trajectory_info: {e:?}");
                        }
                        if let Err(e) = traj_pub.publish(p.trajectory) {
                            log::warn!("publish planned_trajectory: {e:?}");
                        }
                    }
                },
            );
        }
        log::info!("shutting down");
        Ok(())
    }
}

fn main() -> std::process::ExitCode {
    uv_ros_common::runner::main::<Program>()
}
