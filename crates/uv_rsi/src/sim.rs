//! A robot-side RSI simulator and a loopback driver that runs it against a [`Session`] over
//! real UDP sockets. Loopback only: every address must be `127.0.0.1` (or another loopback
//! address); anything else is refused.
//!
//! The simulator behaves like the controller as far as timing goes: it sends `<Rob>` every
//! cycle on a real clock, expects the reply carrying that packet's IPOC before it sends the
//! next one, and counts a cycle as late when that reply does not arrive in time — judged by
//! the kernel's receive timestamp of the reply, not by when this process got round to
//! reading it (see [`run_simulator`]). Replies with another IPOC, or that came after the
//! deadline, are counted as stale and ignored. It stops, as the controller does, once
//! `late_limit` cycles were late. Motion is ideal: the next packet's `AIPos` is the start
//! pose plus the last accepted correction.
//!
//! A real controller's clock never falls behind; this one runs as an ordinary process and can
//! be descheduled (a virtual machine's vCPU stalls for tens of milliseconds at times). When
//! its own send is more than [`OVERRUN_FRACTION`] of a cycle behind schedule, it does not
//! burst the missed packets back to back — each would be judged "late" microseconds after it
//! went out, which is the simulator's failure, not the PC's — but re-anchors its schedule so
//! that the PC again has a full cycle from the actual send, and counts a `clock_overrun`.
//! `late_replies` therefore counts only cycles in which the PC had at least
//! (1 − [`OVERRUN_FRACTION`]) of a cycle and its answer did not reach the robot's socket.

use crate::protocol::{write_robot_packet, Reply, ReplyFrame};
use crate::session::{LoadReport, Session, SessionState, Trajectory};
use crate::RsiError;
use nix::errno::Errno;
use nix::sys::socket::{recvmsg, setsockopt, sockopt, ControlMessageOwned, MsgFlags, SockaddrIn};
use nix::sys::time::TimeSpec;
use serde::Serialize;
use std::io::IoSliceMut;
use std::net::{SocketAddr, UdpSocket};
use std::os::fd::AsRawFd;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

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
    /// Fault injection for tests: after sending packet `n` (0-based), the clock thread
    /// sleeps this many extra seconds, as a descheduled simulator would.
    pub inject_clock_stall: Option<(u64, f64)>,
}

/// Fraction of a cycle the simulator's own send may lag its schedule before it counts a
/// clock overrun and re-anchors (module docs).
pub const OVERRUN_FRACTION: f64 = 0.1;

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
            inject_clock_stall: None,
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
    /// Round trip seen by the robot (send → kernel arrival of the matching reply), µs:
    /// median, 99th, 99.9th percentile and maximum over the answered cycles.
    pub rtt_p50_us: f64,
    pub rtt_p99_us: f64,
    pub rtt_p999_us: f64,
    pub rtt_max_us: f64,
    /// Cycles the simulator itself sent more than [`OVERRUN_FRACTION`] of a cycle behind
    /// its schedule (it was descheduled); each re-anchored the schedule (module docs).
    pub clock_overruns: u64,
    /// Late cycles closed at one of those overruns: the simulator itself was descheduled
    /// through the deadline, so the whole host most likely was (on a VM, a vCPU stall) and
    /// the PC could not have answered either. `late_replies − late_at_clock_overruns` are
    /// the late cycles during which the simulator kept time.
    pub late_at_clock_overruns: u64,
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

/// The wall-clock time of the monotonic instant `t` (kernel receive timestamps are
/// wall-clock).
fn wall_time_of(t: Instant) -> SystemTime {
    let (now, wall) = (Instant::now(), SystemTime::now());
    if t <= now {
        wall - (now - t)
    } else {
        wall + (t - now)
    }
}

/// Ask the kernel to stamp every datagram `socket` receives with its arrival time.
pub(crate) fn enable_receive_timestamps(socket: &UdpSocket) -> Result<(), RsiError> {
    setsockopt(socket, sockopt::ReceiveTimestampns, &true).map_err(|e| RsiError::Io {
        context: "SO_TIMESTAMPNS",
        kind: std::io::Error::from(e).kind(),
    })
}

/// One datagram as the kernel received it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Received {
    pub(crate) len: usize,
    /// The sender (IPv4; `None` for anything else).
    pub(crate) from: Option<SocketAddr>,
    /// The kernel's arrival time (the time of the read, should the stamp be missing).
    pub(crate) at: SystemTime,
}

