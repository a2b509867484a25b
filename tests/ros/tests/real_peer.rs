#![allow(clippy::unwrap_used)]
//! The four nodes against Eclipse Cyclone DDS (PyPI `cyclonedds`, installed by
//! scripts/setup.sh into .deps/pydeps) as the peer, inside a private network namespace that
//! `tests/ros/netns.sh` makes (`unshare -n`, loopback only): nothing leaves the namespace.
//!
//! The Python scenario joins late and records what it received; this test checks it:
//! `/reference_path` poses against the imported file, the `/plan_path` trajectory (joint
//! names, count, FK of every point on the path), `/path_metrics`, `/joint_states`,
//! malformed requests answered with `success = false` while the nodes keep serving, and a
//! clean exit on SIGTERM.

use std::process::Command;

use uv_print_ros_tests::{build_nodes, netns_available, profile_dir, repo};

use nalgebra::{Quaternion, UnitQuaternion};
use serde_json::Value;

#[test]
fn nodes_against_cyclone_dds() {
    if !netns_available() {
        println!("SKIPPED real-peer test: cannot create a private network namespace (`unshare -n` needs root or user namespaces)");
        return;
    }
    let pydeps = repo().join(".deps/pydeps");
    assert!(
        pydeps.join("cyclonedds").is_dir(),
        "Cyclone DDS for Python is missing in {}; run scripts/setup.sh",
        pydeps.display()
    );
    let bin_dir = profile_dir();
    build_nodes(
        &bin_dir,
        &["cnc_importer", "planner", "evaluator", "kuka_bridge"],
    );
    let part = repo().join(uv_toolpath_part());
    let out = std::env::temp_dir().join(format!("uv_print_real_peer_{}", std::process::id()));
    let status = Command::new("bash")
        .current_dir(repo())
        .env("PYTHONPATH", &pydeps)
        .arg("tests/ros/netns.sh")
        .args(["python3", "tests/ros/real_peer.py", "--bin-dir"])
        .arg(&bin_dir)
        .arg("--cnc-file")
        .arg(&part)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(
        status.success(),
        "the scenario failed; logs in {}",
        out.display()
    );
    let res: Value =
        serde_json::from_slice(&std::fs::read(out.join("result.json")).unwrap()).unwrap();
    assert!(
        res.get("error").is_none(),
        "scenario error: {} (logs in {})",
        res["error"],
        out.display()
    );

    // the same import the node did
    let params = uv_toolpath::ImportParams::load(&repo().join("params/toolpath.yaml")).unwrap();
    let expected = uv_toolpath::import_file(&part, None, &params, uv_toolpath::FrameId::BaseLink)
        .unwrap()
        .reference;

    // late joiner: every pose of the imported file
    let reference = &res["reference"];
    assert_eq!(reference["frame_id"], "base_link");
    let poses = reference["poses"].as_array().unwrap();
    assert_eq!(poses.len(), expected.points.len());
    for (k, (p, e)) in poses.iter().zip(&expected.points).enumerate() {
        let v: Vec<f64> = p
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        for i in 0..3 {
            assert!((v[i] - e.position_m[i]).abs() < 1e-12, "pose {k} position");
        }
        let q = UnitQuaternion::from_quaternion(Quaternion::new(v[6], v[3], v[4], v[5]));
        let r = q.to_rotation_matrix().into_inner();
        let re = uv_toolpath::reference::matrix(&e.rotation);
        assert!((r - re).norm() < 1e-9, "pose {k} orientation");
    }
    println!(
        "late joiner got /reference_path {:.3} s after creating its reader",
        res["late_join_s"].as_f64().unwrap()
    );

    // malformed requests: success = false with a reason, and the node keeps serving
    let calls = &res["plan_calls"];
    // the default method is the shipped GAIL-SAC policy: one joint vector per pose
    let gail = &calls["default_gail_sac"];
    assert_eq!(gail["success"], true, "{}", gail["message"]);
    assert!(
        gail["message"].as_str().unwrap().contains("gail-sac: ")
            && gail["message"]
                .as_str()
                .unwrap()
                .contains("pure policy max position error"),
        "{}",
        gail["message"]
    );
    assert_eq!(
        gail["points"].as_u64().unwrap() as usize,
        expected.points.len()
    );
    for key in ["unknown_method", "bad_quaternion", "wrong_frame"] {
        assert_eq!(calls[key]["success"], false, "{key}");
        assert!(!calls[key]["message"].as_str().unwrap().is_empty(), "{key}");
    }
    assert!(calls["bad_quaternion"]["message"]
        .as_str()
        .unwrap()
        .contains("orientation"));
    assert_eq!(res["import_missing"]["success"], false);
    assert_eq!(res["evaluate_malformed"]["success"], false);
    assert_eq!(res["move_after_malformed"], true);

    // the planned trajectory: names, count, and FK on the path
    assert_eq!(
        calls["move"]["success"], true,
        "{}",
        calls["move"]["message"]
    );
    let robot = uv_kinematics::load_robot(uv_kinematics::default_robot_params_path()).unwrap();
    let tcp = robot.frame("tcp").unwrap();
    let traj = &res["trajectory"];
    let names: Vec<String> = traj["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap().to_owned())
        .collect();
    assert_eq!(names, robot.joint_names());
    let points = traj["positions"].as_array().unwrap();
    assert_eq!(points.len(), expected.points.len());
    let mut max_err_m: f64 = 0.0;
    for (q, e) in points.iter().zip(&expected.points) {
        let q: Vec<f64> = q
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let q: [f64; 6] = q.try_into().unwrap();
        let pose = robot.fk(&q, tcp);
        let p = pose.translation.vector;
        let err = ((p.x - e.position_m[0]).powi(2)
            + (p.y - e.position_m[1]).powi(2)
            + (p.z - e.position_m[2]).powi(2))
        .sqrt();
        max_err_m = max_err_m.max(err);
    }
    assert!(
        max_err_m < 1e-6,
        "FK of the planned points leaves the path by {max_err_m} m"
    );
    assert_eq!(
        res["planned_trajectory_points"].as_u64().unwrap() as usize,
        points.len()
    );

    // the evaluator and the bridge
    assert_eq!(
        res["path_metrics"]["compared_points"].as_u64().unwrap() as usize,
        points.len()
    );
    assert_eq!(res["joint_states"]["name"].as_array().unwrap().len(), 6);

    // SIGTERM: every node exits 0
    for (name, code) in res["exit_codes"].as_object().unwrap() {
        assert_eq!(code, 0, "{name} on SIGTERM");
    }
    std::fs::remove_dir_all(&out).ok();
}

fn uv_toolpath_part() -> &'static str {
    "crates/uv_toolpath/tests/fixtures/windshield/windshield.nc"
}
