//! `uv_print train`: train SAC / GAIL-SAC / BC-SAC / HER-SAC on the printing or Reacher
//! environment (a thin layer over `uv_rl::job`), or overlay finished runs (`--plot`).

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::Context;
use uv_planning::{plan, Method, PlannerConfig};
use uv_rl::job::{EnvKind, Job, PrintJob};
use uv_rl::train::Algo;
use uv_rl::RlParams;
use uv_toolpath::reference::ReferencePath;

use crate::cmd_plan::MethodArg;
use crate::robot_args::RobotArgs;
use crate::train_common::{from_checkpoint, AlgoArg, EnvArg, From};

#[derive(clap::Args, Debug)]
pub struct TrainArgs {
    /// Environment: the printing MDP (needs --reference) or Reacher.
    #[arg(long, value_enum, required_unless_present_any = ["plot", "from", "experiment"])]
    pub env: Option<EnvArg>,
    /// Algorithm.
    #[arg(long, value_enum, required_unless_present_any = ["plot", "from", "experiment"])]
    pub algo: Option<AlgoArg>,
    /// Episodes in total (a resumed run continues up to this count); with --from, the
    /// episodes of fine-tuning on top of the policy's own.
    #[arg(long, default_value_t = 600)]
    pub episodes: usize,
    /// Fine-tune a trained policy on --reference (another part): a policy file whose
    /// metadata names its checkpoint (the shipped `policies/windshield_gail_sac.safetensors`
    /// does) or a checkpoint directory. The whole agent resumes from it; env, algorithm and
    /// recipe default to the checkpoint's; the best whole-path evaluation on the new part is
    /// kept in OUT/best/.
    #[arg(long, value_name = "POLICY", conflicts_with_all = ["resume", "init_actor"])]
    pub from: Option<PathBuf>,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Reference path (`ref.json`) of the printing environment.
    #[arg(long, value_name = "FILE")]
    pub reference: Option<PathBuf>,
    /// Expert trajectory (`traj.json` of any planner over --reference); default: planned
    /// now with --expert-method.
    #[arg(long, value_name = "FILE")]
    pub expert: Option<PathBuf>,
    /// Planner that makes the expert demonstrations when --expert is not given.
    #[arg(long, value_enum, default_value = "optimal")]
    pub expert_method: MethodArg,
    /// Planner parameters for the expert (default: params/planner.yaml).
    #[arg(long, value_name = "FILE")]
    pub planner_params: Option<PathBuf>,
    /// Train on reference points START..END only (a curriculum window).
    #[arg(long, value_name = "START..END")]
    pub window: Option<String>,
    /// Training recipe (default: params/rl/<env>.yaml).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Output directory: rewards.csv, checkpoint/, reward.png, policy.safetensors.
    #[arg(long, value_name = "DIR", required_unless_present_any = ["plot", "experiment"])]
    pub out: Option<PathBuf>,
    /// Resume from a checkpoint directory (e.g. OUT/checkpoint).
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// Start the actor from this policy file (e.g. a BC-SAC run's policy.safetensors: a
    /// warm start); critics, temperature and discriminator start fresh.
    #[arg(long, value_name = "FILE", conflicts_with = "resume")]
    pub init_actor: Option<PathBuf>,
    /// Run every stage of an experiment (`DIR/experiment.yaml`: parts, seeds, a base recipe
    /// and ordered stage overlays) and ship its policy to policies/<name>/; resumes where it
    /// was stopped. Runs go to --out (default DIR/run).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["from", "resume", "init_actor", "reference", "plot"])]
    pub experiment: Option<PathBuf>,
    /// With --experiment: ship now, the stage in progress counting as the last (said so in
    /// the lineage and the report).
    #[arg(long, requires = "experiment")]
    pub finish_now: bool,
    /// With --experiment: where the policy ships, as DIR/<name>/ (default: the
    /// repository's policies/).
    #[arg(long, value_name = "DIR", requires = "experiment")]
    pub policies: Option<PathBuf>,
    /// Overlay the reward curves of these run directories into one PNG and exit.
    #[arg(long, value_name = "DIR", num_args = 1..)]
    pub plot: Vec<PathBuf>,
    /// Output of --plot (default: rewards.png).
    #[arg(long, value_name = "FILE", default_value = "rewards.png")]
    pub plot_out: PathBuf,
    /// Moving-average window of the curves, episodes.
    #[arg(long, default_value_t = 50)]
    pub smooth: usize,
    /// Stop after this many minutes of wall time, as Ctrl-C does: the step in progress
    /// ends, the run checkpoints and writes its policy (and, with --from, OUT/best/); it
    /// resumes with --resume OUT/checkpoint, an experiment by running it again. For a
    /// time-boxed fine-tuning, e.g. `--from POLICY --reference new.json --max-minutes 20`.
    #[arg(long, value_name = "M", value_parser = positive_minutes, allow_negative_numbers = true)]
    pub max_minutes: Option<f64>,
    #[command(flatten)]
    pub robot: RobotArgs,
}