/// Read one datagram with its kernel receive timestamp (`enable_receive_timestamps` first).
/// `flags` = `MSG_DONTWAIT` takes only what is queued; without it the socket's read timeout
/// applies. `None` when nothing came (queue empty or timeout).
pub(crate) fn receive_stamped(
    socket: &UdpSocket,
    rx: &mut [u8],
    cmsg: &mut [u8],
    flags: MsgFlags,
    context: &'static str,
) -> Result<Option<Received>, RsiError> {
    loop {
        let mut iov = [IoSliceMut::new(rx)];
        let msg = match recvmsg::<SockaddrIn>(socket.as_raw_fd(), &mut iov, Some(&mut *cmsg), flags)
        {
            Ok(m) => m,
            Err(Errno::EAGAIN) => return Ok(None),
            Err(Errno::EINTR) => continue,
            // Linux reports an earlier ICMP port-unreachable here; the peer is not up yet.
            Err(Errno::ECONNREFUSED) => continue,
            Err(e) => {
                return Err(RsiError::Io {
                    context,
                    kind: std::io::Error::from(e).kind(),
                })
            }
        };
        let mut at = None;
        if let Ok(cmsgs) = msg.cmsgs() {
            for c in cmsgs {
                if let ControlMessageOwned::ScmTimestampns(ts) = c {
                    let secs = u64::try_from(ts.tv_sec()).unwrap_or(0);
                    let nanos = u32::try_from(ts.tv_nsec()).unwrap_or(0);
                    at = Some(UNIX_EPOCH + Duration::new(secs, nanos));
                }
            }
        }
        return Ok(Some(Received {
            len: msg.bytes,
            from: msg
                .address
                .map(|a| SocketAddr::V4(std::net::SocketAddrV4::from(a))),
            at: at.unwrap_or_else(SystemTime::now),
        }));
    }
}

/// Run the robot side on `socket` (already bound to a loopback address) until `max_cycles`,
/// the late limit, or `done` is set.
///
/// One thread keeps the clock: it sleeps until each send time, then takes every reply
/// queued on the socket and judges each by the *kernel's* arrival timestamp
/// (`SO_TIMESTAMPNS`) against that send time, applies the accepted correction and sends the
/// next packet. So a reply that reached the robot's socket in time counts as in time even
/// when this process was descheduled and read it late, as a controller with its own
/// real-time receive path would. Socket read timeouts are not used for timing: on Linux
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
    enable_receive_timestamps(socket)?;
    let mut robot = SimRobot::new(config, socket);
    loop {
        let (send_at, overran) = robot.wait_for_send_time();
        // Close the previous cycle: which replies reached the socket before this send time?
        let deadline = wall_time_of(send_at);
        let answer = robot.take_answer(deadline)?;
        if robot.k > 0 && robot.close_cycle(answer, overran) {
            break;
        }
        if robot.k >= config.max_cycles || done.load(Ordering::Acquire) {
            break;
        }
        robot.send_next()?;
    }
    Ok(robot.into_stats())
}

/// The simulated robot between cycles for [`run_simulator`]: its clock's schedule, the
/// packet in flight, the correction its axes hold, and what it counted. Every buffer is
/// allocated up front, so a cycle does not allocate.
struct SimRobot<'s> {
    config: &'s SimConfig,
    socket: &'s UdpSocket,
    /// The cycle period.
    cycle: Duration,
    /// The cycle period in whole milliseconds (the IPOC step).
    cycle_ms: u64,
    /// How far a send may lag its schedule before it counts as a clock overrun.
    overrun: Duration,
    stats: SimStats,
    /// The correction last accepted, degrees.
    correction_deg: [f64; 6],
    /// The outgoing packet.
    packet: Vec<u8>,
    /// The incoming datagram.
    rx: [u8; 4096],
    /// Room for the kernel's receive timestamp.
    cmsg: Vec<u8>,
    /// Round trip per answered cycle, ns (at most its reserved capacity).
    rtt_ns: Vec<u32>,
    /// The packet in flight: its IPOC and when it went out (wall clock).
    in_flight: Option<(u64, SystemTime)>,
    /// The schedule: packet k goes out at anchor + (k − anchor_k) cycles.
    anchor: Instant,
    anchor_k: u64,
    /// The next packet's number (0-based).
    k: u64,
}

