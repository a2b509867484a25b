//! Soft Actor–Critic (paper §3.4, Eq. 17–20), with room for a method's own terms: the
//! imitation term of the actor loss ([`ImitationTerm`]) and a reward added to each sampled
//! batch ([`RewardTerm`]). GAIL-SAC's (its discriminator) and BC-SAC's (the expert pairs)
//! live in their algorithm types, [`crate::algo::GailSac`] and [`crate::algo::BcSac`].
//!
//! * Actor: tanh-squashed Gaussian ([`Actor`]); twin critics Q1, Q2 with target copies
//!   updated by Polyak averaging (τ, Eq. 18); automatic temperature with target entropy
//!   −dim(A) (Eq. 20).
//! * Imitation ([`Imitation`]): the actor loss becomes (1 − ω)·L_SAC + ω·L_IL, L_IL the
//!   method's [`ImitationTerm`] (GAIL's L_GAIL through the current discriminator, BC's
//!   squared error on expert pairs).
//! * A [`RewardTerm`] (GAIL-SAC's optional adversarial reward) is added to the environment
//!   reward of each *sampled* batch in the critic target, recomputed at every gradient step,
//!   never written into the replay buffer, so it cannot go stale.

use std::path::Path;

use tch::nn::{self, OptimizerConfig};
use tch::{Device, Kind, Tensor};

use crate::buffer::Batch;
use crate::error::{io_err, Result, RlError};
use crate::nets::{Actor, Critic, NetSpec};
use crate::params::SacParams;
use crate::policy::Policy;

/// A method's imitation term L_IL of the actor loss (GAIL's, BC's: [`crate::algo`]).
pub trait ImitationTerm {
    /// L_IL with its gradient into `actor`, given the replay batch, the actions `a` sampled
    /// on its states, their log π `logp` and the temperature `alpha`; with L_IL's value
    /// alone (for logs).
    fn loss(
        &self,
        actor: &Actor,
        batch: &Batch,
        a: &Tensor,
        logp: &Tensor,
        alpha: &Tensor,
    ) -> (Tensor, f64);
}

/// A reward a method adds to each sampled batch's environment reward in the critic target
/// (GAIL-SAC's adversarial reward), computed without gradient.
pub trait RewardTerm {
    /// The reward of each pair of `batch`, shaped like `batch.rew`.
    fn reward(&self, batch: &Batch) -> Tensor;
}

/// The imitation term of one actor update.
pub enum Imitation<'a> {
    None,
    /// (1 − ω)·L_SAC + ω·L_IL.
    Mixed {
        omega: f64,
        term: &'a dyn ImitationTerm,
    },
}

impl std::fmt::Debug for Imitation<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Imitation::None => f.write_str("None"),
            Imitation::Mixed { omega, .. } => write!(f, "Mixed {{ omega: {omega} }}"),
        }
    }
}

/// Losses and temperatures of one update (for logs).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UpdateInfo {
    pub critic_loss: f64,
    pub actor_loss: f64,
    pub alpha: f64,
    pub imitation_loss: f64,
}

/// The SAC agent: actor, twin critics and their targets, temperature, the optional moving
/// average of the actor, and their checkpoint files.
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
    /// Moving average of the actor's weights (`actor_ema` > 0): the deployed policy.
    actor_ema_vs: Option<nn::VarStore>,
    /// Gradient steps taken by this process (for `actor_warmup_steps`).
    updates: usize,
    target_entropy: f64,
}

impl std::fmt::Debug for Sac {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sac")
            .field("spec", &self.spec)
            .field("alpha", &self.alpha())
            .field("actor_ema", &self.actor_ema_vs.is_some())
            .finish()
    }
}

fn adam(vs: &nn::VarStore, lr: f64) -> Result<nn::Optimizer> {
    Ok(nn::Adam::default().build(vs, lr)?)
}

