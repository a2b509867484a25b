//! `evaluator`: scores joint trajectories against the reference path with `uv_metrics`.
//!
//! * subscribes `reference_path` (+ `reference_path_print`, latched) and
//!   `planned_trajectory`; publishes `path_metrics` (uv_print_msgs/PathMetrics) for every
//!   planned trajectory;
//! * service `evaluate_path` (uv_print_msgs/srv/EvaluatePath).
//!
//! Parameters: `robot_params` (robot YAML, default params/robot.yaml), `tcp_frame` (tcp),
//! plus `service_mapping`.

//!
//! The logic is the library's [`evaluator::EvaluatorNode`]; this loop only moves its
//! messages and requests over DDS, with their arrival times.

use std::time::{Duration, Instant};

use evaluator::{EvaluatorNode, Scorer};
use uv_print_msgs::builtin_interfaces::Time;
use uv_print_msgs::nav_msgs::Path as PathMsg;
use uv_print_msgs::trajectory_msgs::JointTrajectory as JointTrajectoryMsg;
use uv_print_msgs::{EvaluatePath, PathMetrics, PlanInfo, PrintFlags};
use uv_ros_common::node::{qos_default, qos_latched};
use uv_ros_common::runner::NodeProgram;
use uv_ros_common::{Params, RosNode, Waiter};

struct Program(Scorer);

impl NodeProgram for Program {
    const NAME: &'static str = "evaluator";

    fn configure(params: &mut Params) -> anyhow::Result<Program> {
        Scorer::from_params(params).map(Program)
    }

    fn run(self, mut node: RosNode) -> anyhow::Result<()> {
        let mut paths = node.subscription::<PathMsg>("reference_path", &qos_latched())?;
        let mut flags = node.subscription::<PrintFlags>("reference_path_print", &qos_latched())?;
        let mut infos = node.subscription::<PlanInfo>("planned_trajectory_info", &qos_default())?;
        let mut trajs =
            node.subscription::<JointTrajectoryMsg>("planned_trajectory", &qos_default())?;
        let metrics_pub = node.publisher::<PathMetrics>("path_metrics", &qos_default())?;
        let mut server = node.server::<EvaluatePath>("evaluate_path")?;
        let mut waiter = Waiter::new(Duration::from_millis(100))?;
        waiter.register(&mut paths)?;
        waiter.register(&mut flags)?;
        waiter.register(&mut infos)?;
        waiter.register(&mut trajs)?;
        waiter.register(&mut server)?;
        let mut logic = EvaluatorNode::new(self.0);
        while !node.shutting_down() {
            waiter.wait();
            logic.latest.poll(&paths, &flags);
            while let Ok(Some((traj, _))) = trajs.take() {
                logic.on_trajectory(traj, Instant::now());
            }
            while let Ok(Some((info, _))) = infos.take() {
                logic.on_plan_info(info);
            }
            for m in logic.due(Instant::now(), Time::now()) {
                if let Err(e) = metrics_pub.publish(m) {
                    log::warn!("publish path_metrics: {e:?}");
                }
            }
            server.answer_pending("evaluate_path", |req| {
                logic.on_evaluate_request(&req, Time::now())
            });
        }
        log::info!("shutting down");
        Ok(())
    }
}

fn main() -> std::process::ExitCode {
    uv_ros_common::runner::main::<Program>()
}
