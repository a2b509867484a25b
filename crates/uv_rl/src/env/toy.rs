//! A toy task for the "SAC learns" contract test: a point on a line, x₀ ~ U(−1, 1), moves
//! by 0.2·a per step (a ∈ [−1, 1]); reward −|x| after the step; 20 steps. The optimum
//! returns about −1.2 from |x₀| = 1 and ≈ 0 from the centre; a random policy about −10.

use super::{Env, Step};
use crate::rng::Rng;

#[derive(Debug, Clone)]
pub struct ToyEnv {
    rng: Rng,
    x: f64,
    t: usize,
}

impl ToyEnv {
    pub fn new(seed: u64) -> Self {
        ToyEnv {
            rng: Rng::new(seed),
            x: 0.0,
            t: 0,
        }
    }
}

impl Env for ToyEnv {
    fn obs_dim(&self) -> usize {
        1
    }
    fn act_dim(&self) -> usize {
        1
    }
    fn name(&self) -> &str {
        "toy"
    }
    fn reset(&mut self, seed: Option<u64>) -> Vec<f32> {
        if let Some(s) = seed {
            self.rng = Rng::new(s);
        }
        self.x = self.rng.range(-1.0, 1.0);
        self.t = 0;
        vec![self.x as f32]
    }
    fn step(&mut self, action: &[f32]) -> Step {
        let a = action.first().copied().unwrap_or(0.0).clamp(-1.0, 1.0) as f64;
        self.x = (self.x + 0.2 * a).clamp(-2.0, 2.0);
        self.t += 1;
        Step {
            obs: vec![self.x as f32],
            reward: -self.x.abs() as f32,
            terminated: false,
            truncated: self.t >= 20,
            success: self.x.abs() < 0.1,
            achieved_goal: None,
            desired_goals: None,
        }
    }
}
