#![allow(clippy::unwrap_used)]
//! The `kuka_bridge` node against a real ROS 2 peer (Eclipse Cyclone DDS for Python) and a
//! robot on UDP, inside a private network namespace (`tests/ros/netns.sh`): the scenario
//! `tests/ros/bridge_peer.py` drives the node, `tests/ros/rsi_peers.py` plays the robot
//! (127.0.0.1, `robot_address`) and a foreign RSI sender (127.0.0.2, running throughout);
//! this test checks what they recorded:
//!
//! 1. a hostile trajectory (2 points, 1e7 s apart) is refused on `/diagnostics` with ERROR
//!    naming `max_duration_s`; the node stays up, keeps answering the robot and publishing
//!    joint states, and its memory stays small;
//! 2. a trajectory with its joints in reverse order, from the robot's pose, is accepted and
//!    streamed: the robot ends at the pose the names say;
//! 3. a trajectory with an unknown joint name is refused naming it;
//! 4. `/kuka_bridge/stop` while a long trajectory streams: success, the state goes through
//!    stopping to stopped, and every step and change of step the robot executed stays
//!    within the KR210's speed and acceleration limits;
//! 5. the foreign sender is counted (`foreign_packets`, `last_foreign_sender`) and never
//!    answered.

use std::process::Command;

use std::time::Instant;
use uv_print_ros_tests::{
    build_nodes, cyclone_pydeps, f64s, netns_available, profile_dir, repo, scenario_result,
};

use serde_json::Value;

/// KR210 R2700-2 joint speed limits, °/s.
const SPEED_DEG_S: [f64; 6] = [116.8, 111.4, 112.0, 179.0, 172.0, 220.0];
/// KR210 R2700-2 joint acceleration limits, rad/s² (params/robot.yaml).
const ACCEL_RAD_S2: [f64; 6] = [1.98271, 1.26288, 2.56508, 7.03857, 1.76397, 1.87268];
const CYCLE_S: f64 = 0.004;
/// The bridge writes `<AK>` with 6 decimals: each correction is off by up to 0.5e-6°, a step
/// (first difference) by 1e-6°, a change of step (second difference) by 2e-6° (0.2 % of
/// A2's acceleration limit per cycle; with 4 decimals it was 17 %).
const HALF_UNIT_DEG: f64 = 0.5e-6;

fn text(v: &Value) -> &str {
    v.as_str().unwrap_or_else(|| panic!("not a string: {v}"))
}

/// A `/diagnostics` status recorded by the scenario: (level, message, values).
fn status(v: &Value, what: &str) -> (u64, String, serde_json::Map<String, Value>) {
    assert!(
        v.is_object(),
        "{what}: no /diagnostics status came (got {v})"
    );
    (
        v["level"].as_u64().unwrap(),
        text(&v["message"]).to_owned(),
        v["values"].as_object().unwrap().clone(),
    )
}

fn step_max_deg() -> [f64; 6] {
    SPEED_DEG_S.map(|v| v * CYCLE_S)
}

fn dstep_max_deg() -> [f64; 6] {
    ACCEL_RAD_S2.map(|a| a.to_degrees() * CYCLE_S * CYCLE_S)
}

/// The robot's recorded maxima of one phase (or of the whole run) within the limits: per
/// cycle with the reply's rounding as tolerance, and over the window, where it weighs less.
fn check_motion(m: &Value, what: &str) {
    let w = m["window"].as_f64().unwrap();
    let eps = 1e-9;
    let (step_max, dstep_max) = (step_max_deg(), dstep_max_deg());
    for (key, limit, tol) in [
        ("max_step_deg", step_max, 2.0 * HALF_UNIT_DEG),
        ("max_dstep_deg", dstep_max, 4.0 * HALF_UNIT_DEG),
        ("max_step_windowed_deg", step_max, 2.0 * HALF_UNIT_DEG / w),
        (
            "max_dstep_windowed_deg",
            dstep_max,
            4.0 * HALF_UNIT_DEG / (w * w),
        ),
    ] {
        let got = f64s(&m[key]);
        for i in 0..6 {
            assert!(
                got[i] <= limit[i] + tol + eps,
                "{what}: A{} {key} = {:.6}° per cycle, more than the limit {:.6}° (+ {:.6}° rounding)",
                i + 1,
                got[i],
                limit[i],
                tol
            );
        }
    }
}

