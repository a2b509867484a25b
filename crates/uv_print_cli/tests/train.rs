#![allow(clippy::unwrap_used)]
//! `uv_print train --max-minutes`: a time-boxed run stops as Ctrl-C stops it (checkpoint and
//! logs written, resumable), and a bad value is refused naming the flag.

use std::process::Command;

#[test]
fn max_minutes_stops_a_run_with_its_checkpoint_and_policy() {
    let out = std::env::temp_dir().join(format!("uv_train_max_minutes_{}", std::process::id()));
    std::fs::remove_dir_all(&out).ok();
    let run = Command::new(env!("CARGO_BIN_EXE_uv_print"))
        .args([
            "train",
            "--env",
            "reacher",
            "--algo",
            "sac",
            "--episodes",
            "1000000",
        ])
        .args(["--max-minutes", "0.05", "--out"])
        .arg(&out)
        .env("OMP_NUM_THREADS", "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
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
}

#[test]
fn max_minutes_must_be_above_zero() {
    for bad in ["0", "-1", "inf", "soon"] {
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
