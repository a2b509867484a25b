//! The `kuka_bridge` node's logic, without DDS, so that it is tested by replay (a simulated
//! robot and messages fed in-process, `tests/replay.rs`; the RSI thread against the
//! simulator on loopback, `tests/rsi_thread.rs`) and fuzzed:
//!
//! * [`trajectory_from_msg`]: a `trajectory_msgs/JointTrajectory` → a checked
//!   [`uv_rsi::Trajectory`] (joints by name, bounds, static checks), the same
//!   [`uv_rsi::Intake`] `uv_print stream` uses for `traj.json`;
//! * [`Supervisor`]: the node's side of the RSI thread — it takes trajectories and stop
//!   requests, checks loads against the session's pose ([`uv_rsi::Session::prepare`], off
//!   the cycle thread), applies `on_new_trajectory`, and says what to publish on
//!   `/diagnostics`;
//! * [`RsiCommand`], [`apply`] and [`Snapshot`]: what crosses to and from the cycle thread,
//!   which owns the [`uv_rsi::Bridge`];
//! * [`rsi_thread`]: that thread on its UDP socket, the robot simulator's thread, and
//!   [`RsiSide`], which starts, feeds, reads and stops them (sockets, no DDS).

use std::net::SocketAddr;

pub mod rsi_thread;
pub use rsi_thread::{RsiEvent, RsiSettings, RsiSide, RsiThreadError};

use uv_print_msgs::diagnostic_msgs::{DiagnosticStatus, KeyValue};
use uv_print_msgs::trajectory_msgs::JointTrajectory as JointTrajectoryMsg;
use uv_rsi::{
    Bridge, Intake, IntakeError, LinkCounters, LoadContext, LoadReport, OnNewTrajectory,
    PreparedLoad, RsiError, Session, SessionConfig, SessionCounters, SessionState, Trajectory,
};

/// The message's points through the bridge's intake. Memory is bounded by `max_points`
/// before anything is copied. Velocities, where a point gives them, are the tangents the
/// bridge's interpolation follows there (as joint_trajectory_controller does).
pub fn trajectory_from_msg(
    intake: &Intake,
    msg: &JointTrajectoryMsg,
) -> Result<Trajectory, IntakeError> {
    intake.check_with_velocities(
        &msg.joint_names,
        msg.points.len(),
        msg.points.iter().map(|p| {
            (
                p.time_from_start.as_secs_f64(),
                p.positions.as_slice(),
                p.velocities.as_slice(),
            )
        }),
    )
}

/// What the node asks of the cycle thread.
#[derive(Debug, Clone, PartialEq)]
pub enum RsiCommand {
    /// Start streaming this checked load (refused there if the session moved meanwhile).
    Commit(Box<PreparedLoad>),
    /// Ramp down within the acceleration limits and hold.
    Stop,
}

/// What the cycle thread did with a command.
#[derive(Debug, Clone, PartialEq)]
pub enum RsiOutcome {
    Loaded(LoadReport),
    Refused(RsiError),
    Stopping,
}

/// Apply `command` to the bridge (in the cycle thread, between two cycles: cheap).
pub fn apply(bridge: &mut Bridge, command: RsiCommand) -> RsiOutcome {
    match command {
        RsiCommand::Commit(load) => match bridge.session_mut().commit(*load) {
            Ok(report) => RsiOutcome::Loaded(report),
            Err(e) => RsiOutcome::Refused(e),
        },
        RsiCommand::Stop => {
            bridge.session().request_stop();
            RsiOutcome::Stopping
        }
    }
}

/// The cycle thread's state as the node sees it (copied every cycle, no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Snapshot {
    pub state: SessionState,
    pub context: Result<LoadContext, RsiError>,
    pub counters: SessionCounters,
    pub link: LinkCounters,
    pub actual_deg: Option<[f64; 6]>,
    pub robot: Option<SocketAddr>,
}

impl Snapshot {
    /// The bridge's state now.
    pub fn of(bridge: &Bridge) -> Snapshot {
        let s = bridge.session();
        Snapshot {
            state: s.state(),
            context: s.load_context(),
            counters: *s.counters(),
            link: *bridge.link(),
            actual_deg: s.start_deg().map(|_| s.actual_deg()),
            robot: bridge.robot(),
        }
    }

