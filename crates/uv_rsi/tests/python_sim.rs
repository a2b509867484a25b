//! The session against the independent Python robot simulator (`tests/rsi_sim.py` at the
//! repository root) over UDP on 127.0.0.1. Skipped, with a note, when `python3` is missing.

mod common;

use common::{cosine, judge, kr210, retry_real_time, Verdict, HOME_DEG};
use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use uv_rsi::sim::serve_session;
use uv_rsi::{LoopbackConfig, Session, SessionConfig, SessionState};

fn python3() -> Option<&'static str> {
    let ok = Command::new("python3")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    ok.then_some("python3")
}

#[test]
fn streams_against_the_python_simulator() {
    let Some(python) = python3() else {
        eprintln!("python3 not found: skipping the Python simulator test");
        return;
    };
    retry_real_time(|| {
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/rsi_sim.py");
        let pc = UdpSocket::bind("127.0.0.1:0").unwrap();
        let port = pc.local_addr().unwrap().port();
        let cycles = 1000; // 4 s at 4 ms
        let mut child = Command::new(python)
            .arg(script)
            .args([
                "--pc",
                &format!("127.0.0.1:{port}"),
                "--cycles",
                &cycles.to_string(),
            ])
            .args(["--start", "0,-90,90,0,45,0"])
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap();

        let mut session = Session::new(SessionConfig::new(kr210(), 0.004)).unwrap();
        let delta = [8.0, -6.0, 10.0, 20.0, -12.0, 30.0];
        let trajectory = cosine(HOME_DEG, delta, 2.5, 0.008);
        let config = LoopbackConfig::new(HOME_DEG);
        let done = AtomicBool::new(false);
        let report = serve_session(&mut session, &pc, Some(&trajectory), &config, &done, || {
            child.try_wait().ok().flatten().is_some()
        })
        .unwrap();
        let output = child.wait_with_output().unwrap();
        assert!(output.status.success());
        let stats: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
        eprintln!("python sim: {stats}");
        eprintln!(
            "PC latency p50/p99/p99.9/max µs: {:?}",
            uv_rsi::sim::latency_percentiles_us(&report.latency_ns)
        );

        let late = stats["late_replies"].as_u64().unwrap();
        let lag_us = stats["max_send_lag_us"].as_u64().unwrap();
        let verdict = judge(late, lag_us);
        if verdict != Verdict::Clean {
            return (verdict, stats.to_string());
        }
        assert_eq!(stats["cycles"], cycles);
        assert_eq!(session.state(), SessionState::Finished);
        assert_eq!(session.counters().malformed_frames, 0);
        assert_eq!(stats["malformed_replies"], 0);
        let last = trajectory.points.last().unwrap().q_rad.map(f64::to_degrees);
        for i in 0..6 {
            let q = stats["final_q_deg"][i].as_f64().unwrap();
            assert!(
                (q - last[i]).abs() <= 0.5e-4 + 1e-9,
                "axis {i}: {q} vs {}",
                last[i]
            );
        }
        (verdict, stats.to_string())
    });
}

/// The Python simulator, stalled for 60 ms after cycle 100, re-anchors its clock and still
/// reads the reply that was waiting: no late replies, one clock overrun. Without either fix
/// it counts ≈ 15 late cycles per stall.
#[test]
fn a_stalled_python_simulator_counts_an_overrun_not_late_replies() {
    let Some(python) = python3() else {
        eprintln!("python3 not found: skipping the Python simulator test");
        return;
    };
    let mut last = String::new();
    // Up to three tries: the host can still starve the session thread (genuinely late).
    for _ in 0..3 {
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/rsi_sim.py");
        let pc = UdpSocket::bind("127.0.0.1:0").unwrap();
        let port = pc.local_addr().unwrap().port();
        let mut child = Command::new(python)
            .arg(script)
            .args(["--pc", &format!("127.0.0.1:{port}"), "--cycles", "300"])
            .args(["--stall-after", "100", "--stall-ms", "60"])
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap();
        let mut session = Session::new(SessionConfig::new(kr210(), 0.004)).unwrap();
        let config = LoopbackConfig::new(HOME_DEG);
        let done = AtomicBool::new(false);
        serve_session(&mut session, &pc, None, &config, &done, || {
            child.try_wait().ok().flatten().is_some()
        })
        .unwrap();
        let output = child.wait_with_output().unwrap();
        assert!(output.status.success());
        let stats: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
        assert!(stats["clock_overruns"].as_u64().unwrap() >= 1, "{stats}");
        if stats["late_replies"] == 0 {
            return;
        }
        last = stats.to_string();
    }
    panic!("late replies after a simulator stall: {last}");
}
