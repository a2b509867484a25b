//! GAIL's discriminator (paper Table 1, Eq. 22) as a component of its own: the network,
//! its optimiser and its checkpoint file. GAIL-SAC ([`crate::algo::GailSac`]) holds one
//! when the recipe trains GAIL-SAC and uses it for the actor's imitation term and the
//! optional adversarial reward.

use std::path::Path;

use tch::nn::{self, OptimizerConfig};
use tch::{Device, Kind, Tensor};

use crate::error::Result;
use crate::nets::{Discriminator, NetSpec};

/// Discriminator statistics of one update.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DiscInfo {
    pub loss: f64,
    /// Mean D on expert and on policy samples.
    pub d_expert: f64,
    pub d_policy: f64,
}

/// D(s, a), the probability that a state–action pair is the expert's, with its optimiser.
pub struct GailDiscriminator {
    vs: nn::VarStore,
    net: Discriminator,
    opt: nn::Optimizer,
}

impl std::fmt::Debug for GailDiscriminator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GailDiscriminator").finish_non_exhaustive()
    }
}

/// The discriminator's file in a checkpoint directory.
const FILE: &str = "disc.safetensors";

impl GailDiscriminator {
    /// A new discriminator (seeded by the caller's `tch::manual_seed`), trained by Adam at
    /// learning rate `lr`.
    pub fn new(spec: &NetSpec, lr: f64) -> Result<Self> {
        let vs = nn::VarStore::new(Device::Cpu);
        let net = Discriminator::new(&vs.root(), spec)?;
        let opt = nn::Adam::default().build(&vs, lr)?;
        Ok(GailDiscriminator { vs, net, opt })
    }

    /// The logit of D(s, a) (with gradient: the GAIL actor loss goes through it).
    pub fn logit(&self, obs: &Tensor, act: &Tensor) -> Tensor {
        self.net.logit(obs, act)
    }

    /// D(s, a) of a batch, no gradient.
    pub fn probability(&self, obs: &Tensor, act: &Tensor) -> Tensor {
        tch::no_grad(|| self.net.logit(obs, act).sigmoid())
    }

    /// One step: expert pairs labelled 1 − `label_smoothing`, policy pairs 0 (Eq. 22).
    pub fn update(
        &mut self,
        expert_obs: &Tensor,
        expert_act: &Tensor,
        policy_obs: &Tensor,
        policy_act: &Tensor,
        label_smoothing: f64,
    ) -> DiscInfo {
        let le = self.net.logit(expert_obs, expert_act);
        let lp = self.net.logit(policy_obs, policy_act);
        let ones = le.ones_like() * (1.0 - label_smoothing);
        let zeros = lp.zeros_like();
        let loss =
            le.binary_cross_entropy_with_logits::<Tensor>(&ones, None, None, tch::Reduction::Mean)
                + lp.binary_cross_entropy_with_logits::<Tensor>(
                    &zeros,
                    None,
                    None,
                    tch::Reduction::Mean,
                );
        self.opt.backward_step(&loss);
        DiscInfo {
            loss: loss.double_value(&[]),
            d_expert: le.sigmoid().mean(Kind::Float).double_value(&[]),
            d_policy: lp.sigmoid().mean(Kind::Float).double_value(&[]),
        }
    }

    /// Write the weights into checkpoint directory `dir`.
    pub fn save(&self, dir: &Path) -> Result<()> {
        self.vs.save(dir.join(FILE))?;
        Ok(())
    }

    /// Read the weights from checkpoint directory `dir`, if it has them (a checkpoint of a
    /// run without GAIL does not: the discriminator then starts fresh).
    pub fn load(&mut self, dir: &Path) -> Result<()> {
        let f = dir.join(FILE);
        if f.exists() {
            self.vs.load(f)?;
        }
        Ok(())
    }
}
