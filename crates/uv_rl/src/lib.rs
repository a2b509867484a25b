//! # uv_rl
//!
//! Reinforcement learning for joint-space print-path planning (paper §3.3–§4.3) on
//! libtorch through `tch`. This crate is the only one that links libtorch.
//!
//! So far it holds the network builder shared by trainer and planner ([`nets::mlp`]) and
//! the thread set-up; environments and algorithms (SAC, GAIL-SAC, BC-SAC, HER-SAC) build on
//! these.

pub mod nets;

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
