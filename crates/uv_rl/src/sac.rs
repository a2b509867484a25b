//! Soft Actor–Critic (paper §3.4, Eq. 17–20) with the imitation terms of GAIL-SAC
//! (Table 1, Eq. 26–27) and BC-SAC.
//!
//! * Actor: tanh-squashed Gaussian ([`Actor`]); twin critics Q1, Q2 with target copies
//!   updated by Polyak averaging (τ, Eq. 18); automatic temperature with target entropy
//!   −dim(A) (Eq. 20).
//! * Imitation ([`Imitation`]): the actor loss becomes (1 − ω)·L_SAC + ω·L_IL, with
//!   L_GAIL = −E_s[log D(s, ã)], ã ~ π(·|s) reparameterised, so its gradient reaches the
//!   actor *through the current discriminator* (a GAN generator loss; nothing adversarial is
//!   stored), or L_BC = weight · E_{(s,a)~D^E} ‖tanh μ(s) − a‖².
//! * Optional adversarial reward (`gail.reward_coef`): c · (−log(1 − D(s, a))) is added to
//!   the environment reward of each *sampled* batch, recomputed from the current D at
//!   every gradient step, never written into the replay buffer, so it cannot go stale.

use std::path::Path;

use tch::nn::{self, OptimizerConfig};
use tch::{Device, Kind, Tensor};

use crate::buffer::Batch;
use crate::error::{io_err, Result, RlError};
use crate::gail::{DiscInfo, GailDiscriminator};
use crate::nets::{Actor, Critic, NetSpec};
use crate::params::SacParams;
use crate::policy::Policy;

/// The imitation term of one actor update.
#[derive(Debug)]
pub enum Imitation<'a> {
    None,
    /// GAIL-SAC: weight ω of L_GAIL (needs the discriminator).
    Gail {
        omega: f64,
        /// States L_GAIL is taken on (`None`: the replay batch's).
        states: Option<&'a Tensor>,
    },
    /// BC-SAC: weight ω and scale of the BC term, expert obs/act batch.
    Bc {
        omega: f64,
        weight: f64,
        expert_obs: &'a Tensor,
        expert_act: &'a Tensor,
    },
}

/// Losses and temperatures of one update (for logs).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UpdateInfo {
    pub critic_loss: f64,
    pub actor_loss: f64,
    pub alpha: f64,
    pub imitation_loss: f64,
}

/// The SAC agent (with an optional GAIL discriminator).
pub struct Sac {
    pub spec: NetSpec,
    pub params: SacParams,
    actor_vs: nn::VarStore,
    pub actor: Actor,
    critic_vs: nn::VarStore,
    q1: Critic,
    q2: Critic,
    target_vs: nn::VarStore,
    q1_t: Critic,
    q2_t: Critic,
    alpha_vs: nn::VarStore,
    log_alpha: Tensor,
    opt_actor: nn::Optimizer,
    opt_critic: nn::Optimizer,
    opt_alpha: nn::Optimizer,
    disc: Option<GailDiscriminator>,
    /// Moving average of the actor's weights (`actor_ema` > 0): the deployed policy.
    actor_ema_vs: Option<nn::VarStore>,
    /// Gradient steps taken by this process (for `actor_warmup_steps`).
    updates: usize,
    target_entropy: f64,
    /// Adversarial reward coefficient (0 = off).
    pub gail_reward_coef: f64,
    pub label_smoothing: f64,
}

impl std::fmt::Debug for Sac {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sac")
            .field("spec", &self.spec)
            .field("alpha", &self.alpha())
            .field("disc", &self.disc.is_some())
            .finish()
    }
}

fn adam(vs: &nn::VarStore, lr: f64) -> Result<nn::Optimizer> {
    Ok(nn::Adam::default().build(vs, lr)?)
}

