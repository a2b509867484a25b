//! The training loop for SAC, GAIL-SAC (Table 1), BC-SAC and HER-SAC ("future"), over
//! vectorised environments, with checkpoints, resume and per-episode logs.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use serde::{Deserialize, Serialize};
use tch::Tensor;

use crate::buffer::ReplayBuffer;
use crate::env::{Env, VecEnv};
use crate::error::{io_err, Result, RlError};
use crate::expert::ExpertBuffer;
use crate::nets::NetSpec;
use crate::params::RlParams;
use crate::params::{EvalSelection, GailNegatives};
use crate::rng::Rng;
use crate::sac::{Imitation, Sac};

/// The algorithms of the paper's comparisons.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algo {
    Sac,
    GailSac,
    BcSac,
    HerSac,
}

impl Algo {
    pub fn name(self) -> &'static str {
        match self {
            Algo::Sac => "sac",
            Algo::GailSac => "gail-sac",
            Algo::BcSac => "bc-sac",
            Algo::HerSac => "her-sac",
        }
    }

    pub fn needs_expert(self) -> bool {
        matches!(self, Algo::GailSac | Algo::BcSac)
    }
}

/// A training algorithm name that is not one of [`Algo`]'s.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown algorithm '{given}' (sac, gail-sac, bc-sac, her-sac)")]
pub struct UnknownAlgo {
    /// The name given.
    pub given: String,
}

impl std::str::FromStr for Algo {
    type Err = UnknownAlgo;
    fn from_str(s: &str) -> std::result::Result<Self, UnknownAlgo> {
        match s {
            "sac" => Ok(Algo::Sac),
            "gail-sac" => Ok(Algo::GailSac),
            "bc-sac" | "bc" => Ok(Algo::BcSac),
            "her-sac" => Ok(Algo::HerSac),
            _ => Err(UnknownAlgo {
                given: s.to_owned(),
            }),
        }
    }
}

/// ω of Eq. 27 at episode i (0 after N).
pub fn omega(i: usize, n: usize) -> f64 {
    if i > n || n == 0 {
        0.0
    } else {
        1.0 / (1.0 + (0.05 * (i as f64 - n as f64 / 2.0)).exp())
    }
}

/// One finished episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeLog {
    pub episode: usize,
    pub reward: f64,
    pub length: usize,
    pub success: bool,
    pub env_steps: usize,
    pub wall_s: f64,
    pub omega: f64,
    pub alpha: f64,
}

/// Trainer state saved with each checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainState {
    pub algo: Algo,
    pub env: String,
    pub seed: u64,
    pub episode: usize,
    pub env_steps: usize,
    pub wall_s: f64,
    pub rng_state: u64,
    pub torch_threads: i32,
}

impl TrainState {
    /// The file of a checkpoint directory that holds its state.
    pub const FILE: &'static str = "state.json";

    /// Read the state of the checkpoint in `dir` (`dir/state.json`): the one reader, for
    /// resuming ([`Trainer::load_checkpoint`]), fine-tuning (`train --from`) and the
    /// experiment's stages.
    pub fn read(dir: &Path) -> Result<TrainState> {
        let f = dir.join(Self::FILE);
        let text = std::fs::read_to_string(&f).map_err(|e| io_err(&f, "read", e))?;
        serde_json::from_str(&text).map_err(|e| RlError::Checkpoint {
            file: f.display().to_string(),
            reason: e.to_string(),
        })
    }
}

#[derive(Debug, Clone)]
struct HerStep {
    obs: Vec<f32>,
    act: Vec<f32>,
    next_obs: Vec<f32>,
    done: bool,
    achieved: Vec<f32>,
}

/// Whole-path evaluation of the deployed policy during training
/// (`train.eval_every_env_steps`, printing MDP): the rollout `uv_print plan` makes, from the
/// expert's first joints at rest, with the dense inference of planning.
#[derive(Debug)]
pub struct PathEval {
    /// The parts rolled out, by name: the training part, or the selection parts of a
    /// corpus run. Each evaluation's record is the worst over them (the largest of each
    /// error), and with more than one part every part's own row goes to
    /// `OUT/eval_parts.csv`.
    pub parts: Vec<(String, crate::env::print::PrintMdp)>,
    pub every_env_steps: usize,
    /// Every evaluation, one row (`OUT/eval.csv`).
    pub csv: PathBuf,
    /// Where the best policy so far is kept (`OUT/best/policy.safetensors`, with its `.json`,
    /// `eval.json` and the whole agent at that moment in `checkpoint/`).
    pub best_policy: PathBuf,
    /// Metadata written beside the best policy (`episodes` set at each save).
    pub meta: crate::policy::PolicyMeta,
}

