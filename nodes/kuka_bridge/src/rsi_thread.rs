//! The RSI side of the node, without DDS: the socket, the cycle thread that owns the
//! [`Bridge`] (placed by `rt_priority` / `rt_cpu`), the robot simulator's thread when
//! `simulator: true`, the channels to and from them and the copy of the cycle's state the
//! node reads ([`RsiSide`]). The node's `main` only connects it to its topics; the tests in
//! `tests/rsi_thread.rs` run it against the simulator on loopback.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use uv_rsi::bridge::Event;
use uv_rsi::rt::RtError;
use uv_rsi::sim::{SimConfig, SimStats};
use uv_rsi::{
    Bridge, Intake, JointLimits, Reply, RobotAddressError, RsiError, Session, StreamConfig,
};

use crate::{apply, Level, Report, RsiCommand, RsiOutcome, Snapshot, Supervisor};

/// What the RSI side needs: where to listen, the robot (or the simulator), the stream
/// parameters, the limits and the joint names of the trajectories it takes.
#[derive(Debug, Clone)]
pub struct RsiSettings {
    /// The PC's RSI socket (`rsi_address`).
    pub rsi_address: SocketAddr,
    /// Run uv_rsi's robot simulator on loopback instead of waiting for a robot.
    pub simulator: bool,
    /// The simulator's start pose, degrees.
    pub start_joints_deg: [f64; 6],
    pub stream: StreamConfig,
    pub limits: JointLimits,
    /// The robot model's joint names, in axis order (A1 … A6).
    pub joint_names: [String; 6],
}

/// Why the RSI side could not start, or stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RsiThreadError {
    #[error("bind the RSI socket {address}: {os_error}")]
    Bind {
        address: SocketAddr,
        os_error: String,
    },
    #[error("bind the simulator's socket on loopback: {os_error}")]
    BindSimulator { os_error: String },
    #[error("RSI session: {0}")]
    Session(RsiError),
    #[error("robot_address: {0}")]
    RobotAddress(RobotAddressError),
    #[error("RSI thread: {0}")]
    Placement(RtError),
    #[error("RSI socket: {0}")]
    Socket(RsiError),
    #[error("RSI socket: {os_error}")]
    SocketIo { os_error: String },
    #[error("the RSI simulator stopped: {0}")]
    Simulator(RsiError),
    #[error("spawn the {thread} thread: {os_error}")]
    Spawn {
        thread: &'static str,
        os_error: String,
    },
    #[error("the RSI thread panicked")]
    Panicked,
}

fn socket_io(e: std::io::Error) -> RsiThreadError {
    RsiThreadError::SocketIo {
        os_error: e.to_string(),
    }
}

/// What the RSI thread tells the node.
#[derive(Debug, Clone, PartialEq)]
pub enum RsiEvent {
    /// What it did with a command.
    Outcome(RsiOutcome),
    /// The robot went silent past its timeout.
    RobotLost,
    /// The thread ended on this error (also its result).
    Failed(RsiThreadError),
}

impl RsiEvent {
    /// What the supervisor makes of it.
    pub fn report(self, supervisor: &mut Supervisor) -> Option<Report> {
        match self {
            RsiEvent::Outcome(o) => supervisor.on_outcome(&o),
            RsiEvent::RobotLost => Some(supervisor.on_robot_lost()),
            RsiEvent::Failed(e) => Some(Report {
                level: Level::Error,
                message: format!("RSI thread failed: {e}"),
            }),
        }
    }
}

/// The simulator's thread: its statistics at the end, or why it stopped.
type SimThread = JoinHandle<Result<SimStats, RsiError>>;

/// The RSI side of the node: its thread (and the simulator's), the channels to it and the
/// copy of its state the node reads.
#[derive(Debug)]
pub struct RsiSide {
    /// `None` before the thread is started and once [`RsiSide::stop`] (or the drop) has
    /// joined it.
    rsi: Option<JoinHandle<Result<(), RsiThreadError>>>,
    sim: Option<SimThread>,
    shared: Arc<Mutex<Snapshot>>,
    done: Arc<AtomicBool>,
    commands: Sender<RsiCommand>,
    events: Receiver<RsiEvent>,
    pc_address: SocketAddr,
}

