//! A robot-side RSI simulator and a loopback driver that runs it against a [`Session`] over
//! real UDP sockets. Loopback only: every address must be `127.0.0.1` (or another loopback
//! address); anything else is refused.
//!
//! The simulator behaves like the controller as far as timing goes: it sends `<Rob>` every
//! cycle on a real clock, expects the reply carrying that packet's IPOC before it sends the
//! next one, and counts a cycle as late when that reply does not arrive in time. Replies with
//! another IPOC are counted as stale and ignored. It stops, as the controller does, once
//! `late_limit` cycles were late. Motion is ideal: the next packet's `AIPos` is the start
//! pose plus the last accepted correction.

use crate::protocol::{write_robot_packet, Reply, ReplyFrame};
use crate::session::{LoadReport, Session, SessionState, Trajectory};
use crate::RsiError;
use serde::Serialize;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Simulator parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Where the PC (the session) listens. Must be a loopback address.
    pub pc_addr: SocketAddr,
    /// Cycle period in seconds (0.004 or 0.012).
    pub cycle_s: f64,
    /// The robot's pose at the start, degrees.
    pub start_q_deg: [f64; 6],
    /// Stop after this many cycles.
    pub max_cycles: u64,
    /// Stop once this many cycles were late (the controller's limit, about 100).
    pub late_limit: u64,
    /// Correction element of the replies (`AK`).
    pub correction_element: String,
    /// The controller's correction range per axis, degrees: larger corrections are clamped
    /// and counted.
    pub correction_range_deg: [f64; 6],
    /// Every `n`th packet is sent corrupted (AIPos A1 replaced by garbage), IPOC intact.
    pub malformed_every: Option<u64>,
    /// The first IPOC.
    pub ipoc_start: u64,
}

impl SimConfig {
    /// Defaults: 4 ms, 1000 cycles, late limit 100, `AK`, ±90°.
    pub fn new(pc_addr: SocketAddr, start_q_deg: [f64; 6]) -> SimConfig {
        SimConfig {
            pc_addr,
            cycle_s: 0.004,
            start_q_deg,
            max_cycles: 1000,
            late_limit: 100,
            correction_element: "AK".to_owned(),
            correction_range_deg: [90.0; 6],
            malformed_every: None,
            ipoc_start: 1_000,
        }
    }
}

/// What the simulator saw.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct SimStats {
    /// Packets sent.
    pub cycles: u64,
    /// Cycles whose reply (with that packet's IPOC) did not arrive before the next cycle.
    pub late_replies: u64,
    /// Replies carrying another IPOC (ignored).
    pub stale_replies: u64,
    /// Replies that did not parse.
    pub malformed_replies: u64,
    /// Packets deliberately sent corrupted.
    pub injected_malformed: u64,
    /// Corrections outside the controller's range (clamped).
    pub range_violations: u64,
    /// Largest change of the correction between consecutive cycles per axis, degrees.
    pub max_step_deg: [f64; 6],
    /// Final robot pose, degrees.
    pub final_q_deg: [f64; 6],
    /// True when the late limit stopped the robot.
    pub stopped_by_late_limit: bool,
    /// Largest lateness of the simulator's own sends behind the clock, microseconds.
    pub max_send_lag_us: u64,
    /// Round trip seen by the robot (send → matching reply received), microseconds:
    /// median, 99th, 99.9th percentile and maximum over the answered cycles.
    pub rtt_p50_us: f64,
    pub rtt_p99_us: f64,
    pub rtt_p999_us: f64,
    pub rtt_max_us: f64,
}

fn check_loopback(addr: &SocketAddr) -> Result<(), RsiError> {
    if addr.ip().is_loopback() {
        Ok(())
    } else {
        Err(RsiError::Io {
            context: "the simulator only talks to loopback addresses",
            kind: std::io::ErrorKind::AddrNotAvailable,
        })
    }
}

fn sleep_until(deadline: Instant) {
    let now = Instant::now();
    if deadline > now {
        std::thread::sleep(deadline - now);
    }
}

