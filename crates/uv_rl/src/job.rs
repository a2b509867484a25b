//! A whole training job, as `uv_print train` runs it: environments and experts from the
//! recipe, a progress line, `rewards.csv`, checkpoints (every `checkpoint_every`
//! episodes, at the end and when `stop` is set, e.g. by Ctrl-C), resume, the reward-curve
//! PNG and, for the printing environment, the exported policy (`policy.safetensors` +
//! `policy.json`).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use uv_core::JointTrajectory;
use uv_core::ReferencePath;
use uv_kinematics::{FrameId, Robot};

use crate::env::print::{PrintEnv, PrintMdp, PrintTask};
use crate::env::reacher::ReacherEnv;
use crate::env::Env;
use crate::error::{io_err, Result, RlError};
use crate::params::RlParams;
use crate::policy::{write_meta, PolicyMeta};
use crate::train::{append_csv, Algo, CheckpointEvery, EpisodeCallback, EpisodeLog, Trainer};

/// Which environment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnvKind {
    Print,
    Reacher,
}

impl EnvKind {
    pub fn name(self) -> &'static str {
        match self {
            EnvKind::Print => "print",
            EnvKind::Reacher => "reacher",
        }
    }
}

/// The printing task of a job: the reference and the expert planner's trajectory over it
/// (start states and demonstrations), and an optional window of reference indices.
#[derive(Debug, Clone)]
pub struct PrintJob {
    pub reference: ReferencePath,
    pub reference_name: String,
    pub expert: JointTrajectory,
    pub window: Option<std::ops::Range<usize>>,
}

/// Everything a job needs.
#[derive(Debug)]
pub struct Job {
    pub env: EnvKind,
    pub algo: Algo,
    pub episodes: usize,
    pub seed: u64,
    pub params: RlParams,
    pub params_name: String,
    pub out: PathBuf,
    pub resume: Option<PathBuf>,
    /// Warm start: the actor's weights from a policy file.
    pub init_actor: Option<PathBuf>,
    /// The printing environment's parts (empty for Reacher); with more than one, each
    /// episode and DAgger rollout draws its part, and the demonstrations cover all.
    pub print: Vec<PrintJob>,
    /// The parts the whole-path evaluations roll out and `OUT/best` is chosen on (the
    /// selection parts of a corpus run); empty: the training parts.
    pub select: Vec<PrintJob>,
    /// Progress line on stderr.
    pub progress: bool,
    /// After loading `resume`, draw a new sampling stream for `seed` instead of the
    /// checkpoint's (a stage starting from another run's checkpoint: several seeds from one
    /// checkpoint would otherwise sample alike).
    pub reseed: bool,
}

/// What a job did.
#[derive(Debug, Clone, PartialEq)]
pub struct JobSummary {
    pub episodes: usize,
    pub env_steps: usize,
    pub wall_s: f64,
    pub steps_per_s: f64,
    /// Mean reward of the last 100 episodes (or fewer).
    pub final_reward: f64,
    pub final_success: f64,
    pub interrupted: bool,
}

fn make_envs(
    job: &Job,
    robot: &Arc<Robot>,
    tcp: FrameId,
    tasks: &[Arc<PrintTask>],
) -> Result<Vec<Box<dyn Env>>> {
    let n = job.params.train.n_envs;
    (0..n)
        .map(|i| -> Result<Box<dyn Env>> {
            let seed = job.seed.wrapping_add(i as u64);
            Ok(match job.env {
                EnvKind::Reacher => Box::new(ReacherEnv::new(
                    robot.clone(),
                    tcp,
                    job.params.reacher.clone(),
                    seed,
                )),
                EnvKind::Print if tasks.is_empty() => {
                    return Err(RlError::Reference {
                        reason: "the printing environment needs --reference".into(),
                    })
                }
                EnvKind::Print => Box::new(PrintEnv::with_tasks(
                    tasks.to_vec(),
                    job.params.print.clone(),
                    seed,
                )?),
            })
        })
        .collect()
}

/// The printing MDP of one part's task with the job's MDP parameters.
fn print_mdp(job: &Job, task: &Arc<PrintTask>) -> PrintMdp {
    PrintMdp {
        task: task.clone(),
        params: job.params.print.clone(),
    }
}

