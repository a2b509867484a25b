//! # uv_ros_common — what the four uv_print nodes share
//!
//! * [`args`] — `--ros-args` (`-p`, `--params-file`, `-r`, `__node`, `__ns`, `--log-level`)
//!   and the ROS 2 parameter YAML files (`node_name: ros__parameters: …`).
//! * [`params`] — typed parameters; unknown or invalid ones stop the node at start-up with
//!   the name, the value, where it came from and why.
//! * [`node`] — the DDS participant (`ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE` —
//!   LOCALHOST keeps every packet on loopback), name resolution and remapping, QoS
//!   profiles, service mapping (`service_mapping` parameter), SIGINT/SIGTERM.
//! * [`convert`] — wire types ↔ the libraries' types.
//! * `param_services` — the rcl_interfaces parameter services in the node's own service
//!   mapping (`auto`, `cyclone`), so `ros2 param` works from Cyclone as from Fast DDS.
//!
//! * [`latest`] — the latest `/reference_path` with its print flags.
//! * [`runner`] — the one start-up of every node ([`runner::NodeProgram`]).
//!
//! Nodes stay thin: each is a [`runner::NodeProgram`] (its parameters, its loop) whose
//! `main` is [`runner::main`]; its logic sits in its library, fed messages and requests
//! and returning what to publish and answer, so its tests replay them without DDS.

pub mod args;
pub mod convert;
pub mod error;
pub mod latest;
pub mod node;
mod param_services;
pub mod params;
pub mod runner;
pub mod service;

pub use error::RosError;
pub use node::{CommonParams, NodeSpec, RosNode, Waiter};
pub use params::Params;

/// A node's `main`: an error becomes one line on stderr (`name: error: …`, with its causes)
/// and exit code 1.
pub fn exit_on_error<E: std::fmt::Display>(
    name: &str,
    result: Result<(), E>,
) -> std::process::ExitCode {
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{name}: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

/// A file of the repository (`params/…`, `crates/…`): under `$UV_PRINT_ROOT` when set
/// (installed images), else under the source tree this was built from.
pub fn repo_path(relative: &str) -> std::path::PathBuf {
    let root = std::env::var_os("UV_PRINT_ROOT")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."));
    // tidy `nodes/uv_ros_common/../..` for messages; keep it as is when that fails
    std::fs::canonicalize(&root).unwrap_or(root).join(relative)
}
