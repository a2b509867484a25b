//! `std_msgs`: Header.

use crate::builtin_interfaces::Time;

ros_msg! {
    /// `std_msgs/Header`: stamp and coordinate frame.
    #[derive(Default)]
    "std_msgs/Header" struct Header {
        stamp: Time,
        frame_id: String,
    }
}
