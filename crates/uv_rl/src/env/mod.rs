//! Environments (pure Rust, no ROS): the printing MDP ([`print::PrintEnv`], paper §4.2) and
//! the Reacher task ([`reacher::ReacherEnv`], §5.3); the environment checker and
//! vectorised stepping over threads.
//!
//! Actions are always in [−1, 1]^dim(A) (the squashed policy output); each environment
//! scales them to joint increments and clips anything outside.

pub mod print;
pub mod reacher;
pub mod toy;

use crate::error::{Result, RlError};
use crate::rng::Rng;

/// One transition's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    pub obs: Vec<f32>,
    pub reward: f32,
    /// A terminal state: no bootstrapping from `obs`.
    pub terminated: bool,
    /// Time limit reached: the episode ends but `obs` is bootstrapped from.
    pub truncated: bool,
    /// Task success so far in this episode (Reacher: held inside the radius).
    pub success: bool,
    /// Goal-conditioned environments: the goal achieved in `obs` (for HER).
    pub achieved_goal: Option<Vec<f32>>,
    /// Goal-conditioned environments whose goal moves with every step (the printing MDP:
    /// the goal is the next reference pose): the goal inside the observation the step
    /// started from, and the one inside `obs`, which [`Env::relabel`] reads to replace them.
    /// `None` where the goal stays for the episode (Reacher) or there is none.
    pub desired_goals: Option<[Vec<f32>; 2]>,
}

/// A continuous-control environment.
pub trait Env: Send {
    fn obs_dim(&self) -> usize;
    fn act_dim(&self) -> usize;
    /// Start an episode; `Some(seed)` reseeds the environment's generator first.
    fn reset(&mut self, seed: Option<u64>) -> Vec<f32>;
    fn step(&mut self, action: &[f32]) -> Step;
    /// Goal-conditioned environments: replace the goal inside `obs` by `goal` (HER
    /// relabelling); `desired` is the goal `obs` holds now where the environment reports it
    /// ([`Step::desired_goals`]). False where `obs` cannot be relabelled.
    fn relabel(&self, _obs: &mut [f32], _desired: Option<&[f32]>, _goal: &[f32]) -> bool {
        false
    }
    /// Goal-conditioned environments: the reward of reaching `achieved` when aiming at `goal`.
    fn goal_reward(&self, _achieved: &[f32], _goal: &[f32]) -> Option<f32> {
        None
    }
    /// A short name for logs.
    fn name(&self) -> &str;
}

/// What [`check_env`] verified.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvReport {
    pub obs_dim: usize,
    pub act_dim: usize,
    pub steps: usize,
    pub episodes: usize,
    pub reward_min: f32,
    pub reward_max: f32,
}

/// The environment checker: observation and action shapes, seeding (same seed → same
/// first observation and same rewards), every observation and reward finite, actions
/// outside [−1, 1] accepted (clipped) without NaN, episodes end.
pub fn check_env(env: &mut dyn Env, seed: u64, steps: usize) -> Result<EnvReport> {
    let name = env.name().to_string();
    let fail = |what: String| RlError::EnvCheck {
        what: format!("{name}: {what}"),
    };
    let (od, ad) = (env.obs_dim(), env.act_dim());
    if od == 0 || ad == 0 {
        return Err(fail(format!("obs_dim {od}, act_dim {ad} must be positive")));
    }
    let run = |env: &mut dyn Env, seed: u64| -> Result<(Vec<Vec<f32>>, Vec<f32>, usize)> {
        let mut rng = Rng::new(seed);
        let mut obs_log = vec![env.reset(Some(seed))];
        let mut rewards = Vec::new();
        let mut episodes = 0;
        for k in 0..steps {
            // every 7th action deliberately out of bounds
            let scale = if k % 7 == 3 { 3.0 } else { 1.0 };
            let a: Vec<f32> = (0..ad)
                .map(|_| (scale * rng.range(-1.0, 1.0)) as f32)
                .collect();
            let st = env.step(&a);
            if st.obs.len() != od {
                return Err(RlError::Shape {
                    what: format!("{} observation", env.name()),
                    expected: od,
                    got: st.obs.len(),
                });
            }
            rewards.push(st.reward);
            obs_log.push(st.obs.clone());
            if st.terminated || st.truncated {
                episodes += 1;
                obs_log.push(env.reset(None));
            }
        }
        Ok((obs_log, rewards, episodes))
    };
    let (obs_a, rew_a, episodes) = run(env, seed)?;
    let (obs_b, rew_b, _) = run(env, seed)?;
    if obs_a[0].len() != od {
        return Err(RlError::Shape {
            what: format!("{} reset observation", env.name()),
            expected: od,
            got: obs_a[0].len(),
        });
    }
    if let Some((k, o)) = obs_a
        .iter()
        .enumerate()
        .find(|(_, o)| o.iter().any(|v| !v.is_finite()))
    {
        return Err(fail(format!("observation {k} is not finite: {o:?}")));
    }
    if let Some((k, r)) = rew_a.iter().enumerate().find(|(_, r)| !r.is_finite()) {
        return Err(fail(format!("reward {k} = {r} is not finite")));
    }
    if obs_a != obs_b || rew_a != rew_b {
        return Err(fail(
            "the same seed gave different observations or rewards".into(),
        ));
    }
    if episodes == 0 && steps >= 200 {
        return Err(fail(format!("no episode ended in {steps} steps")));
    }
    let reward_min = rew_a.iter().copied().fold(f32::INFINITY, f32::min);
    let reward_max = rew_a.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    Ok(EnvReport {
        obs_dim: od,
        act_dim: ad,
        steps,
        episodes,
        reward_min,
        reward_max,
    })
}

/// N environments stepped together; `threads > 1` steps disjoint chunks on scoped threads.
/// Results are in environment order whatever the thread count, so seeded runs do not
/// depend on it.
pub struct VecEnv {
    pub envs: Vec<Box<dyn Env>>,
    pub threads: usize,
}

impl std::fmt::Debug for VecEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VecEnv")
            .field("n", &self.envs.len())
            .field("threads", &self.threads)
            .finish()
    }
}

impl VecEnv {
    pub fn new(envs: Vec<Box<dyn Env>>, threads: usize) -> Self {
        VecEnv {
            envs,
            threads: threads.max(1),
        }
    }

    pub fn len(&self) -> usize {
        self.envs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Reset environment i with seed `seed + i`.
    pub fn reset_all(&mut self, seed: u64) -> Vec<Vec<f32>> {
        self.envs
            .iter_mut()
            .enumerate()
            .map(|(i, e)| e.reset(Some(seed.wrapping_add(i as u64))))
            .collect()
    }

    /// Step every environment with its action (`actions[i]`).
    pub fn step_all(&mut self, actions: &[Vec<f32>]) -> Vec<Step> {
        let n = self.envs.len();
        if self.threads <= 1 || n <= 1 {
            return self
                .envs
                .iter_mut()
                .zip(actions)
                .map(|(e, a)| e.step(a))
                .collect();
        }
        let chunk = n.div_ceil(self.threads.min(n));
        let mut out: Vec<Option<Step>> = vec![None; n];
        std::thread::scope(|scope| {
            for ((envs, acts), outs) in self
                .envs
                .chunks_mut(chunk)
                .zip(actions.chunks(chunk))
                .zip(out.chunks_mut(chunk))
            {
                scope.spawn(move || {
                    for ((e, a), o) in envs.iter_mut().zip(acts).zip(outs.iter_mut()) {
                        *o = Some(e.step(a));
                    }
                });
            }
        });
        // every slot was filled by exactly one thread above
        out.into_iter().flatten().collect()
    }
}
