//! `uv_print train --experiment DIR`: every stage of a training recipe from one command
//! (issue 21, item 4), on a set of corpus parts, resumable after any interruption, ending
//! in a shipped policy with its lineage, logs and a per-part report.
//!
//! `DIR/experiment.yaml` names the algorithm, the seeds, a base recipe, an optional
//! policy to start from, the parts (training, selection, test: disjoint by part) and the
//! ordered stages, each an overlay on the base recipe and a number of episodes:
//!
//! ```yaml
//! name: general_gail_sac        # ships as policies/<name>/
//! algo: gail-sac
//! seeds: [1, 2, 3]
//! recipe: base.yaml             # relative to DIR
//! from: policies/windshield_gail_sac.safetensors   # optional, relative to the repository
//! parts:
//!   train: [windshield, flat_plate, flat_plate@other]
//!   select: [long_strip]
//!   test: [half_pipe]
//! stages:
//!   - {name: corpus, overlay: corpus.yaml, episodes: 4000}
//! ```
//!
//! A part is a corpus name (`parts/`, plus `windshield`), at its default placement or, with
//! `@other`, at its other one. Its reference is imported with its own `toolpath.yaml` and its
//! expert planned with `optimal` once; both are kept in `RUN/experts/`.
//!
//! **Where it goes on.** Each seed's stage runs in `RUN/seed<S>/<stage>/` (RUN: `--out`, or
//! `DIR/run`; its `experts/` is git-ignored and planned again, each seed's directory is
//! committed at a stop, since a new checkout holds only what the repository does). A stage
//! with `done.json` is finished; one with a checkpoint resumes from it up
//! to the episode count recorded in its `stage.json`; otherwise it starts from the previous
//! stage's best checkpoint (its last one when no evaluation ran), the first stage from
//! `from` (or from scratch). Ctrl-C or SIGTERM checkpoints and stops; the same command goes
//! on from there. A seed whose directory is missing but whose policy shipped is restored from
//! the ship (`stages::restore_shipped_seed`).
//!
//! **Selection** (written down, and only on the selection parts): within a stage, `best/` is
//! the policy whose whole-path evaluation over the selection parts is best by the recipe's
//! `train.select` (uv_rl `PathEval`; `parts_geometric_mean` in the shipped experiment). The
//! shipped policy is the last stage's best of the seed whose best is best by the same rule.
//! The test parts take part in nothing but the final report.
//!
//! **Shipping.** When every stage of every seed is done (or with `--finish-now`, which says
//! so in the lineage), `policies/<name>/` receives `policy.safetensors` + `.json`, the whole
//! agent at that policy (`checkpoint/`, for `--from`), `lineage.json` (every stage of every
//! seed: source, episodes, env steps, wall time, best selection error), every stage's
//! `rewards.csv` / `eval.csv` / `eval_parts.csv` under `logs/`, and `report.md` / `report.json`:
//! every seed's best policy planned (pure, from the closed-form IK nearest the expert's first
//! joints, as `uv_print plan` does) over every part, with its role.
//!
//! In parts: `recipe` (`experiment.yaml`, its checks, each stage's recipe, the parts'
//! experts), `stages` (running, resuming and restoring the stages of every seed) and `ship`
//! (choosing the shipped seed, the ship and its report).

mod recipe;
mod record;
mod ship;
mod stages;

use std::path::Path;

use anyhow::Context as _;
use serde::Serialize;

pub use stages::{run, ExperimentArgs};

fn read_json<T: serde::de::DeserializeOwned>(f: &Path) -> anyhow::Result<T> {
    let text = std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}", f.display()))
}

fn write_json<T: Serialize>(f: &Path, v: &T) -> anyhow::Result<()> {
    std::fs::write(f, serde_json::to_string_pretty(v)? + "\n")
        .with_context(|| format!("writing {}", f.display()))
}

fn copy_dir(from: &Path, to: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(to)?;
    for e in std::fs::read_dir(from)? {
        let e = e?;
        if e.file_type()?.is_file() {
            std::fs::copy(e.path(), to.join(e.file_name()))?;
        }
    }
    Ok(())
}
