#![allow(clippy::unwrap_used)]
//! `uv_print train --max-minutes`: a time-boxed run stops as Ctrl-C stops it (checkpoint and
//! logs written, resumable), and a bad value is refused naming the flag.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn max_minutes_stops_a_run_with_its_checkpoint_and_policy() {
    let out = std::env::temp_dir().join(format!("uv_train_max_minutes_{}", std::process::id()));
    std::fs::remove_dir_all(&out).ok();
    let log = out.with_extension("log");
    let mut child = Command::new(env!("CARGO_BIN_EXE_uv_print"))
        .args(["train", "--env", "reacher", "--algo", "sac"])
        .args(["--episodes", "1000000", "--max-minutes", "0.05", "--out"])
        .arg(&out)
        .env("OMP_NUM_THREADS", "1")
        .stdout(Stdio::null())
        // a file, not a pipe: the progress lines cannot fill a pipe nobody reads yet
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    // a watchdog: 3 s asked; a run still going after 180 s has ignored the limit
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > Duration::from_secs(180) {
            child.kill().ok();
            panic!("--max-minutes 0.05: still training after 180 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let status = child.wait().unwrap();
    let stderr = std::fs::read_to_string(&log).unwrap();
    assert!(status.success(), "{stderr}");
    assert!(
        stderr.contains("--max-minutes 0.05 reached: stopping after this step"),
        "{stderr}"
    );
    let state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("checkpoint/state.json")).unwrap())
            .unwrap();
    let episode = state["episode"].as_u64().unwrap();
    assert!(episode < 1_000_000, "{state}");
    assert!(out.join("rewards.csv").is_file());
    std::fs::remove_dir_all(&out).ok();
    std::fs::remove_file(&log).ok();
}

#[test]
fn max_minutes_must_be_above_zero() {
    for bad in ["0", "-1", "inf", "1e300", "soon"] {
        let run = Command::new(env!("CARGO_BIN_EXE_uv_print"))
            .args([
                "train",
                "--env",
                "reacher",
                "--algo",
                "sac",
                "--out",
                "/nonexistent",
            ])
            .args(["--max-minutes", bad])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success(), "{bad}: {stderr}");
        assert!(stderr.contains("--max-minutes"), "{bad}: {stderr}");
    }
}
