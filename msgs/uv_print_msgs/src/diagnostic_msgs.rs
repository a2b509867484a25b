//! `diagnostic_msgs`: DiagnosticArray, DiagnosticStatus, KeyValue — the status topic
//! `/diagnostics` that ROS 2 drivers publish and `rqt_robot_monitor` / the aggregator read.

use crate::std_msgs::Header;

/// ROS `byte`: one octet, a type of its own in `.msg` files (`uint8` on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct Byte(pub u8);

impl crate::RosType for Byte {
    fn ros_type() -> String {
        "byte".to_owned()
    }
}

impl std::fmt::Display for Byte {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

ros_msg! {
    /// `diagnostic_msgs/KeyValue`.
    #[derive(Default)]
    "diagnostic_msgs/KeyValue" struct KeyValue {
        key: String,
        value: String,
    }
}

ros_msg! {
    /// `diagnostic_msgs/DiagnosticStatus`: one component's level, message and values.
    #[derive(Default)]
    "diagnostic_msgs/DiagnosticStatus" struct DiagnosticStatus {
        level: Byte,
        name: String,
        message: String,
        hardware_id: String,
        values: Vec<KeyValue>,
    }
    consts {
        OK: Byte = Byte(0),
        WARN: Byte = Byte(1),
        ERROR: Byte = Byte(2),
        STALE: Byte = Byte(3),
    }
}

ros_msg! {
    /// `diagnostic_msgs/DiagnosticArray`.
    #[derive(Default)]
    "diagnostic_msgs/DiagnosticArray" struct DiagnosticArray {
        header: Header,
        status: Vec<DiagnosticStatus>,
    }
}
