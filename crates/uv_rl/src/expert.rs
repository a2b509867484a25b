//! Expert demonstrations (GAIL-SAC's expert buffer D^E, BC-SAC's targets).
//!
//! * Printing: from **any planner's `JointTrajectory`** ([`print_demos`]): the MOVE baseline
//!   (`uv_planning::plan_move`) today, the print-grade planner when it lands — the source is
//!   just a function argument. Each reference step i → i+1 gives the state at the expert's
//!   joints and the action that the MDP would need to reach the expert's next joints
//!   ([`PrintMdp::action_towards`]); `augment_copies` perturbed copies of each state are
//!   labelled with the action that returns to the expert's next joints (a corrective
//!   expert, so the imitation targets cover the states a learning policy visits).
//! * Reacher: quintic joint-space polynomials from the start to the target's joints
//!   ([`reacher_demos`]), the paper's fifth-degree-polynomial experts.

use tch::{Device, Kind, Tensor};
use uv_kinematics::{Joints, N_JOINTS};

use crate::env::print::PrintMdp;
use crate::env::reacher::ReacherEnv;
use crate::env::Env;
use crate::error::{Result, RlError};
use crate::params::{ExpertParams, PairReplacement};
use crate::rng::Rng;

/// State–action pairs of an expert.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExpertBuffer {
    pub obs_dim: usize,
    pub act_dim: usize,
    pub obs: Vec<f32>,
    pub act: Vec<f32>,
    /// Labels that had to be clipped to ±1 (the expert leaves the action bound).
    pub clipped: usize,
    /// Replacements made by [`ExpertBuffer::push_capped`] once full (its FIFO cursor).
    pub replaced: usize,
}

impl ExpertBuffer {
    pub fn new(obs_dim: usize, act_dim: usize) -> Self {
        ExpertBuffer {
            obs_dim,
            act_dim,
            ..Default::default()
        }
    }