/// One whole-path evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EvalRecord {
    pub episode: usize,
    pub env_steps: usize,
    pub wall_s: f64,
    /// Largest TCP position error over all reference points, mm.
    pub max_error_mm: f64,
    /// The same over the printed points only, mm.
    pub print_max_error_mm: f64,
    pub rms_error_mm: f64,
    pub max_orientation_error_deg: f64,
    /// The geometric mean over the evaluated parts of each one's `max_error_mm` (one part:
    /// its own). Absent in records written before session 10.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parts_geomean_max_error_mm: Option<f64>,
}

impl EvalRecord {
    /// The selection rule of `OUT/best` ([`EvalSelection`]): the lower maximum error over
    /// all points, or over the printed points (all points breaking a tie).
    pub fn better_than(&self, other: &EvalRecord, rule: EvalSelection) -> bool {
        match rule {
            EvalSelection::AllPoints => self.max_error_mm < other.max_error_mm,
            EvalSelection::PrintPoints => {
                (self.print_max_error_mm, self.max_error_mm)
                    < (other.print_max_error_mm, other.max_error_mm)
            }
            EvalSelection::PartsGeometricMean => {
                // a record without the figure (older runs) is beaten by any with one
                let g = |r: &EvalRecord| r.parts_geomean_max_error_mm.unwrap_or(f64::INFINITY);
                (g(self), self.max_error_mm) < (g(other), other.max_error_mm)
            }
        }
    }
}

/// Trainer of one agent on N environments.
pub struct Trainer {
    pub algo: Algo,
    pub params: RlParams,
    pub agent: Sac,
    venv: VecEnv,
    buffer: ReplayBuffer,
    expert: Option<ExpertBuffer>,
    /// DAgger relabelling of the policy's own states into `expert` (printing MDP).
    pub dagger: Option<crate::expert::PrintDagger>,
    /// The last relabelling round.
    pub last_dagger: Option<crate::expert::DaggerRound>,
    /// Whole-path evaluation, when enabled.
    pub eval: Option<PathEval>,
    pub last_eval: Option<EvalRecord>,
    /// The policy kept in `eval.best_policy`.
    pub best_eval: Option<EvalRecord>,
    rng: Rng,
    obs: Vec<Vec<f32>>,
    ep_reward: Vec<f64>,
    ep_len: Vec<usize>,
    ep_success: Vec<bool>,
    her: Vec<Vec<HerStep>>,
    pub seed: u64,
    pub episode: usize,
    pub env_steps: usize,
    vec_steps: usize,
    /// Environment steps before learning (random actions); 0 after a resume.
    learning_starts: usize,
    wall_before_s: f64,
    started: Instant,
    /// Every environment reward in order, when enabled (determinism tests).
    pub step_rewards: Option<Vec<f32>>,
}

impl std::fmt::Debug for Trainer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trainer")
            .field("algo", &self.algo)
            .field("episode", &self.episode)
            .field("env_steps", &self.env_steps)
            .finish()
    }
}