impl<'s> SimRobot<'s> {
    /// At rest at `config.start_q_deg`, packet 0 due now.
    fn new(config: &'s SimConfig, socket: &'s UdpSocket) -> SimRobot<'s> {
        let cycle = Duration::from_secs_f64(config.cycle_s);
        let cycle_ms = (config.cycle_s * 1000.0).round().max(1.0) as u64;
        let overrun = cycle.mul_f64(OVERRUN_FRACTION);
        let stats = SimStats {
            final_q_deg: config.start_q_deg,
            ..SimStats::default()
        };
        let packet = Vec::with_capacity(1024);
        let cmsg = nix::cmsg_space!(TimeSpec);
        let rtt_ns =
            Vec::with_capacity(usize::try_from(config.max_cycles).unwrap_or(0).min(1 << 24));
        SimRobot {
            config,
            socket,
            cycle,
            cycle_ms,
            overrun,
            stats,
            correction_deg: [0.0; 6],
            packet,
            rx: [0u8; 4096],
            cmsg,
            rtt_ns,
            in_flight: None,
            anchor: Instant::now(),
            anchor_k: 0,
            k: 0,
        }
    }

    /// Sleep until packet `k`'s send time and return it, with whether the wake-up lagged it
    /// by more than [`OVERRUN_FRACTION`] of a cycle; such an overrun re-anchors the
    /// schedule at the wake-up, which becomes the send time (module docs).
    fn wait_for_send_time(&mut self) -> (Instant, bool) {
        let mut send_at =
            self.anchor + self.cycle * u32::try_from(self.k - self.anchor_k).unwrap_or(u32::MAX);
        sleep_until(send_at);
        let woke = Instant::now();
        let lag = woke.saturating_duration_since(send_at);
        self.stats.max_send_lag_us = self.stats.max_send_lag_us.max(lag.as_micros() as u64);
        let overran = lag > self.overrun && self.k > 0;
        if overran {
            // Descheduled: the packet in flight had more than a cycle; judge it now, and
            // give the next packets their full cycles again instead of bursting them.
            self.stats.clock_overruns += 1;
            self.anchor = woke;
            self.anchor_k = self.k;
            send_at = woke;
        }
        (send_at, overran)
    }

    /// Take every reply queued on the socket: the first that carries the in-flight IPOC
    /// and reached the socket by `deadline` is the answer (its correction, degrees, and
    /// its round trip recorded); the others are counted stale or malformed.
    fn take_answer(&mut self, deadline: SystemTime) -> Result<Option<[f64; 6]>, RsiError> {
        let mut answer = None;
        while let Some(Received { len, at, .. }) = receive_stamped(
            self.socket,
            &mut self.rx,
            &mut self.cmsg,
            MsgFlags::MSG_DONTWAIT,
            "simulator recv",
        )? {
            let parsed = self
                .rx
                .get(..len)
                .map(|b| ReplyFrame::parse(b, &self.config.correction_element, None));
            match (parsed, self.in_flight) {
                (Some(Ok(r)), Some((ipoc, sent)))
                    if r.ipoc == ipoc && answer.is_none() && at <= deadline =>
                {
                    answer = Some(r.correction_deg);
                    let ns = at.duration_since(sent).unwrap_or_default().as_nanos();
                    if self.rtt_ns.len() < self.rtt_ns.capacity() {
                        self.rtt_ns.push(u32::try_from(ns).unwrap_or(u32::MAX));
                    }
                }
                // another IPOC, a second answer, or one that came after the deadline
                (Some(Ok(_)), _) => self.stats.stale_replies += 1,
                _ => self.stats.malformed_replies += 1,
            }
        }
        Ok(answer)
    }

    /// Close the cycle of the packet in flight with its `answer`: move the axes by it
    /// (clamped to the controller's range), or count the cycle late (`overran`: at a clock
    /// overrun). True when the late limit stops the robot.
    fn close_cycle(&mut self, answer: Option<[f64; 6]>, overran: bool) -> bool {
        match answer {
            Some(c) => {
                self.accept(c);
                false
            }
            None => {
                self.stats.late_replies += 1;
                if overran {
                    self.stats.late_at_clock_overruns += 1;
                }
                if self.stats.late_replies >= self.config.late_limit {
                    self.stats.stopped_by_late_limit = true;
                    return true;
                }
                false
            }
        }
    }

    /// Apply the answered correction `c` (degrees): clamp it to the controller's range,
    /// track the largest step, and move the ideal axes there.
    fn accept(&mut self, mut c: [f64; 6]) {
        for (v, range) in c.iter_mut().zip(self.config.correction_range_deg) {
            if v.abs() > range {
                self.stats.range_violations += 1;
                *v = v.clamp(-range, range);
            }
        }
        for i in 0..6 {
            let step = (c[i] - self.correction_deg[i]).abs();
            self.stats.max_step_deg[i] = self.stats.max_step_deg[i].max(step);
        }
        self.correction_deg = c;
        // Ideal axes: the robot is where it was told to be by the next cycle.
        self.stats.final_q_deg = std::array::from_fn(|i| self.config.start_q_deg[i] + c[i]);
    }

    /// Write packet `k` (corrupted when it is one of `malformed_every`), send it, and
    /// stall the clock after it when the fault injection says so.
    fn send_next(&mut self) -> Result<(), RsiError> {
        let config = self.config;
        let k = self.k;
        let ipoc = config.ipoc_start + k * self.cycle_ms;
        let commanded: [f64; 6] =
            std::array::from_fn(|i| config.start_q_deg[i] + self.correction_deg[i]);
        write_robot_packet(
            &mut self.packet,
            &self.stats.final_q_deg,
            &commanded,
            self.stats.late_replies,
            ipoc,
        )?;
        if config
            .malformed_every
            .is_some_and(|n| n > 0 && (k + 1) % n == 0)
        {
            corrupt(&mut self.packet);
            self.stats.injected_malformed += 1;
        }
        let sent = SystemTime::now();
        self.socket
            .send_to(&self.packet, config.pc_addr)
            .map_err(|e| RsiError::io("simulator send", &e))?;
        self.in_flight = Some((ipoc, sent));
        self.stats.cycles += 1;
        if let Some((n, stall_s)) = config.inject_clock_stall {
            if n == k {
                std::thread::sleep(Duration::from_secs_f64(stall_s.max(0.0)));
            }
        }
        self.k += 1;
        Ok(())
    }

    /// The statistics, with the round-trip percentiles.
    fn into_stats(self) -> SimStats {
        let mut stats = self.stats;
        (
            stats.rtt_p50_us,
            stats.rtt_p99_us,
            stats.rtt_p999_us,
            stats.rtt_max_us,
        ) = latency_percentiles_us(&self.rtt_ns);
        stats
    }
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
    /// Fault injection for tests: [`SimConfig::inject_clock_stall`].
    pub inject_clock_stall: Option<(u64, f64)>,
    /// Pin the simulator thread to this CPU (so it does not share the bridge's core).
    pub sim_cpu: Option<usize>,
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
            inject_clock_stall: None,
            sim_cpu: None,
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
    /// Per answered cycle: from the packet's kernel arrival to `send` returning
    /// ([`ServeReport::arrival_to_send_ns`]).
    pub arrival_to_send_ns: Vec<u32>,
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
        inject_clock_stall: config.inject_clock_stall,
        ..SimConfig::new(pc_addr, config.start_q_deg)
    };
    let done = Arc::new(AtomicBool::new(false));
    let done_sim = Arc::clone(&done);
    let sim_cpu = config.sim_cpu;
    let sim = std::thread::Builder::new()
        .name("rsi-sim".into())
        .spawn(move || {
            if let Some(cpu) = sim_cpu {
                let mut set = nix::sched::CpuSet::new();
                if set.set(cpu).is_ok() {
                    let _ = nix::sched::sched_setaffinity(nix::unistd::Pid::from_raw(0), &set);
                }
            }
            run_simulator(&sim_config, &robot, &done_sim)
        })
        .map_err(|e| RsiError::io("spawn the simulator thread", &e))?;

    let result = serve_session(session, &pc, trajectory, config, &done, || {
        sim.is_finished()
    });
    done.store(true, Ordering::Release);
    let sim_stats = sim.join().map_err(|_| RsiError::SimulatorThread)??;
    let ServeReport {
        latency_ns,
        arrival_to_send_ns,
        load,
        ..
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
        arrival_to_send_ns,
        load,
        final_state: session.state(),
    })
}

