//! GAIL-SAC (Table 1, Eq. 26–27): discriminator steps on expert against policy pairs, and
//! the actor loss mixed with L_GAIL through the current discriminator, weighted by ω over
//! the first `gail.n_gail` episodes; the discriminator keeps learning after them while the
//! adversarial reward (`gail.reward_coef`) is on.

use super::{omega, Algo, Algorithm, GradientStep};
use crate::buffer::Batch;
use crate::error::Result;
use crate::expert::ExpertBuffer;
use crate::nets::NetSpec;
use crate::params::{GailNegatives, GailParams, SacParams};
use crate::rng::Rng;
use crate::sac::{Imitation, Sac};

/// SAC with GAIL's discriminator and actor term ([`Imitation::Gail`]).
#[derive(Debug, Clone)]
pub struct GailSac {
    params: GailParams,
    /// Expert (and negative) pairs per discriminator step: the replay mini-batch size.
    batch_size: usize,
}

impl GailSac {
    /// GAIL-SAC with the recipe's `gail` settings, `batch_size` pairs per draw.
    pub fn new(params: GailParams, batch_size: usize) -> Self {
        GailSac { params, batch_size }
    }

    /// Whether the discriminator learns at `episode`: during the imitation episodes, or
    /// for as long as it makes the adversarial reward.
    fn discriminator_active(&self, episode: usize) -> bool {
        episode <= self.params.n_gail || self.params.reward_coef > 0.0
    }

    /// `gail.disc_steps` (at least one) discriminator steps: expert pairs against the
    /// replay batch's, or against the policy's actions on other expert states
    /// (`negatives: expert_states`).
    fn discriminator_steps(
        &self,
        agent: &mut Sac,
        batch: &Batch,
        expert: &ExpertBuffer,
        rng: &mut Rng,
    ) {
        let bs = self.batch_size;
        let on_expert_states = self.params.negatives == GailNegatives::ExpertStates;
        for _ in 0..self.params.disc_steps.max(1) {
            let (eo, ea) = expert.sample(bs, rng);
            if on_expert_states {
                let (no, _) = expert.sample(bs, rng);
                let na = agent.sample_actions(&no);
                agent.update_discriminator(&eo, &ea, &no, &na);
            } else {
                agent.update_discriminator(&eo, &ea, &batch.obs, &batch.act);
            }
        }
    }
}

impl Algorithm for GailSac {
    fn algo(&self) -> Algo {
        Algo::GailSac
    }

    fn new_agent(&self, spec: NetSpec, params: &SacParams) -> Result<Sac> {
        let mut agent = Sac::new(spec, params.clone(), Some(self.params.lr_disc))?;
        agent.gail_reward_coef = self.params.reward_coef;
        agent.label_smoothing = self.params.label_smoothing;
        Ok(agent)
    }

    fn omega(&self, episode: usize) -> f64 {
        omega(episode, self.params.n_gail)
    }

    fn gradient_step(&mut self, step: GradientStep<'_>) {
        let GradientStep {
            agent,
            batch,
            expert,
            rng,
            episode,
        } = step;
        let w = self.omega(episode);
        let Some(expert) = expert else {
            agent.update(batch, Imitation::None);
            return;
        };
        if self.discriminator_active(episode) {
            self.discriminator_steps(agent, batch, expert, rng);
        }
        let on_expert_states = self.params.negatives == GailNegatives::ExpertStates;
        let states = on_expert_states.then(|| expert.sample(self.batch_size, rng).0);
        let im = if episode <= self.params.n_gail {
            Imitation::Gail {
                omega: w,
                states: states.as_ref(),
            }
        } else {
            Imitation::None
        };
        agent.update(batch, im);
    }
}
