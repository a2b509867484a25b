//! The `evaluator` node's logic, without DDS, so that it is tested by replay (messages and
//! requests fed in-process with their arrival times, what it would publish checked):
//!
//! * [`Scorer`]: a trajectory message scored against a reference path (uv_metrics);
//! * [`EvaluatorNode`]: the latest reference path, `planned_trajectory_info` and
//!   `planned_trajectory` messages and `evaluate_path` requests in; `path_metrics` and
//!   replies out.

use std::time::{Duration, Instant};

use uv_core::reference::ReferencePath;
use uv_kinematics::{FrameId, Robot};
use uv_print_msgs::builtin_interfaces::Time;
use uv_print_msgs::std_msgs::Header;
use uv_print_msgs::trajectory_msgs::JointTrajectory as JointTrajectoryMsg;
use uv_print_msgs::{EvaluatePathRequest, EvaluatePathResponse, PathMetrics, PlanInfo};
use uv_ros_common::convert::{self, ConvertError};
use uv_ros_common::latest::{LatestReference, ReferenceError};
use uv_ros_common::Params;

/// Why a trajectory is not scored; its text is the reply's `message` or the log line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScoreError {
    /// No usable reference path.
    #[error(transparent)]
    Reference(#[from] ReferenceError),
    /// The message is not a trajectory of finite values with increasing times.
    #[error(transparent)]
    Message(#[from] ConvertError),
    /// Its joints are not the robot model's.
    #[error(transparent)]
    Joints(#[from] uv_core::CoreError),
    /// The evaluator refused it (uv_metrics).
    #[error(transparent)]
    Metrics(#[from] uv_metrics::MetricsError),
}

/// The robot model trajectories are scored with.
#[derive(Debug)]
pub struct Scorer {
    robot: Robot,
    tcp: FrameId,
}

impl Scorer {
    /// `robot_params` and `tcp_frame`.
    pub fn from_params(params: &mut Params) -> anyhow::Result<Scorer> {
        let robot = params.robot_model()?;
        let tcp = params.tcp_frame(&robot)?;
        Ok(Scorer { robot, tcp })
    }

    /// `traj` against `reference`; the metrics stamped `stamp` and named `method`.
    pub fn score(
        &self,
        reference: &ReferencePath,
        traj: &JointTrajectoryMsg,
        method: &str,
        stamp: Time,
    ) -> Result<PathMetrics, ScoreError> {
        let t = convert::trajectory_from_msg(traj)?;
        t.check_joint_names("trajectory", &self.robot.joint_names())?;
        let evaluation = uv_metrics::evaluate(&self.robot, self.tcp, reference, &t)?;
        let header = Header {
            stamp,
            frame_id: convert::BASE_FRAME.to_owned(),
        };
        Ok(convert::metrics_to_msg(&evaluation.metrics, header, method))
    }
}

/// How long a planned trajectory waits for its `planned_trajectory_info` (a few Waiter ticks).
pub const INFO_WAIT: Duration = Duration::from_millis(500);

/// The last few `planned_trajectory_info` messages: the method of a planned trajectory is
/// the one whose stamp equals the trajectory's (the planner publishes it just before).
#[derive(Debug, Default)]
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

/// The node's whole state between DDS and the scorer.
#[derive(Debug)]
pub struct EvaluatorNode {
    scorer: Scorer,
    /// The latest `reference_path` (+ `reference_path_print`).
    pub latest: LatestReference,
    methods: PlanMethods,
    /// Planned trajectories waiting for their info, with their arrival time.
    waiting: Vec<(JointTrajectoryMsg, Instant)>,
}

impl EvaluatorNode {
    /// No reference path, nothing waiting.
    pub fn new(scorer: Scorer) -> EvaluatorNode {
        EvaluatorNode {
            scorer,
            latest: LatestReference::default(),
            methods: PlanMethods::default(),
            waiting: Vec::new(),
        }
    }

    /// A `planned_trajectory_info` arrived.
    pub fn on_plan_info(&mut self, info: PlanInfo) {
        self.methods.push(info);
    }

    /// A `planned_trajectory` arrived at `now`: it is scored by [`EvaluatorNode::due`].
    pub fn on_trajectory(&mut self, traj: JointTrajectoryMsg, now: Instant) {
        self.waiting.push((traj, now));
    }

    /// The `path_metrics` due at `now`: every waiting trajectory whose info has arrived,
    /// or that waited [`INFO_WAIT`] for it (scored without a method: DDS keeps no order
    /// between the two topics). A trajectory that cannot be scored is logged and dropped.
    pub fn due(&mut self, now: Instant, stamp: Time) -> Vec<PathMetrics> {
        let mut out = Vec::new();
        let mut still = Vec::new();
        for (traj, since) in std::mem::take(&mut self.waiting) {
            let method = self.methods.method_of(&traj.header.stamp);
            if method.is_empty() && now.saturating_duration_since(since) < INFO_WAIT {
                still.push((traj, since));
                continue;
            }
            let result = self
                .latest
                .get()
                .map_err(ScoreError::from)
                .and_then(|r| self.scorer.score(r, &traj, method, stamp));
            match result {
                Ok(m) => {
                    log::info!(
                        "planned_trajectory ({}): {} points, max position error {:.3} mm, smoothness {:.4}",
                        if method.is_empty() { "method unknown" } else { method },
                        traj.points.len(),
                        m.max_position_error_mm,
                        m.joint_smoothness
                    );
                    out.push(m);
                }
                Err(e) => log::warn!("planned_trajectory not scored: {e}"),
            }
        }
        self.waiting = still;
        out
    }

    /// Answers `evaluate_path`: the request's trajectory against its own path, else the
    /// latest `reference_path`.
    pub fn on_evaluate_request(
        &mut self,
        req: &EvaluatePathRequest,
        stamp: Time,
    ) -> EvaluatePathResponse {
        let result = self
            .latest
            .for_request(&req.reference, &req.print)
            .map_err(ScoreError::from)
            .and_then(|r| self.scorer.score(&r, &req.trajectory, "", stamp));
        match result {
            Ok(metrics) => EvaluatePathResponse {
                success: true,
                message: format!(
                    "{} samples, {} compared",
                    metrics.trajectory_samples, metrics.compared_points
                ),
                metrics,
            },
            Err(e) => {
                let message = e.to_string();
                log::warn!("evaluate_path: {message}");
                EvaluatePathResponse {
                    success: false,
                    message,
                    ..Default::default()
                }
            }
        }
    }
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