    fn is_moving(&self) -> bool {
        matches!(
            self.state,
            SessionState::Approaching
                | SessionState::Streaming
                | SessionState::Finishing
                | SessionState::Stopping
        )
    }
}

/// How serious a report is (`diagnostic_msgs/DiagnosticStatus` levels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    Ok,
    Warn,
    Error,
}

/// One thing to tell on `/diagnostics` and in the log.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub level: Level,
    pub message: String,
}

/// The node's side of the RSI thread: trajectories, stops, what to report.
#[derive(Debug)]
pub struct Supervisor {
    intake: Intake,
    session_config: SessionConfig,
    policy: OnNewTrajectory,
    /// A trajectory waiting for the running one to stop (`replace_after_stop`).
    pending: Option<Trajectory>,
    last_state: Option<SessionState>,
    last_report: Option<Report>,
}

impl Supervisor {
    pub fn new(intake: Intake, session_config: SessionConfig, policy: OnNewTrajectory) -> Self {
        Supervisor {
            intake,
            session_config,
            policy,
            pending: None,
            last_state: None,
            last_report: None,
        }
    }

    /// The last refusal or event reported.
    pub fn last_report(&self) -> Option<&Report> {
        self.last_report.as_ref()
    }

    /// Is a trajectory waiting for a stop?
    pub fn has_pending(&self) -> bool {
        self.pending.is_some()
    }

    fn report(&mut self, level: Level, message: String) -> Report {
        let r = Report { level, message };
        self.last_report = Some(r.clone());
        r
    }

    /// A trajectory message arrived. Returns the commands for the cycle thread and what to
    /// report.
    pub fn on_trajectory(
        &mut self,
        msg: &JointTrajectoryMsg,
        snap: &Snapshot,
    ) -> (Vec<RsiCommand>, Report) {
        let trajectory = match trajectory_from_msg(&self.intake, msg) {
            Ok(t) => t,
            Err(e) => {
                let r = self.report(Level::Error, format!("planned_trajectory refused: {e}"));
                return (Vec::new(), r);
            }
        };
        if snap.is_moving() {
            return match self.policy {
                OnNewTrajectory::Refuse => {
                    let r = self.report(
                        Level::Warn,
                        format!(
                            "planned_trajectory refused: the bridge is {} (on_new_trajectory: refuse; call ~/stop first)",
                            snap.state.name()
                        ),
                    );
                    (Vec::new(), r)
                }
                OnNewTrajectory::ReplaceAfterStop => {
                    self.pending = Some(trajectory);
                    let r = self.report(
                        Level::Ok,
                        format!(
                            "planned_trajectory queued: stopping the running one first (was {})",
                            snap.state.name()
                        ),
                    );
                    (vec![RsiCommand::Stop], r)
                }
            };
        }
        self.prepare(trajectory, snap)
    }

    fn prepare(&mut self, trajectory: Trajectory, snap: &Snapshot) -> (Vec<RsiCommand>, Report) {
        let context = match snap.context {
            Ok(c) => c,
            Err(e) => {
                let r = self.report(Level::Warn, format!("planned_trajectory refused: {e}"));
                return (Vec::new(), r);
            }
        };
        match Session::prepare(&self.session_config, &context, trajectory) {
            Ok(load) => {
                let rep = load.report();
                let r = self.report(
                    Level::Ok,
                    format!(
                        "planned_trajectory accepted: {} cycles ({:.2} s), approach {} cycles",
                        rep.trajectory_cycles, rep.duration_s, rep.approach_cycles
                    ),
                );
                (vec![RsiCommand::Commit(Box::new(load))], r)
            }
            Err(e) => {
                let r = self.report(Level::Error, format!("planned_trajectory refused: {e}"));
                (Vec::new(), r)
            }
        }
    }

