#![allow(clippy::unwrap_used)]
//! The node's logic by replay, without DDS or sockets: an ideal robot (its next `AIPos` is
//! the pose it was commanded) exchanges RSI packets with the node's [`Bridge`] cycle by
//! cycle, and trajectory messages, stop calls and silences go through the node's
//! [`Supervisor`] as the DDS side would send them. Every scenario checks what the robot's
//! axes were commanded, cycle by cycle: never a step beyond the speed limit, never a change
//! of step beyond the acceleration limit, never outside the joint limits or the correction
//! range around the start pose.

use std::net::SocketAddr;
use std::time::{Duration, SystemTime};

use kuka_bridge::{apply, Level, RsiCommand, RsiOutcome, Snapshot, Supervisor};
use uv_print_msgs::builtin_interfaces::Duration as RosDuration;
use uv_print_msgs::trajectory_msgs::JointTrajectory;
use uv_rsi::{Bridge, Intake, OnNewTrajectory, Reply, Session, SessionState, StreamConfig};

mod common;
use common::{cosine_msg, limits, names, HOME, IN_ORDER};

/// The node in-process: bridge (the RSI thread's side), supervisor (the DDS side), an ideal
/// robot and a clock.
struct Cell {
    bridge: Bridge,
    sup: Supervisor,
    robot: SocketAddr,
    robot_deg: [f64; 6],
    ipoc: u64,
    now: SystemTime,
    /// The absolute pose commanded in every answered cycle (start pose + correction).
    commanded: Vec<[f64; 6]>,
    /// The correction sent in every answered cycle.
    corrections: Vec<[f64; 6]>,
    reply: Reply,
}

impl Cell {
    fn new(config: StreamConfig) -> Cell {
        let session_config = config.session_config(limits());
        let session = Session::new(session_config.clone()).unwrap();
        let bridge = Bridge::new(session, &config).unwrap();
        let sup = Supervisor::new(
            Intake::new(names(), limits(), &config),
            session_config,
            config.on_new_trajectory,
        );
        let mut cell = Cell {
            bridge,
            sup,
            robot: "127.0.0.1:6008".parse().unwrap(),
            robot_deg: HOME,
            ipoc: 1000,
            now: SystemTime::UNIX_EPOCH + Duration::from_secs(1_000_000),
            commanded: Vec::new(),
            corrections: Vec::new(),
            reply: Reply::default(),
        };
        cell.cycles(5);
        cell
    }

    fn snap(&self) -> Snapshot {
        Snapshot::of(&self.bridge)
    }

    fn send(&mut self, commands: Vec<RsiCommand>) -> Vec<RsiOutcome> {
        commands
            .into_iter()
            .map(|c| {
                let o = apply(&mut self.bridge, c);
                if let Some(r) = self.sup.on_outcome(&o) {
                    panic!("refused at commit: {}", r.message);
                }
                o
            })
            .collect()
    }

    /// A planned_trajectory message, as the DDS side handles it.
    fn trajectory(&mut self, msg: &JointTrajectory) -> kuka_bridge::Report {
        let snap = self.snap();
        let (commands, report) = self.sup.on_trajectory(msg, &snap);
        self.send(commands);
        report
    }

    fn stop(&mut self) -> (bool, String) {
        let snap = self.snap();
        let (commands, ok, message) = self.sup.on_stop(&snap);
        self.send(commands);
        (ok, message)
    }

    fn packet(&self) -> Vec<u8> {
        let mut p = Vec::new();
        uv_rsi::protocol::write_robot_packet(
            &mut p,
            &self.robot_deg,
            &self.robot_deg,
            0,
            self.ipoc,
        )
        .unwrap();
        p
    }