/// Replies as the receiver thread hands them to the clock thread.
#[derive(Debug, Default)]
struct Inbox {
    /// The IPOC of the packet whose reply is awaited now.
    current_ipoc: u64,
    /// The correction of the reply to `current_ipoc`, once it arrived.
    answer_deg: Option<[f64; 6]>,
    stale_replies: u64,
    malformed_replies: u64,
    /// When the packet with `current_ipoc` was sent.
    sent_at: Option<Instant>,
    /// Round trips of the accepted replies, nanoseconds.
    rtt_ns: Vec<u32>,
}

fn lock(inbox: &Mutex<Inbox>) -> std::sync::MutexGuard<'_, Inbox> {
    // A poisoned lock only means the other simulator thread panicked; the data is plain.
    inbox
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Run the robot side on `socket` (already bound to a loopback address) until `max_cycles`,
/// the late limit, or `done` is set.
///
/// Two threads: this one keeps the clock (it sleeps until each send time, decides whether
/// the previous packet was answered, applies the correction and sends), a second one blocks
/// in `recv` and files each reply. Socket read timeouts are not used for timing: on Linux
/// they round up to the scheduler tick (4 ms at HZ=250), a whole RSI cycle.
pub fn run_simulator(
    config: &SimConfig,
    socket: &UdpSocket,
    done: &AtomicBool,
) -> Result<SimStats, RsiError> {
    check_loopback(&config.pc_addr)?;
    let local = socket
        .local_addr()
        .map_err(|e| RsiError::io("simulator local_addr", &e))?;
    check_loopback(&local)?;
    let rx_socket = socket
        .try_clone()
        .map_err(|e| RsiError::io("simulator socket clone", &e))?;
    rx_socket
        .set_read_timeout(Some(Duration::from_millis(20)))
        .map_err(|e| RsiError::io("simulator set_read_timeout", &e))?;
    let inbox = Mutex::new(Inbox {
        current_ipoc: u64::MAX,
        ..Inbox::default()
    });
    let finished = AtomicBool::new(false);
    let correction_element = config.correction_element.as_str();
    std::thread::scope(|scope| {
        let receiver = scope.spawn(|| receive(&rx_socket, &inbox, &finished, correction_element));
        let result = clock(config, socket, &inbox, done);
        finished.store(true, Ordering::Release);
        let received = receiver.join().map_err(|_| RsiError::SimulatorThread)?;
        let mut stats = result?;
        received?;
        let inbox = lock(&inbox);
        stats.stale_replies = inbox.stale_replies;
        stats.malformed_replies = inbox.malformed_replies;
        (
            stats.rtt_p50_us,
            stats.rtt_p99_us,
            stats.rtt_p999_us,
            stats.rtt_max_us,
        ) = latency_percentiles_us(&inbox.rtt_ns);
        Ok(stats)
    })
}

fn receive(
    socket: &UdpSocket,
    inbox: &Mutex<Inbox>,
    finished: &AtomicBool,
    correction_element: &str,
) -> Result<(), RsiError> {
    let mut rx = [0u8; 4096];
    while !finished.load(Ordering::Acquire) {
        let n = match socket.recv_from(&mut rx) {
            Ok((n, _)) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                continue
            }
            // Linux reports an earlier ICMP port-unreachable here; the PC is not up yet.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => continue,
            Err(e) => return Err(RsiError::io("simulator recv", &e)),
        };
        let parsed = rx
            .get(..n)
            .map(|b| ReplyFrame::parse(b, correction_element, None));
        let mut inbox = lock(inbox);
        match parsed {
            Some(Ok(r)) if r.ipoc == inbox.current_ipoc && inbox.answer_deg.is_none() => {
                inbox.answer_deg = Some(r.correction_deg);
                if let Some(sent) = inbox.sent_at {
                    let ns = u32::try_from(sent.elapsed().as_nanos()).unwrap_or(u32::MAX);
                    inbox.rtt_ns.push(ns);
                }
            }
            Some(Ok(_)) => inbox.stale_replies += 1,
            _ => inbox.malformed_replies += 1,
        }
    }
    Ok(())
}

