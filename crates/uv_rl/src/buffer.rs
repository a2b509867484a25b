//! The replay buffer D (a ring of transitions, uniform sampling with the crate's seeded
//! generator).

use tch::Tensor;

use crate::rng::Rng;

/// One mini-batch as tensors: obs [B, O], act [B, A], rew [B, 1], next_obs [B, O],
/// done [B, 1] (1 = terminal, no bootstrapping).
#[derive(Debug)]
pub struct Batch {
    pub obs: Tensor,
    pub act: Tensor,
    pub rew: Tensor,
    pub next_obs: Tensor,
    pub done: Tensor,
}

/// A fixed-capacity ring buffer of transitions.
#[derive(Debug, Clone)]
pub struct ReplayBuffer {
    obs_dim: usize,
    act_dim: usize,
    capacity: usize,
    len: usize,
    next: usize,
    obs: Vec<f32>,
    act: Vec<f32>,
    rew: Vec<f32>,
    next_obs: Vec<f32>,
    done: Vec<f32>,
}

impl ReplayBuffer {
    pub fn new(obs_dim: usize, act_dim: usize, capacity: usize) -> Self {
        let capacity = capacity.max(1);
        ReplayBuffer {
            obs_dim,
            act_dim,
            capacity,
            len: 0,
            next: 0,
            obs: Vec::new(),
            act: Vec::new(),
            rew: Vec::new(),
            next_obs: Vec::new(),
            done: Vec::new(),
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn push(&mut self, obs: &[f32], act: &[f32], rew: f32, next_obs: &[f32], done: bool) {
        debug_assert_eq!(obs.len(), self.obs_dim);
        debug_assert_eq!(act.len(), self.act_dim);
        let (o, a) = (self.obs_dim, self.act_dim);
        if self.len < self.capacity {
            self.obs.extend_from_slice(obs);
            self.act.extend_from_slice(act);
            self.rew.push(rew);
            self.next_obs.extend_from_slice(next_obs);
            self.done.push(if done { 1.0 } else { 0.0 });
            self.len += 1;
        } else {
            let k = self.next;
            self.obs[k * o..(k + 1) * o].copy_from_slice(obs);
            self.act[k * a..(k + 1) * a].copy_from_slice(act);
            self.rew[k] = rew;
            self.next_obs[k * o..(k + 1) * o].copy_from_slice(next_obs);
            self.done[k] = if done { 1.0 } else { 0.0 };
        }
        self.next = (self.next + 1) % self.capacity;
    }

    /// A uniform mini-batch of `batch` transitions (with replacement).
    pub fn sample(&self, batch: usize, rng: &mut Rng) -> Batch {
        let (o, a) = (self.obs_dim, self.act_dim);
        let mut bo = Vec::with_capacity(batch * o);
        let mut ba = Vec::with_capacity(batch * a);
        let mut br = Vec::with_capacity(batch);
        let mut bn = Vec::with_capacity(batch * o);
        let mut bd = Vec::with_capacity(batch);
        for _ in 0..batch {
            let k = rng.below(self.len);
            bo.extend_from_slice(&self.obs[k * o..(k + 1) * o]);
            ba.extend_from_slice(&self.act[k * a..(k + 1) * a]);
            br.push(self.rew[k]);
            bn.extend_from_slice(&self.next_obs[k * o..(k + 1) * o]);
            bd.push(self.done[k]);
        }
        let b = batch as i64;
        Batch {
            obs: Tensor::from_slice(&bo).view([b, o as i64]),
            act: Tensor::from_slice(&ba).view([b, a as i64]),
            rew: Tensor::from_slice(&br).view([b, 1]),
            next_obs: Tensor::from_slice(&bn).view([b, o as i64]),
            done: Tensor::from_slice(&bd).view([b, 1]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_overwrites_oldest_and_samples_shapes() {
        let mut b = ReplayBuffer::new(2, 1, 3);
        for k in 0..5 {
            let v = k as f32;
            b.push(&[v, v], &[v], v, &[v, v], k == 4);
        }
        assert_eq!(b.len(), 3);
        assert_eq!(b.rew, vec![3.0, 4.0, 2.0]);
        let s = b.sample(8, &mut Rng::new(1));
        assert_eq!(s.obs.size(), vec![8, 2]);
        assert_eq!(s.done.size(), vec![8, 1]);
    }
}
