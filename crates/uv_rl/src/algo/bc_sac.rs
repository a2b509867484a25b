//! BC-SAC: the actor loss mixes in behaviour cloning on expert pairs, weighted by ω of
//! Eq. 27 over the first `bc.n_bc` episodes; plain SAC after.

use tch::{Kind, Tensor};

use super::{omega, Algo, Algorithm, GradientStep};
use crate::buffer::Batch;
use crate::nets::Actor;
use crate::params::BcParams;
use crate::sac::{Imitation, ImitationTerm};

/// L_BC = weight · E‖tanh μ(s) − a‖² on a draw of expert pairs, plus the entropy term.
struct BcTerm<'a> {
    weight: f64,
    expert_obs: &'a Tensor,
    expert_act: &'a Tensor,
}

impl ImitationTerm for BcTerm<'_> {
    fn loss(
        &self,
        actor: &Actor,
        _batch: &Batch,
        _a: &Tensor,
        logp: &Tensor,
        alpha: &Tensor,
    ) -> (Tensor, f64) {
        let l_bc = (actor.act(self.expert_obs) - self.expert_act)
            .square()
            .mean(Kind::Float)
            * self.weight;
        let v = l_bc.double_value(&[]);
        // the same entropy term as GAIL's: BC fits tanh μ only, the temperature keeps σ
        (l_bc + (alpha * logp).mean(Kind::Float), v)
    }
}

/// SAC with the BC actor term.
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
                let term = BcTerm {
                    weight: self.params.weight,
                    expert_obs: &eo,
                    expert_act: &ea,
                };
                step.agent.update(
                    step.batch,
                    Imitation::Mixed {
                        omega: w,
                        term: &term,
                    },
                    None,
                );
            }
            _ => {
                step.agent.update(step.batch, Imitation::None, None);
            }
        }
    }
}