/// The MDP task of one part (its window applied).
fn print_task(robot: &Arc<Robot>, tcp: FrameId, p: &PrintJob) -> Result<Arc<PrintTask>> {
    let full = PrintTask::new(robot.clone(), tcp, &p.reference, Some(&p.expert))?;
    Ok(Arc::new(match &p.window {
        Some(w) => full.slice(w.clone()),
        None => full,
    }))
}

/// Where a job writes, under `OUT`.
#[derive(Debug, Clone)]
struct OutPaths {
    /// `rewards.csv`: one row per episode.
    rewards_csv: PathBuf,
    /// `eval.csv`: one row per whole-path evaluation.
    eval_csv: PathBuf,
    /// `best/policy.safetensors`: the best evaluated policy.
    best_policy: PathBuf,
    /// `checkpoint/`: the periodic and final checkpoint.
    checkpoint: PathBuf,
}

impl OutPaths {
    fn of(job: &Job) -> Self {
        OutPaths {
            rewards_csv: job.out.join("rewards.csv"),
            eval_csv: job.out.join("eval.csv"),
            best_policy: job.out.join("best").join("policy.safetensors"),
            checkpoint: job.out.join("checkpoint"),
        }
    }
}

/// Run a job to the end (or until `stop`).
pub fn run(job: &Job, robot: Arc<Robot>, tcp: FrameId, stop: &AtomicBool) -> Result<JobSummary> {
    crate::set_torch_threads(job.params.train.torch_threads);
    std::fs::create_dir_all(&job.out)
        .map_err(|e| io_err(&job.out, "create the output directory", e))?;
    let (tasks, select) = tasks_and_selection(job, &robot, tcp)?;
    let mut trainer = new_trainer(job, &robot, tcp, &tasks)?;
    let meta = policy_meta(job, &trainer, &tasks);
    let paths = OutPaths::of(job);
    if !select.is_empty() && job.params.train.eval_every_env_steps > 0 {
        trainer.eval = Some(crate::train::PathEval {
            parts: select
                .iter()
                .map(|(n, t)| (n.clone(), print_mdp(job, t)))
                .collect(),
            every_env_steps: job.params.train.eval_every_env_steps,
            csv: paths.eval_csv.clone(),
            best_policy: paths.best_policy.clone(),
            meta: meta.clone(),
        });
    }
    resume_or_start_clean(
        job,
        &mut trainer,
        &paths.best_policy,
        &paths.rewards_csv,
        &paths.eval_csv,
    )?;
    let yaml =
        serde_yaml::to_string(&job.params).map_err(|e| io_err(&job.out, "write params.yaml", e))?;
    std::fs::write(job.out.join("params.yaml"), yaml)
        .map_err(|e| io_err(&job.out, "write params.yaml", e))?;
    let recent = train(job, &mut trainer, &paths, stop)?;
    finish(job, &trainer, &paths, meta)?;
    let (final_reward, final_success) = mean(&recent);
    let wall_s = trainer.wall_s();
    Ok(JobSummary {
        episodes: trainer.episode,
        env_steps: trainer.env_steps,
        wall_s,
        steps_per_s: trainer.env_steps as f64 / wall_s.max(1e-9),
        final_reward,
        final_success,
        interrupted: trainer.episode < job.episodes,
    })
}

/// The trainer of a job: its environments and expert buffer, DAgger when the recipe and
/// the algorithm ask for it, the actor's warm start.
fn new_trainer(
    job: &Job,
    robot: &Arc<Robot>,
    tcp: FrameId,
    tasks: &[Arc<PrintTask>],
) -> Result<Trainer> {
    let envs = make_envs(job, robot, tcp, tasks)?;
    let expert = expert_buffer(job, robot, tcp, tasks)?;
    let base_pairs = expert.as_ref().map_or(0, |e| e.len());
    let mut trainer = Trainer::new(job.algo, job.params.clone(), envs, expert, job.seed)?;
    if let (Some((first, rest)), true) = (
        tasks.split_first(),
        job.params.dagger.every_env_steps > 0 && job.algo.needs_expert(),
    ) {
        trainer.dagger = Some(crate::expert::PrintDagger {
            mdp: print_mdp(job, first),
            more: rest.iter().map(|t| print_mdp(job, t)).collect(),
            params: job.params.dagger.clone(),
            base_pairs,
        });
    }
    if let Some(f) = &job.init_actor {
        trainer.agent.load_actor(f)?;
    }
    Ok(trainer)
}

