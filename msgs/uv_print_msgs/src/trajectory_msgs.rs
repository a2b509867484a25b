//! `trajectory_msgs`: JointTrajectory, JointTrajectoryPoint.

use crate::builtin_interfaces::Duration;
use crate::std_msgs::Header;

ros_msg! {
    /// `trajectory_msgs/JointTrajectoryPoint`.
    #[derive(Default)]
    "trajectory_msgs/JointTrajectoryPoint" struct JointTrajectoryPoint {
        positions: Vec<f64>,
        velocities: Vec<f64>,
        accelerations: Vec<f64>,
        effort: Vec<f64>,
        time_from_start: Duration,
    }
}

ros_msg! {
    /// `trajectory_msgs/JointTrajectory`.
    #[derive(Default)]
    "trajectory_msgs/JointTrajectory" struct JointTrajectory {
        header: Header,
        joint_names: Vec<String>,
        points: Vec<JointTrajectoryPoint>,
    }
}