    /// One robot cycle with `bytes` (None: a well-formed packet at the robot's pose), then
    /// the DDS side's tick.
    fn cycle_with(&mut self, bytes: Option<Vec<u8>>) {
        self.now += Duration::from_millis(4);
        self.ipoc += 4;
        let bytes = bytes.unwrap_or_else(|| self.packet());
        let out = self
            .bridge
            .handle(&bytes, self.robot, self.now, &mut self.reply);
        if let uv_rsi::Packet::Answered(_) = out {
            self.bridge.sent(self.now + Duration::from_micros(100));
            let s = self.bridge.session();
            let start = s.start_deg().unwrap();
            let c = s.correction_deg();
            // the ideal robot goes where it was told
            self.robot_deg = std::array::from_fn(|i| start[i] + c[i]);
            self.commanded.push(self.robot_deg);
            self.corrections.push(c);
        }
        let snap = self.snap();
        let (commands, _reports) = self.sup.on_tick(&snap);
        self.send(commands);
    }

    fn cycles(&mut self, n: usize) {
        for _ in 0..n {
            self.cycle_with(None);
        }
    }

    fn run_until(&mut self, state: SessionState, max: usize) {
        for _ in 0..max {
            if self.bridge.session().state() == state {
                return;
            }
            self.cycle_with(None);
        }
        panic!(
            "not {} within {max} cycles: {}",
            state.name(),
            self.bridge.session().state().name()
        );
    }

    /// Every commanded cycle within speed, acceleration, joint limits and correction range.
    fn assert_within_limits(&self) {
        let s = self.bridge.session();
        let (step_max, dstep_max) = (s.step_max_deg(), s.dstep_max_deg());
        let l = limits();
        let c = &self.commanded;
        for k in 0..c.len() {
            for i in 0..6 {
                assert!(
                    c[k][i] >= l.min_deg[i] - 1e-9 && c[k][i] <= l.max_deg[i] + 1e-9,
                    "cycle {k} A{}: {} outside the joint limits",
                    i + 1,
                    c[k][i]
                );
                if k >= 1 {
                    let v = c[k][i] - c[k - 1][i];
                    assert!(
                        v.abs() <= step_max[i] * (1.0 + 1e-9) + 1e-12,
                        "cycle {k} A{}: step {v}° > {}°",
                        i + 1,
                        step_max[i]
                    );
                }
                if k >= 2 {
                    let a = (c[k][i] - c[k - 1][i]) - (c[k - 1][i] - c[k - 2][i]);
                    assert!(
                        a.abs() <= dstep_max[i] * (1.0 + 1e-6) + 1e-12,
                        "cycle {k} A{}: change of step {a}° > {}°",
                        i + 1,
                        dstep_max[i]
                    );
                }
            }
        }
        let range = self.bridge.session().config().correction_range_deg;
        for (k, c) in self.corrections.iter().enumerate() {
            for i in 0..6 {
                assert!(
                    c[i].abs() <= range[i] + 1e-9,
                    "cycle {k} A{}: correction {}° outside ±{}°",
                    i + 1,
                    c[i],
                    range[i]
                );
            }
        }
    }
}

fn big_move() -> JointTrajectory {
    cosine_msg(HOME, [40.0, -30.0, 35.0, 60.0, 40.0, 80.0], 4.0, IN_ORDER)
}

#[test]
fn a_trajectory_with_its_joints_in_another_order_streams_as_mapped() {
    let mut cell = Cell::new(StreamConfig::default());
    let delta = [10.0, -5.0, 8.0, 20.0, -10.0, 30.0];
    let r = cell.trajectory(&cosine_msg(HOME, delta, 2.0, [5, 4, 3, 2, 1, 0]));
    assert_eq!(r.level, Level::Ok, "{}", r.message);
    cell.run_until(SessionState::Finished, 800);
    for i in 0..6 {
        assert!(
            (cell.robot_deg[i] - (HOME[i] + delta[i])).abs() < 1e-5,
            "{:?}",
            cell.robot_deg
        );
    }
    cell.assert_within_limits();
    // an unknown joint is refused, naming it
    let mut bad = cosine_msg(HOME, delta, 1.0, IN_ORDER);
    bad.joint_names[2] = "A3".into();
    let r = cell.trajectory(&bad);
    assert_eq!(r.level, Level::Error);
    assert!(r.message.contains("A3"), "{}", r.message);
}

