//! Fixtures shared by tests, benches and examples: a synthetic reference path that the
//! robot follows exactly along a known smooth joint path (so expert joints are exact).

use std::sync::Arc;

use uv_core::reference::{Placement, RefFrame, ReferencePath, ReferencePoint};
use uv_core::{JointTrajectory, TrajectoryPoint};
use uv_kinematics::{FrameId, Joints, Robot, N_JOINTS};

/// The project robot and its `tcp` frame.
pub fn robot() -> (Arc<Robot>, FrameId) {
    // the shipped robot parameters load in every checkout (tests of uv_kinematics)
    let robot = uv_kinematics::load_robot(uv_kinematics::default_robot_params_path())
        .expect("params/robot.yaml loads");
    let tcp = robot.frame("tcp").expect("the URDF has a tcp frame");
    (Arc::new(robot), tcp)
}

/// A smooth joint path of `n` points around the print posture and the reference path
/// it traces (base_link frame, about 2.5 mm between points), plus its trajectory.
pub fn synthetic_path(robot: &Robot, tcp: FrameId, n: usize) -> (ReferencePath, JointTrajectory) {
    let home: Joints = [
        0.0,
        -90f64.to_radians(),
        100f64.to_radians(),
        0.0,
        60f64.to_radians(),
        0.0,
    ];
    let q: Vec<Joints> = (0..n)
        .map(|k| {
            let t = k as f64 / n.max(2) as f64;
            let mut v = home;
            v[0] += 0.25 * (t - 0.5) + 0.02 * (6.0 * t).sin();
            v[1] += 0.05 * (3.0 * t).sin();
            v[2] += 0.04 * (4.0 * t).cos();
            v[3] += 0.05 * (2.0 * t).sin();
            v[4] += 0.06 * (5.0 * t).sin();
            v[5] += 0.08 * t;
            v
        })
        .collect();
    let mut s = 0.0;
    let mut prev: Option<nalgebra::Vector3<f64>> = None;
    let mut points = Vec::with_capacity(n);
    for (k, qk) in q.iter().enumerate() {
        let pose = robot.fk(qk, tcp);
        let p = pose.translation.vector;
        if let Some(pp) = prev {
            s += (p - pp).norm();
        }
        prev = Some(p);
        points.push(ReferencePoint {
            position_m: p,
            frame_from_tcp: pose.rotation.to_rotation_matrix().into_inner(),
            s_m: s,
            print: true,
            source_line: k as u32 + 1,
        });
    }
    let reference = ReferencePath {
        frame_id: RefFrame::BaseLink,
        base_from_workpiece: Placement::identity(),
        points,
    };
    let traj = JointTrajectory {
        joint_names: robot.joint_names(),
        points: q
            .iter()
            .enumerate()
            .map(|(k, qk)| TrajectoryPoint {
                t_s: k as f64 * 0.0125,
                positions_rad: *qk,
                velocities_rad_s: None,
                ref_index: Some(k),
            })
            .collect(),
    };
    let _ = N_JOINTS;
    (reference, traj)
}
