//! Running the stages: `train --experiment`'s [`run`] (the experts, then every stage of
//! every seed in order, then the ship), where each stage starts or goes on from (its own
//! checkpoint, the previous stage's best, `from`), what a finished or stopped stage
//! records, and the restore of a shipped seed whose run directory is missing.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::{ensure, Context as _};
use serde::{Deserialize, Serialize};
use uv_kinematics::{FrameId, Robot};
use uv_planning::PlannerConfig;
use uv_rl::job::{EnvKind, Job, PrintJob};
use uv_rl::train::{Algo, TrainState};

use super::recipe::{algo, part_job, stage_params, Experiment, Stage};
use super::record::{best_eval, shipped_log_name, StageRecord, STAGE_LOGS};
use super::ship::{finish, Ship};
use super::{copy_dir, read_json, write_json};

/// `RUN/seed<S>/<stage>/stage.json`: what a stage started from, written when it starts.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct StageStart {
    /// Checkpoint it started from (none: from scratch).
    source: Option<PathBuf>,
    start_episode: usize,
    /// The episode count it runs to.
    target_episodes: usize,
}

/// The checkpoint a finished stage hands on: its best, else its last.
fn handed_on(stage_dir: &Path) -> PathBuf {
    let best = stage_dir.join("best").join("checkpoint");
    if best.join("state.json").is_file() {
        best
    } else {
        stage_dir.join("checkpoint")
    }
}

/// A checkpoint's `state.json` (uv_rl's own type: episode, env steps, wall time, …).
fn checkpoint_state(dir: &Path) -> anyhow::Result<TrainState> {
    Ok(TrainState::read(dir)?)
}

pub struct ExperimentArgs<'a> {
    pub dir: &'a Path,
    pub out: Option<PathBuf>,
    pub finish_now: bool,
    /// The policy ships to `<policies>/<name>/` (default: the repository's policies/).
    pub policies: Option<PathBuf>,
    pub robot: Robot,
}

/// `train --experiment DIR`: plan the experts, run (or resume) every stage of every seed,
/// then ship ([`finish`]). An interrupt returns `Ok` after saying where it stopped.
pub fn run(a: ExperimentArgs<'_>, stop: &AtomicBool) -> anyhow::Result<()> {
    let exp = Experiment::load(a.dir)?;
    let algo = algo(&exp.algo)?;
    check_from(a.dir, &exp)?;
    let run_dir = a.out.clone().unwrap_or_else(|| a.dir.join("run"));
    std::fs::create_dir_all(&run_dir).with_context(|| format!("creating {}", run_dir.display()))?;
    let policies = a.policies.clone().unwrap_or_else(uv_methods::policies_dir);
    restore_shipped_seed(&exp, &run_dir, &policies.join(&exp.name));
    let tcp = a.robot.frame("tcp")?;
    let cfg = PlannerConfig::from_yaml_file(&PlannerConfig::default_path())?;
    let Some(jobs) = plan_experts(&exp, &a.robot, tcp, &run_dir, &cfg, stop)? else {
        return Ok(());
    };
    let robot = Arc::new(a.robot.clone());
    let stages = StageRunner {
        dir: a.dir,
        exp: &exp,
        algo,
        finish_now: a.finish_now,
        jobs: &jobs,
        robot: robot.clone(),
        tcp,
        stop,
    };
    let mut records: Vec<StageRecord> = Vec::new();
    for &seed in &exp.seeds {
        if stages.run_seed(seed, &run_dir.join(format!("seed{seed}")), &mut records)?
            == SeedEnd::Interrupted
        {
            return Ok(());
        }
    }
    let last_stage = exp.stages.last().context("no stage")?;
    let rule = stage_params(a.dir, &exp, last_stage)?.train.select;
    finish(
        &exp,
        &run_dir,
        &Ship {
            dir: policies.join(&exp.name),
            rule,
        },
        &jobs,
        &records,
        robot,
        tcp,
    )
}

/// The experiment's `from`, when it names one, must be a policy file with its `.json`.
fn check_from(dir: &Path, exp: &Experiment) -> anyhow::Result<()> {
    if let Some(f) = &exp.from {
        let file = crate::cmd_parts::repo().join(f);
        ensure!(
            file.is_file() && uv_rl::policy::meta_path(&file).is_file(),
            "{}: from: {} is not a policy file with its .json (a checkpoint directory does not name the policy the report starts from)",
            dir.join("experiment.yaml").display(),
            file.display()
        );
    }
    Ok(())
}