/// The per-episode log of a job: `rewards.csv`, the last 100 episodes for the summary and
/// the progress line.
struct EpisodeLogger<'a> {
    job: &'a Job,
    csv: &'a Path,
    /// (reward, success) of the last 100 episodes.
    recent: Vec<(f64, bool)>,
}

impl EpisodeCallback for EpisodeLogger<'_> {
    fn on_episode(&mut self, log: &EpisodeLog, trainer: &Trainer) -> Result<()> {
        append_csv(self.csv, log)?;
        self.recent.push((log.reward, log.success));
        if self.recent.len() > 100 {
            self.recent.remove(0);
        }
        if self.job.progress {
            print_progress(self.job, log, trainer, &self.recent);
        }
        Ok(())
    }
}

/// Train to the job's episode count (or `stop`), logging each episode and checkpointing
/// every `checkpoint_every` episodes; returns the last 100 episodes' (reward, success).
fn train(
    job: &Job,
    trainer: &mut Trainer,
    paths: &OutPaths,
    stop: &AtomicBool,
) -> Result<Vec<(f64, bool)>> {
    let mut logger = EpisodeLogger {
        job,
        csv: &paths.rewards_csv,
        recent: Vec::new(),
    };
    let mut checkpoints = CheckpointEvery {
        dir: paths.checkpoint.clone(),
        env_name: job.env.name().into(),
        every_episodes: job.params.train.checkpoint_every.max(1),
    };
    let mut on_episode = |log: &EpisodeLog, t: &Trainer| -> Result<()> {
        logger.on_episode(log, t)?;
        checkpoints.on_episode(log, t)
    };
    trainer.run(job.episodes, stop, &mut on_episode)?;
    if job.progress {
        eprintln!();
    }
    Ok(logger.recent)
}

/// The end of a job: the last checkpoint, the exported policy (printing MDP) and the
/// reward curve.
fn finish(job: &Job, trainer: &Trainer, paths: &OutPaths, meta: PolicyMeta) -> Result<()> {
    let env_name = job.env.name();
    trainer.save_checkpoint(&paths.checkpoint, env_name)?;
    if job.env == EnvKind::Print {
        let policy = job.out.join("policy.safetensors");
        trainer.agent.save_policy(&policy)?;
        let meta = PolicyMeta {
            episodes: trainer.episode,
            ..meta
        };
        write_meta(&meta, &policy)?;
    }
    // (no curve when stopped before the first episode ended)
    #[cfg(feature = "plot")]
    if paths.rewards_csv.is_file() {
        let rows = crate::train::read_csv(&paths.rewards_csv)?;
        let curve = crate::plot::Curve {
            label: format!("{} ({})", job.algo.name(), env_name),
            points: rows.iter().map(|r| (r.0, r.1)).collect(),
        };
        crate::plot::reward_curves(
            &job.out.join("reward.png"),
            &format!("{} — {}", env_name, job.algo.name()),
            &[curve],
            50,
        )?;
    }
    Ok(())
}

/// The MDP tasks of the training parts, and the parts policies are selected on (the
/// training parts when the job names none), by name.
#[allow(clippy::type_complexity)]
fn tasks_and_selection(
    job: &Job,
    robot: &Arc<Robot>,
    tcp: FrameId,
) -> Result<(Vec<Arc<PrintTask>>, Vec<(String, Arc<PrintTask>)>)> {
    let tasks: Vec<Arc<PrintTask>> = match job.env {
        EnvKind::Print => job
            .print
            .iter()
            .map(|p| print_task(robot, tcp, p))
            .collect::<Result<_>>()?,
        EnvKind::Reacher => Vec::new(),
    };
    let select: Vec<(String, Arc<PrintTask>)> = if job.select.is_empty() {
        job.print
            .iter()
            .map(|p| p.reference_name.clone())
            .zip(tasks.iter().cloned())
            .collect()
    } else {
        job.select
            .iter()
            .map(|p| Ok((p.reference_name.clone(), print_task(robot, tcp, p)?)))
            .collect::<Result<_>>()?
    };
    Ok((tasks, select))
}

