//! `uv_print stream`: one RSI streaming session against the robot (or a simulator) that
//! talks to the bound UDP port, without DDS. Exits when the trajectory is done and held,
//! printing a JSON summary (`cycles`, `late_replies`, `malformed_frames`, `max_step_deg`,
//! `final_error_deg`, `ignored_packets`, `late_reported_by_robot`, `state`, plus
//! `robot_gap_cycles`, `missing_answers`, `robot`).
//!
//! Configuration and intake are the kuka_bridge node's: [`uv_rsi::StreamConfig`] (from
//! `--params`, params/rsi_stream.yaml's keys), [`uv_rsi::Intake`] (joints by name, bounds),
//! [`uv_rsi::Session::prepare`] (the checks as streamed) and [`uv_rsi::Bridge`] (one trusted
//! robot, the controller's late count).

use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, TryRecvError};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use serde::Serialize;
use uv_core::JointTrajectory;
use uv_rsi::bridge::Event;
use uv_rsi::{
    Bridge, Intake, JointLimits, Packet, PreparedLoad, Reply, RsiError, Session, SessionState,
    StreamConfig, Trajectory,
};

use crate::robot_args::RobotArgs;

#[derive(clap::Args, Debug)]
pub struct StreamArgs {
    /// Trajectory to stream (`traj.json`).
    #[arg(long, value_name = "FILE")]
    pub trajectory: PathBuf,
    /// Streaming parameters (YAML, the keys of params/rsi_stream.yaml); defaults otherwise.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// UDP address to listen on for the robot's packets.
    #[arg(long, default_value = "127.0.0.1:49152")]
    pub bind: SocketAddr,
    /// The robot, "IP" or "IP:PORT" (overrides `robot_address` of --params): packets from
    /// any other sender are never answered and are counted (`ignored_packets`). Without
    /// it, the first sender is the robot.
    #[arg(long, value_name = "IP[:PORT]")]
    pub robot: Option<String>,
    /// Seconds to wait for the robot's first packet.
    #[arg(long, default_value_t = 30.0)]
    pub wait_s: f64,
    /// Only check the trajectory, without a robot: load it into a session whose robot stands
    /// at the trajectory's first point, print `{"accepted": true, "cycles": …,
    /// "duration_s": …}` or the refusal (exit status 1), and exit.
    #[arg(long)]
    pub check: bool,
    #[command(flatten)]
    pub robot_model: RobotArgs,
}

#[derive(Serialize)]
struct Summary {
    cycles: u64,
    /// What the controller counts as late: answers sent after its next packet, and packets
    /// left unanswered.
    late_replies: u64,
    malformed_frames: u64,
    max_step_deg: [f64; 6],
    final_error_deg: [f64; 6],
    /// Packets from senders other than the robot (never answered).
    ignored_packets: u64,
    /// Late replies the controller itself reported (its `Delay D=` counter); each was
    /// replayed from the pose the robot held, so `max_step_deg` is what the axes saw.
    late_reported_by_robot: u64,
    state: String,
    /// Cycles the robot itself did not send in (its own timing gaps; not our lateness).
    robot_gap_cycles: u64,
    /// Robot packets that could not be answered (no IPOC).
    missing_answers: u64,
    /// The robot's address.
    robot: Option<String>,
}

/// The stream configuration: `--params` (or the defaults), `--robot` over its robot_address.
fn stream_config(a: &StreamArgs) -> anyhow::Result<StreamConfig> {
    let mut config = match &a.params {
        Some(f) => StreamConfig::load(f)?,
        None => StreamConfig::default(),
    };
    if let Some(robot) = &a.robot {
        config.robot_address = robot.clone();
        config.validate("--robot")?;
    }
    Ok(config)
}

/// `traj.json` through the bridge's intake: joints by name, bounds, static checks.
pub fn intake_file(path: &Path, intake: &Intake) -> anyhow::Result<Trajectory> {
    let traj = JointTrajectory::load(path)?;
    intake
        .check_joint_trajectory(&traj)
        .with_context(|| format!("{}: refused", path.display()))
}

/// The intake for the robot model's joints and limits.
pub fn robot_intake(
    robot: &uv_kinematics::Robot,
    config: &StreamConfig,
) -> anyhow::Result<(Intake, JointLimits)> {
    let limits = JointLimits::from_robot(robot).context("joint limits of the robot model")?;
    let names: [String; 6] = robot.joint_names().try_into().map_err(|n: Vec<String>| {
        anyhow::anyhow!("the robot model has {} joints, not 6", n.len())
    })?;
    Ok((Intake::new(names, limits, config), limits))
}