/// Every part's job ([`part_job`]), in role order; None when a stop came first (said on
/// stderr).
fn plan_experts(
    exp: &Experiment,
    robot: &Robot,
    tcp: FrameId,
    run_dir: &Path,
    cfg: &PlannerConfig,
    stop: &AtomicBool,
) -> anyhow::Result<Option<BTreeMap<String, PrintJob>>> {
    let mut jobs: BTreeMap<String, PrintJob> = BTreeMap::new();
    for (name, _) in exp.roles() {
        if stop.load(std::sync::atomic::Ordering::Relaxed) {
            eprintln!(
                "experiment {}: interrupted while planning the experts; the same command goes on",
                exp.name
            );
            return Ok(None);
        }
        let j = part_job(robot, tcp, run_dir, &name, cfg)?;
        jobs.insert(name, j);
    }
    Ok(Some(jobs))
}

/// How a seed's stages ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SeedEnd {
    /// Every stage done, or the seed's last stage reached under `--finish-now`.
    Done,
    /// A stop came mid-stage (said on stderr); the experiment stops.
    Interrupted,
}

/// What every stage of every seed shares.
struct StageRunner<'a> {
    /// The experiment directory.
    dir: &'a Path,
    exp: &'a Experiment,
    algo: Algo,
    finish_now: bool,
    jobs: &'a BTreeMap<String, PrintJob>,
    robot: Arc<Robot>,
    tcp: FrameId,
    stop: &'a AtomicBool,
}

impl StageRunner<'_> {
    /// The stages of `seed` (in `seed_dir`) in order: a done one's record is read, an
    /// unfinished one runs (or, with `--finish-now`, ends the seed, [`stopped_stage_record`]).
    /// Every stage record reached is pushed onto `records`.
    fn run_seed(
        &self,
        seed: u64,
        seed_dir: &Path,
        records: &mut Vec<StageRecord>,
    ) -> anyhow::Result<SeedEnd> {
        for (k, stage) in self.exp.stages.iter().enumerate() {
            let sd = seed_dir.join(&stage.name);
            let done = sd.join("done.json");
            if done.is_file() {
                records.push(read_json(&done)?);
                continue;
            }
            if self.finish_now {
                if let Some(r) = stopped_stage_record(self.exp, seed, stage, &sd)? {
                    records.push(r);
                }
                return Ok(SeedEnd::Done);
            }
            let Some(rec) = self.run_stage(seed, k, seed_dir, &sd)? else {
                return Ok(SeedEnd::Interrupted);
            };
            write_json(&done, &rec)?;
            records.push(rec);
        }
        Ok(SeedEnd::Done)
    }

    /// Train stage `k` of `seed` in `sd`: from its own checkpoint when it has one, else from
    /// where [`start_stage_clean`] says. Its record, or None when a stop interrupted it (said
    /// on stderr).
    fn run_stage(
        &self,
        seed: u64,
        k: usize,
        seed_dir: &Path,
        sd: &Path,
    ) -> anyhow::Result<Option<StageRecord>> {
        let (exp, stage) = (self.exp, &self.exp.stages[k]);
        let params = stage_params(self.dir, exp, stage)?;
        let own = sd.join("checkpoint");
        let from_own = own.join("state.json").is_file();
        let start: StageStart = if from_own {
            read_json(&sd.join("stage.json"))?
        } else {
            start_stage_clean(exp, k, seed_dir, sd)?
        };
        let resume = if from_own {
            Some(own)
        } else {
            start.source.clone()
        };
        eprintln!(
            "experiment {}: seed {seed}, stage {} ({}/{}), episodes {} → {}{}",
            exp.name,
            stage.name,
            k + 1,
            exp.stages.len(),
            start.start_episode,
            start.target_episodes,
            resume
                .as_ref()
                .map(|r| format!(", from {}", r.display()))
                .unwrap_or_default()
        );
        let pick = |names: &[String]| -> Vec<PrintJob> {
            names
                .iter()
                .filter_map(|n| self.jobs.get(n).cloned())
                .collect()
        };
        let job = Job {
            env: EnvKind::Print,
            algo: self.algo,
            episodes: start.target_episodes,
            seed,
            params,
            params_name: format!("{} stage {} (seed {seed})", self.dir.display(), stage.name),
            out: sd.to_path_buf(),
            resume,
            init_actor: None,
            print: pick(&exp.parts.train),
            select: pick(&exp.parts.select),
            progress: true,
            // from another run's checkpoint, each seed samples its own stream
            reseed: !from_own,
        };
        let s = uv_rl::job::run(&job, self.robot.clone(), self.tcp, self.stop)?;
        if s.interrupted {
            eprintln!(
                "experiment {}: interrupted in seed {seed}, stage {} at episode {}; the same command goes on from there",
                exp.name, stage.name, s.episodes
            );
            return Ok(None);
        }
        Ok(Some(StageRecord {
            seed,
            stage: stage.name.clone(),
            overlay: stage.overlay.clone(),
            source: start.source,
            start_episode: start.start_episode,
            end_episode: s.episodes,
            env_steps: s.env_steps,
            wall_s: s.wall_s,
            steps_per_s: s.steps_per_s,
            best: best_eval(sd)?,
            complete: true,
        }))
    }
}

