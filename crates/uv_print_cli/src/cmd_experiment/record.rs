//! What a stage leaves behind: its record (`done.json`, one stage of `lineage.json`), the
//! logs it writes and its best evaluation, read by the stage runner and by the ship alike.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use uv_rl::train::EvalRecord;

use super::read_json;

/// `done.json` and one stage of `lineage.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StageRecord {
    pub seed: u64,
    pub stage: String,
    pub overlay: Option<PathBuf>,
    pub source: Option<PathBuf>,
    pub start_episode: usize,
    pub end_episode: usize,
    pub env_steps: usize,
    /// Wall time of the whole lineage up to the end of this stage (all resumes), s.
    pub wall_s: f64,
    pub steps_per_s: f64,
    /// The stage's best evaluation on the selection parts (its record: the worst part's
    /// errors and the geometric mean of the parts' maxima).
    pub best: Option<EvalRecord>,
    /// Finished (`false`: stopped early by `--finish-now`).
    pub complete: bool,
}

/// The logs a stage writes, shipped under `logs/` ([`shipped_log_name`]).
pub(super) const STAGE_LOGS: [&str; 3] = ["rewards.csv", "eval.csv", "eval_parts.csv"];

/// The name under the ship's `logs/` of stage log `file` of the stage `r` records.
pub(super) fn shipped_log_name(r: &StageRecord, file: &str) -> String {
    format!("seed{}_{}_{file}", r.seed, r.stage)
}

/// The best evaluation a stage kept (`best/eval.json`), if any.
pub(super) fn best_eval(stage_dir: &Path) -> anyhow::Result<Option<EvalRecord>> {
    let f = stage_dir.join("best").join("eval.json");
    f.is_file().then(|| read_json(&f)).transpose()
}