impl Sac {
    /// Build every network (seeded by the caller's `tch::manual_seed`). `disc_lr`: build the
    /// GAIL discriminator with this learning rate.
    pub fn new(spec: NetSpec, params: SacParams, disc_lr: Option<f64>) -> Result<Self> {
        let dev = Device::Cpu;
        let actor_vs = nn::VarStore::new(dev);
        let actor = Actor::new(&actor_vs.root(), &spec)?;
        let critic_vs = nn::VarStore::new(dev);
        let q1 = Critic::new(&critic_vs.root(), "q1", &spec)?;
        let q2 = Critic::new(&critic_vs.root(), "q2", &spec)?;
        let mut target_vs = nn::VarStore::new(dev);
        let q1_t = Critic::new(&target_vs.root(), "q1", &spec)?;
        let q2_t = Critic::new(&target_vs.root(), "q2", &spec)?;
        target_vs.copy(&critic_vs)?;
        target_vs.freeze();
        let alpha_vs = nn::VarStore::new(dev);
        let log_alpha =
            alpha_vs
                .root()
                .var("log_alpha", &[1], nn::Init::Const(params.init_alpha.ln()));
        let opt_actor = adam(&actor_vs, params.lr_actor)?;
        let opt_critic = adam(&critic_vs, params.lr_critic)?;
        let opt_alpha = adam(&alpha_vs, params.lr_alpha)?;
        let disc = match disc_lr {
            None => None,
            Some(lr) => Some(GailDiscriminator::new(&spec, lr)?),
        };
        let target_entropy = params.target_entropy.unwrap_or(-(spec.act_dim as f64));
        let actor_ema_vs = if params.actor_ema > 0.0 {
            let mut vs = nn::VarStore::new(dev);
            Actor::new(&vs.root(), &spec)?;
            vs.copy(&actor_vs)?;
            vs.freeze();
            Some(vs)
        } else {
            None
        };
        Ok(Sac {
            spec,
            params,
            actor_vs,
            actor,
            critic_vs,
            q1,
            q2,
            target_vs,
            q1_t,
            q2_t,
            alpha_vs,
            log_alpha,
            opt_actor,
            opt_critic,
            opt_alpha,
            disc,
            actor_ema_vs,
            updates: 0,
            target_entropy,
            gail_reward_coef: 0.0,
            label_smoothing: 0.0,
        })
    }

    pub fn alpha(&self) -> f64 {
        self.log_alpha.exp().double_value(&[0])
    }

    pub fn has_discriminator(&self) -> bool {
        self.disc.is_some()
    }

    /// Actions for a batch of observations (stochastic for exploration, or tanh μ).
    pub fn act_batch(&self, obs: &[Vec<f32>], deterministic: bool) -> Vec<Vec<f32>> {
        let n = obs.len() as i64;
        let flat: Vec<f32> = obs.iter().flatten().copied().collect();
        let t = Tensor::from_slice(&flat).view([n, self.spec.obs_dim]);
        let a = tch::no_grad(|| {
            if deterministic {
                self.actor.act(&t)
            } else {
                self.actor.sample(&t).0
            }
        });
        let v: Vec<f32> = a.flatten(0, -1).try_into().unwrap_or_default();
        v.chunks(self.spec.act_dim as usize)
            .map(|c| c.to_vec())
            .collect()
    }

    /// Sampled actions ã ~ π(·|s) for a batch of states (no gradient).
    pub fn sample_actions(&self, obs: &Tensor) -> Tensor {
        tch::no_grad(|| self.actor.sample(obs).0)
    }

    /// Mean D(s, a) (probability "expert") of a batch.
    pub fn discriminate(&self, obs: &Tensor, act: &Tensor) -> Option<Tensor> {
        self.disc.as_ref().map(|d| d.probability(obs, act))
    }

    /// One discriminator step: expert pairs labelled 1, policy pairs 0 (Eq. 22).
    pub fn update_discriminator(
        &mut self,
        expert_obs: &Tensor,
        expert_act: &Tensor,
        policy_obs: &Tensor,
        policy_act: &Tensor,
    ) -> Option<DiscInfo> {
        let smoothing = self.label_smoothing;
        let d = self.disc.as_mut()?;
        Some(d.update(expert_obs, expert_act, policy_obs, policy_act, smoothing))
    }