impl Trainer {
    /// Seeds libtorch (`tch::manual_seed(seed)`) and every environment (`seed + i`).
    pub fn new(
        algo: Algo,
        params: RlParams,
        envs: Vec<Box<dyn Env>>,
        expert: Option<ExpertBuffer>,
        seed: u64,
    ) -> Result<Self> {
        params.validate().map_err(|e| RlError::Params {
            file: "recipe".into(),
            reason: e.to_string(),
        })?;
        let first = envs.first().ok_or_else(|| RlError::Params {
            file: "recipe".into(),
            reason: "no environment".into(),
        })?;
        let (od, ad) = (first.obs_dim(), first.act_dim());
        if algo.needs_expert() && expert.as_ref().is_none_or(|e| e.is_empty()) {
            return Err(RlError::Expert {
                reason: format!("{} needs expert demonstrations", algo.name()),
            });
        }
        if let Some(e) = &expert {
            if e.obs_dim != od || e.act_dim != ad {
                return Err(RlError::Shape {
                    what: "expert observation".into(),
                    expected: od,
                    got: e.obs_dim,
                });
            }
        }
        tch::manual_seed(seed as i64);
        let spec = NetSpec {
            obs_dim: od as i64,
            act_dim: ad as i64,
            hidden: params.sac.hidden.clone(),
        };
        let disc_lr = (algo == Algo::GailSac).then_some(params.gail.lr_disc);
        let mut agent = Sac::new(spec, params.sac.clone(), disc_lr)?;
        if algo == Algo::GailSac {
            agent.gail_reward_coef = params.gail.reward_coef;
            agent.label_smoothing = params.gail.label_smoothing;
        }
        let mut venv = VecEnv::new(envs, params.train.env_threads);
        let obs = venv.reset_all(seed);
        let n = venv.len();
        Ok(Trainer {
            algo,
            buffer: ReplayBuffer::new(od, ad, params.sac.buffer_size),
            learning_starts: params.sac.learning_starts,
            params,
            agent,
            venv,
            expert,
            dagger: None,
            last_dagger: None,
            eval: None,
            last_eval: None,
            best_eval: None,
            rng: Rng::new(seed ^ 0xA5A5_A5A5),
            obs,
            ep_reward: vec![0.0; n],
            ep_len: vec![0; n],
            ep_success: vec![false; n],
            her: vec![Vec::new(); n],
            seed,
            episode: 0,
            env_steps: 0,
            vec_steps: 0,
            wall_before_s: 0.0,
            started: Instant::now(),
            step_rewards: None,
        })
    }

    pub fn wall_s(&self) -> f64 {
        self.wall_before_s + self.started.elapsed().as_secs_f64()
    }

    pub fn omega(&self) -> f64 {
        match self.algo {
            Algo::GailSac => omega(self.episode, self.params.gail.n_gail),
            Algo::BcSac => omega(self.episode, self.params.bc.n_bc),
            _ => 0.0,
        }
    }

    /// Run until `episodes` episodes are done in total or `stop` is set; `on_episode` sees
    /// each finished episode.
    pub fn run(
        &mut self,
        episodes: usize,
        stop: &AtomicBool,
        on_episode: &mut dyn FnMut(&EpisodeLog, &Trainer) -> Result<()>,
    ) -> Result<()> {
        while self.episode < episodes && !stop.load(Ordering::Relaxed) {
            for log in self.step()? {
                on_episode(&log, self)?;
            }
        }
        Ok(())
    }

    /// One vectorised step (N transitions) and the updates it triggers; returns the
    /// episodes that ended.
    pub fn step(&mut self) -> Result<Vec<EpisodeLog>> {
        let n = self.venv.len();
        let ad = self.agent.spec.act_dim as usize;
        let actions: Vec<Vec<f32>> = if self.env_steps < self.learning_starts {
            (0..n)
                .map(|_| (0..ad).map(|_| self.rng.range(-1.0, 1.0) as f32).collect())
                .collect()
        } else {
            self.agent.act_batch(&self.obs, false)
        };
        let steps = self.venv.step_all(&actions);
        let mut ended = Vec::new();
        for (i, st) in steps.into_iter().enumerate() {
            if let Some(r) = &mut self.step_rewards {
                r.push(st.reward);
            }
            self.buffer
                .push(&self.obs[i], &actions[i], st.reward, &st.obs, st.terminated);
            if self.algo == Algo::HerSac {
                if let Some(g) = &st.achieved_goal {
                    self.her[i].push(HerStep {
                        obs: self.obs[i].clone(),
                        act: actions[i].clone(),
                        next_obs: st.obs.clone(),
                        done: st.terminated,
                        achieved: g.clone(),
                    });
                }
            }
            self.ep_reward[i] += st.reward as f64;
            self.ep_len[i] += 1;
            self.ep_success[i] = st.success;
            self.env_steps += 1;
            if st.terminated || st.truncated {
                if self.algo == Algo::HerSac {
                    self.her_relabel(i);
                }
                self.episode += 1;
                ended.push(EpisodeLog {
                    episode: self.episode,
                    reward: self.ep_reward[i],
                    length: self.ep_len[i],
                    success: self.ep_success[i],
                    env_steps: self.env_steps,
                    wall_s: self.wall_s(),
                    omega: self.omega(),
                    alpha: self.agent.alpha(),
                });
                self.ep_reward[i] = 0.0;
                self.ep_len[i] = 0;
                self.ep_success[i] = false;
                self.obs[i] = self.venv.envs[i].reset(None);
            } else {
                self.obs[i] = st.obs;
            }
        }
        self.vec_steps += 1;
        self.maybe_relabel(n);
        self.maybe_evaluate(n)?;
        let p = &self.params.sac;
        if self.env_steps >= self.learning_starts
            && self.buffer.len() >= p.batch_size
            && self.vec_steps % p.train_every == 0
        {
            for _ in 0..p.gradient_steps {
                self.gradient_step();
            }
        }
        Ok(ended)
    }