fn clock(
    config: &SimConfig,
    socket: &UdpSocket,
    inbox: &Mutex<Inbox>,
    done: &AtomicBool,
) -> Result<SimStats, RsiError> {
    let cycle = Duration::from_secs_f64(config.cycle_s);
    let cycle_ms = (config.cycle_s * 1000.0).round().max(1.0) as u64;
    let mut stats = SimStats {
        final_q_deg: config.start_q_deg,
        ..SimStats::default()
    };
    let mut correction_deg = [0.0; 6];
    let mut packet = Vec::with_capacity(1024);
    let t0 = Instant::now();
    let mut k: u64 = 0;
    loop {
        let send_at = t0 + cycle * u32::try_from(k).unwrap_or(u32::MAX);
        sleep_until(send_at);
        let lag = Instant::now().saturating_duration_since(send_at);
        stats.max_send_lag_us = stats.max_send_lag_us.max(lag.as_micros() as u64);
        let ipoc = config.ipoc_start + k * cycle_ms;
        // Close the previous cycle: was its reply in?
        let answer = {
            let mut inbox = lock(inbox);
            let a = inbox.answer_deg.take();
            inbox.current_ipoc = ipoc;
            a
        };
        if k > 0 {
            match answer {
                Some(mut c) => {
                    for (v, range) in c.iter_mut().zip(config.correction_range_deg) {
                        if v.abs() > range {
                            stats.range_violations += 1;
                            *v = v.clamp(-range, range);
                        }
                    }
                    for i in 0..6 {
                        let step = (c[i] - correction_deg[i]).abs();
                        stats.max_step_deg[i] = stats.max_step_deg[i].max(step);
                    }
                    correction_deg = c;
                    // Ideal axes: the robot is where it was told to be by the next cycle.
                    stats.final_q_deg = std::array::from_fn(|i| config.start_q_deg[i] + c[i]);
                }
                None => {
                    stats.late_replies += 1;
                    if stats.late_replies >= config.late_limit {
                        stats.stopped_by_late_limit = true;
                        break;
                    }
                }
            }
        }
        if k >= config.max_cycles || done.load(Ordering::Acquire) {
            break;
        }
        let commanded: [f64; 6] =
            std::array::from_fn(|i| config.start_q_deg[i] + correction_deg[i]);
        write_robot_packet(
            &mut packet,
            &stats.final_q_deg,
            &commanded,
            stats.late_replies,
            ipoc,
        )?;
        if config
            .malformed_every
            .is_some_and(|n| n > 0 && (k + 1) % n == 0)
        {
            corrupt(&mut packet);
            stats.injected_malformed += 1;
        }
        lock(inbox).sent_at = Some(Instant::now());
        socket
            .send_to(&packet, config.pc_addr)
            .map_err(|e| RsiError::io("simulator send", &e))?;
        stats.cycles += 1;
        k += 1;
    }
    Ok(stats)
}

/// Replace the value of AIPos A1 with garbage, keeping the IPOC readable.
fn corrupt(packet: &mut [u8]) {
    const KEY: &[u8] = b"A1=\"";
    if let Some(p) = packet.windows(KEY.len()).position(|w| w == KEY) {
        if let Some(b) = packet.get_mut(p + KEY.len()) {
            *b = b'#';
        }
    }
}

/// Loopback run parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopbackConfig {
    /// The simulated robot's start pose, degrees.
    pub start_q_deg: [f64; 6],
    /// Upper bound on cycles.
    pub max_cycles: u64,
    /// Cycles to keep holding after the session finished or stopped before ending.
    pub settle_cycles: u64,
    /// Cycles to run without a trajectory (after the first frame, before loading).
    pub hold_cycles_before_load: u64,
    /// Request a stop after this many cycles.
    pub stop_after_cycles: Option<u64>,
    /// Every `n`th robot packet is corrupted.
    pub malformed_every: Option<u64>,
    /// The controller's late limit.
    pub late_limit: u64,
}

