//! `uv_print cell`: the whole print cell in one command — `cnc_importer` (with the shipped
//! windshield part), `planner`, `evaluator` and `kuka_bridge` (with the built-in RSI robot
//! simulator), the node binaries found next to this executable (built with cargo first when
//! they are missing there and this is a source tree). Runs until Ctrl-C / SIGTERM,
//! then stops every node (SIGTERM, then SIGKILL after a grace period).
//!
//! Unless `ROS_AUTOMATIC_DISCOVERY_RANGE` is already set, the nodes get LOCALHOST: the
//! cell is one host, and no DDS packet leaves loopback.

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Arguments of `uv_print cell`.
#[derive(clap::Args, Debug)]
pub struct CellArgs {
    /// ROS 2 parameter file for all nodes (default: params/cell.yaml of the repository).
    #[arg(long, value_name = "FILE")]
    pub params_file: Option<PathBuf>,
    /// CNC tool path to import (overrides the parameter file's cnc_file).
    #[arg(long, value_name = "FILE")]
    pub cnc_file: Option<PathBuf>,
    /// Namespace of every node (`-r __ns:=NS`).
    #[arg(long, value_name = "NS")]
    pub namespace: Option<String>,
    /// Log level of the nodes.
    #[arg(long, default_value = "info")]
    pub log_level: String,
    /// Directory of the node binaries (default: the directory of this executable).
    #[arg(long, value_name = "DIR")]
    pub bin_dir: Option<PathBuf>,
}

const NODES: [&str; 4] = ["cnc_importer", "planner", "evaluator", "kuka_bridge"];

fn repo_root() -> PathBuf {
    std::env::var_os("UV_PRINT_ROOT")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."))
}

fn stop(children: &mut [(String, Child)]) {
    for (name, child) in children.iter() {
        if let Ok(pid) = i32::try_from(child.id()) {
            // SIGTERM through kill(1): the nodes shut down cleanly on it
            let _ = Command::new("kill")
                .arg("-TERM")
                .arg(pid.to_string())
                .status();
            log::debug!("SIGTERM → {name}");
        }
    }
    let deadline = Instant::now() + Duration::from_secs(10);
    for (name, child) in children.iter_mut() {
        loop {
            match child.try_wait() {
                Ok(Some(status)) => {
                    eprintln!("uv_print cell: {name} stopped ({status})");
                    break;
                }
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(50))
                }
                _ => {
                    eprintln!("uv_print cell: {name} did not stop in 10 s; killing it");
                    let _ = child.kill();
                    let _ = child.wait();
                    break;
                }
            }
        }
    }
}

/// Builds the missing node binaries with cargo, in the profile of `bin_dir` (`…/release` →
/// `--release`), so that `cargo build --release --bin uv_print` then `uv_print cell` works.
fn build_nodes(root: &Path, bin_dir: &Path, missing: &[&str]) -> anyhow::Result<()> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(root).arg("build");
    for n in missing {
        cmd.args(["-p", n]);
    }
    if bin_dir.file_name().is_some_and(|d| d == "release") {
        cmd.arg("--release");
    }
    eprintln!(
        "uv_print cell: building the missing node binaries ({}) with cargo",
        missing.join(", ")
    );
    let status = cmd.status().map_err(|e| {
        anyhow::anyhow!(
            "cell: cannot run cargo to build {}: {e}",
            missing.join(", ")
        )
    })?;
    if !status.success() {
        anyhow::bail!(
            "cell: `cargo build` of {} failed ({status})",
            missing.join(", ")
        );
    }
    Ok(())
}

/// Runs `uv_print cell`: checks the parameter file and the node binaries (building the
/// missing ones when it can), starts every node, waits for Ctrl-C / SIGTERM or a node's
/// exit, then stops them all.
pub fn run(args: &CellArgs) -> anyhow::Result<()> {
    let bin_dir = node_bin_dir(args)?;
    let root = repo_root();
    let params_file = cell_params_file(args, &root)?;
    ensure_node_binaries(args, &root, &bin_dir)?;
    let shutdown = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&shutdown))?;
    }
    let mut children = start_nodes(args, &root, &bin_dir, &params_file)?;
    eprintln!(
        "uv_print cell: {} running (params {}); try `ros2 service call /plan_path uv_print_msgs/srv/PlanPath \"{{method: move}}\"`; Ctrl-C stops",
        NODES.join(", "),
        params_file.display()
    );
    let failed = watch_nodes(&shutdown, &mut children);
    stop(&mut children);
    match failed {
        Some(why) => anyhow::bail!("cell: {why}"),
        None => Ok(()),
    }
}