/// The longest `--max-minutes`: a year.
const MAX_MINUTES: f64 = 525_600.0;

/// `--max-minutes`: minutes above 0, at most [`MAX_MINUTES`].
fn positive_minutes(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(m) if m > 0.0 && m <= MAX_MINUTES => Ok(m),
        Ok(m) => Err(format!(
            "{m} minutes: expected a number above 0 and at most {MAX_MINUTES} (a year)"
        )),
        Err(e) => Err(format!("{text}: {e}")),
    }
}

fn repo_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn parse_window(s: &str) -> anyhow::Result<std::ops::Range<usize>> {
    let (a, b) = s
        .split_once("..")
        .with_context(|| format!("--window {s}: expected START..END"))?;
    let (a, b): (usize, usize) = (
        a.trim()
            .parse()
            .with_context(|| format!("--window {s}: START"))?,
        b.trim()
            .parse()
            .with_context(|| format!("--window {s}: END"))?,
    );
    anyhow::ensure!(b > a + 1, "--window {s}: END must exceed START + 1");
    Ok(a..b)
}

/// Ctrl-C and SIGTERM set the flag, and so does `--max-minutes` once that time has passed;
/// the trainer stops after the current step and checkpoints.
fn stop_flag(max_minutes: Option<f64>) -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    signal_hook::flag::register(signal_hook::consts::SIGINT, stop.clone())
        .context("installing the Ctrl-C handler")?;
    signal_hook::flag::register(signal_hook::consts::SIGTERM, stop.clone())
        .context("installing the SIGTERM handler")?;
    if let Some(minutes) = max_minutes {
        let timer = Arc::clone(&stop);
        // a detached timer: the process ends with the run, whichever comes first
        std::thread::Builder::new()
            .name("max-minutes".into())
            .spawn(move || {
                // at most a year (positive_minutes): far inside what a Duration holds
                std::thread::sleep(std::time::Duration::from_secs_f64(minutes * 60.0));
                if !timer.swap(true, std::sync::atomic::Ordering::Relaxed) {
                    eprintln!("\ntrain: --max-minutes {minutes} reached: stopping after this step");
                }
            })
            .context("starting the --max-minutes timer")?;
    }
    Ok(stop)
}

