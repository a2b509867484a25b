//! `evaluator`: scores joint trajectories against the reference path with `uv_metrics`.
//!
//! * subscribes `reference_path` (+ `reference_path_print`, latched) and
//!   `planned_trajectory`; publishes `path_metrics` (uv_print_msgs/PathMetrics) for every
//!   planned trajectory;
//! * service `evaluate_path` (uv_print_msgs/srv/EvaluatePath).
//!
//! Parameters: `robot_params` (robot YAML, default params/robot.yaml), `tcp_frame` (tcp),
//! plus `service_mapping`.

use std::time::{Duration, Instant};

use anyhow::Context as _;
use uv_core::reference::ReferencePath;
use uv_kinematics::{FrameId, Robot};
use uv_print_msgs::builtin_interfaces::Time;
use uv_print_msgs::nav_msgs::Path as PathMsg;
use uv_print_msgs::std_msgs::Header;
use uv_print_msgs::trajectory_msgs::JointTrajectory as JointTrajectoryMsg;
use uv_print_msgs::{EvaluatePath, EvaluatePathResponse, PathMetrics, PlanInfo, PrintFlags};
use uv_ros_common::latest::LatestReference;
use uv_ros_common::node::{qos_default, qos_latched};
use uv_ros_common::{convert, CommonParams, NodeSpec, RosNode, Waiter};

struct Scorer {
    robot: Robot,
    tcp: FrameId,
}

impl Scorer {
    fn score(
        &self,
        reference: &ReferencePath,
        traj: &JointTrajectoryMsg,
        method: &str,
    ) -> Result<PathMetrics, String> {
        let t = convert::trajectory_from_msg(traj).map_err(|e| e.to_string())?;
        t.check_joint_names("trajectory", &self.robot.joint_names())
            .map_err(|e| e.to_string())?;
        let evaluation = uv_metrics::evaluate(&self.robot, self.tcp, reference, &t)
            .map_err(|e| e.to_string())?;
        let header = Header {
            stamp: Time::now(),
            frame_id: convert::BASE_FRAME.to_owned(),
        };
        Ok(convert::metrics_to_msg(&evaluation.metrics, header, method))
    }
}

/// How long a planned trajectory waits for its `planned_trajectory_info` (a few Waiter ticks).
const INFO_WAIT: Duration = Duration::from_millis(500);

/// The last few `planned_trajectory_info` messages: the method of a planned trajectory is
/// the one whose stamp equals the trajectory's (the planner publishes it just before).
#[derive(Default)]
struct PlanMethods(std::collections::VecDeque<PlanInfo>);

impl PlanMethods {
    /// More than the plans that can be in flight at once.
    const KEEP: usize = 16;

    fn push(&mut self, info: PlanInfo) {
        if self.0.len() == Self::KEEP {
            self.0.pop_front();
        }
        self.0.push_back(info);
    }

    /// The method of the trajectory stamped `stamp`, "" when no info names it (a
    /// trajectory from another publisher, or its info was lost).
    fn method_of(&self, stamp: &Time) -> &str {
        self.0
            .iter()
            .rev()
            .find(|i| i.header.stamp == *stamp)
            .map_or("", |i| i.method.as_str())
    }
}

fn run(mut node: RosNode, scorer: Scorer) -> anyhow::Result<()> {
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
    let mut latest = LatestReference::default();
    let mut methods = PlanMethods::default();
    let mut waiting: Vec<(JointTrajectoryMsg, Instant)> = Vec::new();
    while !node.shutting_down() {
        waiter.wait();
        latest.poll(&paths, &flags);
        while let Ok(Some((traj, _))) = trajs.take() {
            waiting.push((traj, Instant::now()));
        }
        while let Ok(Some((info, _))) = infos.take() {
            methods.push(info);
        }
        // DDS keeps no order between the two topics: a trajectory waits up to
        // INFO_WAIT for its info, then is scored without a method
        let mut still = Vec::new();
        for (traj, since) in waiting.drain(..) {
            let method = methods.method_of(&traj.header.stamp);
            if method.is_empty() && since.elapsed() < INFO_WAIT {
                still.push((traj, since));
                continue;
            }
            let result = latest
                .get()
                .map_err(|e| e.to_string())
                .and_then(|r| scorer.score(r, &traj, method));
            match result {
                Ok(m) => {
                    log::info!(
                        "planned_trajectory ({}): {} points, max position error {:.3} mm, smoothness {:.4}",
                        if method.is_empty() { "method unknown" } else { method },
                        traj.points.len(),
                        m.max_position_error_mm,
                        m.joint_smoothness
                    );
                    if let Err(e) = metrics_pub.publish(m) {
                        log::warn!("publish path_metrics: {e:?}");
                    }
                }
                Err(e) => log::warn!("planned_trajectory not scored: {e}"),
            }
        }
        waiting = still;
        server.answer_pending("evaluate_path", |req| {
            let result = latest
                .for_request(&req.reference, &req.print)
                .map_err(|e| e.to_string())
                .and_then(|r| scorer.score(&r, &req.trajectory, ""));
            match result {
                Ok(metrics) => EvaluatePathResponse {
                    success: true,
                    message: format!(
                        "{} samples, {} compared",
                        metrics.trajectory_samples, metrics.compared_points
                    ),
                    metrics,
                },
                Err(message) => {
                    log::warn!("evaluate_path: {message}");
                    EvaluatePathResponse {
                        success: false,
                        message,
                        ..Default::default()
                    }
                }
            }
        });
    }
    log::info!("shutting down");
    Ok(())
}

fn main_inner() -> anyhow::Result<()> {
    let (spec, mut params) = NodeSpec::from_args("evaluator", std::env::args().skip(1))?;
    let common = CommonParams::take(&mut params)?;
    let robot = params.robot_model()?;
    let tcp = params.tcp_frame(&robot)?;
    // every parameter is read at start-up: a run-time set is refused with that reason
    let declared = params.finish()?;
    let node = RosNode::start(spec, common, declared).context("start the node")?;
    run(node, Scorer { robot, tcp })
}

fn main() -> std::process::ExitCode {
    uv_ros_common::exit_on_error("evaluator", main_inner())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn info(sec: i32, method: &str) -> PlanInfo {
        PlanInfo {
            header: Header {
                stamp: Time { sec, nanosec: 5 },
                frame_id: String::new(),
            },
            method: method.into(),
            message: String::new(),
        }
    }

    #[test]
    fn a_trajectory_gets_the_method_of_the_info_with_its_stamp() {
        let mut m = PlanMethods::default();
        m.push(info(1, "move"));
        m.push(info(2, "gail-sac"));
        let stamp = |sec| Time { sec, nanosec: 5 };
        assert_eq!(m.method_of(&stamp(1)), "move");
        assert_eq!(m.method_of(&stamp(2)), "gail-sac");
        assert_eq!(m.method_of(&stamp(3)), "");
        for k in 0..PlanMethods::KEEP as i32 {
            m.push(info(10 + k, "optimal"));
        }
        // the oldest are forgotten
        assert_eq!(m.method_of(&stamp(1)), "");
        assert_eq!(m.method_of(&stamp(10)), "optimal");
    }
}
