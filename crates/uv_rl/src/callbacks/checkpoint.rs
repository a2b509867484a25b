//! The periodic checkpoint of a job (`OUT/checkpoint` every `train.checkpoint_every`
//! episodes).

use std::path::PathBuf;

use super::EpisodeCallback;
use crate::error::Result;
use crate::train::{EpisodeLog, Trainer};

/// Writes the trainer's checkpoint into `dir` each time the episode count reaches a
/// multiple of `every_episodes`.
#[derive(Debug, Clone)]
pub struct CheckpointEvery {
    /// The checkpoint directory (replaced atomically at each save).
    pub dir: PathBuf,
    /// The environment's name, recorded in `state.json`.
    pub env_name: String,
    /// Episodes between checkpoints (at least 1).
    pub every_episodes: usize,
}

impl EpisodeCallback for CheckpointEvery {
    fn on_episode(&mut self, log: &EpisodeLog, trainer: &Trainer) -> Result<()> {
        if log.episode % self.every_episodes.max(1) == 0 {
            trainer.save_checkpoint(&self.dir, &self.env_name)?;
        }
        Ok(())
    }
}
