//! `sensor_msgs`: JointState.

use crate::std_msgs::Header;

ros_msg! {
    /// `sensor_msgs/JointState`: rad, rad/s, N·m.
    #[derive(Default)]
    "sensor_msgs/JointState" struct JointState {
        header: Header,
        name: Vec<String>,
        position: Vec<f64>,
        velocity: Vec<f64>,
        effort: Vec<f64>,
    }
}
