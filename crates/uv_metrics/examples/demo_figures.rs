//! Evaluates three trajectories of the sample windshield and draws the figures.
//!
//! `cargo run -p uv_metrics --example demo_figures [-- OUT_DIR]` imports
//! `crates/uv_toolpath/tests/fixtures/windshield/windshield.csv` with `params/toolpath.yaml`,
//! solves IK point by point (the solution nearest to the previous one), times it at
//! 50 mm/s, and writes into OUT_DIR (default `target/uv_metrics_demo`): `ref.json`,
//! `traj_ik.json` (exact), `traj_jitter.json` (±0.5 mrad joint noise), `traj_lag.json`
//! (joint values low-pass filtered: smooth but cutting corners), the comparison table and
//! the PNG figures.

#[path = "common/ik_path.rs"]
mod ik_path;

use std::path::PathBuf;

use uv_kinematics::{default_robot_params_path, load_robot, N_JOINTS};
use uv_metrics::{report, Evaluator, JointTrajectory, TrajectoryPoint};
use uv_toolpath::{import_file, ImportParams, RefFrame};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = std::env::args()
        .nth(1)
        .map_or_else(|| root.join("target/uv_metrics_demo"), PathBuf::from);
    std::fs::create_dir_all(&out)?;
    let params = ImportParams::load(&root.join("params/toolpath.yaml"))?;
    let csv = root.join("crates/uv_toolpath/tests/fixtures/windshield/windshield.csv");
    let reference = import_file(&csv, None, &params, RefFrame::BaseLink)?.reference;
    reference.save(&out.join("ref.json"))?;

    let robot = load_robot(default_robot_params_path())?;
    let tcp = robot.frame("tcp")?;
    let qs = ik_path::nearest_ik_path(&robot, tcp, &reference, [0.0, -1.2, 1.6, 0.0, 1.0, 0.0])?;
    let speed_m_s = 0.05;
    let times: Vec<f64> = reference
        .points
        .iter()
        .enumerate()
        .map(|(k, p)| p.s_m / speed_m_s + k as f64 * 1e-3)
        .collect();
    let make = |qs: &[[f64; N_JOINTS]]| JointTrajectory {
        joint_names: robot.joint_names(),
        points: qs
            .iter()
            .zip(&times)
            .map(|(q, t)| TrajectoryPoint {
                t_s: *t,
                positions_rad: *q,
                velocities_rad_s: None,
                ref_index: None,
            })
            .collect(),
    };
    let mut rng = uv_core::SplitMix64::new(1);
    let mut noise = || (rng.uniform() - 0.5) * 1e-3;
    let jitter: Vec<[f64; N_JOINTS]> = qs
        .iter()
        .map(|q| std::array::from_fn(|j| q[j] + noise()))
        .collect();
    let mut lag = qs.clone();
    for k in 1..lag.len() {
        for j in 0..N_JOINTS {
            lag[k][j] = 0.7 * lag[k - 1][j] + 0.3 * qs[k][j];
        }
    }
    let evaluator = Evaluator::new(&robot, tcp, &reference)?;
    let mut evaluations = Vec::new();
    for (name, q) in [("ik", &qs), ("jitter", &jitter), ("lag", &lag)] {
        let traj = make(q);
        traj.save(&out.join(format!("traj_{name}.json")))?;
        evaluations.push((name, evaluator.evaluate(&traj, name)?));
    }
    let columns: Vec<(&str, &uv_metrics::Metrics)> =
        evaluations.iter().map(|(n, e)| (*n, &e.metrics)).collect();
    let table = report::comparison_table(&columns);
    std::fs::write(out.join("comparison.txt"), &table)?;
    println!("{table}");
    let runs: Vec<uv_metrics::plot::Run<'_>> = evaluations
        .iter()
        .map(|(n, e)| uv_metrics::plot::Run {
            name: n,
            evaluation: e,
        })
        .collect();
    for f in uv_metrics::plot::write_figures(&out, evaluator.reference_in_base_m(), &runs)? {
        println!("wrote {}", f.display());
    }
    Ok(())
}
