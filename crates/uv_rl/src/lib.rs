//! # uv_rl
//!
//! Reinforcement learning for joint-space print-path planning (paper §3.3–§4.3) on
//! libtorch through `tch`. This crate is the only one that links libtorch.
//!
//! * [`env`]: the printing MDP (§4.2) and the Reacher task (§5.3), the environment checker
//!   and vectorised stepping;
//! * [`sac`]: SAC with the GAIL (Eq. 26–27) and BC actor terms; [`gail`]: the GAIL
//!   discriminator it holds for GAIL-SAC; [`train`]: the training
//!   loop for SAC, GAIL-SAC, BC-SAC and HER-SAC, checkpoints, logs;
//! * [`nets`]: the one builder of each network, shared by trainer and planner;
//! * [`policy`]: the deployed policies (`Policy`, `PrintPolicy` with its `PolicyMeta`),
//!   apart from the algorithm that trains them;
//! * [`plan`]: rolling a trained policy out over a reference path into `traj.json`.
//!
//! See `docs/rl.md` for the design choices and measured figures.

pub mod buffer;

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