impl RsiSide {
    /// Binds the RSI socket, builds the session and the bridge, starts the simulator (or
    /// waits for the robot) and the RSI thread; returns them with the node's supervisor.
    pub fn start(s: &RsiSettings) -> Result<(RsiSide, Supervisor), RsiThreadError> {
        let socket = UdpSocket::bind(s.rsi_address).map_err(|e| RsiThreadError::Bind {
            address: s.rsi_address,
            os_error: e.to_string(),
        })?;
        let pc_address = socket.local_addr().map_err(socket_io)?;
        let session_config = s.stream.session_config(s.limits);
        let session = Session::new(session_config.clone()).map_err(RsiThreadError::Session)?;
        let bridge = Bridge::new(session, &s.stream).map_err(RsiThreadError::RobotAddress)?;
        let supervisor = Supervisor::new(
            Intake::new(s.joint_names.clone(), s.limits, &s.stream),
            session_config,
            s.stream.on_new_trajectory,
        );
        let shared = Arc::new(Mutex::new(Snapshot::of(&bridge)));
        let done = Arc::new(AtomicBool::new(false));
        let (cmd_tx, cmd_rx) = mpsc::channel();
        let (ev_tx, ev_rx) = mpsc::channel();
        let sim = start_simulator_or_wait(s, pc_address, &done, ev_tx.clone())?;
        let cycle = Cycle {
            socket,
            bridge,
            commands: cmd_rx,
            events: ev_tx,
            shared: Arc::clone(&shared),
            done: Arc::clone(&done),
        };
        let mut side = RsiSide {
            rsi: None,
            sim,
            shared,
            done,
            commands: cmd_tx,
            events: ev_rx,
            pc_address,
        };
        // should the RSI thread not start, dropping `side` ends the simulator's
        side.rsi = Some(cycle.spawn(s.stream.clone())?);
        Ok((side, supervisor))
    }

    /// The PC's RSI socket address (the port the OS chose for `rsi_address` port 0).
    pub fn pc_address(&self) -> SocketAddr {
        self.pc_address
    }

    /// The RSI thread's state, at most one cycle old.
    pub fn snapshot(&self) -> Snapshot {
        *self
            .shared
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Commands for the RSI thread, applied between its cycles.
    pub fn send(&self, commands: Vec<RsiCommand>) {
        for c in commands {
            // a send fails only once the thread has ended; `is_finished` then tells the node
            let _ = self.commands.send(c);
        }
    }

    /// The RSI thread's next event, if one is waiting.
    pub fn try_event(&self) -> Option<RsiEvent> {
        self.events.try_recv().ok()
    }

    /// Has the RSI thread, or the simulator's, ended (on an error: the last event says
    /// which)?
    pub fn is_finished(&self) -> bool {
        self.rsi.as_ref().is_none_or(JoinHandle::is_finished)
            || self.sim.as_ref().is_some_and(JoinHandle::is_finished)
    }

    /// Ends both threads; the RSI thread's result, the simulator's end logged.
    pub fn stop(mut self) -> Result<(), RsiThreadError> {
        self.join()
    }

    /// Ends both threads and waits for them (nothing left to do the second time).
    fn join(&mut self) -> Result<(), RsiThreadError> {
        self.done.store(true, Ordering::Relaxed);
        let rsi_result = match self.rsi.take() {
            Some(rsi) => rsi.join().map_err(|_| RsiThreadError::Panicked),
            None => Ok(Ok(())),
        };
        if let Some(sim) = self.sim.take() {
            log_simulator_end(sim);
        }
        rsi_result?
    }
}

impl Drop for RsiSide {
    /// Without [`RsiSide::stop`] (an error or a panic on the way): both threads end all the
    /// same, and the robot is no longer answered.
    fn drop(&mut self) {
        if let Err(e) = self.join() {
            log::error!("RSI side dropped: {e}");
        }
    }
}

/// What the cycle thread owns.
struct Cycle {
    socket: UdpSocket,
    bridge: Bridge,
    commands: Receiver<RsiCommand>,
    events: Sender<RsiEvent>,
    shared: Arc<Mutex<Snapshot>>,
    done: Arc<AtomicBool>,
}

impl Cycle {
    /// The RSI thread: placed as the stream parameters say (priority, CPU), then
    /// [`Cycle::run`]; a failure is also sent as an event, so the node reports it.
    fn spawn(
        self,
        stream: StreamConfig,
    ) -> Result<JoinHandle<Result<(), RsiThreadError>>, RsiThreadError> {
        std::thread::Builder::new()
            .name("rsi".into())
            .spawn(move || {
                let events = self.events.clone();
                let result = uv_rsi::rt::apply_to_current_thread(&stream)
                    .map_err(RsiThreadError::Placement)
                    .and_then(|placed| {
                        if placed.priority.is_some() || placed.cpu.is_some() {
                            log::info!("RSI thread: {placed:?}");
                        }
                        self.run()
                    });
                if let Err(e) = &result {
                    let _ = events.send(RsiEvent::Failed(e.clone()));
                }
                result
            })
            .map_err(|e| RsiThreadError::Spawn {
                thread: "RSI",
                os_error: e.to_string(),
            })
    }