/// Runs `uv_print stream`: `--check` only checks the trajectory; otherwise serves the
/// robot on `--bind` until the trajectory is done and held, then prints the summary.
pub fn run(a: &StreamArgs) -> anyhow::Result<()> {
    let config = stream_config(a)?;
    let robot = a.robot_model.load()?;
    let (intake, limits) = robot_intake(&robot, &config)?;
    let session = Session::new(config.session_config(limits)).context("stream parameters")?;
    if a.check {
        return check_only(session, &intake, &a.trajectory);
    }
    let rsi_traj = intake_file(&a.trajectory, &intake)?;
    let last_deg = match rsi_traj.points.last() {
        Some(pt) => pt.q_rad.map(f64::to_degrees),
        None => bail!("{}: the trajectory has no points", a.trajectory.display()),
    };
    let placed = uv_rsi::rt::apply_to_current_thread(&config)?;
    if placed.priority.is_some() || placed.cpu.is_some() {
        log::info!("RSI thread: {placed:?}");
    }
    let mut bridge = Bridge::new(session, &config)?;
    let sock = UdpSocket::bind(a.bind).with_context(|| format!("binding {}", a.bind))?;
    Bridge::prepare_socket(&sock)?;
    let first_wait = Duration::from_secs_f64(a.wait_s.max(0.01));
    sock.set_read_timeout(Some(first_wait))?;
    Serve::new(a, &config, first_wait).until_settled(&mut bridge, &sock, &rsi_traj)?;
    let summary = summary(&bridge, &last_deg);
    println!("{}", serde_json::to_string(&summary)?);
    Ok(())
}

/// The serve loop of one streaming session: what it has seen of the robot, where the
/// load check of the trajectory stands, and how long the session has been settled.
struct Serve<'a> {
    args: &'a StreamArgs,
    config: &'a StreamConfig,
    /// The trajectory is loaded into the session.
    loaded: bool,
    /// The load check running on another thread, while it runs.
    checking: Option<Receiver<Result<PreparedLoad, RsiError>>>,
    /// Consecutive cycles in a finished or stopped state.
    settled: u64,
    /// A packet of the robot came in.
    seen_robot: bool,
    /// Until when the robot's first packet is awaited (`--wait-s` from the start): a
    /// deadline, not only the socket's timeout, so that other senders' packets cannot
    /// keep the wait going for ever.
    first_packet_by: Instant,
    /// A foreign packet was logged (only the first is).
    warned_foreign: bool,
}

impl<'a> Serve<'a> {
    /// Nothing seen yet, nothing loaded; the robot's first packet is awaited for
    /// `first_wait` from now.
    fn new(args: &'a StreamArgs, config: &'a StreamConfig, first_wait: Duration) -> Self {
        Serve {
            args,
            config,
            loaded: false,
            checking: None,
            settled: 0,
            seen_robot: false,
            first_packet_by: Instant::now() + first_wait,
            warned_foreign: false,
        }
    }

    /// Answers the robot on `sock` until the session has been finished or stopped for
    /// `settle_cycles` cycles, loading `rsi_traj` as soon as the session can take it.
    fn until_settled(
        &mut self,
        bridge: &mut Bridge,
        sock: &UdpSocket,
        rsi_traj: &Trajectory,
    ) -> anyhow::Result<()> {
        let mut reply = Reply::default();
        loop {
            if !self.robot_spoke(bridge.serve_one(sock, &mut reply)?)? {
                continue;
            }
            if !self.seen_robot {
                self.seen_robot = true;
                // the robot's timeout takes over from the first wait
                let cycle = Duration::from_secs_f64(self.config.cycle_s);
                sock.set_read_timeout(Some(cycle.saturating_mul(5)))?;
            }
            self.start_load_check(bridge, rsi_traj);
            self.poll_load_check(bridge)?;
            if self.settle(bridge) {
                return Ok(());
            }
        }
    }

    /// Whether `event` was a packet of the robot (answered or not); silence fails before
    /// the first packet and once the robot counts as lost, foreign packets are logged once.
    fn robot_spoke(&mut self, event: Event) -> anyhow::Result<bool> {
        match event {
            Event::Silence { robot_lost } => {
                if !self.seen_robot {
                    bail!(
                        "no RSI packet on {} within {} s",
                        self.args.bind,
                        self.args.wait_s
                    );
                }
                if robot_lost {
                    bail!(
                        "the robot stopped sending (no packet for {} cycles) while {}",
                        self.config.robot_timeout_cycles,
                        if self.loaded {
                            "streaming"
                        } else {
                            "waiting to load"
                        }
                    );
                }
                Ok(false)
            }
            Event::Packet(Packet::Foreign(from)) => {
                if !self.warned_foreign {
                    log::warn!("RSI packet from {from} ignored: it is not the robot (more are counted in ignored_packets)");
                    self.warned_foreign = true;
                }
                if !self.seen_robot && Instant::now() >= self.first_packet_by {
                    bail!(
                        "no RSI packet from the robot ({}) on {} within {} s; packets from {from}, which is not the robot, were ignored",
                        if self.config.robot_address.is_empty() {
                            "the first sender"
                        } else {
                            &self.config.robot_address
                        },
                        self.args.bind,
                        self.args.wait_s
                    );
                }
                Ok(false)
            }
            Event::Packet(Packet::Unanswerable(e)) => {
                log::warn!("RSI frame: {e}");
                Ok(true)
            }
            Event::Packet(Packet::Answered(_)) => Ok(true),
        }
    }