    /// Every wake-up: load a queued trajectory once the running one has stopped; report state
    /// changes.
    pub fn on_tick(&mut self, snap: &Snapshot) -> (Vec<RsiCommand>, Vec<Report>) {
        let mut reports = Vec::new();
        if self.last_state != Some(snap.state) {
            if let Some(prev) = self.last_state {
                let level = match snap.state {
                    SessionState::WaitingForRobot => Level::Warn,
                    _ => Level::Ok,
                };
                let msg = format!("{} → {}", prev.name(), snap.state.name());
                reports.push(self.report(level, msg));
            }
            self.last_state = Some(snap.state);
        }
        let mut commands = Vec::new();
        if snap.context.is_ok() {
            if let Some(t) = self.pending.take() {
                let (c, r) = self.prepare(t, snap);
                commands = c;
                reports.push(r);
            }
        }
        (commands, reports)
    }

    /// `~/stop` was called: (commands, success, message). A queued trajectory is dropped.
    pub fn on_stop(&mut self, snap: &Snapshot) -> (Vec<RsiCommand>, bool, String) {
        let dropped = self.pending.take().is_some();
        let tail = if dropped {
            "; the queued trajectory is dropped"
        } else {
            ""
        };
        if snap.is_moving() {
            let m = format!("stopping: ramping down from {}{tail}", snap.state.name());
            self.report(Level::Warn, m.clone());
            (vec![RsiCommand::Stop], true, m)
        } else {
            (
                vec![RsiCommand::Stop],
                true,
                format!("at rest ({}){tail}", snap.state.name()),
            )
        }
    }

    /// The robot went silent past its timeout.
    pub fn on_robot_lost(&mut self) -> Report {
        self.pending = None;
        self.report(
            Level::Error,
            "the robot stopped sending: its RSI context has ended, the trajectory is dropped; the next packet starts a new session".into(),
        )
    }

    /// A command came back refused from the cycle thread.
    pub fn on_outcome(&mut self, outcome: &RsiOutcome) -> Option<Report> {
        match outcome {
            RsiOutcome::Refused(e) => Some(self.report(
                Level::Error,
                format!("planned_trajectory refused at commit: {e}"),
            )),
            RsiOutcome::Loaded(_) | RsiOutcome::Stopping => None,
        }
    }
}

/// The `/diagnostics` status of the bridge: `level` and `message` of the latest report (or
/// the state), every counter as a value.
pub fn diagnostic_status(
    name: &str,
    snap: &Snapshot,
    report: Option<&Report>,
    supervisor: &Supervisor,
) -> DiagnosticStatus {
    let (level, message) = match report {
        Some(r) => (r.level, r.message.clone()),
        None => (
            if snap.state == SessionState::WaitingForRobot {
                Level::Warn
            } else {
                Level::Ok
            },
            snap.state.name().to_owned(),
        ),
    };
    let kv = |key: &str, value: String| KeyValue {
        key: key.to_owned(),
        value,
    };
    let c = &snap.counters;
    let l = &snap.link;
    let mut values = vec![
        kv("state", snap.state.name().to_owned()),
        kv("cycles", c.cycles.to_string()),
        kv("late_replies", l.late_replies().to_string()),
        kv("late_reported_by_robot", c.late_reported.to_string()),
        kv("robot_gap_cycles", l.robot_gap_cycles.to_string()),
        kv("malformed_frames", c.malformed_frames.to_string()),
        kv("foreign_packets", l.foreign_packets.to_string()),
        kv("robot_losses", l.robot_losses.to_string()),
        kv("speed_clamps", c.speed_clamps.to_string()),
        kv("position_clamps", c.position_clamps.to_string()),
        kv("trajectory_queued", supervisor.has_pending().to_string()),
    ];
    if let Some(f) = l.last_foreign {
        values.push(kv("last_foreign_sender", f.to_string()));
    }
    if let Some(q) = snap.actual_deg {
        values.push(kv("actual_deg", format!("{q:.3?}")));
    }
    if let Some(r) = supervisor.last_report() {
        values.push(kv("last_event", r.message.clone()));
    }
    DiagnosticStatus {
        level: match level {
            Level::Ok => DiagnosticStatus::OK,
            Level::Warn => DiagnosticStatus::WARN,
            Level::Error => DiagnosticStatus::ERROR,
        },
        name: name.to_owned(),
        message,
        hardware_id: snap.robot.map(|r| r.to_string()).unwrap_or_default(),
        values,
    }
}