impl Sac {
    /// Build every network (seeded by the caller's `tch::manual_seed`).
    pub fn new(spec: NetSpec, params: SacParams) -> Result<Self> {
        Self::without_average(spec, params)?.with_average()
    }

    /// The networks but the actor's moving average, which [`Sac::with_average`] adds. The
    /// two are apart so that a method that builds networks of its own (GAIL-SAC's
    /// discriminator) builds them in between: a seeded run then draws the initial weights
    /// in the order it always has (actor, critics, targets, discriminator, average).
    pub fn without_average(spec: NetSpec, params: SacParams) -> Result<Self> {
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
        let target_entropy = params.target_entropy.unwrap_or(-(spec.act_dim as f64));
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
            actor_ema_vs: None,
            updates: 0,
            target_entropy,
        })
    }

    /// Adds the actor's moving average when `actor_ema` > 0 (it starts at the actor).
    pub fn with_average(mut self) -> Result<Self> {
        if self.params.actor_ema > 0.0 {
            let mut vs = nn::VarStore::new(Device::Cpu);
            Actor::new(&vs.root(), &self.spec)?;
            vs.copy(&self.actor_vs)?;
            vs.freeze();
            self.actor_ema_vs = Some(vs);
        }
        Ok(self)
    }

    pub fn alpha(&self) -> f64 {
        self.log_alpha.exp().double_value(&[0])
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

    /// One SAC gradient step on `batch` with an optional imitation term and an optional
    /// reward term: the critics, then (after `actor_warmup_steps`) the actor and the
    /// temperature, then the targets.
    pub fn update(
        &mut self,
        batch: &Batch,
        imitation: Imitation<'_>,
        reward: Option<&dyn RewardTerm>,
    ) -> UpdateInfo {
        let alpha = self.log_alpha.exp().detach();
        let critic_loss = self.critic_step(batch, &alpha, reward);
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

    /// The critic target of Eq. 17 (no gradient), with the reward term recomputed now if
    /// there is one.
    fn critic_target(
        &self,
        batch: &Batch,
        alpha: &Tensor,
        reward: Option<&dyn RewardTerm>,
    ) -> Tensor {
        let gamma = self.params.gamma;
        tch::no_grad(|| {
            let (a2, logp2) = self.actor.sample(&batch.next_obs);
            let q_t = self
                .q1_t
                .q(&batch.next_obs, &a2)
                .min_other(&self.q2_t.q(&batch.next_obs, &a2));
            let mut r = batch.rew.shallow_clone();
            if let Some(term) = reward {
                r += term.reward(batch);
            }
            r + (batch.done.ones_like() - &batch.done) * gamma * (q_t - alpha * logp2)
        })
    }

    /// One step of both critics towards the target; returns their loss.
    fn critic_step(
        &mut self,
        batch: &Batch,
        alpha: &Tensor,
        reward: Option<&dyn RewardTerm>,
    ) -> Tensor {
        let target = self.critic_target(batch, alpha, reward);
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
            Imitation::Mixed { omega, term } => {
                let (l_il, v) = term.loss(&self.actor, batch, &a, &logp, alpha);
                (l_sac * (1.0 - omega) + l_il * omega, v)
            }
        };
        (actor_loss, logp, il)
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

    /// Write a checkpoint: actor, critics, targets, temperature and the moving average as
    /// safetensors files in `dir`, plus `spec.json` (a method's own networks beside them:
    /// [`crate::algo::Algorithm::save`]).
    pub fn save(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir)
            .map_err(|e| io_err(dir, "create the checkpoint directory", e))?;
        self.actor_vs.save(dir.join("actor.safetensors"))?;
        self.critic_vs.save(dir.join("critic.safetensors"))?;
        self.target_vs.save(dir.join("critic_target.safetensors"))?;
        self.alpha_vs.save(dir.join("alpha.safetensors"))?;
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
        let mut sac = Sac::new(spec(), params).unwrap();
        let ema0 = weights(sac.actor_ema_vs.as_ref().unwrap());
        let actor0 = weights(&sac.actor_vs);
        assert_eq!(max_diff(&ema0, &actor0), 0.0, "starts at the actor");
        sac.update(&batch(), Imitation::None, None);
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

    /// An imitation term pulling tanh μ to 0, and a reward of 1 per pair.
    struct TowardsZero;

    impl ImitationTerm for TowardsZero {
        fn loss(
            &self,
            actor: &Actor,
            batch: &Batch,
            _a: &Tensor,
            logp: &Tensor,
            alpha: &Tensor,
        ) -> (Tensor, f64) {
            let l = actor.act(&batch.obs).square().mean(Kind::Float);
            let v = l.double_value(&[]);
            (l + (alpha * logp).mean(Kind::Float), v)
        }
    }

    impl RewardTerm for TowardsZero {
        fn reward(&self, batch: &Batch) -> Tensor {
            batch.rew.ones_like()
        }
    }

    #[test]
    fn the_imitation_and_reward_terms_reach_the_update() {
        let _rng = crate::TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
        let b = batch();
        let run = |imitation: bool, reward: bool| {
            tch::manual_seed(3);
            let mut sac = Sac::new(spec(), SacParams::default()).unwrap();
            let term = TowardsZero;
            let im = if imitation {
                Imitation::Mixed {
                    omega: 1.0,
                    term: &term,
                }
            } else {
                Imitation::None
            };
            let info = sac.update(&b, im, reward.then_some(&term as &dyn RewardTerm));
            (info, weights(&sac.actor_vs), weights(&sac.critic_vs))
        };
        let (plain, actor_plain, critic_plain) = run(false, false);
        let (again, actor_again, critic_again) = run(false, false);
        assert_eq!(plain, again, "seeded updates repeat");
        assert_eq!(max_diff(&actor_plain, &actor_again), 0.0);
        assert_eq!(max_diff(&critic_plain, &critic_again), 0.0);
        let (mixed, actor_mixed, critic_mixed) = run(true, false);
        assert!(mixed.imitation_loss > 0.0 && plain.imitation_loss == 0.0);
        assert!(
            max_diff(&actor_mixed, &actor_plain) > 1e-7,
            "the term moves the actor"
        );
        assert_eq!(max_diff(&critic_mixed, &critic_plain), 0.0);
        let (_, _, critic_reward) = run(false, true);
        assert!(
            max_diff(&critic_reward, &critic_plain) > 1e-7,
            "the reward moves the critics"
        );
    }

    #[test]
    fn during_the_warm_up_only_the_critics_learn() {
        let _rng = crate::TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
        let params = SacParams {
            actor_warmup_steps: 2,
            ..SacParams::default()
        };
        let mut sac = Sac::new(spec(), params).unwrap();
        let (actor0, critic0, alpha0) =
            (weights(&sac.actor_vs), weights(&sac.critic_vs), sac.alpha());
        let b = batch();
        let term = TowardsZero;
        let mixed = || Imitation::Mixed {
            omega: 1.0,
            term: &term,
        };
        for _ in 0..2 {
            sac.update(&b, mixed(), Some(&term));
        }
        assert_eq!(max_diff(&weights(&sac.actor_vs), &actor0), 0.0);
        assert_eq!(sac.alpha(), alpha0);
        assert!(max_diff(&weights(&sac.critic_vs), &critic0) > 1e-6);
        sac.update(&b, mixed(), Some(&term));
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
        let mut sac = Sac::new(spec(), params.clone()).unwrap();
        let b = batch();
        for _ in 0..3 {
            sac.update(&b, Imitation::None, None);
        }
        let dir = std::env::temp_dir().join(format!("uv_rl_ema_ckpt_{}", std::process::id()));
        sac.save(&dir).unwrap();
        let o = [0.3f32, 0.2, -0.1, 0.4, 0.0];
        let deployed = sac.deployed_policy().unwrap().act(&o);
        let mut fresh = Sac::new(spec(), params).unwrap();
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