    /// The RSI cycle: answer the robot's packets, apply the node's commands between cycles,
    /// copy the state out for the node.
    fn run(mut self) -> Result<(), RsiThreadError> {
        // 100 ms: the shutdown flag is seen and the robot's timeout checked at least that often
        self.socket
            .set_read_timeout(Some(Duration::from_millis(100)))
            .map_err(socket_io)?;
        Bridge::prepare_socket(&self.socket).map_err(RsiThreadError::Socket)?;
        let mut reply = Reply::default();
        while !self.done.load(Ordering::Relaxed) {
            while let Ok(command) = self.commands.try_recv() {
                let outcome = apply(&mut self.bridge, command);
                let _ = self.events.send(RsiEvent::Outcome(outcome));
            }
            match self.bridge.serve_one(&self.socket, &mut reply) {
                Ok(Event::Silence { robot_lost: true }) => {
                    let _ = self.events.send(RsiEvent::RobotLost);
                }
                Ok(_) => {}
                Err(e) => return Err(RsiThreadError::Socket(e)),
            }
            // never wait for the node in the cycle: it reads a copy at most one cycle old
            if let Ok(mut s) = self.shared.try_lock() {
                *s = Snapshot::of(&self.bridge);
            }
        }
        Ok(())
    }
}

/// With `simulator`: the robot-side RSI simulator on a thread of its own, sending to
/// `pc_addr`; else a log line that the bridge waits for the robot's packets (and a warning
/// when no robot address is set). A failure of the simulator is also sent on `events`, so
/// that the node reports it then and not only when it stops.
fn start_simulator_or_wait(
    s: &RsiSettings,
    pc_addr: SocketAddr,
    done: &Arc<AtomicBool>,
    events: Sender<RsiEvent>,
) -> Result<Option<SimThread>, RsiThreadError> {
    if !s.simulator {
        let robot = if s.stream.robot_address.is_empty() {
            log::warn!(
                "robot_address is not set: the first RSI sender is taken for the robot; set it to the controller's IP"
            );
            "the first sender"
        } else {
            &s.stream.robot_address
        };
        log::info!("waiting for the robot's RSI packets on {pc_addr} (robot_address: {robot})");
        return Ok(None);
    }
    let bind_error = |e: std::io::Error| RsiThreadError::BindSimulator {
        os_error: e.to_string(),
    };
    let robot = UdpSocket::bind("127.0.0.1:0").map_err(bind_error)?;
    let mut cfg = SimConfig::new(pc_addr, s.start_joints_deg);
    cfg.cycle_s = s.stream.cycle_s;
    cfg.max_cycles = u64::MAX;
    cfg.late_limit = u64::MAX;
    let d = Arc::clone(done);
    log::info!(
        "RSI simulator on {} → {pc_addr}",
        robot.local_addr().map_err(bind_error)?
    );
    std::thread::Builder::new()
        .name("rsi-sim".into())
        .spawn(move || {
            let result = uv_rsi::sim::run_simulator(&cfg, &robot, &d);
            if let Err(e) = result {
                let _ = events.send(RsiEvent::Failed(RsiThreadError::Simulator(e)));
            }
            result
        })
        .map(Some)
        .map_err(|e| RsiThreadError::Spawn {
            thread: "simulator",
            os_error: e.to_string(),
        })
}

/// Join the simulator's thread and log how it ended.
fn log_simulator_end(sim: SimThread) {
    match sim.join() {
        Ok(Ok(stats)) => log::info!(
            "simulator: {} cycles, {} late",
            stats.cycles,
            stats.late_replies
        ),
        Ok(Err(e)) => log::warn!("simulator: {e}"),
        Err(_) => log::warn!("the simulator thread panicked"),
    }
}
