//! One algorithm type per method of the paper's comparisons (as stable-baselines3 has one
//! class per algorithm over a shared SAC core): [`SacAlgo`], [`GailSac`], [`BcSac`] and
//! [`HerSac`], each implementing [`Algorithm`], what differs between the methods:
//!
//! * the agent it trains and the networks of its own ([`Algorithm::new_agent`]: GAIL-SAC's
//!   discriminator, which it holds, uses and checkpoints: [`Algorithm::save`]);
//! * the imitation weight ω at an episode ([`Algorithm::omega`], Eq. 27);
//! * what one gradient step does with the replay batch and the expert buffer
//!   ([`Algorithm::gradient_step`]: discriminator steps, L_GAIL and the adversarial reward,
//!   the BC term, plain SAC; the terms are [`crate::sac::ImitationTerm`] and
//!   [`crate::sac::RewardTerm`] handed to the shared [`Sac::update`]);
//! * whether transitions are kept for relabelling, and the relabelling at an episode's end
//!   ([`Algorithm::on_transition`], [`Algorithm::on_episode_end`]: HER's "future").
//!
//! [`Algo`] stays the public name of a method (checkpoints' `state.json`, the CLI) and
//! builds its algorithm type ([`Algo::build`]); the trainer ([`crate::train::Trainer`])
//! holds a `Box<dyn Algorithm>` and never matches on [`Algo`].

mod bc_sac;
mod gail_sac;
mod her_sac;
mod sac;

pub use bc_sac::BcSac;
pub use gail_sac::GailSac;
pub use her_sac::{HerSac, HerStep};
pub use sac::SacAlgo;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::buffer::{Batch, ReplayBuffer};
use crate::env::{Env, Step};
use crate::error::Result;
use crate::expert::ExpertBuffer;
use crate::nets::NetSpec;
use crate::params::{RlParams, SacParams};
use crate::rng::Rng;
use crate::sac::Sac;

/// The algorithms of the paper's comparisons, by name (`sac`, `gail-sac`, `bc-sac`,
/// `her-sac`: the spelling of `state.json` and of the CLI).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algo {
    /// Plain SAC (§3.4).
    Sac,
    /// SAC with GAIL's actor term (Table 1, Eq. 26–27).
    GailSac,
    /// SAC with a behaviour-cloning actor term.
    BcSac,
    /// SAC with hindsight relabelling ("future"), on goal-conditioned environments.
    HerSac,
}

impl Algo {
    /// Every method, in the order the tools list them.
    pub const ALL: [Algo; 4] = [Algo::Sac, Algo::GailSac, Algo::BcSac, Algo::HerSac];

    /// The name of `state.json` and the CLI.
    pub fn name(self) -> &'static str {
        match self {
            Algo::Sac => "sac",
            Algo::GailSac => "gail-sac",
            Algo::BcSac => "bc-sac",
            Algo::HerSac => "her-sac",
        }
    }

    /// Whether the method learns from expert demonstrations (GAIL-SAC, BC-SAC).
    pub fn needs_expert(self) -> bool {
        matches!(self, Algo::GailSac | Algo::BcSac)
    }

    /// The algorithm type of this method with the recipe's settings, for `n_envs`
    /// environments stepped together.
    pub fn build(self, params: &RlParams, n_envs: usize) -> Box<dyn Algorithm> {
        let batch_size = params.sac.batch_size;
        match self {
            Algo::Sac => Box::new(SacAlgo),
            Algo::GailSac => Box::new(GailSac::new(params.gail.clone(), batch_size)),
            Algo::BcSac => Box::new(BcSac::new(params.bc.clone(), batch_size)),
            Algo::HerSac => Box::new(HerSac::new(params.her.k_future, n_envs)),
        }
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

/// What one gradient step works on: the agent, the replay mini-batch the trainer just drew,
/// the expert buffer (GAIL-SAC, BC-SAC) and the trainer's sampling generator for any further
/// draws.
#[derive(Debug)]
pub struct GradientStep<'a> {
    /// The agent being trained.
    pub agent: &'a mut Sac,
    /// The replay mini-batch of this step.
    pub batch: &'a Batch,
    /// Expert demonstrations (plus DAgger pairs), when the job has them.
    pub expert: Option<&'a ExpertBuffer>,
    /// The trainer's sampling generator (replay, expert and DAgger draws).
    pub rng: &'a mut Rng,
    /// Episodes finished so far (ω and the imitation horizons count these).
    pub episode: usize,
}

/// What differs between the methods; the trainer does the rest (stepping, the replay
/// buffer, the schedule of gradient steps, checkpoints, callbacks).
pub trait Algorithm: std::fmt::Debug {
    /// The method's public name.
    fn algo(&self) -> Algo;

    /// The agent this method trains, and the method's own networks (all seeded by the
    /// caller's `tch::manual_seed`). Default: SAC alone.
    fn new_agent(&mut self, spec: NetSpec, params: &SacParams) -> Result<Sac> {
        Sac::new(spec, params.clone())
    }

    /// Write the method's own networks into the checkpoint directory `dir`, beside the
    /// agent's ([`Sac::save`]). Default: none.
    fn save(&self, _dir: &Path) -> Result<()> {
        Ok(())
    }

    /// Load what [`Algorithm::save`] wrote. Default: nothing.
    fn load(&mut self, _dir: &Path) -> Result<()> {
        Ok(())
    }

    /// The imitation weight ω at `episode` (0: none).
    fn omega(&self, _episode: usize) -> f64 {
        0.0
    }

    /// One gradient step on the replay batch (and the expert buffer, if the method uses it).
    fn gradient_step(&mut self, step: GradientStep<'_>);

    /// Environment `env_index` made transition `obs` → `step` with `act` (after the replay
    /// buffer took it). Default: nothing kept.
    fn on_transition(&mut self, _env_index: usize, _obs: &[f32], _act: &[f32], _step: &Step) {}

    /// Environment `env_index`'s episode ended: a method that relabels adds its copies to
    /// `buffer` here. Default: nothing.
    fn on_episode_end(
        &mut self,
        _env_index: usize,
        _env: &dyn Env,
        _buffer: &mut ReplayBuffer,
        _rng: &mut Rng,
    ) {
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_method_builds_its_own_algorithm_type() {
        let p = RlParams::default();
        for algo in Algo::ALL {
            let built = algo.build(&p, 2);
            assert_eq!(built.algo(), algo);
            assert_eq!(algo.name().parse::<Algo>(), Ok(algo));
        }
        let dbg = |a: Algo| format!("{:?}", a.build(&p, 1));
        assert!(dbg(Algo::Sac).starts_with("SacAlgo"));
        assert!(dbg(Algo::GailSac).starts_with("GailSac"));
        assert!(dbg(Algo::BcSac).starts_with("BcSac"));
        assert!(dbg(Algo::HerSac).starts_with("HerSac"));
    }

    #[test]
    fn only_the_imitation_methods_weigh_their_term() {
        let mut p = RlParams::default();
        p.gail.n_gail = 200;
        p.bc.n_bc = 100;
        let w = |a: Algo, i: usize| a.build(&p, 1).omega(i);
        assert_eq!(w(Algo::GailSac, 100), omega(100, 200));
        assert_eq!(w(Algo::BcSac, 50), omega(50, 100));
        assert_eq!(w(Algo::BcSac, 101), 0.0);
        assert_eq!(w(Algo::Sac, 0), 0.0);
        assert_eq!(w(Algo::HerSac, 0), 0.0);
    }
}