/// The directory of the node binaries: `--bin-dir`, else the directory of this executable.
fn node_bin_dir(args: &CellArgs) -> anyhow::Result<PathBuf> {
    Ok(match &args.bin_dir {
        Some(d) => d.clone(),
        None => std::env::current_exe()?
            .parent()
            .map(Path::to_path_buf)
            .ok_or_else(|| anyhow::anyhow!("cannot find the directory of uv_print"))?,
    })
}

/// The nodes' parameter file (`--params-file`, else `params/cell.yaml` under `root`); an
/// error when it is not a file.
fn cell_params_file(args: &CellArgs, root: &Path) -> anyhow::Result<PathBuf> {
    let params_file = args
        .params_file
        .clone()
        .unwrap_or_else(|| root.join("params/cell.yaml"));
    if !params_file.is_file() {
        anyhow::bail!("cell: parameter file {} not found", params_file.display());
    }
    Ok(params_file)
}

/// Every node binary in `bin_dir`: the missing ones built with cargo first when `bin_dir`
/// is the default and `root` is a source tree; an error naming the first still missing.
fn ensure_node_binaries(args: &CellArgs, root: &Path, bin_dir: &Path) -> anyhow::Result<()> {
    let missing: Vec<&str> = NODES
        .into_iter()
        .filter(|n| !bin_dir.join(n).is_file())
        .collect();
    if !missing.is_empty() && args.bin_dir.is_none() && root.join("Cargo.toml").is_file() {
        build_nodes(root, bin_dir, &missing)?;
    }
    for n in NODES {
        if !bin_dir.join(n).is_file() {
            anyhow::bail!(
                "cell: node binary {} not found; build it with `cargo build -p {n}` (or give --bin-dir)",
                bin_dir.join(n).display()
            );
        }
    }
    Ok(())
}

/// The command line of node `n`: run in `root` with the cell's parameter file, log level,
/// namespace and (for `cnc_importer`) CNC file, on loopback DDS unless the environment
/// says otherwise.
fn node_command(
    args: &CellArgs,
    root: &Path,
    bin_dir: &Path,
    params_file: &Path,
    n: &str,
) -> Command {
    let mut cmd = Command::new(bin_dir.join(n));
    cmd.current_dir(root).env("UV_PRINT_ROOT", root);
    if std::env::var_os("ROS_AUTOMATIC_DISCOVERY_RANGE").is_none() {
        cmd.env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST");
    }
    cmd.args(["--ros-args", "--params-file"])
        .arg(params_file)
        .args(["--log-level", &args.log_level]);
    if let Some(ns) = &args.namespace {
        cmd.args(["-r", &format!("__ns:={ns}")]);
    }
    if n == "cnc_importer" {
        if let Some(f) = &args.cnc_file {
            cmd.args(["-p", &format!("cnc_file:={}", f.display())]);
        }
    }
    cmd
}

/// Starts every node in [`NODES`] order; when one cannot start, stops those already
/// running and fails naming it.
fn start_nodes(
    args: &CellArgs,
    root: &Path,
    bin_dir: &Path,
    params_file: &Path,
) -> anyhow::Result<Vec<(String, Child)>> {
    let mut children: Vec<(String, Child)> = Vec::new();
    for n in NODES {
        match node_command(args, root, bin_dir, params_file, n).spawn() {
            Ok(child) => children.push((n.to_owned(), child)),
            Err(e) => {
                stop(&mut children);
                anyhow::bail!("cell: start {n}: {e}");
            }
        }
    }
    Ok(children)
}

/// Polls every 100 ms until `shutdown` is set (`None`) or a node exits (why, as the
/// failure to report).
fn watch_nodes(shutdown: &AtomicBool, children: &mut [(String, Child)]) -> Option<String> {
    while !shutdown.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(100));
        if let Some((name, status)) = children
            .iter_mut()
            .find_map(|(n, c)| c.try_wait().ok().flatten().map(|s| (n.clone(), s)))
        {
            return Some(format!("{name} exited ({status}); stopping the cell"));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use clap::Parser;

    #[derive(Parser, Debug)]
    struct T {
        #[command(flatten)]
        a: CellArgs,
    }

    #[test]
    fn parses_cell_arguments() {
        let t = T::try_parse_from([
            "cell",
            "--cnc-file",
            "x.nc",
            "--namespace",
            "/cell1",
            "--log-level",
            "debug",
        ])
        .unwrap();
        assert_eq!(t.a.cnc_file.as_deref(), Some(Path::new("x.nc")));
        assert_eq!(t.a.namespace.as_deref(), Some("/cell1"));
        assert!(T::try_parse_from(["cell", "--bogus"]).is_err());
    }
}