/// With `--finish-now`: the stage in progress counts as the seed's last, marked incomplete,
/// once it has a checkpoint and an evaluated best policy (its own files, of this attempt);
/// before that the previous stage is the seed's last (None).
fn stopped_stage_record(
    exp: &Experiment,
    seed: u64,
    stage: &Stage,
    sd: &Path,
) -> anyhow::Result<Option<StageRecord>> {
    let ck = sd.join("checkpoint");
    let usable = sd.join("stage.json").is_file()
        && ck.join("state.json").is_file()
        && sd.join("best").join("policy.safetensors").is_file();
    if !usable && sd.exists() {
        eprintln!(
            "experiment {}: seed {seed}, stage {} has no checkpoint with an evaluated policy yet; the stage before it ships",
            exp.name, stage.name
        );
    }
    if !usable {
        return Ok(None);
    }
    let start: StageStart = read_json(&sd.join("stage.json"))?;
    let st = checkpoint_state(&ck)?;
    Ok(Some(StageRecord {
        seed,
        stage: stage.name.clone(),
        overlay: stage.overlay.clone(),
        source: start.source,
        start_episode: start.start_episode,
        end_episode: st.episode,
        env_steps: st.env_steps,
        wall_s: st.wall_s,
        steps_per_s: 0.0,
        best: best_eval(sd)?,
        complete: false,
    }))
}

/// Where stage `k` of a seed starts when it has no checkpoint of its own: the experiment's
/// `from` (the first stage) or the previous stage's handed-on checkpoint, at that
/// checkpoint's episode. The stage directory is cleared (an attempt that died before its
/// first checkpoint leaves logs and a best policy of a run now thrown away) and its
/// `stage.json` written.
fn start_stage_clean(
    exp: &Experiment,
    k: usize,
    seed_dir: &Path,
    sd: &Path,
) -> anyhow::Result<StageStart> {
    let stage = &exp.stages[k];
    let source = if k == 0 {
        exp.from
            .as_ref()
            .map(|f| -> anyhow::Result<PathBuf> {
                Ok(crate::train_common::from_checkpoint(&crate::cmd_parts::repo().join(f))?.dir)
            })
            .transpose()?
    } else {
        Some(handed_on(&seed_dir.join(&exp.stages[k - 1].name)))
    };
    let start_episode = source
        .as_deref()
        .map(|d| checkpoint_state(d).map(|st| st.episode))
        .transpose()?
        .unwrap_or(0);
    let s = StageStart {
        source,
        start_episode,
        target_episodes: start_episode + stage.episodes,
    };
    // an attempt that died before its first checkpoint leaves logs and a best
    // policy of a run that is now thrown away: start the stage clean
    if sd.exists() {
        std::fs::remove_dir_all(sd).with_context(|| format!("clearing {}", sd.display()))?;
    }
    std::fs::create_dir_all(sd).with_context(|| format!("creating {}", sd.display()))?;
    write_json(&sd.join("stage.json"), &s)?;
    Ok(s)
}

/// A checkout without the run directory (it is the repository's only from the first stop
/// that commits it; session 12 found a new checkout without the then git-ignored `run/`, and
/// seed 1 would have been trained again from scratch) still knows the seed that shipped: its
/// stages are in the shipped `lineage.json`, its last stage's best policy and whole agent are
/// the shipped `policy.safetensors` and `checkpoint/`, its logs are under `logs/`. Where that
/// seed has no directory under `run_dir`, its policy is of the experiment's algorithm, and the
/// lineage records the experiment's first stages for it as complete, with the same overlays
/// and episode counts (all of them, or a prefix when stages were added since), those stages are
/// written back (`done.json`, logs, the last one's `best/`), so that the experiment goes on
/// with the next stage or seed and can ship again. The directory is built beside and renamed
/// into place, so a restore that fails leaves nothing half-made. Anything else (no ship, a
/// ship of another recipe, a failure) is a warning and the seed trains as before; other
/// seeds' best policies do not ship, so they cannot be restored.
fn restore_shipped_seed(exp: &Experiment, run_dir: &Path, ship_dir: &Path) {
    match try_restore_shipped_seed(exp, run_dir, ship_dir) {
        Ok(Some((seed, n))) => eprintln!(
            "experiment {}: seed {seed} restored from {} ({n} stage(s); this checkout had no run directory for it)",
            exp.name,
            ship_dir.display()
        ),
        Ok(None) => {}
        Err(e) => eprintln!(
            "experiment {}: the shipped seed in {} is not restored ({e:#}); it trains again",
            exp.name,
            ship_dir.display()
        ),
    }
}

