//! Per-point error of a trajectory against its reference, as CSV on stdout (where along the
//! path a planner or policy is off, and how big the reference's steps are there):
//! `cargo run --release -p uv_rl --example error_profile -- REF.json TRAJ.json [EXPERT.json [POLICY]]`.
//! Columns: index, print (0/1), ds_mm (arc-length step arriving at the point), rot_deg
//! (rotation step arriving at the point), position_error_mm, orientation_error_deg; with an
//! expert trajectory and a policy file (for its MDP parameters) also expert_correction:
//! max_j |a_j| of the expert's own correction into the point (what `turn_min_correction`
//! compares).
use std::path::{Path, PathBuf};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 3 && args.len() != 5 {
        return Err(
            "usage: error_profile REF.json TRAJ.json [EXPERT.json POLICY.safetensors]".into(),
        );
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let robot = uv_kinematics::params::load_robot(root.join("params/robot.yaml"))?;
    let tcp = robot.frame("tcp")?;
    let reference = uv_toolpath::ReferencePath::load(Path::new(&args[1]))?;
    let traj = uv_metrics::JointTrajectory::load(Path::new(&args[2]))?;
    let targets = reference.poses_in_base();
    let corrections: Option<Vec<f64>> = if args.len() == 5 {
        let expert = uv_metrics::JointTrajectory::load(Path::new(&args[3]))?;
        let meta = uv_rl::policy::PrintPolicy::load(Path::new(&args[4]))?.meta;
        let task = uv_rl::env::print::PrintTask::new(
            std::sync::Arc::new(robot.clone()),
            tcp,
            &reference,
            Some(&expert),
        )?;
        let q = task.expert_q.clone();
        let mdp = uv_rl::env::print::PrintMdp {
            task: std::sync::Arc::new(task),
            params: meta.print,
        };
        Some(
            (0..q.len())
                .map(|i| {
                    if i == 0 {
                        return 0.0;
                    }
                    mdp.action_towards(&mdp.expert_state(&q, i - 1, true), &q[i])
                        .iter()
                        .fold(0.0f64, |m, a| m.max(f64::from(a.abs())))
                })
                .collect(),
        )
    } else {
        None
    };
    print!("index,print,ds_mm,rot_deg,position_error_mm,orientation_error_deg");
    println!(
        "{}",
        if corrections.is_some() {
            ",expert_correction"
        } else {
            ""
        }
    );
    for p in &traj.points {
        let Some(i) = p.ref_index else { continue };
        let mut q = [0.0; uv_kinematics::N_JOINTS];
        q.copy_from_slice(&p.positions_rad);
        let pose = robot.fk(&q, tcp);
        let t = &targets[i];
        let ds = if i == 0 {
            0.0
        } else {
            (reference.points[i].s_m - reference.points[i - 1].s_m) * 1000.0
        };
        let rot = if i == 0 {
            0.0
        } else {
            targets[i - 1].rotation.angle_to(&t.rotation).to_degrees()
        };
        print!(
            "{i},{},{ds:.4},{rot:.4},{:.4},{:.4}",
            u8::from(reference.points[i].print),
            (pose.translation.vector - t.translation.vector).norm() * 1000.0,
            pose.rotation.angle_to(&t.rotation).to_degrees()
        );
        match &corrections {
            Some(c) => println!(",{:.4}", c[i]),
            None => println!(),
        }
    }
    Ok(())
}
