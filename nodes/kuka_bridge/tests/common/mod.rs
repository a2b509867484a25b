#![allow(clippy::unwrap_used, dead_code)]
//! What the bridge's integration tests share: the robot's start pose, its limits, the joint
//! names and a smooth test move as a trajectory message.

use uv_print_msgs::builtin_interfaces::Duration as RosDuration;
use uv_print_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use uv_rsi::JointLimits;

pub const HOME: [f64; 6] = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0];

pub fn limits() -> JointLimits {
    serde_json::from_str(include_str!(
        "../../../../crates/uv_rsi/config/kr210_r2700_2_limits.json"
    ))
    .unwrap()
}

pub fn names() -> [String; 6] {
    std::array::from_fn(|i| format!("joint_{}", i + 1))
}

/// A raised-cosine move from `from_deg` by `delta_deg` in `duration_s`, sampled every 10 ms,
/// as a message with the joints in `order`.
pub fn cosine_msg(
    from_deg: [f64; 6],
    delta_deg: [f64; 6],
    duration_s: f64,
    order: [usize; 6],
) -> JointTrajectory {
    let n = (duration_s / 0.01).round() as usize;
    let points = (0..=n)
        .map(|k| {
            let t = k as f64 * 0.01;
            let s = (1.0 - (std::f64::consts::PI * t / duration_s).cos()) / 2.0;
            let q: Vec<f64> = (0..6)
                .map(|i| (from_deg[i] + delta_deg[i] * s).to_radians())
                .collect();
            JointTrajectoryPoint {
                positions: order.iter().map(|&a| q[a]).collect(),
                time_from_start: RosDuration {
                    sec: t.trunc() as i32,
                    nanosec: (t.fract() * 1e9).round() as u32,
                },
                ..JointTrajectoryPoint::default()
            }
        })
        .collect();
    JointTrajectory {
        joint_names: order.iter().map(|&a| format!("joint_{}", a + 1)).collect(),
        points,
        ..JointTrajectory::default()
    }
}

pub const IN_ORDER: [usize; 6] = [0, 1, 2, 3, 4, 5];