/// [`restore_shipped_seed`]: the seed and the number of stages restored, or None when there
/// is nothing to restore.
fn try_restore_shipped_seed(
    exp: &Experiment,
    run_dir: &Path,
    ship_dir: &Path,
) -> anyhow::Result<Option<(u64, usize)>> {
    let lineage = ship_dir.join("lineage.json");
    let policy = ship_dir.join("policy.safetensors");
    let meta_file = uv_rl::policy::meta_path(&policy);
    if !lineage.is_file() || !policy.is_file() || !meta_file.is_file() {
        return Ok(None);
    }
    let meta = uv_rl::policy::read_meta(&policy)?;
    let seed = meta.seed;
    let seed_dir = run_dir.join(format!("seed{seed}"));
    if seed_dir.exists() || !exp.seeds.contains(&seed) {
        return Ok(None);
    }
    ensure!(
        meta.algo == exp.algo,
        "its policy is {}, the experiment {}",
        meta.algo,
        exp.algo
    );
    let records: Vec<StageRecord> = read_json(&lineage)?;
    let mine = restorable_stages(exp, seed, &records)?;
    let building = run_dir.join(format!("seed{seed}.restoring"));
    if building.exists() {
        std::fs::remove_dir_all(&building)
            .with_context(|| format!("clearing {}", building.display()))?;
    }
    for (k, r) in mine.iter().enumerate() {
        let sd = building.join(&r.stage);
        std::fs::create_dir_all(&sd).with_context(|| format!("creating {}", sd.display()))?;
        for f in STAGE_LOGS {
            let shipped = ship_dir.join("logs").join(shipped_log_name(r, f));
            if shipped.is_file() {
                std::fs::copy(&shipped, sd.join(f))
                    .with_context(|| format!("copying {}", shipped.display()))?;
            }
        }
        if k + 1 == mine.len() {
            restore_best(ship_dir, &sd.join("best"), r)?;
        }
        write_json(&sd.join("done.json"), r)?;
    }
    std::fs::rename(&building, &seed_dir)
        .with_context(|| format!("moving {} into place", building.display()))?;
    Ok(Some((seed, mine.len())))
}

/// [`try_restore_shipped_seed`]: the shipped lineage's stages of `seed`, checked to be the
/// experiment's first stages (same names and overlays, complete, same episode counts).
fn restorable_stages<'r>(
    exp: &Experiment,
    seed: u64,
    records: &'r [StageRecord],
) -> anyhow::Result<Vec<&'r StageRecord>> {
    let mine: Vec<&StageRecord> = records.iter().filter(|r| r.seed == seed).collect();
    ensure!(
        !mine.is_empty() && mine.len() <= exp.stages.len(),
        "the lineage has {} stage(s) of seed {seed}, the experiment {}",
        mine.len(),
        exp.stages.len()
    );
    for (r, stage) in mine.iter().zip(&exp.stages) {
        ensure!(
            r.stage == stage.name && r.overlay == stage.overlay && r.complete,
            "its stage {} (overlay {:?}, complete: {}) is not the experiment's stage {} (overlay {:?})",
            r.stage,
            r.overlay,
            r.complete,
            stage.name,
            stage.overlay
        );
        ensure!(
            r.end_episode.checked_sub(r.start_episode) == Some(stage.episodes),
            "its stage {} ran {} episodes, the experiment's {}",
            r.stage,
            r.end_episode.saturating_sub(r.start_episode),
            stage.episodes
        );
    }
    Ok(mine)
}

/// [`try_restore_shipped_seed`]: the last restored stage's `best/` (`best`) from the ship in
/// `ship_dir`: its policy with its `.json`, its whole agent (`checkpoint/`) and, when the
/// lineage record `r` has one, its evaluation.
fn restore_best(ship_dir: &Path, best: &Path, r: &StageRecord) -> anyhow::Result<()> {
    let policy = ship_dir.join("policy.safetensors");
    let meta_file = uv_rl::policy::meta_path(&policy);
    std::fs::create_dir_all(best)?;
    let dest = best.join("policy.safetensors");
    std::fs::copy(&policy, &dest).with_context(|| format!("copying {}", policy.display()))?;
    std::fs::copy(&meta_file, uv_rl::policy::meta_path(&dest))
        .with_context(|| format!("copying {}", meta_file.display()))?;
    let ck = ship_dir.join("checkpoint");
    ensure!(
        ck.join("state.json").is_file(),
        "{} has no checkpoint to hand on",
        ship_dir.display()
    );
    copy_dir(&ck, &best.join("checkpoint"))?;
    if let Some(b) = &r.best {
        write_json(&best.join("eval.json"), b)?;
    }
    Ok(())
}