    /// Whether a periodic task every `every` environment steps falls within the `n` steps
    /// just taken (never before learning starts; `every` = 0: never).
    fn due(&self, every: usize, n: usize) -> bool {
        every > 0
            && self.env_steps >= self.learning_starts
            && self.env_steps / every != (self.env_steps - n) / every
    }

    /// A DAgger round when one is due (after learning has started); `n` environment steps
    /// were just taken.
    fn maybe_relabel(&mut self, n: usize) {
        if !self.due(self.params.dagger.every_env_steps, n) {
            return;
        }
        let (Some(dagger), Some(expert)) = (&self.dagger, &mut self.expert) else {
            return;
        };
        let agent = &self.agent;
        let mut policy = |o: &[f32]| {
            agent
                .act_batch(&[o.to_vec()], true)
                .pop()
                .unwrap_or_default()
        };
        self.last_dagger = Some(dagger.round(&mut policy, expert, &mut self.rng));
    }

    /// A whole-path evaluation when one is due; keeps the best policy.
    fn maybe_evaluate(&mut self, n: usize) -> Result<()> {
        let Some(ev) = &self.eval else {
            return Ok(());
        };
        if !self.due(ev.every_env_steps, n) {
            return Ok(());
        }
        let policy = self.agent.deployed_policy()?;
        let mut rec: Option<EvalRecord> = None;
        let (mut log_sum, mut evaluated) = (0.0f64, 0usize);
        for (name, mdp) in &ev.parts {
            let Some(q0) = mdp.task.expert_q.first() else {
                continue;
            };
            let r = crate::plan::rollout(mdp, Some(&policy), *q0);
            let part = EvalRecord {
                episode: self.episode,
                env_steps: self.env_steps,
                wall_s: self.wall_s(),
                max_error_mm: r.max_position_error_mm(),
                print_max_error_mm: r.max_position_error_where(&mdp.task.print),
                rms_error_mm: r.rms_position_error_mm(),
                max_orientation_error_deg: r.max_orientation_error_deg(),
                parts_geomean_max_error_mm: None,
            };
            log_sum += part.max_error_mm.max(1e-9).ln();
            evaluated += 1;
            if ev.parts.len() > 1 {
                append_row(
                    &ev.csv.with_file_name("eval_parts.csv"),
                    "episode,env_steps,part,max_error_mm,print_max_error_mm,rms_error_mm,max_orientation_error_deg",
                    &format!(
                        "{},{},{},{:.4},{:.4},{:.4},{:.4}",
                        part.episode,
                        part.env_steps,
                        name,
                        part.max_error_mm,
                        part.print_max_error_mm,
                        part.rms_error_mm,
                        part.max_orientation_error_deg
                    ),
                )?;
            }
            rec = Some(match rec {
                None => part,
                Some(w) => EvalRecord {
                    max_error_mm: w.max_error_mm.max(part.max_error_mm),
                    print_max_error_mm: w.print_max_error_mm.max(part.print_max_error_mm),
                    rms_error_mm: w.rms_error_mm.max(part.rms_error_mm),
                    max_orientation_error_deg: w
                        .max_orientation_error_deg
                        .max(part.max_orientation_error_deg),
                    ..w
                },
            });
        }
        let Some(mut rec) = rec else {
            return Ok(());
        };
        rec.parts_geomean_max_error_mm = Some((log_sum / evaluated.max(1) as f64).exp());
        append_row(
            &ev.csv,
            "episode,env_steps,wall_s,max_error_mm,print_max_error_mm,rms_error_mm,max_orientation_error_deg",
            &format!(
                "{},{},{:.3},{:.4},{:.4},{:.4},{:.4}",
                rec.episode,
                rec.env_steps,
                rec.wall_s,
                rec.max_error_mm,
                rec.print_max_error_mm,
                rec.rms_error_mm,
                rec.max_orientation_error_deg
            ),
        )?;
        let rule = self.params.train.select;
        if self.best_eval.is_none_or(|b| rec.better_than(&b, rule)) {
            if let Some(dir) = ev.best_policy.parent() {
                std::fs::create_dir_all(dir).map_err(|e| io_err(dir, "create", e))?;
            }
            self.agent.save_policy(&ev.best_policy)?;
            let meta = crate::policy::PolicyMeta {
                episodes: self.episode,
                ..ev.meta.clone()
            };
            crate::policy::write_meta(&meta, &ev.best_policy)?;
            let ej = ev.best_policy.with_file_name("eval.json");
            let text = serde_json::to_string_pretty(&rec).map_err(|e| io_err(&ej, "write", e))?;
            std::fs::write(&ej, text).map_err(|e| io_err(&ej, "write", e))?;
            // the whole agent too, so that training can go on from the best policy
            // (`--resume OUT/best/checkpoint`): an actor alone does not fine-tune (docs/rl.md)
            let ckpt = ev.best_policy.with_file_name("checkpoint");
            self.save_checkpoint(&ckpt, "print")?;
            self.best_eval = Some(rec);
        }
        self.last_eval = Some(rec);
        Ok(())
    }