/// `uv_print train`: `--plot`, `--experiment`, or one training run.
pub fn run(a: &TrainArgs) -> anyhow::Result<()> {
    if !a.plot.is_empty() {
        uv_rl::job::overlay(&a.plot, &a.plot_out, a.smooth)?;
        eprintln!("wrote {}", a.plot_out.display());
        return Ok(());
    }
    if let Some(dir) = &a.experiment {
        let stop = stop_flag(a.max_minutes)?;
        return crate::cmd_experiment::run(
            crate::cmd_experiment::ExperimentArgs {
                dir,
                out: a.out.clone(),
                finish_now: a.finish_now,
                policies: a.policies.clone(),
                robot: a.robot.load()?,
            },
            &stop,
        );
    }
    let from = a.from.as_deref().map(from_checkpoint).transpose()?;
    let (env, algo, out) = env_algo_out(a, from.as_ref())?;
    let params_path = a
        .params
        .clone()
        .or_else(|| from.as_ref().map(|f| f.dir.join("params.yaml")))
        .unwrap_or_else(|| repo_path(&format!("params/rl/{}.yaml", env.name())));
    let params = RlParams::from_yaml_file(&params_path)?;
    let robot = a.robot.load()?;
    let tcp = robot.frame("tcp")?;
    let print = if env == EnvKind::Print {
        vec![print_job(a, &robot, tcp)?]
    } else {
        Vec::new()
    };
    let job = Job {
        env,
        algo,
        episodes: from.as_ref().map_or(a.episodes, |f| f.episode + a.episodes),
        seed: a.seed,
        params,
        params_name: params_path.display().to_string(),
        out: out.clone(),
        resume: a
            .resume
            .clone()
            .or_else(|| from.as_ref().map(|f| f.dir.clone())),
        init_actor: a.init_actor.clone(),
        print,
        select: Vec::new(),
        progress: true,
        reseed: false,
    };
    let stop = stop_flag(a.max_minutes)?;
    let s = uv_rl::job::run(&job, Arc::new(robot), tcp, &stop)?;
    report_run(env, algo, &out, &s);
    Ok(())
}

/// The environment, algorithm and output directory of a training run: the flags, else
/// (env, algo) what `--from`'s checkpoint recorded.
fn env_algo_out(a: &TrainArgs, from: Option<&From>) -> anyhow::Result<(EnvKind, Algo, PathBuf)> {
    // clap enforces these unless --plot or --from
    let env = a.env.or(from.map(|f| f.env));
    let algo = a.algo.or(from.map(|f| f.algo));
    let (Some(env), Some(algo), Some(out)) = (env, algo, a.out.clone()) else {
        anyhow::bail!("train: --env, --algo and --out are required");
    };
    let env = match env {
        EnvArg::Print => EnvKind::Print,
        EnvArg::Reacher => EnvKind::Reacher,
    };
    Ok((env, algo.0, out))
}

/// `--env print`'s job: `--reference`, with `--expert` or, without it, the expert planned
/// with `--expert-method` (and `--planner-params`), and `--window`.
fn print_job(
    a: &TrainArgs,
    robot: &uv_kinematics::Robot,
    tcp: uv_kinematics::FrameId,
) -> anyhow::Result<PrintJob> {
    let ref_path = a
        .reference
        .clone()
        .context("train --env print needs --reference ref.json")?;
    let reference = ReferencePath::load(&ref_path)?;
    let expert = match &a.expert {
        Some(p) => uv_metrics::JointTrajectory::load(p)?,
        None => {
            let cfg_path = a
                .planner_params
                .clone()
                .unwrap_or_else(PlannerConfig::default_path);
            let cfg = PlannerConfig::from_yaml_file(&cfg_path)?;
            let method: Method = a.expert_method.into();
            eprintln!(
                "expert: planning {} with {}",
                ref_path.display(),
                method.name()
            );
            plan(robot, tcp, &reference, method, &cfg)
                .context("planning the expert demonstrations")?
                .trajectory
        }
    };
    Ok(PrintJob {
        reference,
        reference_name: ref_path.display().to_string(),
        expert,
        window: a.window.as_deref().map(parse_window).transpose()?,
    })
}

/// The summary a finished (or interrupted) training run prints on stderr.
fn report_run(env: EnvKind, algo: Algo, out: &Path, s: &uv_rl::job::JobSummary) {
    eprintln!(
        "train: {} on {}: {} episodes, {} env steps in {:.1} s ({:.0} steps/s, {}); last-100 reward {:.3}, success {:.1}%{}",
        algo.name(),
        env.name(),
        s.episodes,
        s.env_steps,
        s.wall_s,
        s.steps_per_s,
        uv_rl::backend_description(),
        s.final_reward,
        100.0 * s.final_success,
        if s.interrupted { " (interrupted; resume with --resume OUT/checkpoint)" } else { "" }
    );
    eprintln!(
        "wrote {}/{{rewards.csv,checkpoint/,reward.png{}}}",
        out.display(),
        if env == EnvKind::Print {
            ",policy.safetensors,policy.json"
        } else {
            ""
        }
    );
}
