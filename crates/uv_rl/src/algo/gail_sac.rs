//! GAIL-SAC (Table 1, Eq. 26–27): discriminator steps on expert against policy pairs, and
//! the actor loss mixed with L_GAIL through the current discriminator, weighted by ω over
//! the first `gail.n_gail` episodes; the discriminator keeps learning after them while the
//! adversarial reward (`gail.reward_coef`) is on.

use std::path::Path;

use tch::{Kind, Tensor};

use super::{omega, Algo, Algorithm, GradientStep};
use crate::buffer::Batch;
use crate::error::Result;
use crate::expert::ExpertBuffer;
use crate::gail::GailDiscriminator;
use crate::nets::{Actor, NetSpec};
use crate::params::{GailNegatives, GailParams, SacParams};
use crate::rng::Rng;
use crate::sac::{Imitation, ImitationTerm, RewardTerm, Sac};

/// SAC with GAIL's discriminator, its actor term and its optional adversarial reward. The
/// discriminator is this type's: built with the agent ([`Algorithm::new_agent`]), saved
/// beside the agent's networks in a checkpoint (`disc.safetensors`).
#[derive(Debug)]
pub struct GailSac {
    params: GailParams,
    /// Expert (and negative) pairs per discriminator step: the replay mini-batch size.
    batch_size: usize,
    /// D(s, a), from [`Algorithm::new_agent`] on.
    disc: Option<GailDiscriminator>,
}

/// L_GAIL = −E_s[log D(s, ã)] on the batch's states (the actor's sampled actions) or on
/// `states` (actions sampled now), plus GAIL's causal-entropy term.
struct GailTerm<'a> {
    disc: &'a GailDiscriminator,
    /// States L_GAIL is taken on (`None`: the replay batch's).
    states: Option<&'a Tensor>,
}

impl ImitationTerm for GailTerm<'_> {
    fn loss(
        &self,
        actor: &Actor,
        batch: &Batch,
        a: &Tensor,
        logp: &Tensor,
        alpha: &Tensor,
    ) -> (Tensor, f64) {
        let d = self.disc;
        let (l_gail, logp_g) = match self.states {
            None => (
                d.logit(&batch.obs, a).neg().softplus().mean(Kind::Float),
                logp.shallow_clone(),
            ),
            Some(s_e) => {
                let (a_e, logp_e) = actor.sample(s_e);
                (
                    d.logit(s_e, &a_e).neg().softplus().mean(Kind::Float),
                    logp_e,
                )
            }
        };
        let v = l_gail.double_value(&[]);
        // GAIL's causal-entropy term −λH(π) with SAC's learned temperature as λ,
        // so the temperature keeps its meaning while ω ≈ 1 (docs/rl.md)
        (l_gail + (alpha * &logp_g).mean(Kind::Float), v)
    }
}

/// The adversarial reward c · (−log(1 − D(s, a))) (`gail.reward_coef` = c).
struct AdversarialReward<'a> {
    disc: &'a GailDiscriminator,
    coef: f64,
}

impl RewardTerm for AdversarialReward<'_> {
    fn reward(&self, batch: &Batch) -> Tensor {
        self.disc.logit(&batch.obs, &batch.act).softplus() * self.coef
    }
}

impl GailSac {
    /// GAIL-SAC with the recipe's `gail` settings, `batch_size` pairs per draw.
    pub fn new(params: GailParams, batch_size: usize) -> Self {
        GailSac {
            params,
            batch_size,
            disc: None,
        }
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
        disc: &mut GailDiscriminator,
        params: &GailParams,
        bs: usize,
        agent: &Sac,
        batch: &Batch,
        expert: &ExpertBuffer,
        rng: &mut Rng,
    ) {
        let on_expert_states = params.negatives == GailNegatives::ExpertStates;
        let smoothing = params.label_smoothing;
        for _ in 0..params.disc_steps.max(1) {
            let (eo, ea) = expert.sample(bs, rng);
            if on_expert_states {
                let (no, _) = expert.sample(bs, rng);
                let na = agent.sample_actions(&no);
                disc.update(&eo, &ea, &no, &na, smoothing);
            } else {
                disc.update(&eo, &ea, &batch.obs, &batch.act, smoothing);
            }
        }
    }
}

impl Algorithm for GailSac {
    fn algo(&self) -> Algo {
        Algo::GailSac
    }

    fn new_agent(&mut self, spec: NetSpec, params: &SacParams) -> Result<Sac> {
        let agent = Sac::without_average(spec.clone(), params.clone())?;
        self.disc = Some(GailDiscriminator::new(&spec, self.params.lr_disc)?);
        agent.with_average()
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
        let active = self.discriminator_active(episode);
        let (params, bs) = (&self.params, self.batch_size);
        let Some(disc) = self.disc.as_mut() else {
            // no agent was built through this type: plain SAC
            agent.update(batch, Imitation::None, None);
            return;
        };
        if let Some(expert) = expert {
            if active {
                Self::discriminator_steps(disc, params, bs, agent, batch, expert, rng);
            }
        }
        let disc = &*disc;
        let reward = AdversarialReward {
            disc,
            coef: params.reward_coef,
        };
        let reward = (params.reward_coef > 0.0).then_some(&reward as &dyn RewardTerm);
        let Some(expert) = expert else {
            agent.update(batch, Imitation::None, reward);
            return;
        };
        let on_expert_states = params.negatives == GailNegatives::ExpertStates;
        let states = on_expert_states.then(|| expert.sample(bs, rng).0);
        let term = GailTerm {
            disc,
            states: states.as_ref(),
        };
        let im = if episode <= params.n_gail {
            Imitation::Mixed {
                omega: w,
                term: &term,
            }
        } else {
            Imitation::None
        };
        agent.update(batch, im, reward);
    }

    fn save(&self, dir: &Path) -> Result<()> {
        match &self.disc {
            Some(d) => d.save(dir),
            None => Ok(()),
        }
    }

    fn load(&mut self, dir: &Path) -> Result<()> {
        match &mut self.disc {
            Some(d) => d.load(dir),
            None => Ok(()),
        }
    }
}
