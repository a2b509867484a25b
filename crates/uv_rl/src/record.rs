//! What a run records besides its networks: the trainer's state in each checkpoint
//! (`state.json`, [`TrainState`]), the training clock across resumed processes, the atomic
//! checkpoint write, and CSV log rows. Used by the trainer ([`crate::train`]) and its
//! callbacks ([`crate::callbacks`]) alike, and depending on neither.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::algo::{Algo, Algorithm};
use crate::error::{io_err, Result, RlError};
use crate::params::RlParams;
use crate::rng::Rng;
use crate::sac::Sac;

/// Trainer state saved with each checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainState {
    /// The method trained.
    pub algo: Algo,
    /// The environment's name (`print`, `reacher`).
    pub env: String,
    /// The run's seed.
    pub seed: u64,
    /// Episodes finished.
    pub episode: usize,
    /// Environment steps taken.
    pub env_steps: usize,
    /// Seconds of training, over every resumed process.
    pub wall_s: f64,
    /// The sampling generator's state.
    pub rng_state: u64,
    /// libtorch's intra-op threads when saved.
    pub torch_threads: i32,
}

impl TrainState {
    /// The state of a trainer of `algo` on `env_name` with `seed` at (episodes,
    /// environment steps) `at`: the one place a checkpoint's `state.json` is made, for
    /// the trainer and its callbacks.
    pub(crate) fn now(
        algo: Algo,
        env_name: &str,
        seed: u64,
        at: (usize, usize),
        clock: &Clock,
        rng: &Rng,
    ) -> TrainState {
        TrainState {
            algo,
            env: env_name.into(),
            seed,
            episode: at.0,
            env_steps: at.1,
            wall_s: clock.wall_s(),
            rng_state: rng.state(),
            torch_threads: tch::get_num_threads(),
        }
    }

    /// The file of a checkpoint directory that holds its state.
    pub const FILE: &'static str = "state.json";

    /// Read the state of the checkpoint in `dir` (`dir/state.json`): the one reader, for
    /// resuming ([`crate::train::Trainer::load_checkpoint`]), fine-tuning (`train --from`) and the
    /// experiment's stages.
    pub fn read(dir: &Path) -> Result<TrainState> {
        let f = dir.join(Self::FILE);
        let text = std::fs::read_to_string(&f).map_err(|e| io_err(&f, "read", e))?;
        serde_json::from_str(&text).map_err(|e| RlError::Checkpoint {
            file: f.display().to_string(),
            reason: e.to_string(),
        })
    }
}

/// Training time: the seconds of earlier processes (a resumed run) plus this one's.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Clock {
    before_s: f64,
    started: Instant,
}

impl Clock {
    /// A clock that starts now, `before_s` seconds in.
    pub(crate) fn starting_at(before_s: f64) -> Self {
        Clock {
            before_s,
            started: Instant::now(),
        }
    }

    /// Seconds of training so far.
    pub(crate) fn wall_s(&self) -> f64 {
        self.before_s + self.started.elapsed().as_secs_f64()
    }
}

/// Write a checkpoint into `dir` (networks, `state.json`, `params.yaml`), atomically:
/// written to `dir.tmp` first, then renamed, so an interrupted save leaves the previous one.
pub(crate) fn save_checkpoint(
    dir: &Path,
    agent: &Sac,
    algorithm: &dyn Algorithm,
    state: &TrainState,
    params: &RlParams,
) -> Result<()> {
    let tmp = PathBuf::from(format!("{}.tmp", dir.display()));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(|e| io_err(&tmp, "remove", e))?;
    }
    agent.save(&tmp)?;
    algorithm.save(&tmp)?;
    let text =
        serde_json::to_string_pretty(state).map_err(|e| io_err(&tmp, "write state.json", e))?;
    std::fs::write(tmp.join(TrainState::FILE), text)
        .map_err(|e| io_err(&tmp, "write state.json", e))?;
    let yaml = serde_yaml::to_string(params).map_err(|e| io_err(&tmp, "write params.yaml", e))?;
    std::fs::write(tmp.join("params.yaml"), yaml)
        .map_err(|e| io_err(&tmp, "write params.yaml", e))?;
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(|e| io_err(dir, "replace", e))?;
    }
    std::fs::rename(&tmp, dir).map_err(|e| io_err(dir, "rename the checkpoint into", e))?;
    Ok(())
}

/// Append one CSV row, writing `header` first when the file is new.
pub(crate) fn append_row(path: &Path, header: &str, row: &str) -> Result<()> {
    let new = !path.exists();
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| io_err(path, "open", e))?;
    if new {
        writeln!(f, "{header}").map_err(|e| io_err(path, "write", e))?;
    }
    writeln!(f, "{row}").map_err(|e| io_err(path, "write", e))
}