    /// One SAC gradient step on `batch` with an optional imitation term: the critics, then
    /// (after `actor_warmup_steps`) the actor and the temperature, then the targets.
    pub fn update(&mut self, batch: &Batch, imitation: Imitation<'_>) -> UpdateInfo {
        let alpha = self.log_alpha.exp().detach();
        let critic_loss = self.critic_step(batch, &alpha);
        self.updates += 1;
        if self.updates <= self.params.actor_warmup_steps {
            self.polyak_targets();
            return UpdateInfo {
                critic_loss: critic_loss.double_value(&[]),
                actor_loss: 0.0,
                alpha: self.alpha(),
                imitation_loss: 0.0,
            };
        }
        let (actor_loss, logp, il) = self.actor_loss(batch, &alpha, imitation);
        self.opt_actor.backward_step(&actor_loss);
        self.update_actor_ema();
        self.temperature_step(&logp);
        self.polyak_targets();
        UpdateInfo {
            critic_loss: critic_loss.double_value(&[]),
            actor_loss: actor_loss.double_value(&[]),
            alpha: self.alpha(),
            imitation_loss: il,
        }
    }

    /// The critic target of Eq. 17 (no gradient), with the adversarial reward recomputed
    /// now if enabled.
    fn critic_target(&self, batch: &Batch, alpha: &Tensor) -> Tensor {
        let gamma = self.params.gamma;
        tch::no_grad(|| {
            let (a2, logp2) = self.actor.sample(&batch.next_obs);
            let q_t = self
                .q1_t
                .q(&batch.next_obs, &a2)
                .min_other(&self.q2_t.q(&batch.next_obs, &a2));
            let mut r = batch.rew.shallow_clone();
            if self.gail_reward_coef > 0.0 {
                if let Some(d) = &self.disc {
                    r += d.logit(&batch.obs, &batch.act).softplus() * self.gail_reward_coef;
                }
            }
            r + (batch.done.ones_like() - &batch.done) * gamma * (q_t - alpha * logp2)
        })
    }

    /// One step of both critics towards the target; returns their loss.
    fn critic_step(&mut self, batch: &Batch, alpha: &Tensor) -> Tensor {
        let target = self.critic_target(batch, alpha);
        let q1 = self.q1.q(&batch.obs, &batch.act);
        let q2 = self.q2.q(&batch.obs, &batch.act);
        let critic_loss =
            (&q1 - &target).square().mean(Kind::Float) + (&q2 - &target).square().mean(Kind::Float);
        self.opt_critic.backward_step(&critic_loss);
        critic_loss
    }

    /// The actor loss (Eq. 19, minimised as α·log π − Q) mixed with the imitation term
    /// (Eq. 26); with log π of the batch's sampled actions and the imitation loss's value.
    fn actor_loss(
        &self,
        batch: &Batch,
        alpha: &Tensor,
        imitation: Imitation<'_>,
    ) -> (Tensor, Tensor, f64) {
        let (a, logp) = self.actor.sample(&batch.obs);
        let q_pi = self
            .q1
            .q(&batch.obs, &a)
            .min_other(&self.q2.q(&batch.obs, &a));
        let l_sac = (alpha * &logp - q_pi).mean(Kind::Float);
        let (actor_loss, il) = match imitation {
            Imitation::None => (l_sac, 0.0),
            Imitation::Gail { omega, states } => match &self.disc {
                Some(d) => {
                    let (l_gail, v) = self.gail_term(d, batch, &a, &logp, alpha, states);
                    (l_sac * (1.0 - omega) + l_gail * omega, v)
                }
                None => (l_sac, 0.0),
            },
            Imitation::Bc {
                omega,
                weight,
                expert_obs,
                expert_act,
            } => {
                let (l_bc, v) = self.bc_term(expert_obs, expert_act, weight, &logp, alpha);
                (l_sac * (1.0 - omega) + l_bc * omega, v)
            }
        };
        (actor_loss, logp, il)
    }