#[test]
fn kuka_bridge_against_cyclone_dds_and_a_robot() {
    if !netns_available() {
        println!("SKIPPED bridge real-peer test: cannot create a private network namespace (`unshare -n` needs root or user namespaces)");
        return;
    }
    let pydeps = cyclone_pydeps();
    let bin_dir = profile_dir();
    build_nodes(&bin_dir, &["kuka_bridge"]);
    let out = std::env::temp_dir().join(format!("uv_print_bridge_peer_{}", std::process::id()));
    let t0 = Instant::now();
    let status_ = Command::new("bash")
        .current_dir(repo())
        .env("PYTHONPATH", &pydeps)
        .arg("tests/ros/netns.sh")
        .args([
            "timeout",
            "120",
            "python3",
            "tests/ros/bridge_peer.py",
            "--bin-dir",
        ])
        .arg(&bin_dir)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let res = scenario_result(status_.success(), &out);
    let logs = out.display();

    // 1. the hostile trajectory: refused with ERROR naming max_duration_s, node unharmed
    let h = &res["hostile"];
    let (level, message, _) = status(&h["status"], "hostile trajectory");
    assert_eq!(level, 2, "hostile trajectory: {message} (logs in {logs})");
    assert!(
        message.starts_with("planned_trajectory refused") && message.contains("max_duration_s"),
        "hostile trajectory: {message}"
    );
    assert_eq!(
        h["node_alive"], true,
        "the node died on the hostile trajectory"
    );
    assert!(
        h["joint_states_after_1s"].as_u64().unwrap() >= 10,
        "joint_states stopped after the hostile trajectory: {} in 1 s",
        h["joint_states_after_1s"]
    );
    let robot_cycles = h["robot_cycles_after_1s"].as_u64().unwrap();
    assert!(
        robot_cycles >= 100,
        "the robot cycled only {robot_cycles} times in the second after the hostile trajectory"
    );
    let (rss_before, rss_after) = (
        h["rss_kb_before"].as_u64().unwrap(),
        h["rss_kb_after"].as_u64().unwrap(),
    );
    assert!(
        rss_after < 200 * 1024,
        "kuka_bridge's RSS is {rss_after} kB after the hostile trajectory ({rss_before} kB before)"
    );
    println!("hostile trajectory refused: {message}; VmRSS {rss_before} kB → {rss_after} kB");

    // 3. an unknown joint name: refused naming it
    let u = &res["unknown_joint"];
    let (level, message, _) = status(&u["status"], "unknown joint");
    assert_eq!(level, 2, "unknown joint: {message}");
    assert!(
        message.starts_with("planned_trajectory refused") && message.contains(text(&u["name"])),
        "unknown joint: {message}"
    );

    // 2. joints in reverse order: accepted, streamed, ends where the names say
    let r = &res["reordered"];
    let (level, message, _) = status(&r["status"], "reordered trajectory");
    assert_eq!(level, 0, "reordered trajectory: {message}");
    assert!(
        message.starts_with("planned_trajectory accepted"),
        "reordered trajectory: {message}"
    );
    assert_eq!(
        r["finished"], true,
        "the reordered trajectory never finished"
    );
    let expected = f64s(&r["expected_end_deg"]);
    let wrong = f64s(&r["wrong_mapping_end_deg"]);
    let got = f64s(&r["robot"]["q_deg"]);
    for i in 0..6 {
        assert!(
            (got[i] - expected[i]).abs() < 1e-3,
            "reordered trajectory: A{} ends at {}°, expected {}° (robot {got:?}, expected {expected:?})",
            i + 1,
            got[i],
            expected[i]
        );
    }
    assert!(
        (0..6).any(|i| (got[i] - wrong[i]).abs() > 1.0),
        "the end pose does not tell the mapped order from the message's order"
    );
    let js = &r["joint_state"];
    let names: Vec<&str> = js["name"].as_array().unwrap().iter().map(text).collect();
    assert_eq!(
        names,
        ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"]
    );
    let pos = f64s(&js["position"]);
    for i in 0..6 {
        assert!(
            (pos[i].to_degrees() - expected[i]).abs() < 1e-2,
            "joint_states {} = {}°, expected {}°",
            names[i],
            pos[i].to_degrees(),
            expected[i]
        );
    }

    // 4. ~/stop while the long trajectory streams
    let l = &res["long"];
    let (level, message, _) = status(&l["status"], "long trajectory");
    assert_eq!(level, 0, "long trajectory: {message}");
    assert!(
        message.starts_with("planned_trajectory accepted"),
        "long trajectory: {message}"
    );
    assert_eq!(l["streaming_seen"], true);
    let s = &res["stop"];
    assert_eq!(s["success"], true, "~/stop: {}", s["message"]);
    assert!(
        text(&s["message"]).contains("ramping down from streaming"),
        "~/stop was not called while streaming: {}",
        s["message"]
    );
    let (_, _, values) = status(&s["stopped"], "state stopped after ~/stop");
    assert_eq!(values["state"], "stopped");
    let states: Vec<&str> = s["states_after"]
        .as_array()
        .unwrap()
        .iter()
        .map(text)
        .collect();
    assert!(
        states
            .iter()
            .all(|s| ["streaming", "stopping", "stopped"].contains(s)),
        "states after ~/stop: {states:?}"
    );
    // at rest, short of the trajectory's end
    let at_stop = f64s(&s["robot"]["q_deg"]);
    let later = f64s(&s["robot_later"]["q_deg"]);
    assert_eq!(at_stop, later, "the robot still moves after the stop");
    assert!(
        f64s(&s["robot"]["phases"]["stop"]["last_step_deg"])
            .iter()
            .all(|v| *v == 0.0),
        "the last step after the stop is not zero"
    );
    let end = f64s(&l["trajectory_end_deg"]);
    assert!(
        (0..6).any(|i| (at_stop[i] - end[i]).abs() > 5.0),
        "the robot reached the trajectory's end {end:?}: the stop came too late to test (at {at_stop:?})"
    );
    assert!(
        (0..6).any(|i| (at_stop[i] - expected[i]).abs() > 1.0),
        "the long trajectory never moved the robot"
    );
    // the ramp down and everything before it, as the robot executed it
    let robot = &res["robot_final"];
    check_motion(&robot["phases"]["stop"], "the stop ramp");
    check_motion(&robot["global"], "the whole run");
    let stop_phase = &robot["phases"]["stop"];
    let ratio = |key: &str, limit: [f64; 6]| {
        let v = f64s(&stop_phase[key]);
        (0..6).map(|i| v[i] / limit[i]).fold(0.0_f64, f64::max)
    };
    println!(
        "stop: {} (reply {:.1} ms); stop ramp: step ≤ {:.3} of the speed limit, change of step ≤ {:.3} per cycle / {:.3} over {} cycles of the acceleration limit",
        text(&s["message"]),
        1e3 * s["reply_s"].as_f64().unwrap(),
        ratio("max_step_deg", step_max_deg()),
        ratio("max_dstep_deg", dstep_max_deg()),
        ratio("max_dstep_windowed_deg", dstep_max_deg()),
        stop_phase["window"]
    );
    assert_eq!(
        robot["range_violations"], 0,
        "corrections beyond the controller's range"
    );
    assert_eq!(robot["malformed"], 0, "malformed replies to the robot");

    // 5. the foreign sender: counted, named, never answered
    let (_, _, values) = status(&res["last_diag"], "last /diagnostics");
    let foreign_packets: u64 = text(&values["foreign_packets"]).parse().unwrap();
    assert!(foreign_packets > 0, "foreign_packets = {foreign_packets}");
    let last_foreign = values
        .get("last_foreign_sender")
        .map(text)
        .unwrap_or_default();
    assert!(
        last_foreign.starts_with("127.0.0.2"),
        "last_foreign_sender = {last_foreign:?}"
    );
    assert_eq!(text(&values["robot_losses"]), "0", "the robot was lost");
    let foreign = &res["foreign_final"];
    assert!(foreign["sent"].as_u64().unwrap() > 100, "{foreign}");
    assert_eq!(
        foreign["received"], 0,
        "the foreign sender got replies from {}",
        foreign["received_from"]
    );
    assert_eq!(robot["from_others"], 0);
    println!(
        "foreign sender: {} packets sent, {foreign_packets} counted by the bridge (last from {last_foreign}), 0 answered",
        foreign["sent"]
    );

    assert_eq!(
        res["exit_code"], 0,
        "kuka_bridge on SIGTERM (logs in {logs})"
    );
    println!(
        "scenario {:.1} s (the test: {wall:.1} s with the namespace); robot: {} cycles, {} late",
        res["wall_s"].as_f64().unwrap(),
        robot["cycles"],
        robot["late"]
    );
    std::fs::remove_dir_all(&out).ok();
}