    pub fn len(&self) -> usize {
        self.obs.len().checked_div(self.obs_dim).unwrap_or(0)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn push(&mut self, obs: &[f32], act: &[f32]) {
        if act.iter().any(|a| a.abs() >= 0.999) {
            self.clipped += 1;
        }
        self.obs.extend_from_slice(obs);
        // keep labels strictly inside the tanh range
        self.act.extend(act.iter().map(|a| a.clamp(-0.999, 0.999)));
    }

    /// Append another buffer's pairs (the demonstrations of another part).
    pub fn append(&mut self, other: &ExpertBuffer) -> Result<()> {
        if (other.obs_dim, other.act_dim) != (self.obs_dim, self.act_dim) {
            return Err(RlError::Shape {
                what: "expert pairs of another part".into(),
                expected: self.obs_dim,
                got: other.obs_dim,
            });
        }
        self.obs.extend_from_slice(&other.obs);
        self.act.extend_from_slice(&other.act);
        self.clipped += other.clipped;
        Ok(())
    }

    /// Add a pair, keeping at most `keep_first + cap` pairs: once full, a pair at index
    /// ≥ `keep_first` is replaced — a random one, or the oldest with
    /// [`PairReplacement::Oldest`] (the original demonstrations stay either way).
    pub fn push_capped(
        &mut self,
        obs: &[f32],
        act: &[f32],
        keep_first: usize,
        cap: usize,
        replace: PairReplacement,
        rng: &mut Rng,
    ) {
        if self.len() < keep_first + cap {
            self.push(obs, act);
            return;
        }
        if cap == 0 {
            return;
        }
        let k = keep_first
            + match replace {
                PairReplacement::Random => rng.below(cap),
                PairReplacement::Oldest => self.replaced % cap,
            };
        self.replaced += 1;
        if act.iter().any(|a| a.abs() >= 0.999) {
            self.clipped += 1;
        }
        self.obs[k * self.obs_dim..(k + 1) * self.obs_dim].copy_from_slice(obs);
        for (d, a) in self.act[k * self.act_dim..(k + 1) * self.act_dim]
            .iter_mut()
            .zip(act)
        {
            *d = a.clamp(-0.999, 0.999);
        }
    }

    /// A uniform mini-batch (obs [B, obs_dim], act [B, act_dim]).
    pub fn sample(&self, batch: usize, rng: &mut Rng) -> (Tensor, Tensor) {
        let n = self.len();
        let mut o = Vec::with_capacity(batch * self.obs_dim);
        let mut a = Vec::with_capacity(batch * self.act_dim);
        for _ in 0..batch {
            let k = rng.below(n);
            o.extend_from_slice(&self.obs[k * self.obs_dim..(k + 1) * self.obs_dim]);
            a.extend_from_slice(&self.act[k * self.act_dim..(k + 1) * self.act_dim]);
        }
        (
            Tensor::from_slice(&o)
                .view([batch as i64, self.obs_dim as i64])
                .to_kind(Kind::Float)
                .to_device(Device::Cpu),
            Tensor::from_slice(&a).view([batch as i64, self.act_dim as i64]),
        )
    }
}

/// Demonstrations on the printing MDP from expert joints (one per reference point).
pub fn print_demos(
    mdp: &PrintMdp,
    expert_q: &[Joints],
    params: &ExpertParams,
    seed: u64,
) -> Result<ExpertBuffer> {
    let n = expert_q.len();
    if n < 2 || n != mdp.task.len() {
        return Err(RlError::Expert {
            reason: format!(
                "{n} expert joint vectors for {} reference points",
                mdp.task.len()
            ),
        });
    }
    let mut rng = Rng::new(seed);
    let mut buf = ExpertBuffer::new(crate::env::print::OBS_DIM, N_JOINTS);
    for i in 0..n - 1 {
        let moving = (i > 0).then(|| mdp.expert_state(expert_q, i, true));
        let rest = mdp.expert_state(expert_q, i, false);
        let base = moving.unwrap_or(rest);
        buf.push(
            &mdp.observe(&base),
            &mdp.action_towards(&base, &expert_q[i + 1]),
        );
        for c in 0..params.augment_copies {
            let mut st = if c == 0 && moving.is_some() {
                rest
            } else {
                base
            };
            for v in st.q.iter_mut() {
                *v += params.augment_noise_rad * rng.normal();
            }
            buf.push(
                &mdp.observe(&st),
                &mdp.action_towards(&st, &expert_q[i + 1]),
            );
        }
    }
    Ok(buf)
}

/// DAgger relabelling on the printing MDP (see [`crate::params::DaggerParams`]).
#[derive(Debug, Clone)]
pub struct PrintDagger {
    pub mdp: PrintMdp,
    /// Further parts (corpus training): each rollout draws its part uniformly from `mdp`
    /// and these. Empty: one part, and nothing extra is drawn.
    pub more: Vec<PrintMdp>,
    pub params: crate::params::DaggerParams,
    /// Size of the original demonstration set inside the expert buffer (never replaced).
    pub base_pairs: usize,
}

/// What one relabelling round did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DaggerRound {
    pub states: usize,
    /// Largest position error the policy reached in the round, mm.
    pub max_error_mm: f64,
}

impl PrintDagger {
    /// Roll `policy` (deterministic) out from random expert states and add every visited
    /// state, labelled by the expert, to `buf`.
    pub fn round(
        &self,
        policy: &mut dyn FnMut(&[f32]) -> Vec<f32>,
        buf: &mut ExpertBuffer,
        rng: &mut Rng,
    ) -> DaggerRound {
        let mut out = DaggerRound::default();
        for _ in 0..self.params.rollouts {
            let mdp = if self.more.is_empty() {
                &self.mdp
            } else {
                match rng.below(self.more.len() + 1) {
                    0 => &self.mdp,
                    k => &self.more[k - 1],
                }
            };
            let task = &mdp.task;
            let n = task.len();
            if n < 2 || task.expert_q.len() != n {
                continue;
            }
            let h = mdp.window_len(self.params.horizon);
            let i0 = mdp.window_start(h, rng);
            let moving = i0 > 0 && rng.uniform() >= mdp.params.p_start_at_rest;
            let mut st = mdp.expert_state(&task.expert_q, i0, moving);
            for _ in 0..h {
                let obs = mdp.observe(&st);
                let label = mdp.action_towards(&st, &task.expert_q[st.i + 1]);
                buf.push_capped(
                    &obs,
                    &label,
                    self.base_pairs,
                    self.params.max_pairs,
                    self.params.replace,
                    rng,
                );
                out.states += 1;
                let a = policy(&obs);
                st = mdp.advance(&st, &a);
                let pose = task.robot.fk(&st.q, task.tcp);
                let (ep, _) = crate::env::print::pose_errors(&pose, &task.targets[st.i]);
                out.max_error_mm = out.max_error_mm.max(ep);
                if ep > self.params.stop_error_mm || st.i + 1 >= n {
                    break;
                }
            }
        }
        out
    }
}

