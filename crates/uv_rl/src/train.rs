//! The training loop over vectorised environments, shared by every method: stepping, the
//! replay buffer, the schedule of gradient steps, checkpoints, resume and per-episode logs.
//! What differs between SAC, GAIL-SAC (Table 1), BC-SAC and HER-SAC ("future") is the
//! trainer's [`Algorithm`] ([`crate::algo`]); what runs beside learning (DAgger,
//! whole-path evaluation with best-policy keeping, periodic checkpoints) are its callbacks
//! ([`crate::callbacks`]).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

pub use crate::algo::{omega, Algo, UnknownAlgo};
pub use crate::callbacks::{EvalRecord, PathEval};

use crate::algo::{Algorithm, GradientStep};
use crate::buffer::ReplayBuffer;
use crate::callbacks::{BestPolicyEval, Callback, DaggerRelabel, StepContext};
use crate::env::{Env, VecEnv};
use crate::error::{io_err, Result, RlError};
use crate::expert::ExpertBuffer;
use crate::nets::NetSpec;
use crate::params::RlParams;
use crate::record::{append_row, save_checkpoint, Clock};
use crate::rng::Rng;
use crate::sac::Sac;

pub use crate::record::TrainState;

/// One finished episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeLog {
    /// Episodes finished so far, this one included.
    pub episode: usize,
    /// Sum of the episode's environment rewards.
    pub reward: f64,
    /// Steps of the episode.
    pub length: usize,
    /// The environment's success flag at the episode's last step.
    pub success: bool,
    /// Environment steps taken so far.
    pub env_steps: usize,
    /// Seconds of training so far.
    pub wall_s: f64,
    /// The imitation weight ω at the episode's end.
    pub omega: f64,
    /// SAC's temperature α at the episode's end.
    pub alpha: f64,
}