    /// Pairs in the expert buffer (demonstrations + relabelled).
    pub fn expert_len(&self) -> usize {
        self.expert.as_ref().map_or(0, |e| e.len())
    }

    /// "Future" strategy: k relabelled copies of each transition with a goal achieved later
    /// in the same episode.
    fn her_relabel(&mut self, i: usize) {
        let ep = std::mem::take(&mut self.her[i]);
        let env = &self.venv.envs[i];
        for t in 0..ep.len() {
            for _ in 0..self.params.her.k_future {
                let f = t + self.rng.below(ep.len() - t);
                let goal = &ep[f].achieved;
                let (mut o, mut no) = (ep[t].obs.clone(), ep[t].next_obs.clone());
                if !env.relabel(&mut o, goal) || !env.relabel(&mut no, goal) {
                    return;
                }
                let Some(r) = env.goal_reward(&ep[t].achieved, goal) else {
                    return;
                };
                self.buffer.push(&o, &ep[t].act, r, &no, ep[t].done);
            }
        }
    }

    fn gradient_step(&mut self) {
        let batch = self
            .buffer
            .sample(self.params.sac.batch_size, &mut self.rng);
        let w = self.omega();
        let bs = self.params.sac.batch_size;
        match (self.algo, &self.expert) {
            (Algo::GailSac, Some(expert)) => {
                let gail_active =
                    self.episode <= self.params.gail.n_gail || self.params.gail.reward_coef > 0.0;
                let on_expert_states = self.params.gail.negatives == GailNegatives::ExpertStates;
                if gail_active {
                    for _ in 0..self.params.gail.disc_steps.max(1) {
                        let (eo, ea) = expert.sample(bs, &mut self.rng);
                        if on_expert_states {
                            let (no, _) = expert.sample(bs, &mut self.rng);
                            let na = self.agent.sample_actions(&no);
                            self.agent.update_discriminator(&eo, &ea, &no, &na);
                        } else {
                            self.agent
                                .update_discriminator(&eo, &ea, &batch.obs, &batch.act);
                        }
                    }
                }
                let states = on_expert_states.then(|| expert.sample(bs, &mut self.rng).0);
                let im = if self.episode <= self.params.gail.n_gail {
                    Imitation::Gail {
                        omega: w,
                        states: states.as_ref(),
                    }
                } else {
                    Imitation::None
                };
                self.agent.update(&batch, im);
            }
            (Algo::BcSac, Some(expert)) if self.episode <= self.params.bc.n_bc => {
                let (eo, ea) = expert.sample(bs, &mut self.rng);
                self.agent.update(
                    &batch,
                    Imitation::Bc {
                        omega: w,
                        weight: self.params.bc.weight,
                        expert_obs: &eo,
                        expert_act: &ea,
                    },
                );
            }
            _ => {
                self.agent.update(&batch, Imitation::None);
            }
        }
    }

