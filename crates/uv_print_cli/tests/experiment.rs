#![allow(clippy::unwrap_used)]
//! `uv_print train --experiment`: stages run in order, each from the one before; a run
//! stopped by SIGTERM goes on from its own checkpoint; `--finish-now` ships the stage in
//! progress marked incomplete; the shipped folder holds policy, checkpoint, lineage, logs and
//! a per-part report. Tiny networks and episode counts: this checks the mechanics, not the
//! learning.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const BASE: &str = "\
sac: {hidden: [16, 16], batch_size: 8, buffer_size: 5000, learning_starts: 8}
gail: {n_gail: 1000000}
print: {horizon: 16, observation: relative, corr_rad_per_m: [1.5, 1.5, 1.5, 1.5, 1.5, 1.5], rot_length_m: 2.0}
expert: {augment_copies: 1}
dagger: {every_env_steps: 0}
train: {n_envs: 1, checkpoint_every: 5, eval_every_env_steps: 10}
";

fn experiment(stages: &str) -> String {
    format!(
        "name: tiny\nalgo: gail-sac\nseeds: [3]\nrecipe: base.yaml\n\
         parts: {{train: [flat_plate], select: [long_strip], test: [far_plate]}}\n\
         stages:\n{stages}"
    )
}

fn args<'a>(dir: &'a Path, run: &'a Path, ship: &'a Path) -> Vec<&'a std::ffi::OsStr> {
    vec![
        "train".as_ref(),
        "--experiment".as_ref(),
        dir.as_os_str(),
        "--out".as_ref(),
        run.as_os_str(),
        "--policies".as_ref(),
        ship.as_os_str(),
    ]
}

fn run_to_end(dir: &Path, run: &Path, ship: &Path, extra: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_uv_print"))
        .args(args(dir, run, ship))
        .args(extra)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    err
}

/// Start a run, wait for the line announcing `stage` and then `after`, stop it with
/// SIGTERM; returns that line and the whole stderr.
fn run_and_stop_in(
    dir: &Path,
    run: &Path,
    ship: &Path,
    stage: &str,
    after: std::time::Duration,
) -> (String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_uv_print"))
        .args(args(dir, run, ship))
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let mut reader = BufReader::new(child.stderr.take().unwrap());
    let mut all = String::new();
    let mut line = String::new();
    let announced = loop {
        line.clear();
        assert!(reader.read_line(&mut line).unwrap() > 0, "{all}");
        all.push_str(&line);
        if line.contains(&format!("stage {stage} ")) {
            break line.clone();
        }
    };
    std::thread::sleep(after);
    let ok = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut reader, &mut rest).unwrap();
    all.push_str(&rest);
    assert!(child.wait().unwrap().success(), "{all}");
    (announced, all)
}

fn json(f: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap()
}