/// What [`serve_session`] measured on the PC side.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ServeReport {
    /// Per answered cycle: nanoseconds from `recv` returning to `send` returning.
    pub latency_ns: Vec<u32>,
    /// Per answered cycle: nanoseconds from the packet's arrival at the PC's socket (kernel
    /// timestamp) to `send` returning — `latency_ns` plus the time the packet waited for
    /// the PC thread to be scheduled.
    pub arrival_to_send_ns: Vec<u32>,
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
    let mut log = LatencyLog::with_capacity(config.max_cycles);
    enable_receive_timestamps(pc)?;
    let mut cmsg = nix::cmsg_space!(TimeSpec);
    let mut reply = Reply::default();
    let mut rx = [0u8; 4096];
    let mut progress = ServeProgress::new(trajectory);
    loop {
        let Some(Received { len, from, at }) =
            receive_stamped(pc, &mut rx, &mut cmsg, MsgFlags::empty(), "PC recv")?
        else {
            if peer_finished() {
                break;
            }
            continue;
        };
        let t_rx = Instant::now();
        let Some(from) = from.filter(|a| a.ip().is_loopback()) else {
            continue;
        };
        let packet = rx.get(..len).unwrap_or(&[]);
        // A malformed frame is answered by holding inside update_packet; an unanswerable one
        // is just counted there.
        let _status = session.update_packet(packet, &mut reply);
        if !reply.is_empty() {
            pc.send_to(reply.as_bytes(), from)
                .map_err(|e| RsiError::io("PC send", &e))?;
            log.record(t_rx, at);
        }
        progress.after_cycle(session, config, done)?;
    }
    Ok(ServeReport {
        latency_ns: log.latency_ns,
        arrival_to_send_ns: log.arrival_to_send_ns,
        load: progress.load,
        received: progress.answered,
    })
}