    /// Write a checkpoint into `dir` (networks + `state.json`), atomically: written to
    /// `dir.tmp` first, then renamed, so an interrupted save leaves the previous one.
    pub fn save_checkpoint(&self, dir: &Path, env_name: &str) -> Result<()> {
        let tmp = PathBuf::from(format!("{}.tmp", dir.display()));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(|e| io_err(&tmp, "remove", e))?;
        }
        self.agent.save(&tmp)?;
        let state = TrainState {
            algo: self.algo,
            env: env_name.into(),
            seed: self.seed,
            episode: self.episode,
            env_steps: self.env_steps,
            wall_s: self.wall_s(),
            rng_state: self.rng.state(),
            torch_threads: tch::get_num_threads(),
        };
        let text = serde_json::to_string_pretty(&state)
            .map_err(|e| io_err(&tmp, "write state.json", e))?;
        std::fs::write(tmp.join("state.json"), text)
            .map_err(|e| io_err(&tmp, "write state.json", e))?;
        let yaml = serde_yaml::to_string(&self.params)
            .map_err(|e| io_err(&tmp, "write params.yaml", e))?;
        std::fs::write(tmp.join("params.yaml"), yaml)
            .map_err(|e| io_err(&tmp, "write params.yaml", e))?;
        if dir.exists() {
            std::fs::remove_dir_all(dir).map_err(|e| io_err(dir, "replace", e))?;
        }
        std::fs::rename(&tmp, dir).map_err(|e| io_err(dir, "rename the checkpoint into", e))?;
        Ok(())
    }

    /// A new sampling stream for `seed` (replay, expert and DAgger draws), mixed with the
    /// episode count: a stage that starts from another run's checkpoint
    /// ([`crate::job::Job::reseed`]) would otherwise draw the same stream for every seed.
    pub fn reseed(&mut self, seed: u64) {
        self.rng = Rng::new(
            seed ^ 0xA5A5_A5A5 ^ (self.episode as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
        );
    }

    /// Resume from a checkpoint: networks, counters and the sampling generator. The replay
    /// buffer and Adam moments are not saved; learning restarts once the buffer holds a
    /// batch (no random warm-up).
    pub fn load_checkpoint(&mut self, dir: &Path) -> Result<TrainState> {
        let f = dir.join(TrainState::FILE);
        let state = TrainState::read(dir)?;
        if state.algo != self.algo {
            return Err(RlError::Checkpoint {
                file: f.display().to_string(),
                reason: format!(
                    "was trained with {}, not {}",
                    state.algo.name(),
                    self.algo.name()
                ),
            });
        }
        self.agent.load(dir)?;
        self.episode = state.episode;
        self.env_steps = state.env_steps;
        self.wall_before_s = state.wall_s;
        self.started = Instant::now();
        self.rng = Rng::from_state(state.rng_state);
        self.learning_starts = 0;
        Ok(state)
    }
}

/// Append one episode to a CSV (header written when the file is new).
pub fn append_csv(path: &Path, log: &EpisodeLog) -> Result<()> {
    append_row(
        path,
        "episode,reward,length,success,env_steps,wall_s,omega,alpha",
        &format!(
            "{},{:.6},{},{},{},{:.3},{:.6},{:.6}",
            log.episode,
            log.reward,
            log.length,
            log.success as u8,
            log.env_steps,
            log.wall_s,
            log.omega,
            log.alpha
        ),
    )
}

/// Append one CSV row, writing `header` first when the file is new.
fn append_row(path: &Path, header: &str, row: &str) -> Result<()> {
    let new = !path.exists();
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| io_err(path, "open", e))?;
    if new {
        writeln!(f, "{header}").map_err(|e| io_err(path, "write", e))?;
    }
    writeln!(f, "{row}").map_err(|e| io_err(path, "write", e))
}

