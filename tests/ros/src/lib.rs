//! Real-peer tests live in `tests/`; the scenarios (Cyclone DDS peer) are `real_peer.py` and
//! `bridge_peer.py`, run inside the private network namespace of `netns.sh`. This library
//! holds what the tests share: where the repository and the node binaries are, building
//! the nodes, whether a namespace can be made, and the checks of what a scenario recorded
//! (its result.json, the late-joined reference against the import, a planned trajectory's
//! FK against the path, the exit codes).
#![allow(clippy::unwrap_used, clippy::missing_panics_doc)]

use std::path::{Path, PathBuf};
use std::process::Command;

use nalgebra::{Quaternion, UnitQuaternion};
use serde_json::Value;
use uv_toolpath::reference::ReferencePath;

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

/// Cyclone DDS for Python (installed by scripts/setup.sh), for a scenario's PYTHONPATH.
pub fn cyclone_pydeps() -> PathBuf {
    let pydeps = repo().join(".deps/pydeps");
    assert!(
        pydeps.join("cyclonedds").is_dir(),
        "Cyclone DDS for Python is missing in {}; run scripts/setup.sh",
        pydeps.display()
    );
    pydeps
}

/// The scenario's `out/result.json`, after checking that it exited 0 (`ok`) and recorded no
/// error; the messages point at the logs in `out`.
pub fn scenario_result(ok: bool, out: &Path) -> Value {
    assert!(ok, "the scenario failed; logs in {}", out.display());
    let res: Value =
        serde_json::from_slice(&std::fs::read(out.join("result.json")).unwrap()).unwrap();
    assert!(
        res.get("error").is_none(),
        "scenario error: {} (logs in {})",
        res["error"],
        out.display()
    );
    res
}

/// A JSON array of numbers.
pub fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// `part` imported as the cnc_importer node does (params/toolpath.yaml, base_link).
pub fn imported_reference(part: &Path) -> ReferencePath {
    let params = uv_toolpath::ImportParams::load(&repo().join("params/toolpath.yaml")).unwrap();
    uv_toolpath::import_file(part, None, &params, uv_toolpath::RefFrame::BaseLink)
        .unwrap()
        .reference
}

/// The late-joined `/reference_path` a scenario recorded (`frame_id`, `poses` as
/// [x, y, z, qx, qy, qz, qw]) is `expected`, pose by pose.
pub fn assert_reference_is(reference: &Value, expected: &ReferencePath) {
    assert_eq!(reference["frame_id"], "base_link", "no /reference_path");
    let poses = reference["poses"].as_array().unwrap();
    assert_eq!(poses.len(), expected.points.len());
    for (k, (p, e)) in poses.iter().zip(&expected.points).enumerate() {
        let v = f64s(p);
        for i in 0..3 {
            assert!((v[i] - e.position_m[i]).abs() < 1e-12, "pose {k} position");
        }
        let q = UnitQuaternion::from_quaternion(Quaternion::new(v[6], v[3], v[4], v[5]));
        let r = q.to_rotation_matrix().into_inner();
        assert!((r - e.frame_from_tcp).norm() < 1e-9, "pose {k} orientation");
    }
}

/// A recorded trajectory (`joint_names`, `positions`) has the robot's joint names and one
/// point per reference point; returns the largest distance of its TCP (FK) from them, m.
pub fn trajectory_fk_error_m(traj: &Value, expected: &ReferencePath, what: &str) -> f64 {
    let robot = uv_kinematics::load_robot(uv_kinematics::default_robot_params_path()).unwrap();
    let tcp = robot.frame("tcp").unwrap();
    let names: Vec<String> = traj["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap().to_owned())
        .collect();
    assert_eq!(names, robot.joint_names(), "{what}");
    let points = traj["positions"].as_array().unwrap();
    assert_eq!(points.len(), expected.points.len(), "{what}");
    let mut max_err_m: f64 = 0.0;
    for (q, e) in points.iter().zip(&expected.points) {
        let q: [f64; 6] = f64s(q).try_into().unwrap();
        let p = robot.fk(&q, tcp).translation.vector;
        let err = ((p.x - e.position_m[0]).powi(2)
            + (p.y - e.position_m[1]).powi(2)
            + (p.z - e.position_m[2]).powi(2))
        .sqrt();
        max_err_m = max_err_m.max(err);
    }
    max_err_m
}

/// Every node the scenario stopped with SIGTERM exited 0.
pub fn assert_clean_exits(res: &Value) {
    for (name, code) in res["exit_codes"].as_object().unwrap() {
        assert_eq!(code, 0, "{name} on SIGTERM");
    }
}
