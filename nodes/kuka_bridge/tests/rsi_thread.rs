#![allow(clippy::unwrap_used)]
//! The node's RSI side as `main` runs it, without DDS: [`RsiSide`] binds its UDP socket on
//! loopback, runs the cycle thread and (with `simulator: true`) uv_rsi's robot simulator on
//! its own thread, and the test plays the DDS side: trajectory messages and stop calls go
//! through the [`Supervisor`], events come back as reports, exactly as in `main`'s loop.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

use kuka_bridge::{Level, Report, RsiEvent, RsiSettings, RsiSide, RsiThreadError, Supervisor};
use uv_print_msgs::trajectory_msgs::JointTrajectory;
use uv_rsi::{SessionState, StreamConfig};

mod common;
use common::{limits, names, HOME, IN_ORDER};

fn settings(simulator: bool) -> RsiSettings {
    RsiSettings {
        rsi_address: "127.0.0.1:0".parse().unwrap(),
        simulator,
        start_joints_deg: HOME,
        stream: StreamConfig::default(),
        limits: limits(),
        joint_names: names(),
    }
}

/// A raised-cosine move from HOME by `delta_deg` in `duration_s`.
fn cosine_msg(delta_deg: [f64; 6], duration_s: f64) -> JointTrajectory {
    common::cosine_msg(HOME, delta_deg, duration_s, IN_ORDER)
}

