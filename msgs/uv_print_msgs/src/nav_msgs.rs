//! `nav_msgs`: Path.

use crate::geometry_msgs::PoseStamped;
use crate::std_msgs::Header;

ros_msg! {
    /// `nav_msgs/Path`.
    #[derive(Default)]
    "nav_msgs/Path" struct Path {
        header: Header,
        poses: Vec<PoseStamped>,
    }
}
