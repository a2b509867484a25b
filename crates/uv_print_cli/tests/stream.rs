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

/// `uv_print stream` on a free loopback port with `extra` arguments, waiting 10 s for the
/// robot; returns the child and the address it listens on.
fn spawn_stream(traj: &std::path::Path, extra: &[&str]) -> (std::process::Child, String) {
    spawn_stream_waiting(traj, "10", extra)
}

/// [`spawn_stream`] with `--wait-s wait_s`.
fn spawn_stream_waiting(
    traj: &std::path::Path,
    wait_s: &str,
    extra: &[&str],
) -> (std::process::Child, String) {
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
        ])
        .args(["--wait-s", wait_s])
        .args(extra)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    (child, bind)
}

/// Waits until a socket of this network namespace is bound to `bind`'s UDP port, read
/// from /proc/net/udp: the stream is listening. A robot started before that sends into a
/// closed port, counts its unanswered packets as late and stops after `late_limit` of
/// them; a fixed sleep loses that race on a loaded machine (both stream tests once did in
/// CI, with the stream slower than 300 ms + 100 cycles to bind).
fn wait_until_listening(bind: &str) {
    let port: u16 = bind.rsplit(':').next().unwrap().parse().unwrap();
    let suffix = format!(":{port:04X}");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while std::time::Instant::now() < deadline {
        let table = std::fs::read_to_string("/proc/net/udp").unwrap();
        let bound = table.lines().skip(1).any(|line| {
            line.split_whitespace()
                .nth(1)
                .is_some_and(|local| local.ends_with(&suffix))
        });
        if bound {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("uv_print stream did not bind {bind} within 60 s");
}

/// The Rust robot simulator against `bind`, from `start`, on its own thread; set the flag to
/// end it early.
fn spawn_robot(
    bind: &str,
    start: [f64; 6],
) -> (
    Arc<AtomicBool>,
    std::thread::JoinHandle<Result<uv_rsi::SimStats, uv_rsi::RsiError>>,
) {
    let robot = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut cfg = uv_rsi::SimConfig::new(bind.parse().unwrap(), start);
    // 20 s at 4 ms, far more than the 1.5 s move needs: the simulator stops as soon as the
    // bridge exits, so the margin costs nothing and a loaded machine (it once ran out of
    // 8 s during a parallel build) still finishes
    cfg.max_cycles = 5_000;
    let done = Arc::new(AtomicBool::new(false));
    let done_sim = Arc::clone(&done);
    let sim = std::thread::spawn(move || uv_rsi::sim::run_simulator(&cfg, &robot, &done_sim));
    (done, sim)
}

#[test]
fn stream_reaches_the_last_point_and_reports() {
    let dir = std::env::temp_dir().join(format!("uv_print_stream_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let start = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0];
    let traj = dir.join("traj.json");
    write_traj(&traj, start);
    let (child, bind) = spawn_stream(&traj, &[]);
    wait_until_listening(&bind);
    let (done, sim) = spawn_robot(&bind, start);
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

/// Re-runs the calling test inside a private network namespace (tests/ros/netns.sh) and
/// returns false; returns true when already inside it (then the test does its work), and
/// false with a SKIPPED line when no namespace can be made.
fn in_private_netns(test: &str) -> bool {
    if std::env::var("UV_PRINT_IN_NETNS").as_deref() == Ok("1") {
        return true;
    }
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let ok = Command::new("bash")
        .arg(repo.join("tests/ros/netns.sh"))
        .arg("true")
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        println!("SKIPPED {test}: cannot create a private network namespace");
        return false;
    }
    let out = Command::new("bash")
        .arg(repo.join("tests/ros/netns.sh"))
        .arg(std::env::current_exe().unwrap())
        .args(["--exact", test, "--nocapture", "--test-threads", "1"])
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "{test} in the namespace failed:\n{text}"
    );
    assert!(
        text.contains("1 passed"),
        "{test} did not run in the namespace:\n{text}"
    );
    false
}

/// A second sender on another loopback address (127.0.0.2) sends well-formed frames at the
/// same time as the robot: with `--robot 127.0.0.1` it is never answered, never moves the
/// session (the robot still arrives exactly), and is counted in `ignored_packets`.
#[test]
fn a_foreign_sender_is_never_answered_and_never_touches_the_session() {
    if !in_private_netns("a_foreign_sender_is_never_answered_and_never_touches_the_session") {
        return;
    }
    let dir = std::env::temp_dir().join(format!("uv_print_foreign_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let start = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0];
    let traj = dir.join("traj.json");
    write_traj(&traj, start);
    let (child, bind) = spawn_stream(&traj, &["--robot", "127.0.0.1"]);
    // the intruder starts first: its frames must not become the start pose
    let intruder = UdpSocket::bind("127.0.0.2:0").unwrap();
    intruder
        .set_read_timeout(Some(std::time::Duration::from_millis(1)))
        .unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let stop_intruder = Arc::clone(&stop);
    let target: std::net::SocketAddr = bind.parse().unwrap();
    let intruder_thread = std::thread::spawn(move || {
        let (mut sent, mut answers) = (0u64, 0u64);
        let mut buf = [0u8; 2048];
        let far = [40.0, -60.0, 60.0, 90.0, 0.0, 90.0];
        while !stop_intruder.load(std::sync::atomic::Ordering::Acquire) {
            let mut p = Vec::new();
            uv_rsi::protocol::write_robot_packet(&mut p, &far, &far, 0, 7_000_000 + sent).unwrap();
            let _ = intruder.send_to(&p, target);
            sent += 1;
            if intruder.recv_from(&mut buf).is_ok() {
                answers += 1;
            }
            std::thread::sleep(std::time::Duration::from_millis(3));
        }
        (sent, answers)
    });
    wait_until_listening(&bind);
    std::thread::sleep(std::time::Duration::from_millis(100));
    let (done, sim) = spawn_robot(&bind, start);
    let out = child.wait_with_output().unwrap();
    done.store(true, std::sync::atomic::Ordering::Release);
    stop.store(true, std::sync::atomic::Ordering::Release);
    let stats = sim.join().unwrap().unwrap();
    let (sent, answers) = intruder_thread.join().unwrap();
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(answers, 0, "the intruder got answers: {summary}");
    assert!(sent > 100, "{sent}");
    assert!(
        summary["ignored_packets"].as_u64().unwrap() > 100,
        "{summary}"
    );
    assert!(
        summary["robot"].as_str().unwrap().starts_with("127.0.0.1:"),
        "{summary}"
    );
    let goal = [5.0, -90.0, 90.0, 0.0, 40.0, 0.0];
    for i in 0..6 {
        assert!(
            (stats.final_q_deg[i] - goal[i]).abs() < 1e-3,
            "robot at {:?}",
            stats.final_q_deg
        );
    }
    let step = summary["max_step_deg"].as_array().unwrap()[0]
        .as_f64()
        .unwrap();
    assert!(step <= 116.8 * 0.004 + 1e-9, "{step}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The hostile trajectory (two points 1e7 s apart, 1 KB) is refused by both `--check` and a
/// streaming run with one line naming the limit and the figure, before anything is
/// resampled; a trajectory with its joints in another order is mapped by name.
#[test]
fn a_hostile_trajectory_is_refused_with_its_figures_and_joints_map_by_name() {
    let dir = std::env::temp_dir().join(format!("uv_print_hostile_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let hostile = dir.join("hostile.json");
    let q = "[0.0, -1.5708, 1.5708, 0.0, 0.7854, 0.0]";
    std::fs::write(
        &hostile,
        format!(
            "{{\"joint_names\": [\"joint_1\",\"joint_2\",\"joint_3\",\"joint_4\",\"joint_5\",\"joint_6\"], \"points\": [{{\"t_s\": 0.0, \"positions_rad\": {q}}}, {{\"t_s\": 1e7, \"positions_rad\": {q}}}]}}"
        ),
    )
    .unwrap();
    for args in [
        vec!["stream", "--check", "--trajectory"],
        vec![
            "stream",
            "--wait-s",
            "0.2",
            "--bind",
            "127.0.0.1:0",
            "--trajectory",
        ],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_uv_print"))
            .args(&args)
            .arg(&hostile)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(
            stderr.contains("trajectory lasts 10000000.0 s, more than max_duration_s = 3600.0 s"),
            "{args:?}: {stderr}"
        );
        assert!(!stderr.contains("memory allocation"), "{stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "one line: {stderr}");
    }
    // joints in another order: mapped by name, accepted
    let start = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0];
    let smooth = dir.join("smooth.json");
    write_traj(&smooth, start);
    let mut t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&smooth).unwrap()).unwrap();
    t["joint_names"] =
        serde_json::json!(["joint_6", "joint_5", "joint_4", "joint_3", "joint_2", "joint_1"]);
    for p in t["points"].as_array_mut().unwrap() {
        p["positions_rad"].as_array_mut().unwrap().reverse();
    }
    let reversed = dir.join("reversed.json");
    std::fs::write(&reversed, t.to_string()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_uv_print"))
        .args(["stream", "--check", "--trajectory"])
        .arg(&reversed)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // a joint the robot does not have: refused, naming it
    t["joint_names"][0] = serde_json::json!("A6");
    std::fs::write(&reversed, t.to_string()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_uv_print"))
        .args(["stream", "--check", "--trajectory"])
        .arg(&reversed)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["reason"].as_str().unwrap().contains("names A6"), "{v}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// With `--robot 127.0.0.1` and only another sender (127.0.0.2) sending, the stream gives
/// up after `--wait-s` naming both, instead of waiting for ever: another sender's packets
/// are not the robot's first packet (before, they kept the socket's timeout from firing).
#[test]
fn a_foreign_sender_alone_does_not_keep_the_first_wait_going() {
    if !in_private_netns("a_foreign_sender_alone_does_not_keep_the_first_wait_going") {
        return;
    }
    let dir = std::env::temp_dir().join(format!("uv_print_foreign_only_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let start = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0];
    let traj = dir.join("traj.json");
    write_traj(&traj, start);
    let t0 = std::time::Instant::now();
    let (mut child, bind) = spawn_stream_waiting(&traj, "1", &["--robot", "127.0.0.1"]);
    wait_until_listening(&bind);
    let intruder = UdpSocket::bind("127.0.0.2:0").unwrap();
    let target: std::net::SocketAddr = bind.parse().unwrap();
    let mut p = Vec::new();
    let mut ended = None;
    for ipoc in 0..20_000u64 {
        p.clear();
        uv_rsi::protocol::write_robot_packet(&mut p, &start, &start, 0, ipoc).unwrap();
        let _ = intruder.send_to(&p, target);
        std::thread::sleep(std::time::Duration::from_millis(3));
        if let Some(status) = child.try_wait().unwrap() {
            ended = Some(status);
            break;
        }
    }
    let Some(status) = ended else {
        child.kill().unwrap();
        panic!("the stream still waits after {:?}", t0.elapsed());
    };
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!status.success());
    assert!(
        stderr.contains("no RSI packet from the robot (127.0.0.1)")
            && stderr.contains("within 1 s")
            && stderr.contains("127.0.0.2"),
        "{stderr}"
    );
}
