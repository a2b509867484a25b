//! `uv_print train --experiment DIR`: every stage of a training recipe from one command
//! (issue 21, item 4), on a set of corpus parts, resumable after any interruption, ending
//! in a shipped policy with its lineage, logs and a per-part report.
//!
//! `DIR/experiment.yaml` names the algorithm, the seeds, a base recipe, an optional
//! policy to start from, the parts (training, selection, test: disjoint by part) and the
//! ordered stages, each an overlay on the base recipe and a number of episodes:
//!
//! ```yaml
//! name: general_gail_sac        # ships as policies/<name>/
//! algo: gail-sac
//! seeds: [1, 2, 3]
//! recipe: base.yaml             # relative to DIR
//! from: policies/windshield_gail_sac.safetensors   # optional, relative to the repository
//! parts:
//!   train: [windshield, flat_plate, flat_plate@other]
//!   select: [long_strip]
//!   test: [half_pipe]
//! stages:
//!   - {name: corpus, overlay: corpus.yaml, episodes: 4000}
//! ```
//!
//! A part is a corpus name (`parts/`, plus `windshield`), at its default placement or, with
//! `@other`, at its other one. Its reference is imported with its own `toolpath.yaml` and its
//! expert planned with `optimal` once; both are kept in `RUN/experts/`.
//!
//! **Where it goes on.** Each seed's stage runs in `RUN/seed<S>/<stage>/` (RUN: `--out`, or
//! `DIR/run`; its `experts/` is git-ignored and planned again, each seed's directory is
//! committed at a stop, since a new checkout holds only what the repository does). A stage
//! with `done.json` is finished; one with a checkpoint resumes from it up
//! to the episode count recorded in its `stage.json`; otherwise it starts from the previous
//! stage's best checkpoint (its last one when no evaluation ran), the first stage from
//! `from` (or from scratch). Ctrl-C or SIGTERM checkpoints and stops; the same command goes
//! on from there. A seed whose directory is missing but whose policy shipped is restored from
//! the ship ([`restore_shipped_seed`]).
//!
//! **Selection** (written down, and only on the selection parts): within a stage, `best/` is
//! the policy whose whole-path evaluation over the selection parts is best by the recipe's
//! `train.select` (uv_rl `PathEval`; `parts_geometric_mean` in the shipped experiment). The
//! shipped policy is the last stage's best of the seed whose best is best by the same rule.
//! The test parts take part in nothing but the final report.
//!
//! **Shipping.** When every stage of every seed is done (or with `--finish-now`, which says
//! so in the lineage), `policies/<name>/` receives `policy.safetensors` + `.json`, the whole
//! agent at that policy (`checkpoint/`, for `--from`), `lineage.json` (every stage of every
//! seed: source, episodes, env steps, wall time, best selection error), every stage's
//! `rewards.csv` / `eval.csv` / `eval_parts.csv` under `logs/`, and `report.md` / `report.json`:
//! every seed's best policy planned (pure, from the closed-form IK nearest the expert's first
//! joints, as `uv_print plan` does) over every part, with its role.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::{bail, ensure, Context as _};
use serde::{Deserialize, Serialize};
use uv_core::JointTrajectory;
use uv_kinematics::{FrameId, Robot};
use uv_planning::{Method, PlannerConfig};
use uv_rl::job::{EnvKind, Job, PrintJob};
use uv_rl::policy::PrintPolicy;
use uv_rl::train::{Algo, EvalRecord, TrainState};
use uv_rl::RlParams;
use uv_toolpath::{RefFrame, ReferencePath};

