//! Real-peer tests live in `tests/`; the scenarios (Cyclone DDS peer) are `real_peer.py` and
//! `bridge_peer.py`, run inside the private network namespace of `netns.sh`. This library
//! holds what the tests share: where the repository and the node binaries are, building
//! the nodes, and whether a namespace can be made.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository root.
pub fn repo() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    root.canonicalize().unwrap_or(root)
}

/// target/<profile> of the calling test binary (target/<profile>/deps/<test>).
pub fn profile_dir() -> PathBuf {
    std::env::current_exe()
        .ok()
        .and_then(|exe| Some(exe.parent()?.parent()?.to_path_buf()))
        .unwrap_or_else(|| repo().join("target/debug"))
}

/// Builds the node binaries `packages` in the profile of `profile_dir`; panics (a test
/// failure) naming them when cargo fails.
pub fn build_nodes(profile_dir: &Path, packages: &[&str]) {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(repo()).arg("build");
    for p in packages {
        cmd.args(["-p", p]);
    }
    if profile_dir.file_name().is_some_and(|n| n == "release") {
        cmd.arg("--release");
    }
    let ok = cmd.status().is_ok_and(|s| s.success());
    assert!(ok, "building {packages:?} failed");
}

/// Can `tests/ros/netns.sh` make a private network namespace here?
pub fn netns_available() -> bool {
    Command::new("bash")
        .arg(repo().join("tests/ros/netns.sh"))
        .arg("true")
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}
