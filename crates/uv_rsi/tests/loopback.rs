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
            // The reply carries 6 decimals.
            assert!(s.final_error_deg[i].abs() <= 0.5e-6 + 1e-9, "{s:?}");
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

/// A descheduled simulator (its clock thread stalls for 15 cycles after packet 50) must not
/// blame the PC: before the fix it burst the missed packets back to back and counted each
/// one late microseconds after sending it (≈ 15 late replies per such stall).
#[test]
fn a_stalled_simulator_clock_is_an_overrun_not_late_replies() {
    let _serial = serial();
    let mut last = String::new();
    // Up to three tries: a host can still starve the receiver or the session thread itself,
    // which would be genuine lateness; a simulator that bursts fails all three.
    for _ in 0..3 {
        let mut session = Session::new(SessionConfig::new(kr210(), 0.004)).unwrap();
        let mut config = LoopbackConfig::new(HOME_DEG);
        config.settle_cycles = 150;
        config.inject_clock_stall = Some((50, 0.060));
        let report = run_loopback(&mut session, None, &config).unwrap();
        assert!(report.sim.clock_overruns >= 1, "{:?}", report.sim);
        assert!(report.sim.max_send_lag_us >= 55_000, "{:?}", report.sim);
        if report.sim.late_replies == 0 && report.sim.stale_replies == 0 {
            return;
        }
        last = format!("{:?}", report.sim);
    }
    panic!("late replies after a simulator stall: {last}");
}

/// A PC that answers packets 0..`n` except those in `silent`, and answers packet
/// `delayed.0` only after `delayed.1` seconds. Returns the simulator's statistics.
#[allow(clippy::unwrap_used)] // a test helper
fn against_a_faulty_pc(
    silent: std::ops::Range<u64>,
    delayed: (u64, f64),
    cycles: u64,
    late_limit: u64,
) -> uv_rsi::SimStats {
    use std::sync::atomic::{AtomicBool, Ordering};
    let pc = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let robot = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut cfg = uv_rsi::SimConfig::new(pc.local_addr().unwrap(), HOME_DEG);
    cfg.max_cycles = cycles;
    cfg.late_limit = late_limit;
    let done = AtomicBool::new(false);
    let finished = AtomicBool::new(false);
    std::thread::scope(|s| {
        let sim = s.spawn(|| {
            let r = uv_rsi::sim::run_simulator(&cfg, &robot, &done);
            finished.store(true, Ordering::Release);
            r
        });
        pc.set_read_timeout(Some(std::time::Duration::from_millis(50)))
            .unwrap();
        let mut session = Session::new(SessionConfig::new(kr210(), 0.004)).unwrap();
        let mut reply = uv_rsi::Reply::default();
        let mut rx = [0u8; 4096];
        let mut k = 0u64;
        while !finished.load(Ordering::Acquire) {
            let Ok((n, from)) = pc.recv_from(&mut rx) else {
                continue;
            };
            session.update_packet(&rx[..n], &mut reply).unwrap();
            if k == delayed.0 {
                std::thread::sleep(std::time::Duration::from_secs_f64(delayed.1));
            }
            if !silent.contains(&k) {
                pc.send_to(reply.as_bytes(), from).unwrap();
            }
            k += 1;
        }
        sim.join().unwrap().unwrap()
    })
}

/// The controller's count: a missing answer and one that comes after the next cycle are
/// both late, and the late limit stops the robot.
#[test]
fn missing_and_slow_answers_are_counted_late_and_the_limit_stops() {
    let _serial = serial();
    let mut last = None;
    for _ in 0..3 {
        // 10 unanswered packets, one answered 6 ms late (a 4 ms cycle)
        let stats = against_a_faulty_pc(20..30, (50, 0.006), 100, 1000);
        if stats.clock_overruns > 0 {
            last = Some(stats); // the host starved the simulator: not a clean measurement
            continue;
        }
        // every answer after its deadline is late and, when it comes, stale (ignored): the
        // slow one at least; where this test's own thread was descheduled past a cycle
        // (a loaded host), another answer joins it, on both counts
        assert!(stats.stale_replies >= 1, "{stats:?}");
        assert_eq!(stats.late_replies, 10 + stats.stale_replies, "{stats:?}");
        assert!(!stats.stopped_by_late_limit);
        let stats = against_a_faulty_pc(0..1000, (u64::MAX, 0.0), 100, 5);
        assert!(stats.stopped_by_late_limit, "{stats:?}");
        assert_eq!(stats.late_replies, 5, "{stats:?}");
        return;
    }
    eprintln!("warning: every attempt was starved by the host; last: {last:?}");
}