/// `DIR/experiment.yaml`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// The policy ships as `policies/<name>/`.
    pub name: String,
    /// `sac`, `gail-sac` or `bc-sac` (the printing MDP).
    pub algo: String,
    pub seeds: Vec<u64>,
    /// Base recipe, relative to the experiment directory.
    pub recipe: PathBuf,
    /// Start the first stage from this policy's checkpoint (relative to the repository).
    #[serde(default)]
    pub from: Option<PathBuf>,
    pub parts: PartSets,
    pub stages: Vec<Stage>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartSets {
    pub train: Vec<String>,
    pub select: Vec<String>,
    #[serde(default)]
    pub test: Vec<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stage {
    pub name: String,
    /// Overlay on the base recipe (relative to the experiment directory): only the keys it
    /// changes.
    #[serde(default)]
    pub overlay: Option<PathBuf>,
    pub episodes: usize,
}

/// A part name without its placement (`flat_plate@other` → `flat_plate`).
fn part_of(name: &str) -> &str {
    name.split_once('@').map_or(name, |(p, _)| p)
}

impl Experiment {
    pub fn load(dir: &Path) -> anyhow::Result<Self> {
        let file = dir.join("experiment.yaml");
        let e: Experiment = uv_core::yaml::read(&file)?;
        e.validate()
            .with_context(|| format!("{}", file.display()))?;
        Ok(e)
    }

    fn validate(&self) -> anyhow::Result<()> {
        ensure!(
            !self.name.is_empty()
                && self
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-'),
            "name: `{}` must be letters, digits, _ or - (it names policies/<name>/)",
            self.name
        );
        ensure!(!self.seeds.is_empty(), "seeds: at least one");
        ensure!(!self.stages.is_empty(), "stages: at least one");
        ensure!(
            !self.parts.train.is_empty(),
            "parts.train: at least one part"
        );
        ensure!(
            !self.parts.select.is_empty(),
            "parts.select: at least one part (the best policy is chosen on them, never on the test parts)"
        );
        let mut seen: BTreeMap<&str, &str> = BTreeMap::new();
        for (role, names) in [
            ("train", &self.parts.train),
            ("select", &self.parts.select),
            ("test", &self.parts.test),
        ] {
            for n in names {
                if let Some(other) = seen.insert(part_of(n), role) {
                    ensure!(
                        other == role,
                        "parts: `{}` is in both {other} and {role}; a part (at any placement) belongs to one set",
                        part_of(n)
                    );
                }
            }
        }
        let mut seeds = std::collections::BTreeSet::new();
        for s in &self.seeds {
            ensure!(seeds.insert(*s), "seeds: {s} twice");
        }
        ensure!(
            self.name != "training",
            "name: `training` is policies/training/ (the shipped training logs); choose another"
        );
        let mut stages = std::collections::BTreeSet::new();
        for s in &self.stages {
            ensure!(
                !s.name.is_empty()
                    && s.name
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-'),
                "stages: name `{}` must be letters, digits, _ or - (it names a directory)",
                s.name
            );
            ensure!(stages.insert(s.name.as_str()), "stages: `{}` twice", s.name);
            ensure!(s.episodes > 0, "stages.{}: episodes must be > 0", s.name);
        }
        algo(&self.algo)?;
        Ok(())
    }

    /// Every part with its role, training parts first.
    fn roles(&self) -> Vec<(String, &'static str)> {
        let mut v = Vec::new();
        for (role, names) in [
            ("train", &self.parts.train),
            ("select", &self.parts.select),
            ("test", &self.parts.test),
        ] {
            v.extend(names.iter().map(|n| (n.clone(), role)));
        }
        v
    }
}

/// The experiment's `algo` (uv_rl's names): any method that trains on the printing MDP,
/// i.e. all but HER-SAC (its relabelling needs a goal-conditioned environment).
fn algo(name: &str) -> anyhow::Result<Algo> {
    match name.parse::<Algo>() {
        Ok(Algo::HerSac) | Err(_) => {
            bail!("algo: `{name}` is not one of sac, gail-sac, bc-sac")
        }
        Ok(algo) => Ok(algo),
    }
}

/// Overlay `top` on `base`: mappings merge key by key, anything else is replaced.
pub fn merge_yaml(base: &mut serde_yaml::Value, top: serde_yaml::Value) {
    match (base, top) {
        (serde_yaml::Value::Mapping(b), serde_yaml::Value::Mapping(t)) => {
            for (k, v) in t {
                match b.get_mut(&k) {
                    Some(slot) => merge_yaml(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

/// The recipe of a stage: the base with the stage's overlay on top.
fn stage_params(dir: &Path, exp: &Experiment, stage: &Stage) -> anyhow::Result<RlParams> {
    let read = |rel: &Path| -> anyhow::Result<serde_yaml::Value> {
        Ok(uv_core::yaml::read(&dir.join(rel))?)
    };
    let mut v = read(&exp.recipe)?;
    let mut name = exp.recipe.display().to_string();
    if let Some(o) = &stage.overlay {
        merge_yaml(&mut v, read(o)?);
        name = format!("{name} + {}", o.display());
    }
    // from the merged value: a line number of its re-serialised text would point nowhere
    Ok(RlParams::from_yaml_value(
        &format!("{} ({name})", dir.display()),
        v,
    )?)
}

/// A part's reference and expert, imported and planned once into `RUN/experts/<part>/`.
fn part_job(
    robot: &Robot,
    tcp: FrameId,
    run: &Path,
    name: &str,
    cfg: &PlannerConfig,
) -> anyhow::Result<PrintJob> {
    let (part, placement) = match name.split_once('@') {
        None => (name, "default"),
        Some((p, "other")) => (p, "other"),
        Some((_, pl)) => bail!("part `{name}`: placement `{pl}` is not `other`"),
    };
    let dir = run.join("experts").join(name);
    let (ref_file, expert_file) = (dir.join("ref.json"), dir.join("expert.json"));
    if !(ref_file.is_file() && expert_file.is_file()) {
        let cases =
            crate::cmd_parts::cases(&crate::cmd_parts::repo().join("parts"), &[part.to_owned()])?;
        let case = cases
            .iter()
            .find(|c| c.placement == placement)
            .with_context(|| format!("part `{name}`: no such corpus part (see parts/README.md)"))?;
        ensure!(
            case.expect == uv_toolpath::corpus::Expect::Printable,
            "part `{name}`: its {placement} placement is out of reach"
        );
        let reference =
            uv_toolpath::import_file(&case.program, None, &case.params, RefFrame::BaseLink)
                .with_context(|| format!("part `{name}`: importing {}", case.program.display()))?
                .reference;
        eprintln!("experiment: planning the expert of {name} with optimal");
        let planned = uv_planning::plan(robot, tcp, &reference, Method::Optimal, cfg)
            .with_context(|| format!("part `{name}`: planning its expert"))?;
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        // written beside and renamed into place: a stop mid-write leaves no half file that
        // a later run would take for the expert
        let (ref_tmp, expert_tmp) = (dir.join("ref.json.tmp"), dir.join("expert.json.tmp"));
        reference.save(&ref_tmp)?;
        planned.trajectory.save(&expert_tmp)?;
        std::fs::rename(&ref_tmp, &ref_file)
            .with_context(|| format!("writing {}", ref_file.display()))?;
        std::fs::rename(&expert_tmp, &expert_file)
            .with_context(|| format!("writing {}", expert_file.display()))?;
    }
    Ok(PrintJob {
        reference: ReferencePath::load(&ref_file)?,
        reference_name: name.to_owned(),
        expert: JointTrajectory::load(&expert_file)?,
        window: None,
    })
}

/// `RUN/seed<S>/<stage>/stage.json`: what a stage started from, written when it starts.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct StageStart {
    /// Checkpoint it started from (none: from scratch).
    source: Option<PathBuf>,
    start_episode: usize,
    /// The episode count it runs to.
    target_episodes: usize,
}

/// `done.json` and one stage of `lineage.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StageRecord {
    pub seed: u64,
    pub stage: String,
    pub overlay: Option<PathBuf>,
    pub source: Option<PathBuf>,
    pub start_episode: usize,
    pub end_episode: usize,
    pub env_steps: usize,
    /// Wall time of the whole lineage up to the end of this stage (all resumes), s.
    pub wall_s: f64,
    pub steps_per_s: f64,
    /// The stage's best evaluation on the selection parts (its record: the worst part's
    /// errors and the geometric mean of the parts' maxima).
    pub best: Option<EvalRecord>,
    /// Finished (`false`: stopped early by `--finish-now`).
    pub complete: bool,
}

fn read_json<T: serde::de::DeserializeOwned>(f: &Path) -> anyhow::Result<T> {
    let text = std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}", f.display()))
}

fn write_json<T: Serialize>(f: &Path, v: &T) -> anyhow::Result<()> {
    std::fs::write(f, serde_json::to_string_pretty(v)? + "\n")
        .with_context(|| format!("writing {}", f.display()))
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

/// The logs a stage writes, shipped under `logs/` ([`shipped_log_name`]).
const STAGE_LOGS: [&str; 3] = ["rewards.csv", "eval.csv", "eval_parts.csv"];

/// The name under the ship's `logs/` of stage log `file` of the stage `r` records.
fn shipped_log_name(r: &StageRecord, file: &str) -> String {
    format!("seed{}_{}_{file}", r.seed, r.stage)
}

fn best_eval(stage_dir: &Path) -> anyhow::Result<Option<EvalRecord>> {
    let f = stage_dir.join("best").join("eval.json");
    f.is_file().then(|| read_json(&f)).transpose()
}

/// One row of the report.
#[derive(Debug, Clone, Serialize)]
pub struct ReportRow {
    /// `seed N` (that seed's last-stage best), or `start (from)`: the policy the experiment
    /// started from, planned the same way (the baseline).
    pub policy: String,
    pub part: String,
    pub role: &'static str,
    pub points: usize,
    pub max_error_mm: f64,
    pub print_max_error_mm: f64,
    pub rms_error_mm: f64,
    pub max_orientation_error_deg: f64,
}

/// Where the policy ships and the rule that picks its seed.
struct Ship {
    dir: PathBuf,
    rule: uv_rl::params::EvalSelection,
}

/// Ship: every seed's last-stage best (and `from`) planned over every part (the report),
/// the shipped seed chosen by `ship.rule`, and `ship.dir` written beside and renamed into
/// place (policy, agent, lineage, logs, report); the report is printed on stdout.
fn finish(
    exp: &Experiment,
    run_dir: &Path,
    ship: &Ship,
    jobs: &BTreeMap<String, PrintJob>,
    records: &[StageRecord],
    robot: Arc<Robot>,
    tcp: FrameId,
) -> anyhow::Result<()> {
    // each seed's last stage reached
    let mut last: BTreeMap<u64, &StageRecord> = BTreeMap::new();
    for r in records {
        last.insert(r.seed, r);
    }
    ensure!(
        !last.is_empty(),
        "experiment {}: no stage has run yet",
        exp.name
    );
    // every seed's policy, and the one the experiment started from (`from`) as the baseline
    let mut policies: Vec<(String, PathBuf)> = last
        .values()
        .map(|r| (format!("seed {}", r.seed), stage_policy(run_dir, r)))
        .collect();
    if let Some(f) = &exp.from {
        policies.push(("start (from)".into(), crate::cmd_parts::repo().join(f)));
    }
    let rows = report_rows(exp, &policies, jobs, &robot, tcp)?;
    let chosen = choose_seed(&last, ship.rule).context("no seed")?;
    let final_dir = ship.dir.as_path();
    ensure!(
        !final_dir.exists() || final_dir.join("lineage.json").is_file(),
        "{} exists and is not a shipped experiment (no lineage.json): not replacing it",
        final_dir.display()
    );
    // everything is written beside and renamed into place at the end, so a failure leaves
    // the previous ship as it was
    let building = PathBuf::from(format!("{}.tmp", final_dir.display()));
    if building.exists() {
        std::fs::remove_dir_all(&building)
            .with_context(|| format!("clearing {}", building.display()))?;
    }
    let ship = building.as_path();
    std::fs::create_dir_all(ship.join("logs"))?;
    ship_policy(exp, run_dir, chosen, ship)?;
    ship_lineage_and_logs(run_dir, records, ship)?;
    write_json(&ship.join("report.json"), &rows)?;
    let md = report_markdown(exp, records, &rows, chosen);
    std::fs::write(ship.join("report.md"), &md)?;
    if final_dir.exists() {
        std::fs::remove_dir_all(final_dir)
            .with_context(|| format!("replacing {}", final_dir.display()))?;
    }
    std::fs::rename(ship, final_dir)
        .with_context(|| format!("moving {} into place", ship.display()))?;
    println!("{md}");
    eprintln!("experiment {}: wrote {}", exp.name, final_dir.display());
    Ok(())
}

/// The policy of the stage `r` records: its best, else its last.
fn stage_policy(run_dir: &Path, r: &StageRecord) -> PathBuf {
    let sd = run_dir.join(format!("seed{}", r.seed)).join(&r.stage);
    let best = sd.join("best").join("policy.safetensors");
    if best.is_file() {
        best
    } else {
        sd.join("policy.safetensors")
    }
}

/// The report's rows: each `(label, policy file)` planned (pure, from the expert's first
/// joints) over every part with a job, in role order.
fn report_rows(
    exp: &Experiment,
    policies: &[(String, PathBuf)],
    jobs: &BTreeMap<String, PrintJob>,
    robot: &Arc<Robot>,
    tcp: FrameId,
) -> anyhow::Result<Vec<ReportRow>> {
    let mut rows = Vec::new();
    for (label, pf) in policies {
        let policy = PrintPolicy::load(pf).with_context(|| format!("loading {}", pf.display()))?;
        for (name, role) in exp.roles() {
            let Some(job) = jobs.get(&name) else { continue };
            let q0 = job
                .expert
                .points
                .first()
                .map(|p| p.positions_rad)
                .unwrap_or_default();
            let (mdp, roll) =
                uv_rl::plan::plan_with_policy(robot.clone(), tcp, &job.reference, &policy, &q0)
                    .with_context(|| format!("planning {name} with {}", pf.display()))?;
            rows.push(ReportRow {
                policy: label.clone(),
                part: name.clone(),
                role,
                points: mdp.task.len(),
                max_error_mm: roll.max_position_error_mm(),
                print_max_error_mm: roll.max_position_error_where(&mdp.task.print),
                rms_error_mm: roll.rms_position_error_mm(),
                max_orientation_error_deg: roll.max_orientation_error_deg(),
            });
        }
    }
    Ok(rows)
}

/// The shipped seed's last stage: the best last-stage evaluation on the selection parts by
/// the recipe's own `rule` (the test parts play no part); a seed without one ranks last, the
/// first of equals wins. None only when `last` is empty.
fn choose_seed<'r>(
    last: &BTreeMap<u64, &'r StageRecord>,
    rule: uv_rl::params::EvalSelection,
) -> Option<&'r StageRecord> {
    let mut chosen: Option<&StageRecord> = None;
    for r in last.values().copied() {
        let better = match (chosen.and_then(|c| c.best), r.best) {
            (_, None) => chosen.is_none(),
            (None, Some(_)) => true,
            (Some(c), Some(b)) => b.better_than(&c, rule),
        };
        if better {
            chosen = Some(r);
        }
    }
    chosen
}

/// Into the ship being built (`ship`): the chosen stage's policy, its whole agent
/// (`checkpoint/`, when it has one) and its metadata naming both and the experiment.
fn ship_policy(
    exp: &Experiment,
    run_dir: &Path,
    chosen: &StageRecord,
    ship: &Path,
) -> anyhow::Result<()> {
    let pf = stage_policy(run_dir, chosen);
    let dest = ship.join("policy.safetensors");
    std::fs::copy(&pf, &dest).with_context(|| format!("copying {}", pf.display()))?;
    let mut meta = PrintPolicy::load(&pf)?.meta;
    let ck = pf.with_file_name("checkpoint");
    if ck.join("state.json").is_file() {
        copy_dir(&ck, &ship.join("checkpoint"))?;
        meta.checkpoint = Some("checkpoint".into());
    } else {
        meta.checkpoint = None;
    }
    meta.recipe = format!(
        "experiments/{} (seed {}, stage {}{}; lineage.json)",
        exp.name,
        chosen.seed,
        chosen.stage,
        if chosen.complete {
            ""
        } else {
            ", stopped early"
        }
    );
    uv_rl::policy::write_meta(&meta, &dest)?;
    Ok(())
}

/// Into the ship being built (`ship`): `lineage.json` (sources inside the repository
/// relative to it) and every stage's logs under `logs/`.
fn ship_lineage_and_logs(
    run_dir: &Path,
    records: &[StageRecord],
    ship: &Path,
) -> anyhow::Result<()> {
    // sources inside the repository are written relative to it (the file ships)
    let repo = crate::cmd_parts::repo();
    let shipped_records: Vec<StageRecord> = records
        .iter()
        .map(|r| StageRecord {
            source: r.source.as_ref().map(|s| {
                s.strip_prefix(&repo)
                    .map_or_else(|_| s.clone(), Path::to_path_buf)
            }),
            ..r.clone()
        })
        .collect();
    write_json(&ship.join("lineage.json"), &shipped_records)?;
    for r in records {
        let sd = run_dir.join(format!("seed{}", r.seed)).join(&r.stage);
        for f in STAGE_LOGS {
            if sd.join(f).is_file() {
                std::fs::copy(sd.join(f), ship.join("logs").join(shipped_log_name(r, f)))?;
            }
        }
    }
    Ok(())
}

fn copy_dir(from: &Path, to: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(to)?;
    for e in std::fs::read_dir(from)? {
        let e = e?;
        if e.file_type()?.is_file() {
            std::fs::copy(e.path(), to.join(e.file_name()))?;
        }
    }
    Ok(())
}

fn report_markdown(
    exp: &Experiment,
    records: &[StageRecord],
    rows: &[ReportRow],
    chosen: &StageRecord,
) -> String {
    let mut s = format!(
        "# {}\n\nShipped: seed {} (its best is the best on the selection parts by the recipe's `train.select`; test parts take no part in any choice). \
         Pure policy, planned as `uv_print plan` does (closed-form IK nearest the expert's first joints, then the policy alone).\n\n\
         ## Stages\n\nBest on the selection parts: the geometric mean over them of each one's maximum error (what `parts_geometric_mean` selects on), and the worst part's maximum.\n\n| seed | stage | episodes | env steps | wall s (lineage) | steps/s | best: geometric mean mm | best: worst part mm | complete |\n|---:|---|---|---:|---:|---:|---:|---:|---|\n",
        exp.name, chosen.seed
    );
    for r in records {
        s.push_str(&format!(
            "| {} | {} | {} → {} | {} | {:.0} | {:.0} | {} | {} | {} |\n",
            r.seed,
            r.stage,
            r.start_episode,
            r.end_episode,
            r.env_steps,
            r.wall_s,
            r.steps_per_s,
            r.best
                .and_then(|b| b.parts_geomean_max_error_mm)
                .map_or_else(|| "—".into(), |g| format!("{g:.3}")),
            r.best
                .map_or_else(|| "—".into(), |b| format!("{:.3}", b.max_error_mm)),
            if r.complete {
                "yes"
            } else {
                "no (stopped early)"
            }
        ));
    }
    s.push_str(
        "\n## Per part\n\nOrientation error: the geodesic angle of the error rotation, as the evaluator, the planner's reply and the training logs give it.\n\n| policy | part | role | points | max error mm | max error, print points mm | RMS mm | max orientation error ° |\n|---|---|---|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} |\n",
            r.policy,
            r.part,
            r.role,
            r.points,
            r.max_error_mm,
            r.print_max_error_mm,
            r.rms_error_mm,
            r.max_orientation_error_deg
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlays_merge_key_by_key() {
        let mut base: serde_yaml::Value =
            serde_yaml::from_str("sac: {lr_actor: 0.1, batch_size: 8}\ntrain: {n_envs: 2}\n")
                .unwrap();
        let top: serde_yaml::Value =
            serde_yaml::from_str("sac: {lr_actor: 0.2}\nprint: {horizon: 9}\n").unwrap();
        merge_yaml(&mut base, top);
        let want: serde_yaml::Value = serde_yaml::from_str(
            "sac: {lr_actor: 0.2, batch_size: 8}\ntrain: {n_envs: 2}\nprint: {horizon: 9}\n",
        )
        .unwrap();
        assert_eq!(base, want);
    }

    fn exp(yaml: &str) -> anyhow::Result<Experiment> {
        let e: Experiment = serde_yaml::from_str(yaml)?;
        e.validate()?;
        Ok(e)
    }

    #[test]
    fn a_part_belongs_to_one_set_at_any_placement() {
        let ok = "name: x\nalgo: gail-sac\nseeds: [1]\nrecipe: base.yaml\nparts: {train: [a, a@other], select: [b], test: [c]}\nstages: [{name: s, episodes: 1}]\n";
        assert!(exp(ok).is_ok());
        let leak = ok.replace("test: [c]", "test: [a@other]");
        let e = format!("{:#}", exp(&leak).unwrap_err());
        assert!(e.contains("`a` is in both train and test"), "{e}");
        let no_select = ok.replace("select: [b]", "select: []");
        let e = format!("{:#}", exp(&no_select).unwrap_err());
        assert!(e.contains("parts.select"), "{e}");
        let bad_algo = ok.replace("gail-sac", "her-sac");
        assert!(format!("{:#}", exp(&bad_algo).unwrap_err()).contains("her-sac"));
        let twice = ok.replace(
            "[{name: s, episodes: 1}]",
            "[{name: s, episodes: 1}, {name: s, episodes: 2}]",
        );
        assert!(format!("{:#}", exp(&twice).unwrap_err()).contains("`s` twice"));
        let seeds = ok.replace("seeds: [1]", "seeds: [1, 1]");
        assert!(format!("{:#}", exp(&seeds).unwrap_err()).contains("seeds: 1 twice"));
        let escape = ok.replace("{name: s,", "{name: ../s,");
        assert!(format!("{:#}", exp(&escape).unwrap_err()).contains("names a directory"));
        let training = ok.replace("name: x", "name: training");
        assert!(format!("{:#}", exp(&training).unwrap_err()).contains("policies/training/"));
    }

    #[test]
    fn the_shipped_experiment_file_is_valid() {
        let dir = crate::cmd_parts::repo().join("experiments/general_gail_sac");
        let e = Experiment::load(&dir).unwrap();
        for s in &e.stages {
            stage_params(&dir, &e, s).unwrap();
        }
        assert_eq!(
            stage_params(&dir, &e, &e.stages[0])
                .unwrap()
                .print
                .observation,
            uv_rl::params::Observation::Relative
        );
    }
}