/// Trainer of one agent on N environments.
pub struct Trainer {
    /// The method trained (its algorithm type is built from it).
    pub algo: Algo,
    /// The recipe.
    pub params: RlParams,
    /// The agent being trained.
    pub agent: Sac,
    algorithm: Box<dyn Algorithm>,
    venv: VecEnv,
    buffer: ReplayBuffer,
    expert: Option<ExpertBuffer>,
    /// DAgger relabelling of the policy's own states into `expert` (printing MDP): run as a
    /// [`DaggerRelabel`] callback.
    pub dagger: Option<crate::expert::PrintDagger>,
    /// The last relabelling round.
    pub last_dagger: Option<crate::expert::DaggerRound>,
    /// Whole-path evaluation, when enabled: run as a [`BestPolicyEval`] callback.
    pub eval: Option<PathEval>,
    /// The last whole-path evaluation.
    pub last_eval: Option<EvalRecord>,
    /// The policy kept in `eval.best_policy`.
    pub best_eval: Option<EvalRecord>,
    /// Further callbacks, run after each vectorised step after DAgger and evaluation.
    pub callbacks: Vec<Box<dyn Callback>>,
    rng: Rng,
    obs: Vec<Vec<f32>>,
    ep_reward: Vec<f64>,
    ep_len: Vec<usize>,
    ep_success: Vec<bool>,
    /// The run's seed.
    pub seed: u64,
    /// Episodes finished.
    pub episode: usize,
    /// Environment steps taken.
    pub env_steps: usize,
    vec_steps: usize,
    /// Environment steps before learning (random actions); 0 after a resume.
    learning_starts: usize,
    clock: Clock,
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
        let (od, ad) = check_inputs(algo, &params, &envs, expert.as_ref())?;
        tch::manual_seed(seed as i64);
        let spec = NetSpec {
            obs_dim: od as i64,
            act_dim: ad as i64,
            hidden: params.sac.hidden.clone(),
        };
        let mut algorithm = algo.build(&params, envs.len());
        let agent = algorithm.new_agent(spec, &params.sac)?;
        let mut venv = VecEnv::new(envs, params.train.env_threads);
        let obs = venv.reset_all(seed);
        let n = venv.len();
        Ok(Trainer {
            algo,
            algorithm,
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
            callbacks: Vec::new(),
            rng: Rng::new(seed ^ 0xA5A5_A5A5),
            obs,
            ep_reward: vec![0.0; n],
            ep_len: vec![0; n],
            ep_success: vec![false; n],
            seed,
            episode: 0,
            env_steps: 0,
            vec_steps: 0,
            clock: Clock::starting_at(0.0),
            step_rewards: None,
        })
    }

    /// Seconds of training, over every resumed process.
    pub fn wall_s(&self) -> f64 {
        self.clock.wall_s()
    }

    /// The imitation weight ω now (the algorithm's, at the current episode).
    pub fn omega(&self) -> f64 {
        self.algorithm.omega(self.episode)
    }

    /// The algorithm type being trained.
    pub fn algorithm(&self) -> &dyn Algorithm {
        self.algorithm.as_ref()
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

    /// One vectorised step (N transitions), the callbacks, and the updates it triggers;
    /// returns the episodes that ended.
    pub fn step(&mut self) -> Result<Vec<EpisodeLog>> {
        let n = self.venv.len();
        let actions = self.actions(n);
        let steps = self.venv.step_all(&actions);
        let mut ended = Vec::new();
        for (i, st) in steps.into_iter().enumerate() {
            if let Some(r) = &mut self.step_rewards {
                r.push(st.reward);
            }
            self.buffer
                .push(&self.obs[i], &actions[i], st.reward, &st.obs, st.terminated);
            self.algorithm
                .on_transition(i, &self.obs[i], &actions[i], &st);
            self.ep_reward[i] += st.reward as f64;
            self.ep_len[i] += 1;
            self.ep_success[i] = st.success;
            self.env_steps += 1;
            if st.terminated || st.truncated {
                ended.push(self.end_episode(i));
            } else {
                self.obs[i] = st.obs;
            }
        }
        self.vec_steps += 1;
        self.run_callbacks(n)?;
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

    /// The actions of the next vectorised step: uniform random before learning starts,
    /// else sampled from the policy.
    fn actions(&mut self, n: usize) -> Vec<Vec<f32>> {
        let ad = self.agent.spec.act_dim as usize;
        if self.env_steps < self.learning_starts {
            (0..n)
                .map(|_| (0..ad).map(|_| self.rng.range(-1.0, 1.0) as f32).collect())
                .collect()
        } else {
            self.agent.act_batch(&self.obs, false)
        }
    }

    /// Environment `i`'s episode ended: the algorithm's relabelling, the log, a reset.
    fn end_episode(&mut self, i: usize) -> EpisodeLog {
        self.algorithm
            .on_episode_end(i, &*self.venv.envs[i], &mut self.buffer, &mut self.rng);
        self.episode += 1;
        let log = EpisodeLog {
            episode: self.episode,
            reward: self.ep_reward[i],
            length: self.ep_len[i],
            success: self.ep_success[i],
            env_steps: self.env_steps,
            wall_s: self.wall_s(),
            omega: self.omega(),
            alpha: self.agent.alpha(),
        };
        self.ep_reward[i] = 0.0;
        self.ep_len[i] = 0;
        self.ep_success[i] = false;
        self.obs[i] = self.venv.envs[i].reset(None);
        log
    }

    /// The callbacks after a vectorised step of `n` environment steps, in order: DAgger
    /// relabelling, whole-path evaluation, then [`Trainer::callbacks`].
    fn run_callbacks(&mut self, n: usize) -> Result<()> {
        let mut ctx = StepContext {
            agent: &self.agent,
            algorithm: self.algorithm.as_ref(),
            expert: self.expert.as_mut(),
            rng: &mut self.rng,
            params: &self.params,
            algo: self.algo,
            seed: self.seed,
            episode: self.episode,
            env_steps: self.env_steps,
            learning_starts: self.learning_starts,
            n_steps: n,
            clock: &self.clock,
        };
        let mut dagger = self.dagger.as_ref().map(|dagger| DaggerRelabel {
            dagger,
            last: &mut self.last_dagger,
        });
        let mut eval = self.eval.as_ref().map(|eval| BestPolicyEval {
            eval,
            last: &mut self.last_eval,
            best: &mut self.best_eval,
        });
        let built_in = [
            dagger.as_mut().map(|c| c as &mut dyn Callback),
            eval.as_mut().map(|c| c as &mut dyn Callback),
        ];
        for callback in built_in.into_iter().flatten() {
            callback.on_step(&mut ctx)?;
        }
        for callback in &mut self.callbacks {
            callback.on_step(&mut ctx)?;
        }
        Ok(())
    }

    /// Pairs in the expert buffer (demonstrations + relabelled).
    pub fn expert_len(&self) -> usize {
        self.expert.as_ref().map_or(0, |e| e.len())
    }

    /// One gradient step: a replay mini-batch, then what the algorithm does with it.
    fn gradient_step(&mut self) {
        let batch = self
            .buffer
            .sample(self.params.sac.batch_size, &mut self.rng);
        self.algorithm.gradient_step(GradientStep {
            agent: &mut self.agent,
            batch: &batch,
            expert: self.expert.as_ref(),
            rng: &mut self.rng,
            episode: self.episode,
        });
    }

    /// The trainer's state now, as its checkpoints record it.
    pub fn train_state(&self, env_name: &str) -> TrainState {
        let at = (self.episode, self.env_steps);
        TrainState::now(self.algo, env_name, self.seed, at, &self.clock, &self.rng)
    }

    /// Write a checkpoint into `dir` (networks + `state.json` + `params.yaml`), atomically:
    /// written to `dir.tmp` first, then renamed, so an interrupted save leaves the previous one.
    pub fn save_checkpoint(&self, dir: &Path, env_name: &str) -> Result<()> {
        save_checkpoint(
            dir,
            &self.agent,
            self.algorithm.as_ref(),
            &self.train_state(env_name),
            &self.params,
        )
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
        self.algorithm.load(dir)?;
        self.episode = state.episode;
        self.env_steps = state.env_steps;
        self.clock = Clock::starting_at(state.wall_s);
        self.rng = Rng::from_state(state.rng_state);
        self.learning_starts = 0;
        Ok(state)
    }
}

/// The observation and action sizes of a trainer's inputs, after checking them: valid
/// params, at least one environment, demonstrations when the method needs them, of the
/// environments' sizes.
fn check_inputs(
    algo: Algo,
    params: &RlParams,
    envs: &[Box<dyn Env>],
    expert: Option<&ExpertBuffer>,
) -> Result<(usize, usize)> {
    params.validate().map_err(|e| RlError::Params {
        file: "recipe".into(),
        reason: e.to_string(),
    })?;
    let first = envs.first().ok_or_else(|| RlError::Params {
        file: "recipe".into(),
        reason: "no environment".into(),
    })?;
    let (od, ad) = (first.obs_dim(), first.act_dim());
    if algo.needs_expert() && expert.is_none_or(|e| e.is_empty()) {
        return Err(RlError::Expert {
            reason: format!("{} needs expert demonstrations", algo.name()),
        });
    }
    if let Some(e) = expert {
        if e.obs_dim != od || e.act_dim != ad {
            return Err(RlError::Shape {
                what: "expert observation".into(),
                expected: od,
                got: e.obs_dim,
            });
        }
    }
    Ok((od, ad))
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

/// The rows of CSV log `path` after its header, each parsed by `row` from its columns; a
/// line with fewer than `min_cols` columns, or one `row` refuses, is an error naming the file
/// and the line and saying what was expected (`header`).
pub(crate) fn parse_csv_rows<T>(
    path: &Path,
    header: &str,
    min_cols: usize,
    row: impl Fn(&[&str]) -> Option<T>,
) -> Result<Vec<T>> {
    let text = std::fs::read_to_string(path).map_err(|e| io_err(path, "read", e))?;
    let mut out = Vec::new();
    for (ln, line) in text.lines().enumerate().skip(1) {
        let cols: Vec<&str> = line.split(',').collect();
        let parsed = if cols.len() >= min_cols {
            row(&cols)
        } else {
            None
        };
        let Some(r) = parsed else {
            return Err(RlError::Params {
                file: path.display().to_string(),
                reason: format!("line {}: expected {header}", ln + 1),
            });
        };
        out.push(r);
    }
    Ok(out)
}

/// Read the (episode, reward) columns of a run's CSV.
pub fn read_csv(path: &Path) -> Result<Vec<(usize, f64, bool)>> {
    parse_csv_rows(path, "episode,reward,length,success,...", 4, |c| {
        Some((c[0].parse().ok()?, c[1].parse().ok()?, c[3] == "1"))
    })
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// Records what each step's context says.
    #[derive(Debug)]
    struct Recorder {
        seen: std::sync::Arc<std::sync::Mutex<Vec<(usize, bool)>>>,
    }

    impl Callback for Recorder {
        fn on_step(&mut self, ctx: &mut StepContext<'_>) -> Result<()> {
            let due = ctx.due(4);
            self.seen
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push((ctx.env_steps, due));
            Ok(())
        }
    }

    #[test]
    fn a_callback_runs_after_every_vectorised_step() {
        let _rng = crate::TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
        let mut p = RlParams::default();
        p.sac.hidden = vec![8];
        p.sac.batch_size = 4;
        p.sac.learning_starts = 6;
        let envs: Vec<Box<dyn Env>> = vec![
            Box::new(crate::env::toy::ToyEnv::new(0)),
            Box::new(crate::env::toy::ToyEnv::new(1)),
        ];
        let mut t = Trainer::new(Algo::Sac, p, envs, None, 1).unwrap();
        let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        t.callbacks.push(Box::new(Recorder { seen: seen.clone() }));
        for _ in 0..6 {
            t.step().unwrap();
        }
        let seen = seen.lock().unwrap().clone();
        // two environments: 2 steps each time; due every 4 once learning started at 6
        assert_eq!(
            seen,
            [
                (2, false),
                (4, false),
                (6, false),
                (8, true),
                (10, false),
                (12, true)
            ]
        );
    }
}

/// A task run after each finished episode, with the trainer after the step's gradient steps
/// (what [`Trainer::run`] hands its `on_episode`). It lives with the trainer, which it sees
/// whole; the callbacks after each vectorised step ([`crate::callbacks`]) see a
/// [`StepContext`] instead.
pub trait EpisodeCallback {
    /// Episode `log` ended.
    fn on_episode(&mut self, log: &EpisodeLog, trainer: &Trainer) -> Result<()>;
}

/// The periodic checkpoint of a job (`OUT/checkpoint` every `train.checkpoint_every`
/// episodes): writes the trainer's checkpoint into `dir` each time the episode count
/// reaches a multiple of `every_episodes`.
#[derive(Debug, Clone)]
pub struct CheckpointEvery {
    /// The checkpoint directory (replaced atomically at each save).
    pub dir: PathBuf,
    /// The environment's name, recorded in `state.json`.
    pub env_name: String,
    /// Episodes between checkpoints (at least 1).
    pub every_episodes: usize,
}

impl EpisodeCallback for CheckpointEvery {
    fn on_episode(&mut self, log: &EpisodeLog, trainer: &Trainer) -> Result<()> {
        if log.episode % self.every_episodes.max(1) == 0 {
            trainer.save_checkpoint(&self.dir, &self.env_name)?;
        }
        Ok(())
    }
}