/// Quintic (minimum-jerk) interpolation from `a` to `b`: `steps + 1` samples, ends at rest.
pub fn quintic(a: &Joints, b: &Joints, steps: usize) -> Vec<Joints> {
    (0..=steps)
        .map(|k| {
            let t = if steps == 0 {
                1.0
            } else {
                k as f64 / steps as f64
            };
            let s = t * t * t * (10.0 - 15.0 * t + 6.0 * t * t);
            std::array::from_fn(|j| a[j] + (b[j] - a[j]) * s)
        })
        .collect()
}

/// Reacher demonstrations: quintic joint paths to each episode's target joints, stepped
/// through the environment so observations are exactly the environment's; the rest of
/// the episode holds still.
pub fn reacher_demos(env: &mut ReacherEnv, episodes: usize, seed: u64) -> ExpertBuffer {
    let mut buf = ExpertBuffer::new(env.obs_dim(), env.act_dim());
    for e in 0..episodes {
        let mut obs = env.reset(Some(seed.wrapping_add(e as u64)));
        let (q0, qg) = (env.q, env.q_goal);
        // peak speed of the quintic is 1.875·Δ/T; keep it at 80 % of the action bound
        let steps = (0..N_JOINTS)
            .map(|j| {
                (1.875 * (qg[j] - q0[j]).abs() / (0.8 * env.params.max_step_rad[j])).ceil() as usize
            })
            .max()
            .unwrap_or(1)
            .max(1);
        let path = quintic(&q0, &qg, steps);
        for t in 0..env.params.episode_steps {
            let target = path[(t + 1).min(steps)];
            let a: Vec<f32> = (0..N_JOINTS)
                .map(|j| ((target[j] - env.q[j]) / env.params.max_step_rad[j]) as f32)
                .collect();
            buf.push(&obs, &a);
            let st = env.step(&a);
            obs = st.obs;
            if st.truncated || st.terminated {
                break;
            }
        }
    }
    buf
}

#[cfg(test)]
mod tests {
    use super::*;

    fn filled(replace: PairReplacement) -> ExpertBuffer {
        // 2 demonstrations kept, room for 3 relabelled pairs, then 4 more pushed
        let mut b = ExpertBuffer::new(1, 1);
        let mut rng = Rng::new(7);
        for k in 0..9 {
            let v = k as f32;
            b.push_capped(&[v], &[0.0], 2, 3, replace, &mut rng);
        }
        b
    }

    #[test]
    fn oldest_replacement_is_first_in_first_out() {
        let b = filled(PairReplacement::Oldest);
        assert_eq!(b.len(), 5);
        // demonstrations 0, 1 stay; 5, 6, 7 replaced 2, 3, 4 in turn, then 8 replaced 5,
        // the oldest left
        assert_eq!(b.obs, vec![0.0, 1.0, 8.0, 6.0, 7.0]);
        assert_eq!(b.replaced, 4);
    }

    #[test]
    fn random_replacement_keeps_demonstrations_and_the_cap() {
        let b = filled(PairReplacement::Random);
        assert_eq!(b.len(), 5);
        assert_eq!(&b.obs[..2], &[0.0, 1.0]);
        assert!(
            b.obs[2..].iter().all(|v| (2.0..=8.0).contains(v)),
            "{:?}",
            b.obs
        );
        assert!(
            b.obs[2..].contains(&8.0),
            "the newest pair is always in: {:?}",
            b.obs
        );
        // with a cap of 0 nothing relabelled is taken once the demonstrations are in
        let mut z = ExpertBuffer::new(1, 1);
        let mut rng = Rng::new(7);
        for k in 0..4 {
            z.push_capped(&[k as f32], &[0.0], 2, 0, PairReplacement::Random, &mut rng);
        }
        assert_eq!(z.obs, vec![0.0, 1.0]);
    }
}