    /// Starts the load check of `rsi_traj` when nothing is loaded or being checked and
    /// the session can load. The check walks every cycle of the trajectory: on another
    /// thread, while this one keeps answering the robot (holding).
    fn start_load_check(&mut self, bridge: &Bridge, rsi_traj: &Trajectory) {
        if self.loaded || self.checking.is_some() {
            return;
        }
        if let Ok(context) = bridge.session().load_context() {
            let (tx, rx) = std::sync::mpsc::channel();
            let (config, trajectory) = (bridge.session().config().clone(), rsi_traj.clone());
            std::thread::spawn(move || {
                let _ = tx.send(Session::prepare(&config, &context, trajectory));
            });
            self.checking = Some(rx);
        }
    }

    /// Swaps the checked load in (between two cycles) once the check has answered; fails
    /// on a refusal or when the check ended without an answer.
    fn poll_load_check(&mut self, bridge: &mut Bridge) -> anyhow::Result<()> {
        let Some(rx) = &self.checking else {
            return Ok(());
        };
        match rx.try_recv() {
            Ok(prepared) => {
                let load = prepared.and_then(|p| bridge.session_mut().commit(p));
                load.with_context(|| format!("loading {}", self.args.trajectory.display()))?;
                self.loaded = true;
                self.checking = None;
            }
            Err(TryRecvError::Empty) => {}
            Err(TryRecvError::Disconnected) => {
                bail!(
                    "loading {}: the load check ended without an answer",
                    self.args.trajectory.display()
                )
            }
        }
        Ok(())
    }

    /// Counts the cycles the session has been finished or stopped in a row; whether that
    /// reached `settle_cycles`.
    fn settle(&mut self, bridge: &Bridge) -> bool {
        match bridge.session().state() {
            SessionState::Finished | SessionState::Stopped => {
                self.settled += 1;
                self.settled >= self.config.settle_cycles
            }
            _ => {
                self.settled = 0;
                false
            }
        }
    }
}

/// The summary of the session behind `bridge`, with the final error against the
/// trajectory's last point `last_deg`.
fn summary(bridge: &Bridge, last_deg: &[f64; 6]) -> Summary {
    let session = bridge.session();
    let link = bridge.link();
    let actual = session.actual_deg();
    Summary {
        cycles: session.counters().cycles,
        late_replies: link.late_replies(),
        malformed_frames: session.counters().malformed_frames,
        max_step_deg: session.counters().max_step_deg,
        final_error_deg: std::array::from_fn(|i| actual[i] - last_deg[i]),
        ignored_packets: link.foreign_packets,
        late_reported_by_robot: session.counters().late_reported,
        state: session.state().name().to_string(),
        robot_gap_cycles: link.robot_gap_cycles,
        missing_answers: link.missing_answers,
        robot: bridge.robot().map(|r| r.to_string()),
    }
}

/// The bridge's intake and load checks of `traj` with the robot standing at its first
/// point: the load report, or the refusal's reason.
pub fn check_trajectory(
    mut session: Session,
    intake: &Intake,
    traj: &JointTrajectory,
) -> anyhow::Result<Result<uv_rsi::LoadReport, String>> {
    let trajectory = match intake.check_joint_trajectory(traj) {
        Ok(t) => t,
        Err(e) => return Ok(Err(e.to_string())),
    };
    let Some(first) = trajectory.points.first() else {
        return Ok(Err("the trajectory has no points".into()));
    };
    let first_deg = first.q_rad.map(f64::to_degrees);
    let mut packet = Vec::with_capacity(1024);
    uv_rsi::protocol::write_robot_packet(&mut packet, &first_deg, &first_deg, 0, 1)?;
    let mut reply = Reply::default();
    session
        .update_packet(&packet, &mut reply)
        .context("the session refused the start frame")?;
    Ok(session
        .load_trajectory(&trajectory)
        .map_err(|e| e.to_string()))
}

/// `--check`: the bridge's intake and load checks with the robot standing at the first point.
fn check_only(session: Session, intake: &Intake, file: &Path) -> anyhow::Result<()> {
    let refuse = |reason: String| -> anyhow::Result<()> {
        println!(
            "{}",
            serde_json::json!({ "accepted": false, "reason": reason })
        );
        bail!("{}: refused: {reason}", file.display())
    };
    let traj = JointTrajectory::load(file)?;
    if traj.points.is_empty() {
        bail!("{}: the trajectory has no points", file.display());
    }
    match check_trajectory(session, intake, &traj)? {
        Ok(report) => {
            println!(
                "{}",
                serde_json::json!({
                    "accepted": true,
                    "cycles": report.approach_cycles + report.trajectory_cycles,
                    "duration_s": report.duration_s,
                })
            );
            Ok(())
        }
        Err(reason) => refuse(reason),
    }
}