#[test]
fn a_hostile_trajectory_is_refused_with_its_figures_and_the_stream_goes_on() {
    let mut cell = Cell::new(StreamConfig::default());
    let mut hostile = cosine_msg(HOME, [0.0; 6], 0.01, IN_ORDER);
    hostile.points[1].time_from_start = RosDuration {
        sec: 10_000_000,
        nanosec: 0,
    };
    let r = cell.trajectory(&hostile);
    assert_eq!(r.level, Level::Error);
    assert!(
        r.message.contains("10000000.0 s") && r.message.contains("max_duration_s = 3600.0 s"),
        "{}",
        r.message
    );
    // refused before the session: it still holds, answers, and takes the next one
    cell.cycles(10);
    assert_eq!(cell.bridge.session().state(), SessionState::Holding);
    let r = cell.trajectory(&cosine_msg(HOME, [1.0; 6], 0.5, IN_ORDER));
    assert_eq!(r.level, Level::Ok, "{}", r.message);
    // more points than max_points: refused, naming both figures
    let mut cell = Cell::new(StreamConfig {
        max_points: 50,
        ..StreamConfig::default()
    });
    let r = cell.trajectory(&cosine_msg(HOME, [1.0; 6], 1.0, IN_ORDER));
    assert!(
        r.message.contains("101 points, more than max_points = 50"),
        "{}",
        r.message
    );
}

#[test]
fn a_stop_ramps_down_within_the_limits_and_holds() {
    let mut cell = Cell::new(StreamConfig::default());
    cell.trajectory(&big_move());
    cell.cycles(400);
    assert_eq!(cell.bridge.session().state(), SessionState::Streaming);
    let (ok, message) = cell.stop();
    assert!(ok && message.starts_with("stopping"), "{message}");
    cell.run_until(SessionState::Stopped, 1000);
    let at = cell.robot_deg;
    cell.cycles(50);
    assert_eq!(cell.robot_deg, at, "holds after the stop");
    cell.assert_within_limits();
    // a stop at rest is answered too
    let (ok, message) = cell.stop();
    assert!(ok && message.starts_with("at rest"), "{message}");
}

#[test]
fn a_new_trajectory_while_streaming_is_refused_or_replaced_after_a_stop() {
    // refuse (the default): the running one goes on to its end
    let mut cell = Cell::new(StreamConfig::default());
    cell.trajectory(&big_move());
    cell.cycles(300);
    let r = cell.trajectory(&cosine_msg(HOME, [1.0; 6], 1.0, IN_ORDER));
    assert_eq!(r.level, Level::Warn);
    assert!(
        r.message.contains("on_new_trajectory: refuse"),
        "{}",
        r.message
    );
    cell.run_until(SessionState::Finished, 2000);
    cell.assert_within_limits();

    // replace_after_stop: ramp down, then the new one (approached from where it stopped)
    let mut cell = Cell::new(StreamConfig {
        on_new_trajectory: OnNewTrajectory::ReplaceAfterStop,
        allow_approach: true,
        ..StreamConfig::default()
    });
    cell.trajectory(&big_move());
    cell.cycles(300);
    let target = [5.0, -85.0, 95.0, 5.0, 50.0, 5.0];
    let next = cosine_msg(HOME, [5.0; 6], 1.0, IN_ORDER);
    let r = cell.trajectory(&next);
    assert!(r.message.contains("queued"), "{}", r.message);
    assert!(cell.sup.has_pending());
    cell.run_until(SessionState::Approaching, 1000);
    assert!(!cell.sup.has_pending());
    cell.run_until(SessionState::Finished, 20_000);
    for i in 0..6 {
        assert!(
            (cell.robot_deg[i] - target[i]).abs() < 1e-5,
            "{:?}",
            cell.robot_deg
        );
    }
    cell.assert_within_limits();
}