/// Read the (episode, reward) columns of a run's CSV.
pub fn read_csv(path: &Path) -> Result<Vec<(usize, f64, bool)>> {
    let text = std::fs::read_to_string(path).map_err(|e| io_err(path, "read", e))?;
    let mut out = Vec::new();
    for (ln, line) in text.lines().enumerate().skip(1) {
        let cols: Vec<&str> = line.split(',').collect();
        let bad = || RlError::Params {
            file: path.display().to_string(),
            reason: format!(
                "line {}: expected episode,reward,length,success,...",
                ln + 1
            ),
        };
        if cols.len() < 4 {
            return Err(bad());
        }
        let e = cols[0].parse().map_err(|_| bad())?;
        let r = cols[1].parse().map_err(|_| bad())?;
        out.push((e, r, cols[3] == "1"));
    }
    Ok(out)
}

/// Moving average over a window (the curves of Figs. 7 and 9 are smoothed this way).
pub fn moving_average(x: &[f64], window: usize) -> Vec<f64> {
    let w = window.max(1);
    let mut out = Vec::with_capacity(x.len());
    let mut sum = 0.0;
    for i in 0..x.len() {
        sum += x[i];
        if i >= w {
            sum -= x[i - w];
        }
        out.push(sum / (i + 1).min(w) as f64);
    }
    out
}

/// Evaluate the deterministic policy of `agent` for `episodes` episodes of `env`:
/// mean episode reward and success rate.
pub fn evaluate(agent: &Sac, env: &mut dyn Env, episodes: usize, seed: u64) -> (f64, f64) {
    let mut total = 0.0;
    let mut wins = 0;
    for e in 0..episodes {
        let mut obs = env.reset(Some(seed.wrapping_add(e as u64)));
        loop {
            let a = agent.act_batch(std::slice::from_ref(&obs), true);
            let st = env.step(&a[0]);
            total += st.reward as f64;
            obs = st.obs;
            if st.terminated || st.truncated {
                wins += st.success as usize;
                break;
            }
        }
    }
    (
        total / episodes.max(1) as f64,
        wins as f64 / episodes.max(1) as f64,
    )
}

/// Tensor helper for tests: the number of elements of a tensor.
pub fn numel(t: &Tensor) -> usize {
    t.size().iter().product::<i64>() as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(max_error_mm: f64, print_max_error_mm: f64) -> EvalRecord {
        EvalRecord {
            episode: 0,
            env_steps: 0,
            wall_s: 0.0,
            max_error_mm,
            print_max_error_mm,
            rms_error_mm: 0.0,
            max_orientation_error_deg: 0.0,
            parts_geomean_max_error_mm: None,
        }
    }

    #[test]
    fn selection_rules_rank_evaluations() {
        let (links_good, swaths_good) = (rec(2.9, 1.4), rec(5.0, 0.6));
        assert!(links_good.better_than(&swaths_good, EvalSelection::AllPoints));
        assert!(!swaths_good.better_than(&links_good, EvalSelection::AllPoints));
        assert!(swaths_good.better_than(&links_good, EvalSelection::PrintPoints));
        assert!(!links_good.better_than(&swaths_good, EvalSelection::PrintPoints));
        // equal on the swaths: all points decide; equal in everything: not better
        assert!(rec(3.0, 0.6).better_than(&swaths_good, EvalSelection::PrintPoints));
        assert!(!swaths_good.better_than(&swaths_good, EvalSelection::PrintPoints));
        // over parts: one part at 4 m and one at 1 mm beats 4.5 m and 5 mm, whose worst
        // part is barely worse
        let g = |max: f64, geomean: Option<f64>| EvalRecord {
            parts_geomean_max_error_mm: geomean,
            ..rec(max, max)
        };
        let (progress, stuck) = (g(4000.0, Some(63.2)), g(4500.0, Some(150.0)));
        assert!(progress.better_than(&stuck, EvalSelection::PartsGeometricMean));
        assert!(!stuck.better_than(&progress, EvalSelection::PartsGeometricMean));
        // a record without the figure loses to any with one
        assert!(stuck.better_than(&g(1.0, None), EvalSelection::PartsGeometricMean));
    }
}