/// The expert demonstrations the algorithm needs (none for SAC and HER-SAC): on the
/// printing MDP one buffer over every part, each part with a seed of its own (the first
/// part's as before); on Reacher, demonstrations on seeds apart from the episodes'.
fn expert_buffer(
    job: &Job,
    robot: &Arc<Robot>,
    tcp: FrameId,
    tasks: &[Arc<PrintTask>],
) -> Result<Option<crate::expert::ExpertBuffer>> {
    let mdp_of = |t: &Arc<PrintTask>| print_mdp(job, t);
    Ok(if job.algo.needs_expert() {
        Some(match job.env {
            EnvKind::Print => {
                let mut all: Option<crate::expert::ExpertBuffer> = None;
                for (k, t) in tasks.iter().enumerate() {
                    // one seed per part, the first part's as before
                    let demos = crate::expert::print_demos(
                        &mdp_of(t),
                        &t.expert_q,
                        &job.params.expert,
                        job.seed.wrapping_add(k as u64 * 7_919),
                    )?;
                    match &mut all {
                        None => all = Some(demos),
                        Some(a) => a.append(&demos)?,
                    }
                }
                all.ok_or_else(|| RlError::Reference {
                    reason: "the printing environment needs --reference".into(),
                })?
            }
            EnvKind::Reacher => {
                let mut env = ReacherEnv::new(robot.clone(), tcp, job.params.reacher.clone(), 0);
                // demonstrations on other seeds than the training episodes
                crate::expert::reacher_demos(
                    &mut env,
                    job.params.expert.reacher_demos,
                    job.seed.wrapping_add(1_000_000),
                )
            }
        })
    } else {
        None
    })
}

/// What the policies this job writes carry beside their weights.
fn policy_meta(job: &Job, trainer: &Trainer, tasks: &[Arc<PrintTask>]) -> PolicyMeta {
    PolicyMeta {
        spec: trainer.agent.spec.clone(),
        env: job.env.name().into(),
        algo: job.algo.name().into(),
        print: job.params.print.clone(),
        recipe: match &job.init_actor {
            Some(f) => format!("{}; actor warm start {}", job.params_name, f.display()),
            None => job.params_name.clone(),
        },
        seed: job.seed,
        episodes: 0,
        reference: job
            .print
            .iter()
            .map(|p| p.reference_name.as_str())
            .collect::<Vec<_>>()
            .join(" + "),
        max_rotation_step_deg: tasks
            .iter()
            .map(|t| t.max_rotation_step_deg())
            .reduce(f64::max),
        max_step_mm: tasks.iter().map(|t| t.max_step_mm()).reduce(f64::max),
        checkpoint: None,
    }
}

/// Resume from `job.resume` (the best policy so far stays the one to beat), or start clean:
/// the logs and the best policy of an earlier run in the same folder are removed.
fn resume_or_start_clean(
    job: &Job,
    trainer: &mut Trainer,
    best_policy: &Path,
    csv: &Path,
    eval_csv: &Path,
) -> Result<()> {
    if let Some(dir) = &job.resume {
        let st = trainer.load_checkpoint(dir)?;
        if job.reseed {
            trainer.reseed(job.seed);
        }
        if st.env != job.env.name() {
            return Err(RlError::Checkpoint {
                file: dir.display().to_string(),
                reason: format!("was trained on {}, not {}", st.env, job.env.name()),
            });
        }
        // a run stopped between two checkpoints (killed, crashed) logged episodes the
        // checkpoint does not hold: they are trained again, so their rows go
        for f in [csv, eval_csv, &eval_csv.with_file_name("eval_parts.csv")] {
            truncate_log(f, st.episode)?;
        }
        // the best policy so far stays the one to beat
        let ej = best_policy.with_file_name("eval.json");
        if trainer.eval.is_some() && ej.exists() {
            let text = std::fs::read_to_string(&ej).map_err(|e| io_err(&ej, "read", e))?;
            trainer.best_eval =
                Some(
                    serde_json::from_str(&text).map_err(|e| RlError::Checkpoint {
                        file: ej.display().to_string(),
                        reason: e.to_string(),
                    })?,
                );
        }
    } else {
        for f in [csv, eval_csv, &eval_csv.with_file_name("eval_parts.csv")] {
            if f.exists() {
                std::fs::remove_file(f).map_err(|e| io_err(f, "replace", e))?;
            }
        }
        if let Some(dir) = best_policy.parent().filter(|d| d.exists()) {
            std::fs::remove_dir_all(dir).map_err(|e| io_err(dir, "replace", e))?;
        }
    }
    Ok(())
}

