//! Probe: how precisely can the actor network imitate the expert on the printing MDP?
//! Pure supervised regression (no critic) with DAgger rounds over the whole path; prints
//! the training loss and the full-path rollout error. Diagnostic only:
//! `cargo run -p uv_rl --release --example bc_probe -- REF.json EXPERT.json RECIPE.yaml STEPS`
use std::path::PathBuf;
use std::sync::Arc;

use tch::nn::OptimizerConfig;
use uv_rl::env::print::{PrintMdp, PrintTask};

/// The probe's inputs: `REF.json EXPERT.json RECIPE.yaml STEPS`, and the robot.
struct Inputs {
    robot: Arc<uv_kinematics::Robot>,
    tcp: uv_kinematics::FrameId,
    reference: uv_toolpath::ReferencePath,
    expert: uv_metrics::JointTrajectory,
    params: uv_rl::params::RlParams,
    steps: usize,
}

impl Inputs {
    /// From the command line (a missing argument panics: a diagnostic, not a tool).
    fn from_args() -> Result<Self, Box<dyn std::error::Error>> {
        let a: Vec<String> = std::env::args().collect();
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
        let robot = Arc::new(uv_kinematics::load_robot(root.join("params/robot.yaml"))?);
        let tcp = robot.frame("tcp")?;
        let reference = uv_toolpath::ReferencePath::load(std::path::Path::new(&a[1]))?;
        let expert: uv_metrics::JointTrajectory =
            serde_json::from_str(&std::fs::read_to_string(&a[2])?)?;
        let params = uv_rl::params::RlParams::from_yaml_file(std::path::Path::new(&a[3]))?;
        let steps: usize = a[4].parse()?;
        Ok(Inputs {
            robot,
            tcp,
            reference,
            expert,
            params,
            steps,
        })
    }
}

/// The pure policy's rollout over the whole path from the expert's start at rest.
struct FullPath {
    /// Largest position error, mm, and the path index where it is.
    max_error_mm: f64,
    where_max: usize,
    /// Sum of the position errors over the steps, mm.
    sum_error_mm: f64,
}

/// Roll `pol` over the whole path of `mdp`'s task; with `trace`, print the action beside
/// the expert's label for the first 400 points.
fn full_path(
    mdp: &PrintMdp,
    robot: &uv_kinematics::Robot,
    tcp: uv_kinematics::FrameId,
    pol: &mut dyn FnMut(&[f32]) -> Vec<f32>,
    trace: bool,
) -> FullPath {
    let task = &mdp.task;
    let mut st = uv_rl::env::print::TrackState {
        i: 0,
        q: task.expert_q[0],
        dq_last: [0.0; 6],
        ds_last: 0.0,
    };
    let mut emax: f64 = 0.0;
    let mut esum = 0.0;
    let mut where_max = 0;
    for _ in 1..task.len() {
        let act = pol(&mdp.observe(&st));
        if trace && st.i < 400 {
            let lab = mdp.action_towards(&st, &task.expert_q[st.i + 1]);
            let (ep0, _) =
                uv_rl::env::print::pose_errors(&robot.fk(&st.q, tcp), &task.targets[st.i]);
            let d: Vec<String> = (0..6)
                .map(|j| format!("{:+.3}/{:+.3}", act[j], lab[j]))
                .collect();
            println!("  i {} ep {:.3} act/label {}", st.i, ep0, d.join(" "));
        }
        st = mdp.advance(&st, &act);
        let (ep, _) = uv_rl::env::print::pose_errors(&robot.fk(&st.q, tcp), &task.targets[st.i]);
        esum += ep;
        if ep > emax {
            emax = ep;
            where_max = st.i;
        }
    }
    FullPath {
        max_error_mm: emax,
        where_max,
        sum_error_mm: esum,
    }
}

/// Regress the actor on the expert's pairs; every 1000 steps a DAgger round (when the
/// recipe has them) and a full-path rollout, printed.
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Inputs {
        robot,
        tcp,
        reference,
        expert,
        params,
        steps,
    } = Inputs::from_args()?;
    uv_rl::set_torch_threads(1);
    tch::manual_seed(1);
    let task = Arc::new(PrintTask::new(
        robot.clone(),
        tcp,
        &reference,
        Some(&expert),
    )?);
    let mdp = PrintMdp {
        task: task.clone(),
        params: params.print.clone(),
    };
    let mut buf = uv_rl::expert::print_demos(&mdp, &task.expert_q, &params.expert, 1)?;
    let base = buf.len();
    let spec = uv_rl::nets::NetSpec {
        obs_dim: uv_rl::env::print::OBS_DIM as i64,
        act_dim: 6,
        hidden: params.sac.hidden.clone(),
    };
    let vs = tch::nn::VarStore::new(tch::Device::Cpu);
    let actor = uv_rl::nets::Actor::new(&vs.root(), &spec)?;
    let mut opt = tch::nn::Adam::default().build(&vs, params.sac.lr_actor)?;
    let mut rng = uv_rl::rng::Rng::new(7);
    let dagger = uv_rl::expert::PrintDagger {
        mdp: mdp.clone(),
        more: Vec::new(),
        params: params.dagger.clone(),
        base_pairs: base,
    };
    let t0 = std::time::Instant::now();
    for k in 1..=steps {
        let (o, act) = buf.sample(params.sac.batch_size, &mut rng);
        let loss = (actor.act(&o) - act).square().mean(tch::Kind::Float);
        opt.backward_step(&loss);
        if k % 1000 == 0 {
            let mut pol = |o: &[f32]| -> Vec<f32> {
                let t = tch::Tensor::from_slice(o).view([1, spec.obs_dim]);
                let v = tch::no_grad(|| actor.act(&t));
                v.flatten(0, -1).try_into().unwrap_or_default()
            };
            let r = if params.dagger.every_env_steps > 0 {
                dagger.round(&mut pol, &mut buf, &mut rng).max_error_mm
            } else {
                0.0
            };
            let trace = std::env::var("PROBE_TRACE").is_ok() && k == steps;
            let fp = full_path(&mdp, &robot, tcp, &mut pol, trace);
            println!(
                "step {k} loss {:.3e} pairs {} dagger-max {:.2} mm | full path max {:.3} mm at {} mean {:.3} mm | {:.0} s",
                loss.double_value(&[]),
                buf.len(),
                r,
                fp.max_error_mm,
                fp.where_max,
                fp.sum_error_mm / (task.len() - 1) as f64,
                t0.elapsed().as_secs_f64()
            );
        }
    }
    Ok(())
}
