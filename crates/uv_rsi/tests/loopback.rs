//! The Rust simulator against a session over real UDP sockets on 127.0.0.1.

mod common;

use common::{cosine, judge, kr210, retry_real_time, Verdict, HOME_DEG};
use std::sync::Mutex;
use uv_rsi::sim::latency_percentiles_us;
use uv_rsi::sim::run_loopback;
use uv_rsi::{LoopbackConfig, Session, SessionConfig, SessionState};

/// Real-time tests run one at a time: on 2 cores, parallel simulators starve each other.
static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn verdict(report: &uv_rsi::LoopbackReport) -> Verdict {
    judge(report.sim.late_replies, report.sim.max_send_lag_us)
}

#[test]
fn streams_a_trajectory_over_loopback_with_no_late_replies() {
    let _serial = serial();
    retry_real_time(|| {
        let mut session = Session::new(SessionConfig::new(kr210(), 0.004)).unwrap();
        let delta = [10.0, -8.0, 12.0, 25.0, -15.0, 40.0];
        let trajectory = cosine(HOME_DEG, delta, 1.5, 0.01);
        let report = run_loopback(
            &mut session,
            Some(&trajectory),
            &LoopbackConfig::new(HOME_DEG),
        )
        .unwrap();
        let s = &report.summary;
        eprintln!(
            "{}\n{:?}\nPC latency p50/p99/p99.9/max µs: {:?}",
            serde_json::to_string(s).unwrap(),
            report.sim,
            latency_percentiles_us(&report.latency_ns)
        );
        if verdict(&report) != Verdict::Clean {
            return (verdict(&report), format!("{:?}", report.sim));
        }
        assert_eq!(report.final_state, SessionState::Finished);
        // 10 hold cycles + 375 trajectory cycles + settling.
        assert!(s.cycles >= 385, "{s:?}");
        assert_eq!(s.malformed_frames, 0);
        for i in 0..6 {
            // The reply carries 4 decimals.
            assert!(s.final_error_deg[i].abs() <= 0.5e-4 + 1e-9, "{s:?}");
            let step_max = kr210().speed_deg_s[i] * 0.004;
            assert!(s.max_step_deg[i] <= step_max + 1e-4, "{s:?}");
        }
        assert!(!report.latency_ns.is_empty());
        (verdict(&report), format!("{:?}", report.sim))
    });
}

#[test]
fn holds_without_a_trajectory_and_survives_malformed_frames() {
    let _serial = serial();
    retry_real_time(|| {
        let mut session = Session::new(SessionConfig::new(kr210(), 0.004)).unwrap();
        let mut config = LoopbackConfig::new(HOME_DEG);
        config.malformed_every = Some(10);
        config.settle_cycles = 100;
        let report = run_loopback(&mut session, None, &config).unwrap();
        let s = &report.summary;
        if verdict(&report) != Verdict::Clean {
            return (verdict(&report), format!("{:?}", report.sim));
        }
        assert_eq!(s.malformed_frames, report.sim.injected_malformed);
        assert!(s.malformed_frames >= 9, "{s:?}");
        assert_eq!(s.final_error_deg, [0.0; 6]);
        assert_eq!(s.max_step_deg, [0.0; 6]);
        (verdict(&report), format!("{:?}", report.sim))
    });
}

#[test]
fn a_stop_request_over_loopback_ends_at_rest() {
    let _serial = serial();
    let mut session = Session::new(SessionConfig::new(kr210(), 0.004)).unwrap();
    let trajectory = cosine(HOME_DEG, [30.0; 6], 2.0, 0.004);
    let mut config = LoopbackConfig::new(HOME_DEG);
    config.stop_after_cycles = Some(200);
    let report = run_loopback(&mut session, Some(&trajectory), &config).unwrap();
    assert_eq!(report.final_state, SessionState::Stopped);
    // Stopped early: short of the end.
    assert!(
        report.summary.final_error_deg[0] < -1.0,
        "{:?}",
        report.summary
    );
}

#[test]
fn summary_json_keys_are_the_cli_contract() {
    let _serial = serial();
    let mut session = Session::new(SessionConfig::new(kr210(), 0.004)).unwrap();
    let mut config = LoopbackConfig::new(HOME_DEG);
    config.settle_cycles = 5;
    let report = run_loopback(&mut session, None, &config).unwrap();
    let v = serde_json::to_value(report.summary).unwrap();
    let mut keys: Vec<_> = v.as_object().unwrap().keys().cloned().collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "cycles",
            "final_error_deg",
            "late_replies",
            "malformed_frames",
            "max_step_deg"
        ]
    );
    assert_eq!(v["max_step_deg"].as_array().unwrap().len(), 6);
    assert_eq!(v["final_error_deg"].as_array().unwrap().len(), 6);
}