/// Drop the rows of log `path` (a CSV whose first column is the episode) past `episode`;
/// a missing log is left missing, the header stays.
fn truncate_log(path: &Path, episode: usize) -> Result<()> {
    if !path.exists() {
        return Ok(());
    }
    let text = std::fs::read_to_string(path).map_err(|e| io_err(path, "read", e))?;
    let mut kept = String::with_capacity(text.len());
    let mut dropped = 0usize;
    for (ln, line) in text.lines().enumerate() {
        let past = ln > 0
            && line
                .split(',')
                .next()
                .and_then(|e| e.trim().parse::<usize>().ok())
                .is_some_and(|e| e > episode);
        if past {
            dropped += 1;
        } else {
            kept.push_str(line);
            kept.push('\n');
        }
    }
    if dropped > 0 {
        eprintln!(
            "resume: {}: {dropped} rows past the checkpoint's episode {episode} dropped",
            path.display()
        );
        std::fs::write(path, kept).map_err(|e| io_err(path, "rewrite", e))?;
    }
    Ok(())
}

/// The one-line progress bar on stderr, redrawn each episode.
fn print_progress(job: &Job, log: &EpisodeLog, t: &Trainer, recent: &[(f64, bool)]) {
    let (r, s) = mean(recent);
    let bar_w = 30;
    let done = (log.episode * bar_w / job.episodes.max(1)).min(bar_w);
    eprint!(
            "\r[{}{}] ep {}/{} reward {:9.3} (avg100 {:9.3}) success {:5.1}% {:7.0} steps/s α {:.4} ω {:.3}{}   ",
            "#".repeat(done),
            " ".repeat(bar_w - done),
            log.episode,
            job.episodes,
            log.reward,
            r,
            100.0 * s,
            log.env_steps as f64 / log.wall_s.max(1e-9),
            log.alpha,
            log.omega,
            t.last_dagger
                .map(|d| format!(
                    " dagger {} pairs, rollout max {:.2} mm",
                    t.expert_len(),
                    d.max_error_mm
                ))
                .unwrap_or_default()
                + &t.last_eval
                    .zip(t.best_eval)
                    .map(|(l, b)| format!(
                        " eval {:.2} mm (best {:.2} at ep {})",
                        l.max_error_mm, b.max_error_mm, b.episode
                    ))
                    .unwrap_or_default()
        );
    let _ = std::io::stderr().flush();
}

fn mean(v: &[(f64, bool)]) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let n = v.len() as f64;
    (
        v.iter().map(|x| x.0).sum::<f64>() / n,
        v.iter().filter(|x| x.1).count() as f64 / n,
    )
}

/// Overlay several runs' `rewards.csv` into one PNG (Figs. 7 and 9).
#[cfg(feature = "plot")]
pub fn overlay(dirs: &[PathBuf], out: &Path, window: usize) -> Result<()> {
    let mut curves = Vec::new();
    for d in dirs {
        let rows = crate::train::read_csv(&d.join("rewards.csv"))?;
        let label = d
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| d.display().to_string());
        curves.push(crate::plot::Curve {
            label,
            points: rows.iter().map(|r| (r.0, r.1)).collect(),
        });
    }
    crate::plot::reward_curves(out, "episode reward", &curves, window)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_resumed_log_drops_the_rows_past_its_checkpoint() {
        let dir = std::env::temp_dir().join(format!("uv_rl_truncate_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("rewards.csv");
        let mut text = String::from("episode,reward\n");
        for e in 1..=130 {
            text.push_str(&format!("{e},-1.0\n"));
        }
        std::fs::write(&p, &text).unwrap();
        truncate_log(&p, 100).unwrap();
        let kept = std::fs::read_to_string(&p).unwrap();
        let lines: Vec<&str> = kept.lines().collect();
        assert_eq!(lines.len(), 101);
        assert_eq!(lines[0], "episode,reward");
        assert_eq!(lines[100], "100,-1.0");
        // nothing past it: unchanged; no log: nothing made
        truncate_log(&p, 100).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), kept);
        truncate_log(&dir.join("none.csv"), 5).unwrap();
        assert!(!dir.join("none.csv").exists());
        std::fs::remove_dir_all(&dir).ok();
    }
}
