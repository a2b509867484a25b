//! Callbacks of the training loop (as stable-baselines3's `BaseCallback._on_step`): what
//! runs beside learning without being part of an algorithm.
//!
//! * [`Callback`]: after each vectorised step, before the gradient steps it triggers, with
//!   a [`StepContext`] onto the trainer: [`DaggerRelabel`] (DAgger relabelling of the
//!   policy's own states into the expert buffer) and [`BestPolicyEval`] (whole-path
//!   evaluation, `eval.csv` / `eval_parts.csv`, the best policy kept in `OUT/best/`). The
//!   trainer runs these two from its `dagger` / `eval` settings, then its own list
//!   ([`crate::train::Trainer::callbacks`]).
//!
//! The callbacks after each finished episode, which see the trainer whole, live with it
//! ([`crate::train::EpisodeCallback`], [`crate::train::CheckpointEvery`]): this module
//! depends on the trainer's records ([`crate::record`]), never on the trainer.

mod dagger;
mod eval;

pub use dagger::DaggerRelabel;
pub use eval::{BestPolicyEval, EvalRecord, PathEval};

use std::path::Path;

use crate::algo::{Algo, Algorithm};
use crate::error::Result;
use crate::expert::ExpertBuffer;
use crate::params::RlParams;
use crate::record::{save_checkpoint, Clock, TrainState};
use crate::rng::Rng;
use crate::sac::Sac;

/// What a [`Callback`] sees after a vectorised step: the agent, the expert buffer and the
/// sampling generator (the trainer's own: draws made here come in the trainer's order), and
/// the counters.
#[derive(Debug)]
pub struct StepContext<'a> {
    /// The agent being trained.
    pub agent: &'a Sac,
    /// The method's algorithm type (its own networks go into checkpoints too).
    pub algorithm: &'a dyn Algorithm,
    /// Expert demonstrations (plus DAgger pairs), when the job has them.
    pub expert: Option<&'a mut ExpertBuffer>,
    /// The trainer's sampling generator.
    pub rng: &'a mut Rng,
    /// The recipe.
    pub params: &'a RlParams,
    /// The method trained.
    pub algo: Algo,
    /// The run's seed.
    pub seed: u64,
    /// Episodes finished so far.
    pub episode: usize,
    /// Environment steps taken so far.
    pub env_steps: usize,
    /// Environment steps before learning (0 after a resume).
    pub learning_starts: usize,
    /// Environment steps of this vectorised step (one per environment).
    pub n_steps: usize,
    pub(crate) clock: &'a Clock,
}

impl StepContext<'_> {
    /// Whether a periodic task every `every` environment steps falls within the steps just
    /// taken (never before learning starts; `every` = 0: never).
    pub fn due(&self, every: usize) -> bool {
        every > 0
            && self.env_steps >= self.learning_starts
            && self.env_steps / every != (self.env_steps - self.n_steps) / every
    }

    /// Seconds of training, over every resumed process.
    pub fn wall_s(&self) -> f64 {
        self.clock.wall_s()
    }

    /// The trainer's state now, as its checkpoints record it.
    pub fn train_state(&self, env_name: &str) -> TrainState {
        let at = (self.episode, self.env_steps);
        TrainState::now(self.algo, env_name, self.seed, at, self.clock, self.rng)
    }

    /// Write the whole trainer's checkpoint into `dir`, as
    /// [`crate::train::Trainer::save_checkpoint`] does.
    pub fn save_checkpoint(&self, dir: &Path, env_name: &str) -> Result<()> {
        save_checkpoint(
            dir,
            self.agent,
            self.algorithm,
            &self.train_state(env_name),
            self.params,
        )
    }
}

/// A task run after each vectorised step, before that step's gradient steps.
pub trait Callback: std::fmt::Debug {
    /// One vectorised step was taken.
    fn on_step(&mut self, ctx: &mut StepContext<'_>) -> Result<()>;
}
