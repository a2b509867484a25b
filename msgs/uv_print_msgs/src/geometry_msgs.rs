//! `geometry_msgs`: Point, Quaternion, Pose, PoseStamped.

use crate::std_msgs::Header;

ros_msg! {
    /// `geometry_msgs/Point`, m.
    #[derive(Default, Copy)]
    "geometry_msgs/Point" struct Point {
        x: f64,
        y: f64,
        z: f64,
    }
}

ros_msg! {
    /// `geometry_msgs/Quaternion` (x, y, z, w); the default is the identity, as upstream.
    #[derive(Copy)]
    "geometry_msgs/Quaternion" struct Quaternion {
        x: f64,
        y: f64,
        z: f64,
        w: f64,
    }
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

ros_msg! {
    /// `geometry_msgs/Pose`.
    #[derive(Default, Copy)]
    "geometry_msgs/Pose" struct Pose {
        position: Point,
        orientation: Quaternion,
    }
}

ros_msg! {
    /// `geometry_msgs/PoseStamped`.
    #[derive(Default)]
    "geometry_msgs/PoseStamped" struct PoseStamped {
        header: Header,
        pose: Pose,
    }
}