/// `main`'s loop without its topics: events to reports, the supervisor's tick, until
/// `until` holds for the snapshot or `timeout` passes. Returns every report.
fn drive(
    rsi: &RsiSide,
    sup: &mut Supervisor,
    timeout: Duration,
    until: impl Fn(&kuka_bridge::Snapshot) -> bool,
) -> (bool, Vec<Report>) {
    let t0 = Instant::now();
    let mut reports = Vec::new();
    while t0.elapsed() < timeout {
        while let Some(event) = rsi.try_event() {
            reports.extend(event.report(sup));
        }
        let snap = rsi.snapshot();
        let (commands, rs) = sup.on_tick(&snap);
        rsi.send(commands);
        reports.extend(rs);
        if until(&snap) {
            return (true, reports);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    (false, reports)
}

fn messages(reports: &[Report]) -> String {
    reports
        .iter()
        .map(|r| r.message.as_str())
        .collect::<Vec<_>>()
        .join(" | ")
}

#[test]
fn with_the_simulator_a_trajectory_streams_to_its_end_and_the_threads_end_cleanly() {
    let (rsi, mut sup) = RsiSide::start(&settings(true)).unwrap();
    assert!(rsi.pc_address().ip().is_loopback());
    let (seen, _) = drive(&rsi, &mut sup, Duration::from_secs(10), |s| {
        s.context.is_ok()
    });
    assert!(seen, "the simulator never reached the bridge");
    assert_eq!(rsi.snapshot().actual_deg, Some(HOME));

    let delta = [4.0, -3.0, 2.0, 6.0, -5.0, 8.0];
    let (commands, accepted) = sup.on_trajectory(&cosine_msg(delta, 1.0), &rsi.snapshot());
    assert_eq!(accepted.level, Level::Ok, "{}", accepted.message);
    assert!(
        accepted.message.starts_with("planned_trajectory accepted"),
        "{}",
        accepted.message
    );
    rsi.send(commands);
    let (finished, reports) = drive(&rsi, &mut sup, Duration::from_secs(20), |s| {
        s.state == SessionState::Finished
    });
    assert!(finished, "{}", messages(&reports));
    // the state changes were reported as main reports them, none an error
    let text = messages(&reports);
    assert!(text.contains("→ streaming"), "{text}");
    assert!(text.contains("→ finished"), "{text}");
    assert!(reports.iter().all(|r| r.level != Level::Error), "{text}");
    // the simulated robot reached the trajectory's end (it follows each command at once)
    let (_, _) = drive(&rsi, &mut sup, Duration::from_millis(100), |_| false);
    let actual = rsi.snapshot().actual_deg.unwrap();
    for i in 0..6 {
        assert!(
            (actual[i] - (HOME[i] + delta[i])).abs() < 1e-3,
            "A{}: {} vs {}",
            i + 1,
            actual[i],
            HOME[i] + delta[i]
        );
    }
    assert_eq!(rsi.snapshot().counters.speed_clamps, 0);
    rsi.stop().unwrap();
}

#[test]
fn a_stop_ramps_the_robot_down_before_the_end_and_a_new_trajectory_is_refused_meanwhile() {
    let (rsi, mut sup) = RsiSide::start(&settings(true)).unwrap();
    let (seen, _) = drive(&rsi, &mut sup, Duration::from_secs(10), |s| {
        s.context.is_ok()
    });
    assert!(seen);
    let delta = [30.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let (commands, _) = sup.on_trajectory(&cosine_msg(delta, 6.0), &rsi.snapshot());
    rsi.send(commands);
    let (streaming, reports) = drive(&rsi, &mut sup, Duration::from_secs(10), |s| {
        s.state == SessionState::Streaming && s.actual_deg.is_some_and(|q| q[0] > 2.0)
    });
    assert!(streaming, "{}", messages(&reports));
    // on_new_trajectory: refuse (the default) while it moves
    let (none, refused) = sup.on_trajectory(&cosine_msg(delta, 1.0), &rsi.snapshot());
    assert!(none.is_empty());
    assert_eq!(refused.level, Level::Warn, "{}", refused.message);
    let (commands, success, message) = sup.on_stop(&rsi.snapshot());
    assert!(success && message.starts_with("stopping"), "{message}");
    rsi.send(commands);
    let (stopped, reports) = drive(&rsi, &mut sup, Duration::from_secs(10), |s| {
        s.state == SessionState::Stopped
    });
    assert!(stopped, "{}", messages(&reports));
    let a1 = rsi.snapshot().actual_deg.unwrap()[0];
    assert!(a1 > 2.0 && a1 < 30.0 - 1.0, "A1 stopped at {a1}°");
    rsi.stop().unwrap();
}

#[test]
fn a_robot_that_falls_silent_is_reported_lost() {
    // simulator: false: the bridge waits for a robot; here one that stops after 150 cycles
    let (rsi, mut sup) = RsiSide::start(&settings(false)).unwrap();
    assert_eq!(rsi.snapshot().state, SessionState::WaitingForRobot);
    let robot = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut cfg = uv_rsi::SimConfig::new(rsi.pc_address(), HOME);
    cfg.max_cycles = 150;
    cfg.late_limit = u64::MAX;
    let done = Arc::new(AtomicBool::new(false));
    let d = Arc::clone(&done);
    let sim = std::thread::spawn(move || uv_rsi::sim::run_simulator(&cfg, &robot, &d));
    let mut lost = Vec::new();
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(20) {
        while let Some(event) = rsi.try_event() {
            if event == RsiEvent::RobotLost {
                lost.extend(event.report(&mut sup));
            }
        }
        if !lost.is_empty() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(lost.len(), 1, "no robot-lost event");
    assert_eq!(lost[0].level, Level::Error);
    assert!(
        lost[0].message.contains("stopped sending"),
        "{}",
        lost[0].message
    );
    assert_eq!(rsi.snapshot().link.robot_losses, 1);
    sim.join().unwrap().unwrap();
    rsi.stop().unwrap();
}

#[test]
fn a_taken_rsi_address_is_refused_naming_it() {
    let taken = UdpSocket::bind("127.0.0.1:0").unwrap();
    let address: SocketAddr = taken.local_addr().unwrap();
    let mut s = settings(true);
    s.rsi_address = address;
    let err = RsiSide::start(&s).unwrap_err();
    assert!(
        matches!(&err, RsiThreadError::Bind { address: a, .. } if *a == address),
        "{err}"
    );
    assert!(
        err.to_string()
            .starts_with(&format!("bind the RSI socket {address}: ")),
        "{err}"
    );
}

#[test]
fn a_cycle_thread_that_cannot_start_is_reported_and_stops_the_side() {
    // pinning the RSI thread to a CPU the machine does not have fails in the thread
    let mut s = settings(true);
    s.stream.rt_cpu = 100_000;
    let (rsi, mut sup) = RsiSide::start(&s).unwrap();
    let t0 = Instant::now();
    while !rsi.is_finished() && t0.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(rsi.is_finished(), "the RSI thread did not end");
    let mut failed = Vec::new();
    while let Some(event) = rsi.try_event() {
        if let RsiEvent::Failed(e) = &event {
            assert!(matches!(e, RsiThreadError::Placement(_)), "{e}");
            failed.extend(event.report(&mut sup));
        }
    }
    assert_eq!(failed.len(), 1, "one failure event");
    assert_eq!(failed[0].level, Level::Error);
    assert!(
        failed[0]
            .message
            .starts_with("RSI thread failed: RSI thread: rt_cpu = 100000"),
        "{}",
        failed[0].message
    );
    // the simulator is ended and joined with it; the result is the thread's error
    let err = rsi.stop().unwrap_err();
    assert!(matches!(err, RsiThreadError::Placement(_)), "{err}");
}

#[test]
fn a_dropped_side_ends_its_threads() {
    let (rsi, mut sup) = RsiSide::start(&settings(true)).unwrap();
    let (seen, _) = drive(&rsi, &mut sup, Duration::from_secs(10), |s| {
        s.context.is_ok()
    });
    assert!(seen);
    let pc = rsi.pc_address();
    drop(rsi);
    // the socket is closed with the thread: the address can be bound again
    UdpSocket::bind(pc).unwrap();
}