#[test]
fn stages_chain_resume_after_sigterm_and_ship_with_lineage() {
    let root = std::env::temp_dir().join(format!("uv_exp_{}", std::process::id()));
    std::fs::remove_dir_all(&root).ok();
    let (dir, run, ship) = (root.join("exp"), root.join("run"), root.join("policies"));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("base.yaml"), BASE).unwrap();
    std::fs::write(dir.join("b.yaml"), "sac: {lr_actor: 0.0002}\n").unwrap();
    let two = "  - {name: a, episodes: 12}\n  - {name: b, overlay: b.yaml, episodes: 12}\n";
    std::fs::write(dir.join("experiment.yaml"), experiment(two)).unwrap();

    // 1. two stages to the end
    run_to_end(&dir, &run, &ship, &[]);
    let lineage = json(&ship.join("tiny/lineage.json"));
    let stages = lineage.as_array().unwrap();
    assert_eq!(stages.len(), 2, "{lineage}");
    let (a, b) = (&stages[0], &stages[1]);
    assert_eq!(a["source"], serde_json::Value::Null);
    assert_eq!(a["end_episode"], 12);
    // b starts from a's best checkpoint (the best whole-path evaluation on the selection
    // part), runs 12 episodes more
    let b_source = PathBuf::from(b["source"].as_str().unwrap());
    assert_eq!(b_source, run.join("seed3/a/best/checkpoint"));
    let handed = json(&b_source.join("state.json"))["episode"]
        .as_u64()
        .unwrap();
    assert!(handed <= 12, "{handed}");
    assert_eq!(b["start_episode"], handed);
    assert_eq!(b["end_episode"], handed + 12);
    assert!(a["complete"].as_bool().unwrap() && b["complete"].as_bool().unwrap());
    // the second stage ran the overlay on the base
    let params = std::fs::read_to_string(run.join("seed3/b/params.yaml")).unwrap();
    assert!(params.contains("lr_actor: 0.0002"), "{params}");
    assert!(params.contains("batch_size: 8"), "{params}");
    let meta = json(&ship.join("tiny/policy.json"));
    assert_eq!(meta["print"]["observation"], "relative");
    assert_eq!(meta["checkpoint"], "checkpoint");
    assert!(ship.join("tiny/checkpoint/state.json").is_file());
    assert!(ship.join("tiny/policy.safetensors").is_file());
    assert!(ship.join("tiny/logs/seed3_b_rewards.csv").is_file());
    let report = json(&ship.join("tiny/report.json"));
    let roles: Vec<(&str, &str)> = report
        .as_array()
        .unwrap()
        .iter()
        .map(|r| (r["part"].as_str().unwrap(), r["role"].as_str().unwrap()))
        .collect();
    assert_eq!(
        roles,
        [
            ("flat_plate", "train"),
            ("long_strip", "select"),
            ("far_plate", "test")
        ]
    );
    // finished stages are not run again
    let again = run_to_end(&dir, &run, &ship, &[]);
    assert!(!again.contains("stage a"), "{again}");
    // a checkout without the run directory restores the shipped seed instead of training it
    // again, and ships the same lineage
    let shipped_lineage = json(&ship.join("tiny/lineage.json"));
    let shipped_policy = std::fs::read(ship.join("tiny/policy.safetensors")).unwrap();
    std::fs::remove_dir_all(run.join("seed3")).unwrap();
    let restored = run_to_end(&dir, &run, &ship, &[]);
    assert!(restored.contains("seed 3 restored"), "{restored}");
    assert!(!restored.contains("stage a"), "{restored}");
    assert!(run.join("seed3/a/done.json").is_file());
    assert_eq!(
        std::fs::read(run.join("seed3/b/best/policy.safetensors")).unwrap(),
        shipped_policy
    );
    assert!(run.join("seed3/b/best/checkpoint/state.json").is_file());
    assert!(run.join("seed3/b/rewards.csv").is_file());
    assert_eq!(json(&ship.join("tiny/lineage.json")), shipped_lineage);

    // 2. a long third stage, stopped twice: it starts from b, then goes on from its own
    let three = format!("{two}  - {{name: c, episodes: 1000000}}\n");
    std::fs::write(dir.join("experiment.yaml"), experiment(&three)).unwrap();
    let at_once = std::time::Duration::ZERO;
    let (line, all) = run_and_stop_in(&dir, &run, &ship, "c", at_once);
    assert!(
        line.contains(&format!("seed3{}b", std::path::MAIN_SEPARATOR)),
        "{line}"
    );
    assert!(all.contains("interrupted"), "{all}");
    assert!(!run.join("seed3/c/done.json").exists());
    let target = |l: &str| {
        l.split('→')
            .nth(1)
            .map(|t| t.split(',').next().unwrap_or("").trim().to_owned())
    };
    let first_target = target(&line);
    // stopped before any evaluation: shipping now ships b, and says why
    let now = run_to_end(&dir, &run, &ship, &["--finish-now"]);
    assert!(
        now.contains("stage c has no checkpoint with an evaluated policy yet"),
        "{now}"
    );
    assert_eq!(
        json(&ship.join("tiny/lineage.json"))
            .as_array()
            .unwrap()
            .len(),
        2
    );
    // goes on from its own checkpoint, to the same episode count, and makes progress
    let (line, _) = run_and_stop_in(&dir, &run, &ship, "c", std::time::Duration::from_secs(6));
    assert!(
        line.contains(&format!("c{}checkpoint", std::path::MAIN_SEPARATOR)),
        "{line}"
    );
    assert_eq!(target(&line), first_target, "{line}");

    // 3. ship now: the stage in progress is the last, marked incomplete
    run_to_end(&dir, &run, &ship, &["--finish-now"]);
    let lineage = json(&ship.join("tiny/lineage.json"));
    let c = &lineage.as_array().unwrap()[2];
    assert_eq!(c["stage"], "c");
    assert_eq!(c["complete"], false);
    let b_best = json(&run.join("seed3/b/best/checkpoint/state.json"))["episode"].clone();
    assert_eq!(c["start_episode"], b_best);
    assert!(
        c["end_episode"].as_u64() > c["start_episode"].as_u64(),
        "{c}"
    );
    let md = std::fs::read_to_string(ship.join("tiny/report.md")).unwrap();
    assert!(md.contains("stopped early"), "{md}");
    // a folder that is not a shipped experiment is never replaced
    std::fs::create_dir_all(ship.join("tiny2")).unwrap();
    std::fs::write(
        dir.join("experiment.yaml"),
        experiment(&three).replace("name: tiny", "name: tiny2"),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_uv_print"))
        .args(args(&dir, &run, &ship))
        .arg("--finish-now")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("is not a shipped experiment"), "{err}");
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn a_bad_experiment_file_names_the_file_and_the_key() {
    let dir: PathBuf = std::env::temp_dir().join(format!("uv_exp_bad_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("experiment.yaml"),
        experiment("  - {name: a, episodes: 1}\n")
            .replace("test: [far_plate]", "test: [flat_plate@other]"),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_uv_print"))
        .args(["train", "--experiment"])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("experiment.yaml"), "{err}");
    assert!(
        err.contains("`flat_plate` is in both train and test"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
