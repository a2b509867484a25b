//! BC-SAC: the actor loss mixes in behaviour cloning on expert pairs, weighted by ω of
//! Eq. 27 over the first `bc.n_bc` episodes; plain SAC after.

use super::{omega, Algo, Algorithm, GradientStep};
use crate::params::BcParams;
use crate::sac::Imitation;

/// SAC with the BC actor term ([`Imitation::Bc`]).
#[derive(Debug, Clone)]
pub struct BcSac {
    params: BcParams,
    /// Expert pairs per gradient step (the replay mini-batch size).
    batch_size: usize,
}

impl BcSac {
    /// BC-SAC with the recipe's `bc` settings, `batch_size` expert pairs per step.
    pub fn new(params: BcParams, batch_size: usize) -> Self {
        BcSac { params, batch_size }
    }
}

impl Algorithm for BcSac {
    fn algo(&self) -> Algo {
        Algo::BcSac
    }

    fn omega(&self, episode: usize) -> f64 {
        omega(episode, self.params.n_bc)
    }

    fn gradient_step(&mut self, step: GradientStep<'_>) {
        let w = self.omega(step.episode);
        let imitation_on = step.episode <= self.params.n_bc;
        match step.expert {
            Some(expert) if imitation_on => {
                let (eo, ea) = expert.sample(self.batch_size, step.rng);
                step.agent.update(
                    step.batch,
                    Imitation::Bc {
                        omega: w,
                        weight: self.params.weight,
                        expert_obs: &eo,
                        expert_act: &ea,
                    },
                );
            }
            _ => {
                step.agent.update(step.batch, Imitation::None);
            }
        }
    }
}
