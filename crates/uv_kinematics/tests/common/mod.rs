#![allow(dead_code)]
use std::path::PathBuf;
use uv_kinematics::{load_robot, Robot};

pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn robot() -> Robot {
    load_robot(repo_root().join("params/robot.yaml")).expect("shipped robot params load")
}

/// Largest position (m) and rotation (rad) difference of two poses.
pub fn pose_diff(a: &nalgebra::Isometry3<f64>, b: &nalgebra::Isometry3<f64>) -> (f64, f64) {
    let dp = (a.translation.vector - b.translation.vector).norm();
    let dr = a.rotation.angle_to(&b.rotation);
    (dp, dr)
}