impl LoopbackConfig {
    /// Defaults: up to 10 000 cycles, 25 settle cycles, 10 hold cycles, late limit 100.
    pub fn new(start_q_deg: [f64; 6]) -> LoopbackConfig {
        LoopbackConfig {
            start_q_deg,
            max_cycles: 10_000,
            settle_cycles: 25,
            hold_cycles_before_load: 10,
            stop_after_cycles: None,
            malformed_every: None,
            late_limit: 100,
        }
    }
}

/// The summary printed by `uv_print stream`. The JSON key names are a CLI contract.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoopbackSummary {
    /// Packets the robot sent.
    pub cycles: u64,
    /// Cycles the robot counted late.
    pub late_replies: u64,
    /// Robot packets the session found malformed.
    pub malformed_frames: u64,
    /// Largest per-cycle change of the correction per axis as the robot received it, degrees.
    pub max_step_deg: [f64; 6],
    /// Robot's final pose minus the trajectory's last point (or the start pose without a
    /// trajectory), per axis, degrees.
    pub final_error_deg: [f64; 6],
}

/// Everything a loopback run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopbackReport {
    pub summary: LoopbackSummary,
    pub sim: SimStats,
    /// Per answered cycle: nanoseconds from `recv` returning to `send` returning.
    pub latency_ns: Vec<u32>,
    pub load: Option<LoadReport>,
    /// The session's final state.
    pub final_state: SessionState,
}

/// Run the simulator on its own thread against `session` over UDP on 127.0.0.1, loading
/// `trajectory` (if any) after `hold_cycles_before_load` cycles, and summarise.
pub fn run_loopback(
    session: &mut Session,
    trajectory: Option<&Trajectory>,
    config: &LoopbackConfig,
) -> Result<LoopbackReport, RsiError> {
    let pc = UdpSocket::bind("127.0.0.1:0").map_err(|e| RsiError::io("bind the PC socket", &e))?;
    let robot =
        UdpSocket::bind("127.0.0.1:0").map_err(|e| RsiError::io("bind the robot socket", &e))?;
    let pc_addr = pc
        .local_addr()
        .map_err(|e| RsiError::io("PC local_addr", &e))?;
    let sim_config = SimConfig {
        cycle_s: session.config().cycle_s,
        max_cycles: config.max_cycles,
        late_limit: config.late_limit,
        correction_element: session.config().reply.correction_element.clone(),
        correction_range_deg: session.config().correction_range_deg,
        malformed_every: config.malformed_every,
        ..SimConfig::new(pc_addr, config.start_q_deg)
    };
    let done = Arc::new(AtomicBool::new(false));
    let done_sim = Arc::clone(&done);
    let sim = std::thread::Builder::new()
        .name("rsi-sim".into())
        .spawn(move || run_simulator(&sim_config, &robot, &done_sim))
        .map_err(|e| RsiError::io("spawn the simulator thread", &e))?;

    let result = serve_session(session, &pc, trajectory, config, &done, || {
        sim.is_finished()
    });
    done.store(true, Ordering::Release);
    let sim_stats = sim.join().map_err(|_| RsiError::SimulatorThread)??;
    let ServeReport {
        latency_ns, load, ..
    } = result?;

    let target_deg = match trajectory.and_then(|t| t.points.last()) {
        Some(p) => p.q_rad.map(f64::to_degrees),
        None => config.start_q_deg,
    };
    let summary = LoopbackSummary {
        cycles: sim_stats.cycles,
        late_replies: sim_stats.late_replies,
        malformed_frames: session.counters().malformed_frames,
        max_step_deg: sim_stats.max_step_deg,
        final_error_deg: std::array::from_fn(|i| sim_stats.final_q_deg[i] - target_deg[i]),
    };
    Ok(LoopbackReport {
        summary,
        sim: sim_stats,
        latency_ns,
        load,
        final_state: session.state(),
    })
}

