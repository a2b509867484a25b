#![allow(clippy::unwrap_used)]
//! `uv_print stream` against the built-in RSI robot simulator on loopback: the bridge
//! streams a short move every 4 ms and exits at the last point, printing its summary.

use std::net::UdpSocket;
use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

fn write_traj(path: &std::path::Path, start_deg: [f64; 6]) {
    // A1 +5° and A5 −5° in 1.5 s, smooth at both ends
    let mut pts = Vec::new();
    for k in 0..=30 {
        let t = k as f64 * 0.05;
        let s = t / 1.5;
        let blend = 3.0 * s * s - 2.0 * s * s * s;
        let mut q = start_deg;
        q[0] += 5.0 * blend;
        q[4] -= 5.0 * blend;
        let q_rad: Vec<f64> = q.iter().map(|d| d.to_radians()).collect();
        pts.push(format!("{{\"t_s\": {t}, \"positions_rad\": {q_rad:?}}}"));
    }
    let json = format!(
        "{{\"joint_names\": [\"joint_1\",\"joint_2\",\"joint_3\",\"joint_4\",\"joint_5\",\"joint_6\"], \"points\": [{}]}}",
        pts.join(",")
    );
    std::fs::write(path, json).unwrap();
}

#[test]
fn stream_reaches_the_last_point_and_reports() {
    let dir = std::env::temp_dir().join(format!("uv_print_stream_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let start = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0];
    let traj = dir.join("traj.json");
    write_traj(&traj, start);
    // a free loopback port for the bridge
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let bind = format!("127.0.0.1:{port}");
    let child = Command::new(env!("CARGO_BIN_EXE_uv_print"))
        .args([
            "stream",
            "--trajectory",
            traj.to_str().unwrap(),
            "--bind",
            &bind,
            "--wait-s",
            "10",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(300));
    let robot = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut cfg = uv_rsi::SimConfig::new(bind.parse().unwrap(), start);
    // 20 s at 4 ms, far more than the 1.5 s move needs: the simulator stops as soon as the
    // bridge exits, so the margin costs nothing and a loaded machine (it once ran out of
    // 8 s during a parallel build) still finishes
    cfg.max_cycles = 5_000;
    let done = Arc::new(AtomicBool::new(false));
    let done_sim = Arc::clone(&done);
    let sim = std::thread::spawn(move || uv_rsi::sim::run_simulator(&cfg, &robot, &done_sim));
    let out = child.wait_with_output().unwrap();
    done.store(true, std::sync::atomic::Ordering::Release);
    let stats = sim.join().unwrap().unwrap();
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "cycles",
        "late_replies",
        "malformed_frames",
        "max_step_deg",
        "final_error_deg",
    ] {
        assert!(summary.get(key).is_some(), "missing {key} in {summary}");
    }
    assert!(summary["cycles"].as_u64().unwrap() >= 375, "{summary}"); // ≥ 1.5 s of 4 ms cycles
    assert_eq!(summary["malformed_frames"], 0);
    for e in summary["final_error_deg"].as_array().unwrap() {
        assert!(e.as_f64().unwrap().abs() < 1e-3, "{summary}");
    }
    // the robot side saw the same final pose
    let goal = [5.0, -90.0, 90.0, 0.0, 40.0, 0.0];
    for i in 0..6 {
        assert!(
            (stats.final_q_deg[i] - goal[i]).abs() < 1e-3,
            "robot at {:?}",
            stats.final_q_deg
        );
    }
    // 4 ms cycle, A1 at most 116.8 °/s → ≤ 0.4672° per cycle
    let step = summary["max_step_deg"].as_array().unwrap()[0]
        .as_f64()
        .unwrap();
    assert!(step <= 116.8 * 0.004 + 1e-9, "{step}");
}

/// `--check` loads the trajectory into a session with the robot at its first point and
/// says whether the bridge would stream it, without a robot.
#[test]
fn check_accepts_a_smooth_move_and_refuses_a_jump_naming_the_joint() {
    let dir = std::env::temp_dir().join(format!("uv_print_check_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let start = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0];
    let smooth = dir.join("smooth.json");
    write_traj(&smooth, start);
    let out = Command::new(env!("CARGO_BIN_EXE_uv_print"))
        .args([
            "stream",
            "--check",
            "--trajectory",
            smooth.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["accepted"], true, "{v}");
    assert!(v["cycles"].as_u64().unwrap() >= 375, "{v}"); // 1.5 s at 4 ms
                                                          // the same move in 0.15 s: far over A1's acceleration limit
    let fast = dir.join("fast.json");
    let text = std::fs::read_to_string(&smooth).unwrap();
    let mut t: serde_json::Value = serde_json::from_str(&text).unwrap();
    for p in t["points"].as_array_mut().unwrap() {
        let ts = p["t_s"].as_f64().unwrap();
        p["t_s"] = serde_json::json!(ts / 10.0);
    }
    std::fs::write(&fast, t.to_string()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_uv_print"))
        .args(["stream", "--check", "--trajectory", fast.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["accepted"], false, "{v}");
    let reason = v["reason"].as_str().unwrap();
    assert!(
        reason.contains("joint A") && reason.contains("exceeds"),
        "{reason}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