/// [`serve_session`]'s per-answer latencies, reserved up front so that recording one
/// does not allocate (answers beyond the capacity are not recorded).
struct LatencyLog {
    /// From `recv` returning to `send` returning, ns.
    latency_ns: Vec<u32>,
    /// From the packet's kernel arrival to `send` returning, ns.
    arrival_to_send_ns: Vec<u32>,
}

impl LatencyLog {
    /// Room for `max_cycles` answers (at most 2²⁴).
    fn with_capacity(max_cycles: u64) -> LatencyLog {
        let latency_ns = Vec::with_capacity(usize::try_from(max_cycles).unwrap_or(0).min(1 << 24));
        let arrival_to_send_ns = Vec::with_capacity(latency_ns.capacity());
        LatencyLog {
            latency_ns,
            arrival_to_send_ns,
        }
    }

    /// Record the answer just sent to the packet read at `t_rx` that reached the socket at
    /// `arrival` (kernel timestamp).
    fn record(&mut self, t_rx: Instant, arrival: SystemTime) {
        let ns = t_rx.elapsed().as_nanos();
        let queued_ns = SystemTime::now()
            .duration_since(arrival)
            .unwrap_or_default()
            .as_nanos();
        if self.latency_ns.len() < self.latency_ns.capacity() {
            self.latency_ns.push(u32::try_from(ns).unwrap_or(u32::MAX));
            self.arrival_to_send_ns
                .push(u32::try_from(queued_ns).unwrap_or(u32::MAX));
        }
    }
}

/// [`serve_session`]'s bookkeeping between cycles: the trajectory still to load, the
/// load's report, and the cycles answered and rested.
struct ServeProgress<'t> {
    pending: Option<&'t Trajectory>,
    load: Option<LoadReport>,
    answered: u64,
    settled: u64,
}

impl<'t> ServeProgress<'t> {
    /// Nothing answered yet, `trajectory` (if any) still to load.
    fn new(trajectory: Option<&'t Trajectory>) -> ServeProgress<'t> {
        ServeProgress {
            pending: trajectory,
            load: None,
            answered: 0,
            settled: 0,
        }
    }

    /// Count the packet just handled, then between cycles: load the trajectory when due,
    /// request the stop when due, and set `done` once the session has rested for
    /// `config.settle_cycles`.
    fn after_cycle(
        &mut self,
        session: &mut Session,
        config: &LoopbackConfig,
        done: &AtomicBool,
    ) -> Result<(), RsiError> {
        self.answered += 1;
        if self.answered >= config.hold_cycles_before_load.max(1) {
            if let Some(t) = self.pending.take() {
                self.load = Some(session.load_trajectory(t)?);
            }
        }
        if config.stop_after_cycles == Some(self.answered) {
            session.request_stop();
        }
        let resting = matches!(
            session.state(),
            SessionState::Finished | SessionState::Stopped
        ) || (self.pending.is_none()
            && self.load.is_none()
            && session.state() == SessionState::Holding);
        if resting {
            self.settled += 1;
            if self.settled >= config.settle_cycles {
                done.store(true, Ordering::Release);
            }
        }
        Ok(())
    }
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
