//! DAgger relabelling as a callback: every `dagger.every_env_steps` environment steps
//! (after learning has started), the deterministic policy is rolled out and the states it
//! visits, labelled by the expert, go into the expert buffer.

use super::{Callback, StepContext};
use crate::error::Result;
use crate::expert::{DaggerRound, PrintDagger};

/// One relabelling round when due; the trainer keeps the settings and the last round (its
/// `dagger` and `last_dagger`).
#[derive(Debug)]
pub struct DaggerRelabel<'a> {
    /// What to roll out and how to relabel.
    pub dagger: &'a PrintDagger,
    /// The last round, replaced by each new one.
    pub last: &'a mut Option<DaggerRound>,
}

impl Callback for DaggerRelabel<'_> {
    fn on_step(&mut self, ctx: &mut StepContext<'_>) -> Result<()> {
        if !ctx.due(ctx.params.dagger.every_env_steps) {
            return Ok(());
        }
        let Some(expert) = ctx.expert.as_deref_mut() else {
            return Ok(());
        };
        let agent = ctx.agent;
        let mut policy = |o: &[f32]| {
            agent
                .act_batch(&[o.to_vec()], true)
                .pop()
                .unwrap_or_default()
        };
        *self.last = Some(self.dagger.round(&mut policy, expert, ctx.rng));
        Ok(())
    }
}