    /// L_GAIL = −E_s[log D(s, ã)] on the batch's states (actions `a`, log π `logp`) or on
    /// `states`, plus GAIL's causal-entropy term; with L_GAIL's value alone.
    fn gail_term(
        &self,
        d: &GailDiscriminator,
        batch: &Batch,
        a: &Tensor,
        logp: &Tensor,
        alpha: &Tensor,
        states: Option<&Tensor>,
    ) -> (Tensor, f64) {
        let (l_gail, logp_g) = match states {
            None => (
                d.logit(&batch.obs, a).neg().softplus().mean(Kind::Float),
                logp.shallow_clone(),
            ),
            Some(s_e) => {
                let (a_e, logp_e) = self.actor.sample(s_e);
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

    /// L_BC = weight · E‖tanh μ(s) − a‖² on the expert pairs, plus the entropy term; with
    /// L_BC's value alone.
    fn bc_term(
        &self,
        expert_obs: &Tensor,
        expert_act: &Tensor,
        weight: f64,
        logp: &Tensor,
        alpha: &Tensor,
    ) -> (Tensor, f64) {
        let l_bc = (self.actor.act(expert_obs) - expert_act)
            .square()
            .mean(Kind::Float)
            * weight;
        let v = l_bc.double_value(&[]);
        // the same entropy term: BC fits tanh μ only, the temperature keeps σ
        (l_bc + (alpha * logp).mean(Kind::Float), v)
    }

    /// One temperature step (Eq. 20) on log π of the batch's sampled actions.
    fn temperature_step(&mut self, logp: &Tensor) {
        let alpha_loss = (&self.log_alpha * (logp.detach() + self.target_entropy))
            .mean(Kind::Float)
            .neg();
        self.opt_alpha.backward_step(&alpha_loss);
    }

    /// Polyak averaging of the targets (Eq. 18).
    fn polyak_targets(&mut self) {
        let tau = self.params.tau;
        tch::no_grad(|| {
            let src = self.critic_vs.variables();
            for (name, mut t) in self.target_vs.variables() {
                if let Some(s) = src.get(&name) {
                    t.copy_(&(s * tau + &t * (1.0 - tau)));
                }
            }
        });
    }

    /// ema ← d·ema + (1 − d)·actor, after an actor step.
    fn update_actor_ema(&mut self) {
        let d = self.params.actor_ema;
        let Some(ema) = &self.actor_ema_vs else {
            return;
        };
        tch::no_grad(|| {
            let src = self.actor_vs.variables();
            for (name, mut t) in ema.variables() {
                if let Some(s) = src.get(&name) {
                    t.copy_(&(s * (1.0 - d) + &t * d));
                }
            }
        });
    }

    /// Reset the moving average to the actor's weights (after loading an actor).
    fn reset_actor_ema(&mut self) -> Result<()> {
        if let Some(ema) = &mut self.actor_ema_vs {
            ema.copy(&self.actor_vs)?;
        }
        Ok(())
    }

    /// The weights that are deployed: the moving average when `actor_ema` is on, else the
    /// actor.
    fn deployed_vs(&self) -> &nn::VarStore {
        self.actor_ema_vs.as_ref().unwrap_or(&self.actor_vs)
    }

    /// The deployed policy as planning uses it ([`Policy::act`], dense inference).
    pub fn deployed_policy(&self) -> Result<Policy> {
        Policy::from_store(
            self.deployed_vs(),
            self.spec.clone(),
            Path::new("<training actor>"),
        )
    }

    /// Write a checkpoint: actor, critics, targets, temperature and discriminator as
    /// safetensors files in `dir`, plus `spec.json`.
    pub fn save(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir)
            .map_err(|e| io_err(dir, "create the checkpoint directory", e))?;
        self.actor_vs.save(dir.join("actor.safetensors"))?;
        self.critic_vs.save(dir.join("critic.safetensors"))?;
        self.target_vs.save(dir.join("critic_target.safetensors"))?;
        self.alpha_vs.save(dir.join("alpha.safetensors"))?;
        if let Some(d) = &self.disc {
            d.save(dir)?;
        }
        if let Some(ema) = &self.actor_ema_vs {
            ema.save(dir.join("actor_ema.safetensors"))?;
        }
        let spec = serde_json::to_string_pretty(&self.spec)
            .map_err(|e| io_err(dir, "write spec.json", e))?;
        std::fs::write(dir.join("spec.json"), spec)
            .map_err(|e| io_err(&dir.join("spec.json"), "write", e))?;
        Ok(())
    }

    /// Load every network saved by [`Sac::save`] into this agent (same spec).
    pub fn load(&mut self, dir: &Path) -> Result<()> {
        let spec = read_spec(&dir.join("spec.json"))?;
        if spec != self.spec {
            return Err(RlError::Checkpoint {
                file: dir.display().to_string(),
                reason: format!("networks {spec:?} differ from this agent's {:?}", self.spec),
            });
        }
        self.actor_vs.load(dir.join("actor.safetensors"))?;
        self.critic_vs.load(dir.join("critic.safetensors"))?;
        self.target_vs.load(dir.join("critic_target.safetensors"))?;
        self.alpha_vs.load(dir.join("alpha.safetensors"))?;
        if let Some(d) = &mut self.disc {
            d.load(dir)?;
        }
        // a checkpoint from a run without the average starts it at the actor
        let f = dir.join("actor_ema.safetensors");
        match &mut self.actor_ema_vs {
            Some(ema) if f.exists() => ema.load(f)?,
            _ => self.reset_actor_ema()?,
        }
        Ok(())
    }

    /// Load the actor's weights from a policy file ([`Sac::save_policy`], same spec).
    pub fn load_actor(&mut self, path: &Path) -> Result<()> {
        self.actor_vs.load(path).map_err(|e| RlError::Checkpoint {
            file: path.display().to_string(),
            reason: e.to_string(),
        })?;
        self.reset_actor_ema()
    }

    /// Save only the deployed policy (the actor, or its moving average when `actor_ema` is
    /// on) as `path` (.safetensors).
    pub fn save_policy(&self, path: &Path) -> Result<()> {
        self.deployed_vs().save(path)?;
        Ok(())
    }
}

pub(crate) fn read_spec(path: &Path) -> Result<NetSpec> {
    let text = std::fs::read_to_string(path).map_err(|e| io_err(path, "read", e))?;
    serde_json::from_str(&text).map_err(|e| RlError::Checkpoint {
        file: path.display().to_string(),
        reason: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn spec() -> NetSpec {
        NetSpec {
            obs_dim: 5,
            act_dim: 2,
            hidden: vec![16, 16],
        }
    }

    fn batch() -> Batch {
        let n = 32;
        Batch {
            obs: Tensor::randn([n, 5], (Kind::Float, Device::Cpu)),
            act: Tensor::rand([n, 2], (Kind::Float, Device::Cpu)) * 2.0 - 1.0,
            rew: Tensor::randn([n, 1], (Kind::Float, Device::Cpu)),
            next_obs: Tensor::randn([n, 5], (Kind::Float, Device::Cpu)),
            done: Tensor::zeros([n, 1], (Kind::Float, Device::Cpu)),
        }
    }

    fn weights(vs: &nn::VarStore) -> Vec<(String, Tensor)> {
        let mut v: Vec<_> = vs
            .variables()
            .into_iter()
            .map(|(k, t)| (k, t.detach().copy()))
            .collect();
        v.sort_by(|a, b| a.0.cmp(&b.0));
        v
    }

    fn max_diff(a: &[(String, Tensor)], b: &[(String, Tensor)]) -> f64 {
        a.iter()
            .zip(b)
            .map(|((_, x), (_, y))| (x - y).abs().max().double_value(&[]))
            .fold(0.0, f64::max)
    }

    #[test]
    fn the_deployed_weights_are_the_moving_average_of_the_actor() {
        let _rng = crate::TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
        let params = SacParams {
            actor_ema: 0.75,
            ..SacParams::default()
        };
        let mut sac = Sac::new(spec(), params, None).unwrap();
        let ema0 = weights(sac.actor_ema_vs.as_ref().unwrap());
        let actor0 = weights(&sac.actor_vs);
        assert_eq!(max_diff(&ema0, &actor0), 0.0, "starts at the actor");
        sac.update(&batch(), Imitation::None);
        let actor1 = weights(&sac.actor_vs);
        let ema1 = weights(sac.actor_ema_vs.as_ref().unwrap());
        assert!(max_diff(&actor1, &actor0) > 1e-6, "the actor learned");
        let expected: Vec<(String, Tensor)> = actor0
            .iter()
            .zip(&actor1)
            .map(|((k, a0), (_, a1))| (k.clone(), a0 * 0.75 + a1 * 0.25))
            .collect();
        assert!(max_diff(&ema1, &expected) < 1e-6);
        // what is saved and what plans is the average, not the actor
        let f = std::env::temp_dir().join(format!("uv_rl_ema_{}.safetensors", std::process::id()));
        sac.save_policy(&f).unwrap();
        let saved = Policy::load(&f, spec()).unwrap();
        let deployed = sac.deployed_policy().unwrap();
        let o = [0.1f32, -0.2, 0.3, 0.0, 0.5];
        assert_eq!(saved.act(&o), deployed.act(&o));
        let t = Tensor::from_slice(&o).view([1, 5]);
        let actor_a: Vec<f32> = sac.actor.act(&t).flatten(0, -1).try_into().unwrap();
        assert_ne!(saved.act(&o), actor_a);
        std::fs::remove_file(&f).ok();
    }

    #[test]
    fn during_the_warm_up_only_the_critics_learn() {
        let _rng = crate::TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
        let params = SacParams {
            actor_warmup_steps: 2,
            ..SacParams::default()
        };
        let mut sac = Sac::new(spec(), params, Some(1e-3)).unwrap();
        let (actor0, critic0, alpha0) =
            (weights(&sac.actor_vs), weights(&sac.critic_vs), sac.alpha());
        let b = batch();
        for _ in 0..2 {
            sac.update(
                &b,
                Imitation::Gail {
                    omega: 1.0,
                    states: None,
                },
            );
        }
        assert_eq!(max_diff(&weights(&sac.actor_vs), &actor0), 0.0);
        assert_eq!(sac.alpha(), alpha0);
        assert!(max_diff(&weights(&sac.critic_vs), &critic0) > 1e-6);
        sac.update(
            &b,
            Imitation::Gail {
                omega: 1.0,
                states: None,
            },
        );
        assert!(
            max_diff(&weights(&sac.actor_vs), &actor0) > 1e-6,
            "step 3 moves the actor"
        );
        assert_ne!(sac.alpha(), alpha0);
    }

    #[test]
    fn a_checkpoint_restores_the_moving_average() {
        let _rng = crate::TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
        let params = SacParams {
            actor_ema: 0.5,
            ..SacParams::default()
        };
        let mut sac = Sac::new(spec(), params.clone(), None).unwrap();
        let b = batch();
        for _ in 0..3 {
            sac.update(&b, Imitation::None);
        }
        let dir = std::env::temp_dir().join(format!("uv_rl_ema_ckpt_{}", std::process::id()));
        sac.save(&dir).unwrap();
        let o = [0.3f32, 0.2, -0.1, 0.4, 0.0];
        let deployed = sac.deployed_policy().unwrap().act(&o);
        let mut fresh = Sac::new(spec(), params, None).unwrap();
        fresh.load(&dir).unwrap();
        assert_eq!(fresh.deployed_policy().unwrap().act(&o), deployed);
        // a checkpoint written without the average starts it at the actor
        std::fs::remove_file(dir.join("actor_ema.safetensors")).unwrap();
        fresh.load(&dir).unwrap();
        let ema = weights(fresh.actor_ema_vs.as_ref().unwrap());
        assert_eq!(max_diff(&ema, &weights(&fresh.actor_vs)), 0.0);
        std::fs::remove_dir_all(&dir).ok();
    }
}
