//! Plain SAC: every gradient step is the SAC update alone.

use super::{Algo, Algorithm, GradientStep};
use crate::sac::Imitation;

/// Soft Actor–Critic without an imitation term or relabelling.
#[derive(Debug, Clone, Copy, Default)]
pub struct SacAlgo;

impl Algorithm for SacAlgo {
    fn algo(&self) -> Algo {
        Algo::Sac
    }

    fn gradient_step(&mut self, step: GradientStep<'_>) {
        step.agent.update(step.batch, Imitation::None, None);
    }
}
