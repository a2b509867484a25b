//! HER-SAC ("future" strategy): each environment's transitions of the running episode are
//! kept, and at its end every one is added again `her.k_future` times with a goal achieved
//! later in the same episode.

use super::{Algo, Algorithm, GradientStep};
use crate::buffer::ReplayBuffer;
use crate::env::{Env, Step};
use crate::rng::Rng;
use crate::sac::Imitation;

/// One kept transition of a running episode, with the goal it achieved.
#[derive(Debug, Clone)]
pub struct HerStep {
    /// Observation before the step.
    pub obs: Vec<f32>,
    /// Action taken.
    pub act: Vec<f32>,
    /// Observation after the step.
    pub next_obs: Vec<f32>,
    /// Whether the step terminated the episode (kept for the record; relabelled copies
    /// bootstrap, see `on_episode_end`).
    pub done: bool,
    /// The goal the step achieved (the environment's `achieved_goal`).
    pub achieved: Vec<f32>,
    /// The goals `obs` and `next_obs` hold, where the goal moves with the step (the
    /// environment's `desired_goals`).
    pub desired: Option<[Vec<f32>; 2]>,
}

/// SAC with hindsight relabelling.
#[derive(Debug, Clone)]
pub struct HerSac {
    /// Relabelled copies per transition.
    k_future: usize,
    /// The running episode's kept transitions, per environment.
    episodes: Vec<Vec<HerStep>>,
}

impl HerSac {
    /// HER-SAC with `k_future` copies per transition over `n_envs` environments.
    pub fn new(k_future: usize, n_envs: usize) -> Self {
        HerSac {
            k_future,
            episodes: vec![Vec::new(); n_envs],
        }
    }
}

impl Algorithm for HerSac {
    fn algo(&self) -> Algo {
        Algo::HerSac
    }

    fn gradient_step(&mut self, step: GradientStep<'_>) {
        step.agent.update(step.batch, Imitation::None, None);
    }

    fn on_transition(&mut self, env_index: usize, obs: &[f32], act: &[f32], step: &Step) {
        let Some(g) = &step.achieved_goal else {
            return;
        };
        if self.episodes.len() <= env_index {
            self.episodes.resize(env_index + 1, Vec::new());
        }
        self.episodes[env_index].push(HerStep {
            obs: obs.to_vec(),
            act: act.to_vec(),
            next_obs: step.obs.clone(),
            done: step.terminated,
            achieved: g.clone(),
            desired: step.desired_goals.clone(),
        });
    }

    /// "Future" strategy: `k_future` relabelled copies of each kept transition, each with
    /// a goal achieved at that step or later; a copy the environment cannot relabel is left
    /// out (the printing MDP refuses an observation whose goal inputs were clipped).
    fn on_episode_end(
        &mut self,
        env_index: usize,
        env: &dyn Env,
        buffer: &mut ReplayBuffer,
        rng: &mut Rng,
    ) {
        let Some(kept) = self.episodes.get_mut(env_index) else {
            return;
        };
        let ep = std::mem::take(kept);
        for t in 0..ep.len() {
            for _ in 0..self.k_future {
                let f = t + rng.below(ep.len() - t);
                let goal = &ep[f].achieved;
                let (mut o, mut no) = (ep[t].obs.clone(), ep[t].next_obs.clone());
                let desired = ep[t].desired.as_ref();
                let before = desired.map(|d| d[0].as_slice());
                let after = desired.map(|d| d[1].as_slice());
                if !env.relabel(&mut o, before, goal) || !env.relabel(&mut no, after, goal) {
                    continue;
                }
                let Some(r) = env.goal_reward(&ep[t].achieved, goal) else {
                    continue;
                };
                // never `done`: a step ends its episode when it leaves the *original* goal
                // (the printing MDP's error limit); towards the substituted goal nothing
                // ended, and a terminal copy would be worth Q = 0, the best value there is,
                // to a step that failed (the Reacher never terminates: no change there)
                buffer.push(&o, &ep[t].act, r, &no, false);
            }
        }
    }
}
