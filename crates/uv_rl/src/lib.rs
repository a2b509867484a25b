//! # uv_rl
//!
//! Reinforcement learning for joint-space print-path planning (paper §3.3–§4.3) on
//! libtorch through `tch`. This crate is the only one that links libtorch.
//!
//! Laid out as stable-baselines3 is: policies, buffers, one algorithm type per method,
//! callbacks, and the one training loop they plug into.
//!
//! * [`env`]: the printing MDP (§4.2) and the Reacher task (§5.3), the environment checker
//!   and vectorised stepping;
//! * policies: [`nets`] (the one builder of each network, shared by trainer and planner) and
//!   [`policy`] (the deployed policies, `Policy`, `PrintPolicy` with its `PolicyMeta`, apart
//!   from the algorithm that trains them);
//! * buffers: [`buffer`] (the replay buffer) and [`expert`] (the expert buffer, the
//!   demonstrations and DAgger's relabelling rounds); HER's relabelling is HER-SAC's
//!   ([`algo::HerSac`]);
//! * [`sac`]: the SAC core (actor, critics, temperature, weight average, their checkpoint
//!   files) and the hooks a method's terms plug into ([`sac::ImitationTerm`],
//!   [`sac::RewardTerm`]); [`gail`]: the GAIL discriminator, which [`algo::GailSac`] holds;
//! * [`algo`]: one algorithm type per method behind [`algo::Algorithm`] (ω, what a gradient
//!   step does with the replay batch and the expert buffer, HER relabelling):
//!   [`algo::SacAlgo`], [`algo::GailSac`], [`algo::BcSac`], [`algo::HerSac`], built from
//!   their public name [`algo::Algo`];
//! * [`callbacks`]: what runs beside learning, [`callbacks::Callback`] after each vectorised
//!   step ([`callbacks::DaggerRelabel`], [`callbacks::BestPolicyEval`]: `eval.csv`,
//!   `eval_parts.csv`, `best/`);
//! * [`train`]: the one training loop ([`train::Trainer`]), its [`train::EpisodeCallback`]s
//!   after each episode ([`train::CheckpointEvery`]), checkpoints, logs; [`record`]: what
//!   the trainer and the callbacks both write (`state.json`, the atomic checkpoint, CSV
//!   rows); [`job`]: a whole `uv_print train` run;
//! * [`plan`]: rolling a trained policy out over a reference path into `traj.json`.
//!
//! See `docs/rl.md` for the design choices and measured figures.

pub mod algo;
pub mod buffer;
pub mod callbacks;
pub mod compare;

/// libtorch's random generator is one per process: unit tests that seed it and build
/// networks take this lock, or another test's draws land between their seed and their
/// weights (`nets::tests::mlp_has_the_requested_shape_and_is_seeded` failed that way).
#[cfg(test)]
pub(crate) static TORCH_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());
pub mod env;
pub mod error;
pub mod expert;
pub mod gail;
pub mod job;
pub mod nets;
pub mod params;
pub mod plan;
#[cfg(feature = "plot")]
pub mod plot;
pub mod policy;
pub mod record;
pub mod rng;
pub mod sac;
pub mod testing;
pub mod train;

pub use error::{Result, RlError};
pub use params::RlParams;
pub use tch;

/// Limit libtorch's intra-op threads. With other work on a 2-core machine, 1 is fastest
/// for the small networks used here (batch-1 inference is ~20 µs).
pub fn set_torch_threads(n: i32) {
    tch::set_num_threads(n.max(1));
}

/// The libtorch build this binary runs on, e.g. "libtorch cpu, 1 threads".
pub fn backend_description() -> String {
    let dev = if tch::Cuda::is_available() {
        "cuda"
    } else {
        "cpu"
    };
    format!("libtorch {dev}, {} threads", tch::get_num_threads())
}
