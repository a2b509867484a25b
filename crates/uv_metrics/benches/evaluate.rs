//! Speed target (issue 4): a 10,000-point trajectory evaluated in ≤ 5 ms.
//!
//! The reference is a serpentine raster of 10,000 TCP frames (FK of a joint-space raster,
//! shifted by a sub-millimetre wobble so that the nearest-point search has work to do);
//! the trajectory is the joint raster itself, 4 ms per sample.

use criterion::{criterion_group, criterion_main, Criterion};
use uv_kinematics::{default_robot_params_path, load_robot, Robot, N_JOINTS};
use uv_metrics::{Evaluator, JointTrajectory, TrajectoryPoint};
use uv_toolpath::reference::{Placement, RefFrame, ReferencePath, ReferencePoint};

const N: usize = 10_000;

fn raster() -> Vec<[f64; N_JOINTS]> {
    let lines = 20;
    let per_line = N / lines;
    (0..N)
        .map(|k| {
            let line = k / per_line;
            let i = k % per_line;
            let u = i as f64 / (per_line - 1) as f64;
            let u = if line % 2 == 0 { u } else { 1.0 - u };
            let v = line as f64 / lines as f64;
            [
                -0.4 + 0.8 * u,
                -1.3 + 0.2 * v,
                1.7 - 0.15 * v,
                0.05 * u,
                1.0 - 0.1 * v,
                0.1 * u,
            ]
        })
        .collect()
}

fn setup(robot: &Robot) -> (ReferencePath, JointTrajectory) {
    let tcp = robot.frame("tcp").unwrap_or_else(|e| panic!("{e}"));
    let qs = raster();
    let mut s_m = 0.0;
    let mut prev: Option<nalgebra::Vector3<f64>> = None;
    let points = qs
        .iter()
        .enumerate()
        .map(|(k, q)| {
            let x = robot.fk(q, tcp);
            let wobble = 3e-4 * (k as f64 * 0.37).sin();
            let p = x.translation.vector + nalgebra::Vector3::new(0.0, wobble, -wobble);
            if let Some(q) = prev {
                s_m += (p - q).norm();
            }
            prev = Some(p);
            ReferencePoint {
                position_m: p,
                frame_from_tcp: x.rotation.to_rotation_matrix().into_inner(),
                s_m,
                print: k % 500 != 0,
                source_line: k as u32 + 1,
            }
        })
        .collect();
    let reference = ReferencePath {
        frame_id: RefFrame::BaseLink,
        base_from_workpiece: Placement::identity(),
        points,
    };
    let traj = JointTrajectory {
        joint_names: robot.joint_names(),
        points: qs
            .iter()
            .enumerate()
            .map(|(k, q)| TrajectoryPoint {
                t_s: k as f64 * 0.004,
                positions_rad: *q,
                velocities_rad_s: None,
                ref_index: None,
            })
            .collect(),
    };
    (reference, traj)
}

fn bench(c: &mut Criterion) {
    let robot = load_robot(default_robot_params_path()).unwrap_or_else(|e| panic!("{e}"));
    let tcp = robot.frame("tcp").unwrap_or_else(|e| panic!("{e}"));
    let (reference, traj) = setup(&robot);
    let evaluator = Evaluator::new(&robot, tcp, &reference).unwrap_or_else(|e| panic!("{e}"));
    c.bench_function("evaluate_10k_prepared", |b| {
        b.iter(|| evaluator.evaluate(std::hint::black_box(&traj), "bench"))
    });
    c.bench_function("evaluate_10k_including_reference_index", |b| {
        b.iter(|| uv_metrics::evaluate(&robot, tcp, &reference, std::hint::black_box(&traj)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