/// What [`serve_session`] measured on the PC side.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ServeReport {
    /// Per answered cycle: nanoseconds from `recv` returning to `send` returning.
    pub latency_ns: Vec<u32>,
    /// The trajectory load, when one was loaded.
    pub load: Option<LoadReport>,
    /// Packets received.
    pub received: u64,
}

/// The PC side over UDP: answer every packet on `pc` with `session`, load `trajectory` after
/// `config.hold_cycles_before_load` cycles, request a stop after `config.stop_after_cycles`,
/// and set `done` once the session has rested for `config.settle_cycles`. Returns when no
/// packet arrived for 100 ms and `peer_finished()` says the robot side has ended.
///
/// The socket must be bound to a loopback address. The per-cycle path (`recv`, `update_packet`,
/// `send`) does not allocate: the latency vector is reserved up front.
pub fn serve_session(
    session: &mut Session,
    pc: &UdpSocket,
    trajectory: Option<&Trajectory>,
    config: &LoopbackConfig,
    done: &AtomicBool,
    mut peer_finished: impl FnMut() -> bool,
) -> Result<ServeReport, RsiError> {
    let local = pc
        .local_addr()
        .map_err(|e| RsiError::io("PC local_addr", &e))?;
    check_loopback(&local)?;
    pc.set_read_timeout(Some(Duration::from_millis(100)))
        .map_err(|e| RsiError::io("PC set_read_timeout", &e))?;
    let mut latency_ns =
        Vec::with_capacity(usize::try_from(config.max_cycles).unwrap_or(0).min(1 << 24));
    let mut reply = Reply::default();
    let mut rx = [0u8; 4096];
    let mut answered: u64 = 0;
    let mut settled: u64 = 0;
    let mut pending = trajectory;
    let mut load = None;
    loop {
        let (n, from) = match pc.recv_from(&mut rx) {
            Ok(v) => v,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                if peer_finished() {
                    break;
                }
                continue;
            }
            Err(e) => return Err(RsiError::io("PC recv", &e)),
        };
        let t_rx = Instant::now();
        if !from.ip().is_loopback() {
            continue;
        }
        let packet = rx.get(..n).unwrap_or(&[]);
        // A malformed frame is answered by holding inside update_packet; an unanswerable one
        // is just counted there.
        let _status = session.update_packet(packet, &mut reply);
        if !reply.is_empty() {
            pc.send_to(reply.as_bytes(), from)
                .map_err(|e| RsiError::io("PC send", &e))?;
            let ns = t_rx.elapsed().as_nanos();
            if latency_ns.len() < latency_ns.capacity() {
                latency_ns.push(u32::try_from(ns).unwrap_or(u32::MAX));
            }
        }
        answered += 1;
        // Between cycles: load, stop, finish bookkeeping.
        if answered >= config.hold_cycles_before_load.max(1) {
            if let Some(t) = pending.take() {
                load = Some(session.load_trajectory(t)?);
            }
        }
        if config.stop_after_cycles == Some(answered) {
            session.request_stop();
        }
        let resting =
            matches!(
                session.state(),
                SessionState::Finished | SessionState::Stopped
            ) || (pending.is_none() && load.is_none() && session.state() == SessionState::Holding);
        if resting {
            settled += 1;
            if settled >= config.settle_cycles {
                done.store(true, Ordering::Release);
            }
        }
    }
    Ok(ServeReport {
        latency_ns,
        load,
        received: answered,
    })
}

/// Latency percentiles in microseconds of `latency_ns` (sorted copy), as (p50, p99, p99.9, max).
pub fn latency_percentiles_us(latency_ns: &[u32]) -> (f64, f64, f64, f64) {
    if latency_ns.is_empty() {
        return (0.0, 0.0, 0.0, 0.0);
    }
    let mut v = latency_ns.to_vec();
    v.sort_unstable();
    let pick = |p: f64| {
        let idx = ((v.len() as f64 - 1.0) * p).round() as usize;
        f64::from(v.get(idx).copied().unwrap_or(0)) / 1000.0
    };
    (pick(0.5), pick(0.99), pick(0.999), pick(1.0))
}