#[test]
fn malformed_frames_keep_the_motion_smooth_and_a_burst_ramps_it_down() {
    let mut cell = Cell::new(StreamConfig::default());
    cell.trajectory(&big_move());
    cell.cycles(300);
    let bad = |ipoc: u64| {
        format!("<Rob Type=\"KUKA\"><AIPos A1=\"x\" A2=\"0\" A3=\"0\" A4=\"0\" A5=\"0\" A6=\"0\"/><IPOC>{ipoc}</IPOC></Rob>")
            .into_bytes()
    };
    // a few: answered, the motion goes on
    for _ in 0..3 {
        let b = bad(cell.ipoc + 4);
        cell.cycle_with(Some(b));
    }
    assert_eq!(cell.bridge.session().state(), SessionState::Streaming);
    cell.cycles(100);
    // a burst: ramped down and stopped
    for _ in 0..300 {
        let b = bad(cell.ipoc + 4);
        cell.cycle_with(Some(b));
    }
    assert_eq!(cell.bridge.session().state(), SessionState::Stopped);
    assert!(cell.bridge.session().counters().malformed_frames >= 303);
    cell.assert_within_limits();
}

#[test]
fn a_foreign_sender_never_changes_what_the_robot_is_commanded() {
    let run = |foreign: bool| {
        let mut cell = Cell::new(StreamConfig {
            robot_address: "127.0.0.1".into(),
            ..StreamConfig::default()
        });
        cell.trajectory(&big_move());
        let intruder: SocketAddr = "127.0.0.2:6008".parse().unwrap();
        for _ in 0..1200 {
            if foreign {
                let mut p = Vec::new();
                let q = [10.0, -60.0, 60.0, 30.0, 0.0, 30.0];
                uv_rsi::protocol::write_robot_packet(&mut p, &q, &q, 0, cell.ipoc + 2).unwrap();
                let mut reply = Reply::default();
                let out = cell.bridge.handle(&p, intruder, cell.now, &mut reply);
                assert_eq!(out, uv_rsi::Packet::Foreign(intruder));
                assert!(reply.is_empty(), "a foreign sender is never answered");
            }
            cell.cycle_with(None);
        }
        cell.assert_within_limits();
        (cell.commanded, *cell.bridge.link())
    };
    let (clean, _) = run(false);
    let (attacked, link) = run(true);
    assert_eq!(clean, attacked);
    assert_eq!(link.foreign_packets, 1200);
}

#[test]
fn a_robot_that_stops_sending_ends_the_session_and_the_next_context_starts_at_rest() {
    let mut cell = Cell::new(StreamConfig::default());
    cell.trajectory(&big_move());
    cell.cycles(400);
    let moving_at = cell.robot_deg;
    // silence for 0.6 s (> 125 cycles of 4 ms)
    assert!(!cell.bridge.idle(cell.now + Duration::from_millis(200)));
    assert!(cell.bridge.idle(cell.now + Duration::from_millis(600)));
    let r = cell.sup.on_robot_lost();
    assert_eq!(r.level, Level::Error);
    assert_eq!(cell.snap().state, SessionState::WaitingForRobot);
    // the controller stopped its axes where they were; a new RSI context starts there
    cell.now += Duration::from_millis(600);
    cell.commanded.clear();
    cell.cycles(20);
    let s = cell.bridge.session();
    // (the packet carries the pose to 6 decimals)
    let near = |a: [f64; 6], b: [f64; 6]| (0..6).all(|i| (a[i] - b[i]).abs() < 1e-5);
    assert!(near(s.start_deg().unwrap(), moving_at));
    assert_eq!(s.correction_deg(), [0.0; 6]);
    assert_eq!(s.state(), SessionState::Holding);
    assert!(cell.commanded.iter().all(|q| near(*q, moving_at)));
    assert_eq!(cell.bridge.link().robot_losses, 1);
}
