//! The cyclic streaming session: one `update` per robot packet, no allocation, no I/O, no
//! locks. See the crate docs for the safety model.

use crate::interp::{per_axis, Samples};
use crate::limits::JointLimits;
use crate::protocol::{salvage_ipoc, Reply, ReplyConfig, ReplyTemplate, RobotFrame};
use crate::{RsiError, JOINT_NAMES};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// One point of the session's checked trajectory ([`crate::Intake`] makes them, in axis
/// order): absolute joint positions in radians at a time in seconds, and optionally the
/// joint velocities there (rad/s), which the interpolation then follows. Not a file format:
/// `traj.json`'s points are uv_core's `TrajectoryPoint` (joints by name, `ref_index`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamPoint {
    pub t_s: f64,
    pub q_rad: [f64; 6],
    pub qd_rad_s: Option<[f64; 6]>,
}

/// The points as the interpolation reads them.
impl Samples for [StreamPoint] {
    fn len(&self) -> usize {
        <[StreamPoint]>::len(self)
    }
    fn t_s(&self, i: usize) -> f64 {
        self[i].t_s
    }
    fn q_rad(&self, i: usize) -> [f64; 6] {
        self[i].q_rad
    }
    fn v_rad_s(&self, i: usize) -> Option<[f64; 6]> {
        self[i].qd_rad_s
    }
}

/// A joint trajectory with strictly increasing times. Any sampling; the session follows its
/// cubic Hermite interpolation (C¹, zero velocity at both ends; tangents: the points'
/// velocities where given, see [`crate::interp`]), evaluated at each cycle.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    pub points: Vec<StreamPoint>,
}

/// The slow explicit move to a trajectory's first point when the robot is elsewhere.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ApproachConfig {
    /// Fraction of the joint speed limits the approach may use, in (0, 1].
    pub speed_factor: f64,
    /// Fraction of the joint acceleration limits the approach may use, in (0, 1].
    pub accel_factor: f64,
}

impl Default for ApproachConfig {
    fn default() -> Self {
        ApproachConfig {
            speed_factor: 0.1,
            accel_factor: 0.25,
        }
    }
}

fn default_speed_factor() -> f64 {
    1.0
}
fn default_range() -> [f64; 6] {
    [90.0; 6]
}
fn default_tolerance() -> f64 {
    0.5
}
fn default_true() -> bool {
    true
}
fn default_max_malformed() -> u32 {
    5
}
fn default_max_duration() -> f64 {
    3600.0
}

/// The largest `max_duration_s` a configuration may set: one day.
pub const MAX_DURATION_LIMIT_S: f64 = 86_400.0;

/// Session parameters. `limits` and `cycle_s` have no defaults: the caller must supply them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionConfig {
    /// RSI cycle period in seconds (0.004 for IPO_FAST, 0.012 for IPO).
    pub cycle_s: f64,
    /// Joint limits of the robot.
    pub limits: JointLimits,
    /// Fraction of `limits.speed_deg_s` a commanded step may use, in (0, 1].
    #[serde(default = "default_speed_factor")]
    pub speed_factor: f64,
    /// Fraction of `limits.accel_rad_s2` the stop ramp and trajectory check use, in (0, 1].
    #[serde(default = "default_speed_factor")]
    pub accel_factor: f64,
    /// The RSI correction range per axis: |correction| ≤ this, in degrees (default ±90°).
    #[serde(default = "default_range")]
    pub correction_range_deg: [f64; 6],
    /// Largest per-axis distance between the trajectory's first point and the robot's actual
    /// pose that is accepted without the explicit approach move, in degrees.
    #[serde(default = "default_tolerance")]
    pub start_tolerance_deg: f64,
    /// Allow a slow explicit move to a far first point; `None` refuses such trajectories.
    #[serde(default)]
    pub approach: Option<ApproachConfig>,
    /// Refuse trajectories whose interpolated acceleration (at the cycle times) exceeds the limits × `accel_factor`.
    #[serde(default = "default_true")]
    pub check_accel: bool,
    /// After this many malformed frames in a row a moving session ramps down and stops.
    #[serde(default = "default_max_malformed")]
    pub max_consecutive_malformed: u32,
    /// The longest load (approach and trajectory) accepted, in seconds. Loading walks every
    /// streamed cycle once, so this also bounds the time a load takes.
    #[serde(default = "default_max_duration")]
    pub max_duration_s: f64,
    /// The reply layout.
    #[serde(default)]
    pub reply: ReplyConfig,
}

impl SessionConfig {
    /// A config with the given limits and cycle, everything else at its default.
    pub fn new(limits: JointLimits, cycle_s: f64) -> SessionConfig {
        SessionConfig {
            cycle_s,
            limits,
            speed_factor: default_speed_factor(),
            accel_factor: default_speed_factor(),
            correction_range_deg: default_range(),
            start_tolerance_deg: default_tolerance(),
            approach: None,
            check_accel: true,
            max_consecutive_malformed: default_max_malformed(),
            max_duration_s: default_max_duration(),
            reply: ReplyConfig::default(),
        }
    }

    /// Check every value; the error names the field and the value.
    pub fn validate(&self) -> Result<(), RsiError> {
        self.limits.validate()?;
        let fraction = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 && v <= 1.0 {
                Ok(())
            } else {
                Err(RsiError::InvalidConfig {
                    field,
                    value: v,
                    reason: "must be in (0, 1]",
                })
            }
        };
        if !(self.cycle_s.is_finite() && (0.001..=0.1).contains(&self.cycle_s)) {
            return Err(RsiError::InvalidConfig {
                field: "cycle_s",
                value: self.cycle_s,
                reason: "must be between 0.001 and 0.1 s (RSI uses 0.004 or 0.012)",
            });
        }
        fraction("speed_factor", self.speed_factor)?;
        fraction("accel_factor", self.accel_factor)?;
        if let Some(a) = &self.approach {
            fraction("approach.speed_factor", a.speed_factor)?;
            fraction("approach.accel_factor", a.accel_factor)?;
        }
        for r in self.correction_range_deg {
            if !(r.is_finite() && r >= 0.0) {
                return Err(RsiError::InvalidConfig {
                    field: "correction_range_deg",
                    value: r,
                    reason: "must be finite and ≥ 0",
                });
            }
        }
        if !(self.max_duration_s.is_finite()
            && self.max_duration_s > 0.0
            && self.max_duration_s <= MAX_DURATION_LIMIT_S)
        {
            return Err(RsiError::InvalidConfig {
                field: "max_duration_s",
                value: self.max_duration_s,
                reason: "must be > 0 and ≤ 86400 s (a day: a load's check walks every cycle)",
            });
        }
        if self.max_consecutive_malformed == 0 {
            return Err(RsiError::InvalidConfig {
                field: "max_consecutive_malformed",
                value: 0.0,
                reason: "must be ≥ 1",
            });
        }
        if !(self.start_tolerance_deg.is_finite() && self.start_tolerance_deg >= 0.0) {
            return Err(RsiError::InvalidConfig {
                field: "start_tolerance_deg",
                value: self.start_tolerance_deg,
                reason: "must be finite and ≥ 0",
            });
        }
        Ok(())
    }
}

/// Where the session is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum SessionState {
    /// No robot frame yet: no start pose.
    WaitingForRobot,
    /// Holding the current command, no trajectory.
    Holding,
    /// Moving slowly to the trajectory's first point.
    Approaching,
    /// Streaming the trajectory.
    Streaming,
    /// The trajectory's samples are sent; converging on the last point (only when a step
    /// was clamped).
    Finishing,
    /// Holding exactly at the trajectory's last point.
    Finished,
    /// Ramping down after a stop request.
    Stopping,
    /// At rest after a stop (or after too many malformed frames); holding.
    Stopped,
}

impl SessionState {
    /// A short lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            SessionState::WaitingForRobot => "waiting for the robot",
            SessionState::Holding => "holding",
            SessionState::Approaching => "approaching",
            SessionState::Streaming => "streaming",
            SessionState::Finishing => "finishing",
            SessionState::Finished => "finished",
            SessionState::Stopping => "stopping",
            SessionState::Stopped => "stopped",
        }
    }

    fn can_load(self) -> bool {
        matches!(
            self,
            SessionState::Holding | SessionState::Finished | SessionState::Stopped
        )
    }

    fn is_moving(self) -> bool {
        matches!(
            self,
            SessionState::Approaching
                | SessionState::Streaming
                | SessionState::Finishing
                | SessionState::Stopping
        )
    }
}

/// The result of one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum CycleStatus {
    /// Holding (no trajectory, finished, or stopped: see `state`).
    Holding { state: SessionState },
    /// Approach move, sample `sample` of `samples`.
    Approaching { sample: usize, samples: usize },
    /// Streaming, sample `sample` of `samples` (1-based, `samples` = trajectory samples).
    Streaming { sample: usize, samples: usize },
    /// Converging on the last point.
    Finishing,
    /// Just arrived exactly at the last point (this cycle) or holding there.
    Finished,
    /// Ramping down after a stop request.
    Stopping,
    /// The frame was malformed; it was answered all the same, the motion going on (its
    /// actual pose and Delay count unread). Log `error`.
    HeldMalformed { error: RsiError },
}

/// Counters the node reports.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct SessionCounters {
    /// Frames answered (including malformed ones answered by holding).
    pub cycles: u64,
    /// Malformed frames (answered by holding, or not answered when no IPOC was found).
    pub malformed_frames: u64,
    /// Malformed frames in a row, right now.
    pub consecutive_malformed: u32,
    /// Malformed frames that could not be answered (no IPOC found).
    pub unanswered_frames: u64,
    /// Cycles where the speed limiter shortened the commanded step.
    pub speed_clamps: u64,
    /// Cycles where a target was clamped to the joint limits or the correction range.
    pub position_clamps: u64,
    /// Largest commanded step per axis in degrees (measured from the command the robot
    /// actually holds, so a replay after a late reply counts from there).
    pub max_step_deg: [f64; 6],
    /// Late replies the controller reported (increases of its `Delay D=` counter).
    pub late_reported: u64,
}

/// What the session commanded before the current cycle, to fall back to when the controller
/// reports that the cycle's reply came late (and so was not used).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Snapshot {
    cmd_deg: [f64; 6],
    step_deg: [f64; 6],
    index: usize,
    state: SessionState,
}

/// Report of a successful load.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoadReport {
    /// Cycles of the approach move (0 when the trajectory starts at the commanded pose).
    pub approach_cycles: usize,
    /// Cycles of the trajectory itself.
    pub trajectory_cycles: usize,
    /// Total streaming time in seconds.
    pub duration_s: f64,
}

/// Requests a stop from another thread (lock-free: one atomic flag).
#[derive(Debug, Clone)]
pub struct StopHandle(Arc<AtomicBool>);

impl StopHandle {
    /// Ask the session to ramp down and hold. Takes effect on the next cycle.
    pub fn request_stop(&self) {
        self.0.store(true, Ordering::Release);
    }
}

/// The streaming session. Create it with a validated config, feed it every robot frame with
/// [`Session::update`] (or raw bytes with [`Session::update_packet`]) and send the reply.
#[derive(Debug)]
pub struct Session {
    config: SessionConfig,
    template: ReplyTemplate,
    /// Largest step per cycle per axis (speed limit × factor × cycle).
    step_max_deg: [f64; 6],
    /// Largest change of step per cycle per axis (accel limit × factor × cycle²).
    dstep_max_deg: [f64; 6],
    start_deg: Option<[f64; 6]>,
    lo_deg: [f64; 6],
    hi_deg: [f64; 6],
    cmd_deg: [f64; 6],
    step_deg: [f64; 6],
    actual_deg: [f64; 6],
    state: SessionState,
    /// The loaded motion (approach, then trajectory), evaluated cycle by cycle: nothing is
    /// resampled up front, so memory is the trajectory's own points, whatever its duration.
    motion: Option<Motion>,
    /// The next cycle's sample of `motion`.
    index: usize,
    /// The trajectory segment the last sample fell in (a cursor, so a cycle is O(1)).
    seg: usize,
    stop: Arc<AtomicBool>,
    counters: SessionCounters,
    /// The state before the last answered cycle, and the controller's Delay count then.
    before_last: Option<Snapshot>,
    last_delay: Option<u64>,
}

impl Session {
    /// Validate `config` and prepare the reply template. Allocates; call outside the cycle.
    pub fn new(config: SessionConfig) -> Result<Session, RsiError> {
        config.validate()?;
        let template = ReplyTemplate::new(&config.reply)?;
        let dt = config.cycle_s;
        let step_max_deg = per_axis(|i| config.limits.speed_deg_s[i] * config.speed_factor * dt);
        let accel = config.limits.accel_deg_s2();
        let dstep_max_deg = per_axis(|i| accel[i] * config.accel_factor * dt * dt);
        Ok(Session {
            template,
            step_max_deg,
            dstep_max_deg,
            start_deg: None,
            lo_deg: config.limits.min_deg,
            hi_deg: config.limits.max_deg,
            cmd_deg: [0.0; 6],
            step_deg: [0.0; 6],
            actual_deg: [0.0; 6],
            state: SessionState::WaitingForRobot,
            motion: None,
            index: 0,
            seg: 0,
            stop: Arc::new(AtomicBool::new(false)),
            counters: SessionCounters::default(),
            before_last: None,
            last_delay: None,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SessionConfig {
        &self.config
    }

    /// The current state.
    pub fn state(&self) -> SessionState {
        self.state
    }

    /// The counters.
    pub fn counters(&self) -> &SessionCounters {
        &self.counters
    }

    /// The start pose (AIPos of the first frame), once known.
    pub fn start_deg(&self) -> Option<[f64; 6]> {
        self.start_deg
    }

    /// The commanded absolute pose in degrees.
    pub fn commanded_deg(&self) -> [f64; 6] {
        self.cmd_deg
    }

    /// The robot's last reported actual pose (AIPos) in degrees.
    pub fn actual_deg(&self) -> [f64; 6] {
        self.actual_deg
    }

    /// The correction last sent: commanded pose minus start pose, in degrees.
    pub fn correction_deg(&self) -> [f64; 6] {
        match self.start_deg {
            Some(s) => per_axis(|i| self.cmd_deg[i] - s[i]),
            None => [0.0; 6],
        }
    }

    /// The largest step per cycle per axis the limiter allows, in degrees.
    pub fn step_max_deg(&self) -> [f64; 6] {
        self.step_max_deg
    }

    /// The largest change of step per cycle per axis the stop ramp uses, in degrees.
    pub fn dstep_max_deg(&self) -> [f64; 6] {
        self.dstep_max_deg
    }

    /// The allowed commanded range per axis: the joint limits intersected with the RSI
    /// correction range around the start pose (always containing the start pose).
    pub fn allowed_range_deg(&self) -> ([f64; 6], [f64; 6]) {
        (self.lo_deg, self.hi_deg)
    }

    /// A handle to request a stop from another thread.
    pub fn stop_handle(&self) -> StopHandle {
        StopHandle(Arc::clone(&self.stop))
    }

    /// Request a stop (same as [`StopHandle::request_stop`]).
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::Release);
    }

    fn set_start(&mut self, q_deg: [f64; 6]) {
        let l = &self.config.limits;
        let r = &self.config.correction_range_deg;
        // The start pose is where the robot already is, so it is always allowed.
        self.lo_deg = per_axis(|i| l.min_deg[i].max(q_deg[i] - r[i]).min(q_deg[i]));
        self.hi_deg = per_axis(|i| l.max_deg[i].min(q_deg[i] + r[i]).max(q_deg[i]));
        self.start_deg = Some(q_deg);
        self.cmd_deg = q_deg;
        self.step_deg = [0.0; 6];
        self.state = SessionState::Holding;
    }

    /// One cycle for a parsed frame: advance, limit, write the reply. No allocation.
    pub fn update(
        &mut self,
        frame: &RobotFrame,
        reply: &mut Reply,
    ) -> Result<CycleStatus, RsiError> {
        self.counters.consecutive_malformed = 0;
        if self.start_deg.is_none() {
            self.set_start(frame.ai_pos_deg);
        }
        self.actual_deg = frame.ai_pos_deg;
        self.check_late(frame.delay);
        self.before_last = Some(Snapshot {
            cmd_deg: self.cmd_deg,
            step_deg: self.step_deg,
            index: self.index,
            state: self.state,
        });
        self.take_stop_request();
        let status = self.advance();
        self.answer(frame.ipoc, reply)?;
        Ok(status)
    }

    /// A stop requested (from any thread) since the last cycle: ramp down, or rest.
    fn take_stop_request(&mut self) {
        if self.stop.swap(false, Ordering::AcqRel) {
            self.state = match self.state {
                SessionState::Approaching | SessionState::Streaming | SessionState::Finishing => {
                    SessionState::Stopping
                }
                SessionState::Holding | SessionState::Finished => SessionState::Stopped,
                s => s,
            };
        }
    }

    /// The controller counts a reply that missed its cycle in `Delay D=` and keeps the
    /// correction it had: our last command never reached the axes. Go back to the state
    /// before it (the command the robot holds, and the trajectory sample not yet executed),
    /// so the next step is measured from where the robot really is and no sample is
    /// skipped. A stop requested meanwhile stays requested.
    fn check_late(&mut self, delay: Option<u64>) {
        let Some(d) = delay else { return };
        let previous = self.last_delay.replace(d);
        let Some(prev) = previous else { return };
        if d <= prev {
            return; // unchanged, or the controller reset its counter
        }
        self.counters.late_reported += d - prev;
        if let Some(snap) = self.before_last.take() {
            let stopping = matches!(self.state, SessionState::Stopping | SessionState::Stopped);
            self.cmd_deg = snap.cmd_deg;
            self.step_deg = snap.step_deg;
            self.index = snap.index;
            self.state = snap.state;
            if stopping && self.state.is_moving() {
                self.state = SessionState::Stopping;
            } else if stopping {
                self.state = SessionState::Stopped;
            }
        }
    }

    /// One cycle for raw packet bytes. A malformed packet is counted and answered as a
    /// normal cycle whose actual pose is unknown (`CycleStatus::HeldMalformed`): the motion
    /// goes on, since stopping it at once would be a velocity step. After
    /// `max_consecutive_malformed` in a row a moving session ramps down (`Stopping`). When
    /// not even its IPOC can be found, the reply is left empty and the parse error returned.
    pub fn update_packet(
        &mut self,
        packet: &[u8],
        reply: &mut Reply,
    ) -> Result<CycleStatus, RsiError> {
        match RobotFrame::parse(packet) {
            Ok(frame) => self.update(&frame, reply),
            Err(error) => {
                self.counters.malformed_frames += 1;
                self.counters.consecutive_malformed =
                    self.counters.consecutive_malformed.saturating_add(1);
                let Some(ipoc) = salvage_ipoc(packet) else {
                    self.counters.unanswered_frames += 1;
                    reply.clear();
                    return Err(error);
                };
                // The frame's content is unknown (no actual pose, no Delay count), but the
                // command sequence does not depend on it: keep the motion going (a hold would
                // be a velocity step no acceleration limit allows). Too many in a row: ramp
                // down within the acceleration limits, as for a stop request.
                if self.counters.consecutive_malformed >= self.config.max_consecutive_malformed {
                    self.state = match self.state {
                        SessionState::Approaching
                        | SessionState::Streaming
                        | SessionState::Finishing => SessionState::Stopping,
                        s => s,
                    };
                }
                self.before_last = None;
                self.take_stop_request();
                self.advance();
                self.answer(ipoc, reply)?;
                Ok(CycleStatus::HeldMalformed { error })
            }
        }
    }

    fn answer(&mut self, ipoc: u64, reply: &mut Reply) -> Result<(), RsiError> {
        self.counters.cycles += 1;
        let correction = self.correction_deg();
        reply.write(
            &self.template,
            &correction,
            ipoc,
            self.state == SessionState::Stopped,
        )
    }

    /// Compute this cycle's target from the state and apply it through the limiter.
    fn advance(&mut self) -> CycleStatus {
        match self.state {
            SessionState::WaitingForRobot
            | SessionState::Holding
            | SessionState::Finished
            | SessionState::Stopped => {
                self.step_deg = [0.0; 6];
                if self.state == SessionState::Finished {
                    CycleStatus::Finished
                } else {
                    CycleStatus::Holding { state: self.state }
                }
            }
            SessionState::Approaching | SessionState::Streaming => self.advance_motion(),
            SessionState::Finishing => self.advance_finishing(),
            SessionState::Stopping => self.advance_stopping(),
        }
    }

    /// [`Session::advance`] while approaching or streaming: command the motion's next
    /// sample and move on to streaming, finishing or finished as the sample count says.
    fn advance_motion(&mut self) -> CycleStatus {
        let Some(motion) = self.motion.as_ref() else {
            self.state = SessionState::Finishing;
            return self.advance();
        };
        let (n, approach_len) = (motion.len(), motion.approach_len);
        if self.index >= n {
            self.state = SessionState::Finishing;
            return self.advance();
        }
        let target = motion.sample(self.index, &mut self.seg);
        let last = motion.last_deg();
        self.index += 1;
        self.apply(target);
        if self.index >= n {
            self.state = if last == Some(self.cmd_deg) {
                SessionState::Finished
            } else {
                SessionState::Finishing
            };
        } else if self.index >= approach_len {
            self.state = SessionState::Streaming;
        }
        if self.index <= approach_len {
            CycleStatus::Approaching {
                sample: self.index,
                samples: approach_len,
            }
        } else if self.state == SessionState::Finished {
            CycleStatus::Finished
        } else {
            CycleStatus::Streaming {
                sample: self.index - approach_len,
                samples: n - approach_len,
            }
        }
    }

    /// [`Session::advance`] while finishing: converge on the motion's last pose through the
    /// limiter; finished once the command is exactly there.
    fn advance_finishing(&mut self) -> CycleStatus {
        let target = self
            .motion
            .as_ref()
            .and_then(Motion::last_deg)
            .unwrap_or(self.cmd_deg);
        self.apply(target);
        if self.cmd_deg == target {
            self.state = SessionState::Finished;
            CycleStatus::Finished
        } else {
            CycleStatus::Finishing
        }
    }

    /// [`Session::advance`] while stopping: shrink the step towards rest; stopped once a
    /// cycle or less of deceleration is left.
    fn advance_stopping(&mut self) -> CycleStatus {
        // Synchronised linear deceleration: every axis reaches zero speed in the same
        // number of cycles, none faster than its acceleration limit.
        let cycles_to_rest = (0..6)
            .map(|i| self.step_deg[i].abs() / self.dstep_max_deg[i])
            .fold(0.0_f64, f64::max);
        if cycles_to_rest <= 1.0 || !cycles_to_rest.is_finite() {
            self.step_deg = [0.0; 6];
            self.state = SessionState::Stopped;
            return CycleStatus::Holding {
                state: SessionState::Stopped,
            };
        }
        let keep = 1.0 - 1.0 / cycles_to_rest;
        let target = per_axis(|i| self.cmd_deg[i] + self.step_deg[i] * keep);
        self.apply(target);
        CycleStatus::Stopping
    }

    /// The limiter every commanded pose goes through: clamp into the allowed range (joint
    /// limits ∩ start ± correction range), then shorten the step uniformly to the per-cycle
    /// speed limit. Since the previous command is inside the (convex) range, so is the result.
    fn apply(&mut self, target_deg: [f64; 6]) {
        let mut target = target_deg;
        if target.iter().any(|v| !v.is_finite()) {
            target = self.cmd_deg;
        }
        let mut clamped = false;
        for (i, t) in target.iter_mut().enumerate() {
            let c = t.max(self.lo_deg[i]).min(self.hi_deg[i]);
            if c != *t {
                clamped = true;
                *t = c;
            }
        }
        if clamped {
            self.counters.position_clamps += 1;
        }
        let mut scale = 1.0_f64;
        for (i, t) in target.iter().enumerate() {
            let step = (t - self.cmd_deg[i]).abs();
            if step > self.step_max_deg[i] {
                scale = scale.min(self.step_max_deg[i] / step);
            }
        }
        let new = if scale < 1.0 {
            self.counters.speed_clamps += 1;
            per_axis(|i| self.cmd_deg[i] + (target[i] - self.cmd_deg[i]) * scale)
        } else {
            target
        };
        for i in 0..6 {
            self.step_deg[i] = new[i] - self.cmd_deg[i];
            let s = self.step_deg[i].abs();
            if s > self.counters.max_step_deg[i] {
                self.counters.max_step_deg[i] = s;
            }
        }
        self.cmd_deg = new;
    }

    /// What a trajectory is checked against: the session's start pose and the pose it holds
    /// now. Refused when no robot frame has been seen yet or while the session moves.
    pub fn load_context(&self) -> Result<LoadContext, RsiError> {
        let start_deg = self.start_deg.ok_or(RsiError::NoStartPose)?;
        if !self.state.can_load() {
            return Err(RsiError::Busy {
                state: self.state.name(),
            });
        }
        Ok(LoadContext {
            start_deg,
            cmd_deg: self.cmd_deg,
            actual_deg: self.actual_deg,
        })
    }

    /// Validate `trajectory` and start streaming it on the next cycle (= [`Session::load_context`],
    /// [`Session::prepare`], [`Session::commit`]). Its cost is linear in the streamed
    /// cycles and its memory the trajectory's points: call it between cycles, never inside
    /// one — or prepare on another thread and only commit in the cycle thread.
    pub fn load_trajectory(&mut self, trajectory: &Trajectory) -> Result<LoadReport, RsiError> {
        let context = self.load_context()?;
        let prepared = Session::prepare(&self.config, &context, trajectory.clone())?;
        self.commit(prepared)
    }

    /// Check `trajectory` against `config` and `context` without touching a session (any
    /// thread). Refused when: the trajectory is empty, non-finite or its times do not
    /// increase; its first point is farther than `start_tolerance_deg` from the actual pose
    /// and no approach is configured; any streamed sample (approach and trajectory, exactly
    /// as the cycle will compute it) leaves the joint limits or the correction range, or
    /// steps faster than speed × `speed_factor`, or (with `check_accel`) accelerates harder
    /// than accel × `accel_factor`, counting the start and the end at rest.
    pub fn prepare(
        config: &SessionConfig,
        context: &LoadContext,
        trajectory: Trajectory,
    ) -> Result<PreparedLoad, RsiError> {
        config.validate()?;
        let points = trajectory.points;
        let first = points.first().ok_or(RsiError::EmptyTrajectory)?;
        let t_end = check_points(&points)?;
        let first_deg = first.q_rad.map(f64::to_degrees);
        let cycle_s = config.cycle_s;
        let t0 = first.t_s;
        let approach = approach_to(config, context, &first_deg)?;

        // Refuse an over-long load before walking it (the walk below is linear in cycles).
        let approach_s = approach.as_ref().map_or(0.0, |a| a.cycles as f64 * cycle_s);
        let total_s = approach_s + (t_end - t0);
        if total_s.is_nan() || total_s > config.max_duration_s {
            return Err(RsiError::TooLong {
                duration_s: total_s,
                max_s: config.max_duration_s,
            });
        }
        let approach_len = approach.as_ref().map_or(0, |a| a.cycles);
        let inner = inner_samples(cycle_s, t0, t_end);
        let has_last = points.len() > 1 || approach_len + inner == 0;
        let motion = Motion {
            points,
            approach,
            approach_len,
            inner,
            has_last,
            t0,
            cycle_s,
        };
        validate_motion(config, context, &motion)?;
        let trajectory_cycles = motion.len() - approach_len;
        let report = LoadReport {
            approach_cycles: approach_len,
            trajectory_cycles,
            duration_s: motion.len() as f64 * cycle_s,
        };
        Ok(PreparedLoad {
            context: *context,
            motion,
            report,
        })
    }

    /// Start streaming a prepared trajectory on the next cycle. Cheap (no allocation, no
    /// walk over the trajectory); refused when the session is not in the context the load
    /// was checked in (it moved, or its start pose changed).
    pub fn commit(&mut self, prepared: PreparedLoad) -> Result<LoadReport, RsiError> {
        let now = self.load_context()?;
        if now.start_deg != prepared.context.start_deg || now.cmd_deg != prepared.context.cmd_deg {
            return Err(RsiError::StaleLoad);
        }
        let report = prepared.report;
        self.state = if prepared.motion.approach_len > 0 {
            SessionState::Approaching
        } else {
            SessionState::Streaming
        };
        self.motion = Some(prepared.motion);
        self.index = 0;
        self.seg = 0;
        self.step_deg = [0.0; 6];
        Ok(report)
    }

    /// The robot has gone (no packet for longer than its controller keeps an RSI context):
    /// forget the start pose and the trajectory. The next frame is a new context, whose
    /// `AIPos` becomes the new start pose, with zero correction.
    pub fn robot_lost(&mut self) {
        self.start_deg = None;
        self.motion = None;
        self.index = 0;
        self.seg = 0;
        self.step_deg = [0.0; 6];
        self.before_last = None;
        self.last_delay = None;
        self.state = SessionState::WaitingForRobot;
    }
}

/// The session's pose when a load was checked (see [`Session::load_context`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadContext {
    /// The start pose: corrections are measured from it.
    pub start_deg: [f64; 6],
    /// The commanded pose the motion starts from.
    pub cmd_deg: [f64; 6],
    /// The robot's actual pose (for the start tolerance).
    pub actual_deg: [f64; 6],
}

/// A checked trajectory, ready for [`Session::commit`].
#[derive(Debug, Clone, PartialEq)]
pub struct PreparedLoad {
    context: LoadContext,
    motion: Motion,
    report: LoadReport,
}

impl PreparedLoad {
    /// What the load will stream.
    pub fn report(&self) -> LoadReport {
        self.report
    }
}

/// A synchronised raised-cosine move from the commanded pose to `to_deg`:
/// q(t) = q0 + Δ·(1 − cos(πt/T))/2, peak speed πΔ/(2T), peak acceleration π²Δ/(2T²), with
/// T the smallest whole number of cycles that keeps every axis within its approach limits.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Approach {
    from_deg: [f64; 6],
    to_deg: [f64; 6],
    cycles: usize,
}

impl Approach {
    fn new(
        config: &SessionConfig,
        from_deg: &[f64; 6],
        to_deg: &[f64; 6],
        a: &ApproachConfig,
    ) -> Approach {
        let accel = config.limits.accel_deg_s2();
        let pi = std::f64::consts::PI;
        let mut t_s = 0.0_f64;
        for i in 0..6 {
            let d = (to_deg[i] - from_deg[i]).abs();
            let v = config.limits.speed_deg_s[i] * a.speed_factor * config.speed_factor;
            let acc = accel[i] * a.accel_factor * config.accel_factor;
            t_s = t_s
                .max(pi * d / (2.0 * v))
                .max(pi * (d / (2.0 * acc)).sqrt());
        }
        // `as` saturates; `prepare` refuses anything longer than max_duration_s.
        let cycles = (t_s / config.cycle_s).ceil().max(1.0) as usize;
        Approach {
            from_deg: *from_deg,
            to_deg: *to_deg,
            cycles,
        }
    }

    /// Sample `k` (0-based) of the move; the last one is exactly `to_deg`.
    fn sample(&self, k: usize) -> [f64; 6] {
        let n = self.cycles;
        if k + 1 >= n {
            return self.to_deg;
        }
        let s = (1.0 - (std::f64::consts::PI * (k + 1) as f64 / n as f64).cos()) / 2.0;
        per_axis(|i| self.from_deg[i] + (self.to_deg[i] - self.from_deg[i]) * s)
    }
}

/// What a load streams, one absolute pose per cycle, computed when the cycle asks for it:
/// `approach_len` approach samples, then `inner` samples of the trajectory's cubic at
/// t0 + k·cycle (k = 1 … inner), then (`has_last`) exactly the last point.
#[derive(Debug, Clone, PartialEq)]
struct Motion {
    points: Vec<StreamPoint>,
    approach: Option<Approach>,
    approach_len: usize,
    inner: usize,
    has_last: bool,
    t0: f64,
    cycle_s: f64,
}

impl Motion {
    fn len(&self) -> usize {
        self.approach_len + self.inner + usize::from(self.has_last)
    }

    /// The last commanded pose of the motion, in degrees.
    /// Without `has_last` (a single point reached by the approach) that is the approach's end.
    fn last_deg(&self) -> Option<[f64; 6]> {
        if self.has_last || self.inner > 0 {
            self.points.last().map(|p| p.q_rad.map(f64::to_degrees))
        } else {
            self.approach.map(|a| a.to_deg)
        }
    }

    /// Sample `k` (0-based, < `len()`) in degrees. `seg` is a cursor into the trajectory's
    /// segments that is moved to the sample's segment (either way, so a replayed cycle is
    /// right too).
    fn sample(&self, k: usize, seg: &mut usize) -> [f64; 6] {
        if k < self.approach_len {
            return match &self.approach {
                Some(a) => a.sample(k),
                None => self
                    .points
                    .first()
                    .map_or([0.0; 6], |p| p.q_rad.map(f64::to_degrees)),
            };
        }
        let j = k - self.approach_len;
        if j >= self.inner {
            return self.last_deg().unwrap_or([0.0; 6]);
        }
        let t = self.t0 + (j + 1) as f64 * self.cycle_s;
        let pts = self.points.as_slice();
        while *seg > 0 && pts.get(*seg).is_some_and(|p| p.t_s >= t) {
            *seg -= 1;
        }
        while pts.get(*seg + 1).is_some_and(|p| p.t_s < t) {
            *seg += 1;
        }
        match crate::interp::hermite(pts, *seg, t) {
            Some(q) => q.map(f64::to_degrees),
            None => self.last_deg().unwrap_or([0.0; 6]),
        }
    }
}

/// The times of `points` are finite and strictly increasing and their joints finite;
/// returns the last point's time, s (−∞ for no points).
fn check_points(points: &[StreamPoint]) -> Result<f64, RsiError> {
    let mut prev_t = f64::NEG_INFINITY;
    for (index, p) in points.iter().enumerate() {
        if !(p.t_s.is_finite() && p.t_s > prev_t) {
            return Err(RsiError::NonIncreasingTime {
                index,
                t_s: p.t_s,
                prev_t_s: prev_t,
            });
        }
        prev_t = p.t_s;
        if let Some(j) = p.q_rad.iter().position(|v| !v.is_finite()) {
            return Err(RsiError::NonFinite {
                index,
                joint: JOINT_NAMES[j],
            });
        }
    }
    Ok(prev_t)
}

/// The approach move from `context`'s commanded pose to the trajectory's first point
/// `first_deg`, `None` when it is exactly there. Refused when the first point is farther
/// than the start tolerance from the actual pose and no approach is configured.
fn approach_to(
    config: &SessionConfig,
    context: &LoadContext,
    first_deg: &[f64; 6],
) -> Result<Option<Approach>, RsiError> {
    // Approach: needed whenever the first point is not exactly the commanded pose; only
    // allowed beyond the tolerance when configured.
    let far =
        (0..6).find(|&i| (first_deg[i] - context.actual_deg[i]).abs() > config.start_tolerance_deg);
    let approach = match (far, config.approach) {
        (Some(i), None) => {
            return Err(RsiError::StartTooFar {
                joint: JOINT_NAMES[i],
                first_deg: first_deg[i],
                actual_deg: context.actual_deg[i],
                tolerance_deg: config.start_tolerance_deg,
            })
        }
        (Some(_), Some(a)) => a,
        // Within tolerance: settle with the gentle default profile.
        (None, a) => a.unwrap_or_default(),
    };
    Ok((*first_deg != context.cmd_deg)
        .then(|| Approach::new(config, &context.cmd_deg, first_deg, &approach)))
}

/// How many samples of the trajectory's cubic the motion streams before its last point:
/// the number of k ≥ 1 with t0 + k·cycle_s before `t_end` (less a margin of
/// 1e-9·max(cycle_s, 1) s), sampled by `crate::interp::hermite`; the last point follows
/// exactly. The caller has refused spans longer than `max_duration_s`.
fn inner_samples(cycle_s: f64, t0: f64, t_end: f64) -> usize {
    // An estimate, then corrected by the exact test both ways.
    let end_margin = 1e-9 * cycle_s.max(1.0);
    let before_end = |k: usize| t0 + k as f64 * cycle_s < t_end - end_margin;
    let span_cycles = (t_end - end_margin - t0) / cycle_s;
    let mut inner = if span_cycles > 1.0 {
        // ≤ max_duration_s / cycle_s: checked by the caller, so the cast is in range
        span_cycles.ceil() as usize - 1
    } else {
        0
    };
    while inner > 0 && !before_end(inner) {
        inner -= 1;
    }
    while before_end(inner + 1) {
        inner += 1;
    }
    inner
}

/// Every streamed sample of `motion`, walked once as the cycle will compute it (no sample is
/// stored): joint limits, correction range, speed and acceleration, ending at rest.
fn validate_motion(
    config: &SessionConfig,
    context: &LoadContext,
    motion: &Motion,
) -> Result<(), RsiError> {
    let cycle_s = config.cycle_s;
    let n = motion.len();
    let l = &config.limits;
    let accel = l.accel_deg_s2();
    let step_max_deg = per_axis(|i| l.speed_deg_s[i] * config.speed_factor * cycle_s);
    let dstep_max_deg = per_axis(|i| accel[i] * config.accel_factor * cycle_s * cycle_s);
    let eps = 1e-9;
    let approach_len = motion.approach_len;
    let t_of = |k: usize| {
        // Time from the trajectory's first point (negative during the approach).
        (k as f64 + 1.0 - approach_len as f64) * cycle_s
    };
    let start = &context.start_deg;
    let mut prev = context.cmd_deg;
    let mut prev_step = [0.0; 6];
    let mut seg = 0usize;
    // One extra iteration for "then at rest".
    for k in 0..=n {
        let q = if k < n {
            motion.sample(k, &mut seg)
        } else {
            prev
        };
        for i in 0..6 {
            let t_s = t_of(k);
            if !q[i].is_finite() || q[i] < l.min_deg[i] - eps || q[i] > l.max_deg[i] + eps {
                return Err(RsiError::JointLimit {
                    joint: JOINT_NAMES[i],
                    q_deg: q[i],
                    min_deg: l.min_deg[i],
                    max_deg: l.max_deg[i],
                    t_s,
                });
            }
            let corr = q[i] - start[i];
            if corr.abs() > config.correction_range_deg[i] + eps {
                return Err(RsiError::CorrectionRange {
                    joint: JOINT_NAMES[i],
                    correction_deg: corr,
                    range_deg: config.correction_range_deg[i],
                    t_s,
                });
            }
            let step = q[i] - prev[i];
            if step.abs() > step_max_deg[i] * (1.0 + eps) + eps {
                return Err(RsiError::SpeedLimit {
                    joint: JOINT_NAMES[i],
                    speed_deg_s: step.abs() / cycle_s,
                    limit_deg_s: l.speed_deg_s[i] * config.speed_factor,
                    t_s,
                });
            }
            let dstep = step - prev_step[i];
            if config.check_accel && dstep.abs() > dstep_max_deg[i] * (1.0 + 1e-6) + eps {
                return Err(RsiError::AccelLimit {
                    joint: JOINT_NAMES[i],
                    accel_deg_s2: dstep.abs() / (cycle_s * cycle_s),
                    limit_deg_s2: accel[i] * config.accel_factor,
                    t_s,
                });
            }
            prev_step[i] = step;
        }
        prev = q;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ReplyFrame;

    pub(crate) fn kr210() -> JointLimits {
        serde_json::from_str(include_str!("../config/kr210_r2700_2_limits.json")).unwrap()
    }

    const HOME_DEG: [f64; 6] = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0];

    fn frame(q_deg: [f64; 6], ipoc: u64) -> RobotFrame {
        RobotFrame {
            ai_pos_deg: q_deg,
            ipoc,
            ..RobotFrame::default()
        }
    }

    /// Raised-cosine move from `from_deg` by `delta_deg` over `duration_s`, sampled every
    /// `dt_s` (deliberately not the cycle period).
    fn cosine(from_deg: [f64; 6], delta_deg: [f64; 6], duration_s: f64, dt_s: f64) -> Trajectory {
        let n = (duration_s / dt_s).ceil() as usize;
        let points = (0..=n)
            .map(|k| {
                let t = (k as f64 * dt_s).min(duration_s);
                let s = (1.0 - (std::f64::consts::PI * t / duration_s).cos()) / 2.0;
                StreamPoint {
                    t_s: t,
                    q_rad: std::array::from_fn(|i| (from_deg[i] + delta_deg[i] * s).to_radians()),
                    qd_rad_s: None,
                }
            })
            .collect();
        Trajectory { points }
    }

    /// Run `cycles` cycles with an ideal robot; returns the corrections sent.
    fn run(s: &mut Session, cycles: usize) -> Vec<[f64; 6]> {
        let mut reply = Reply::default();
        let mut out = Vec::new();
        for k in 0..cycles {
            let q = s.commanded_deg();
            s.update(&frame(q, 1000 + 4 * k as u64), &mut reply)
                .unwrap();
            out.push(s.correction_deg());
        }
        out
    }

    fn started(config: SessionConfig) -> Session {
        let mut s = Session::new(config).unwrap();
        let mut reply = Reply::default();
        s.update(&frame(HOME_DEG, 1), &mut reply).unwrap();
        s
    }

    #[test]
    fn a_late_reply_reported_by_the_controller_is_replayed_from_the_held_pose() {
        let mut s = started(SessionConfig::new(kr210(), 0.004));
        s.load_trajectory(&cosine(
            HOME_DEG,
            [90.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            2.1,
            0.01,
        ))
        .unwrap();
        let mut reply = Reply::default();
        let mut held = s.commanded_deg();
        let mut delay = 0u64;
        let mut robot_steps: Vec<f64> = Vec::new();
        for k in 0..400u64 {
            // every 7th reply is "late": the robot keeps its previous command
            let mut f = frame(held, 1000 + 4 * k);
            f.delay = Some(delay);
            s.update(&f, &mut reply).unwrap();
            if k % 7 == 3 {
                delay += 1;
            } else {
                let c = s.commanded_deg();
                robot_steps.push((c[0] - held[0]).abs());
                held = c;
            }
        }
        let max = robot_steps.iter().copied().fold(0.0, f64::max);
        assert!(
            max <= s.step_max_deg()[0] + 1e-9,
            "the robot saw a step of {max}° (limit {}°)",
            s.step_max_deg()[0]
        );
        assert_eq!(s.counters().late_reported, delay - u64::from(400 % 7 > 3));
        // no sample lost: the robot still arrives exactly
        for k in 400..1200u64 {
            let mut f = frame(held, 1000 + 4 * k);
            f.delay = Some(delay);
            s.update(&f, &mut reply).unwrap();
            held = s.commanded_deg();
        }
        assert_eq!(s.state(), SessionState::Finished);
        assert!((held[0] - (HOME_DEG[0] + 90.0)).abs() < 1e-9, "{held:?}");
    }

    #[test]
    fn first_frame_is_the_start_pose_and_the_session_holds() {
        let mut s = Session::new(SessionConfig::new(kr210(), 0.004)).unwrap();
        assert_eq!(s.state(), SessionState::WaitingForRobot);
        let mut reply = Reply::default();
        let st = s.update(&frame(HOME_DEG, 77), &mut reply).unwrap();
        assert_eq!(
            st,
            CycleStatus::Holding {
                state: SessionState::Holding
            }
        );
        assert_eq!(s.start_deg(), Some(HOME_DEG));
        let text = std::str::from_utf8(reply.as_bytes()).unwrap();
        assert!(
            text.contains("<AK A1=\"0.000000\" A2=\"0.000000\""),
            "{text}"
        );
        assert!(text.ends_with("<IPOC>77</IPOC></Sen>"), "{text}");
        // A later frame at another pose does not move the start pose.
        s.update(&frame([1.0; 6], 81), &mut reply).unwrap();
        assert_eq!(s.start_deg(), Some(HOME_DEG));
        assert_eq!(s.correction_deg(), [0.0; 6]);
    }

    #[test]
    fn streams_a_trajectory_and_arrives_exactly_at_the_last_point() {
        let mut s = started(SessionConfig::new(kr210(), 0.004));
        let delta = [10.0, -5.0, 8.0, 20.0, -10.0, 30.0];
        let t = cosine(HOME_DEG, delta, 2.0, 0.01);
        let report = s.load_trajectory(&t).unwrap();
        assert_eq!(report.approach_cycles, 0);
        assert_eq!(report.trajectory_cycles, 500);
        let c = run(&mut s, 520);
        assert_eq!(s.state(), SessionState::Finished);
        let last = t.points.last().unwrap().q_rad.map(f64::to_degrees);
        assert_eq!(s.commanded_deg(), last, "exactly the last point");
        // Halfway the correction is half the move (raised cosine, symmetric).
        for i in 0..6 {
            assert!((c[249][i] - delta[i] / 2.0).abs() < 1e-9 + delta[i].abs() * 0.01);
            assert_eq!(c[519][i], last[i] - HOME_DEG[i]);
        }
        assert_eq!(s.counters().speed_clamps, 0);
        assert_eq!(s.counters().position_clamps, 0);
    }

    #[test]
    fn works_at_the_12_ms_cycle() {
        let mut s = started(SessionConfig::new(kr210(), 0.012));
        let t = cosine(HOME_DEG, [5.0; 6], 1.2, 0.004);
        let report = s.load_trajectory(&t).unwrap();
        assert_eq!(report.trajectory_cycles, 100);
        run(&mut s, 110);
        assert_eq!(s.state(), SessionState::Finished);
    }

    #[test]
    fn a_too_fast_trajectory_is_refused_with_the_evidence() {
        let mut s = started(SessionConfig::new(kr210(), 0.004));
        // 60° in 0.5 s on A1: peak π·60/(2·0.5) ≈ 188°/s > 116.8°/s.
        let t = cosine(HOME_DEG, [60.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.5, 0.004);
        let mut cfg = s.config().clone();
        cfg.check_accel = false;
        let mut s2 = started(cfg);
        for sess in [&mut s, &mut s2] {
            match sess.load_trajectory(&t) {
                Err(RsiError::SpeedLimit {
                    joint: "A1",
                    speed_deg_s,
                    limit_deg_s,
                    ..
                }) => {
                    assert!(speed_deg_s > 116.8 && (limit_deg_s - 116.8).abs() < 1e-9);
                }
                Err(RsiError::AccelLimit { joint: "A1", .. }) => {}
                other => panic!("{other:?}"),
            }
            assert_eq!(
                sess.state(),
                SessionState::Holding,
                "refused loads change nothing"
            );
        }
    }

    #[test]
    fn the_limiter_never_steps_above_the_speed_limit_times_the_factor() {
        let mut cfg = SessionConfig::new(kr210(), 0.004);
        cfg.speed_factor = 0.5;
        let mut s = started(cfg);
        let step_max = s.step_max_deg();
        assert!((step_max[0] - 116.8 * 0.5 * 0.004).abs() < 1e-12);
        // Drive the limiter directly with a far target: every step is bounded, direction kept.
        let target = [30.0, -60.0, 100.0, -50.0, 60.0, 90.0];
        for _ in 0..2000 {
            let before = s.cmd_deg;
            s.apply(target);
            for i in 0..6 {
                assert!((s.cmd_deg[i] - before[i]).abs() <= step_max[i] * (1.0 + 1e-12));
            }
        }
        assert_eq!(s.commanded_deg(), target);
        assert!(s.counters().speed_clamps > 0);
        // A trajectory needing 0.8 of the speed limit is refused at 0.5.
        let mut s = started({
            let mut c = SessionConfig::new(kr210(), 0.004);
            c.speed_factor = 0.5;
            c.check_accel = false;
            c
        });
        // Peak speed πΔ/(2T) = 0.8 · 220°/s with T = 0.5 s.
        let delta_a6 = 0.8 * 220.0 * 2.0 * 0.5 / std::f64::consts::PI;
        let t = cosine(HOME_DEG, [0.0, 0.0, 0.0, 0.0, 0.0, delta_a6], 0.5, 0.004);
        assert!(matches!(
            s.load_trajectory(&t),
            Err(RsiError::SpeedLimit { joint: "A6", .. })
        ));
    }

    #[test]
    fn never_outside_the_joint_limits_or_the_correction_range() {
        let mut s = started(SessionConfig::new(kr210(), 0.004));
        // A2's upper limit is −5°: from −90° a +100° target is beyond it and beyond ±90°.
        let (lo, hi) = s.allowed_range_deg();
        assert_eq!(hi[1], -5.0);
        assert_eq!(lo[1], -140.0);
        assert_eq!(hi[0], 90.0);
        assert_eq!(lo[2], -0.0_f64.max(-120.0).max(90.0 - 90.0));
        for _ in 0..5000 {
            s.apply([500.0, 100.0, -500.0, 400.0, 200.0, -400.0]);
            let q = s.commanded_deg();
            let c = s.correction_deg();
            for i in 0..6 {
                assert!(q[i] >= kr210().min_deg[i] && q[i] <= kr210().max_deg[i]);
                assert!(c[i].abs() <= 90.0 + 1e-9);
            }
        }
        assert_eq!(s.commanded_deg(), [90.0, -5.0, 0.0, 90.0, 125.0, -90.0]);

        // At load time the same limits refuse with the evidence.
        let mut s = started(SessionConfig::new(kr210(), 0.004));
        let t = cosine(HOME_DEG, [0.0, 0.0, -91.2, 0.0, 0.0, 0.0], 6.0, 0.004);
        let err = s.load_trajectory(&t).unwrap_err();
        assert!(
            matches!(err, RsiError::CorrectionRange { joint: "A3", .. }),
            "{err:?}"
        );
        let msg = err.to_string();
        assert!(
            msg.starts_with("A3 correction -90.0") && msg.ends_with("exceeds the RSI range ±90.0°"),
            "{msg}"
        );
        let t = cosine(HOME_DEG, [0.0, 88.0, 0.0, 0.0, 0.0, 0.0], 6.0, 0.004);
        let err = s.load_trajectory(&t).unwrap_err();
        assert!(
            matches!(err, RsiError::JointLimit { joint: "A2", max_deg, .. } if max_deg == -5.0),
            "{err:?}"
        );
        assert!(err.to_string().starts_with("joint A2 = -4."), "{err}");
    }

    #[test]
    fn a_far_first_point_is_refused_without_approach() {
        let mut s = started(SessionConfig::new(kr210(), 0.004));
        let mut from = HOME_DEG;
        from[3] += 5.0;
        let t = cosine(from, [1.0; 6], 1.0, 0.004);
        let err = s.load_trajectory(&t).unwrap_err();
        assert_eq!(
            err,
            RsiError::StartTooFar {
                joint: "A4",
                first_deg: 5.0,
                actual_deg: 0.0,
                tolerance_deg: 0.5
            }
        );
        assert_eq!(s.state(), SessionState::Holding);
    }

    #[test]
    fn a_far_first_point_is_approached_slowly_when_allowed() {
        let mut cfg = SessionConfig::new(kr210(), 0.004);
        cfg.approach = Some(ApproachConfig {
            speed_factor: 0.1,
            accel_factor: 0.25,
        });
        let mut s = started(cfg);
        let mut from = HOME_DEG;
        from[0] += 20.0;
        let t = cosine(from, [1.0; 6], 1.0, 0.004);
        let report = s.load_trajectory(&t).unwrap();
        // 20° at 11.68°/s peak: T ≥ π·20/(2·11.68) ≈ 2.69 s.
        assert!(report.approach_cycles as f64 * 0.004 >= 2.68, "{report:?}");
        let c = run(
            &mut s,
            report.approach_cycles + report.trajectory_cycles + 5,
        );
        let accel = kr210().accel_deg_s2();
        let mut prev_step = [0.0; 6];
        for k in 1..report.approach_cycles {
            for i in 0..6 {
                let step = c[k][i] - c[k - 1][i];
                assert!(step.abs() <= 116.8 * 0.1 * 0.004 * (1.0 + 1e-9) || i != 0);
                assert!(
                    (step - prev_step[i]).abs()
                        <= accel[i] * 0.25 * 0.004 * 0.004 * (1.0 + 1e-6) + 1e-12
                );
                prev_step[i] = step;
            }
        }
        assert_eq!(
            c[report.approach_cycles - 1][0],
            20.0,
            "approach ends exactly on the first point"
        );
        assert_eq!(s.state(), SessionState::Finished);
    }

    #[test]
    fn a_small_start_gap_within_tolerance_is_closed_gently() {
        let mut s = started(SessionConfig::new(kr210(), 0.004));
        let mut from = HOME_DEG;
        from[5] += 0.3;
        let report = s
            .load_trajectory(&cosine(from, [2.0; 6], 1.0, 0.004))
            .unwrap();
        assert!(report.approach_cycles > 1);
    }

    #[test]
    fn a_malformed_frame_is_counted_and_answered_without_a_velocity_step() {
        let mut s = started(SessionConfig::new(kr210(), 0.004));
        s.load_trajectory(&cosine(HOME_DEG, [10.0; 6], 1.0, 0.004))
            .unwrap();
        let mut c = run(&mut s, 100);
        let mut reply = Reply::default();
        let bad = b"<Rob Type=\"KUKA\"><AIPos A1=\"#\" A2=\"0\" A3=\"0\" A4=\"0\" A5=\"0\" A6=\"0\"/><IPOC>5555</IPOC></Rob>";
        let st = s.update_packet(bad, &mut reply).unwrap();
        assert!(
            matches!(
                st,
                CycleStatus::HeldMalformed {
                    error: RsiError::InvalidNumber {
                        element: "AIPos",
                        attribute: "A1",
                        ..
                    }
                }
            ),
            "{st:?}"
        );
        assert_eq!(s.counters().malformed_frames, 1);
        c.push(s.correction_deg());
        let back = ReplyFrame::parse(reply.as_bytes(), "AK", None).unwrap();
        assert_eq!(back.ipoc, 5555);
        for i in 0..6 {
            assert!((back.correction_deg[i] - c[100][i]).abs() < 1e-4);
        }
        // No IPOC at all: counted, not answered, error returned.
        assert!(s.update_packet(b"garbage", &mut reply).is_err());
        assert!(reply.is_empty());
        assert_eq!(s.counters().malformed_frames, 2);
        assert_eq!(s.counters().unanswered_frames, 1);
        c.extend(run(&mut s, 1));
        // Too many in a row while moving: a ramp down, then stopped.
        for _ in 0..5 {
            s.update_packet(bad, &mut reply).unwrap();
            c.push(s.correction_deg());
        }
        assert_eq!(s.state(), SessionState::Stopping);
        for _ in 0..200 {
            s.update_packet(bad, &mut reply).unwrap();
            c.push(s.correction_deg());
        }
        assert_eq!(s.state(), SessionState::Stopped);
        // Nowhere a step beyond the speed limit or a change of step beyond the acceleration
        // limit (the stream's own second differences), malformed frames included.
        let (step, dstep) = (s.step_max_deg(), s.dstep_max_deg());
        for k in 2..c.len() {
            for i in 0..6 {
                let v = c[k][i] - c[k - 1][i];
                let a = v - (c[k - 1][i] - c[k - 2][i]);
                assert!(v.abs() <= step[i] * (1.0 + 1e-9), "cycle {k} axis {i}");
                assert!(
                    a.abs() <= dstep[i] * (1.0 + 1e-6) + 1e-12,
                    "cycle {k} axis {i}: {a}"
                );
            }
        }
    }

    #[test]
    fn a_stop_request_ramps_down_within_the_acceleration_limits() {
        let mut cfg = SessionConfig::new(kr210(), 0.004);
        cfg.accel_factor = 0.8;
        let mut s = started(cfg);
        s.load_trajectory(&cosine(
            HOME_DEG,
            [40.0, -30.0, 35.0, 60.0, 40.0, 80.0],
            4.0,
            0.004,
        ))
        .unwrap();
        let handle = s.stop_handle();
        let mut c = run(&mut s, 400);
        let moving = (0..6).any(|i| (c[399][i] - c[398][i]).abs() > 0.05);
        assert!(moving, "stop requested at speed");
        handle.request_stop();
        c.extend(run(&mut s, 600));
        assert_eq!(s.state(), SessionState::Stopped);
        let dstep = s.dstep_max_deg();
        let mut rest_at = None;
        for k in 400..c.len() {
            for i in 0..6 {
                let step = c[k][i] - c[k - 1][i];
                let prev = c[k - 1][i] - c[k - 2][i];
                assert!(
                    (step - prev).abs() <= dstep[i] * (1.0 + 1e-9) + 1e-12,
                    "cycle {k} axis {i}"
                );
            }
            if rest_at.is_none() && c[k] == c[k - 1] {
                rest_at = Some(k);
            }
        }
        let rest_at = rest_at.unwrap();
        // Must stop in about v/a: A1 ≈ 30°/s at 0.8·113.6°/s² ≈ 0.33 s ≈ 80 cycles.
        assert!(rest_at - 400 < 200, "{rest_at}");
        let reply_stop = {
            let mut r = Reply::default();
            s.update(&frame(s.commanded_deg(), 1), &mut r).unwrap();
            r
        };
        assert!(ReplyFrame::parse(reply_stop.as_bytes(), "AK", None).is_ok());
    }

    #[test]
    fn loading_needs_a_start_pose_and_a_resting_session() {
        let mut s = Session::new(SessionConfig::new(kr210(), 0.004)).unwrap();
        let t = cosine(HOME_DEG, [1.0; 6], 1.0, 0.004);
        assert_eq!(s.load_trajectory(&t), Err(RsiError::NoStartPose));
        let mut s = started(SessionConfig::new(kr210(), 0.004));
        s.load_trajectory(&t).unwrap();
        run(&mut s, 3);
        assert_eq!(
            s.load_trajectory(&t),
            Err(RsiError::Busy { state: "streaming" })
        );
        assert_eq!(
            s.load_trajectory(&Trajectory::default()).map(|_| ()),
            Err(RsiError::Busy { state: "streaming" })
        );
        let mut s = started(SessionConfig::new(kr210(), 0.004));
        assert_eq!(
            s.load_trajectory(&Trajectory::default()),
            Err(RsiError::EmptyTrajectory)
        );
        let mut bad = t.clone();
        bad.points[3].t_s = bad.points[2].t_s;
        assert!(matches!(
            s.load_trajectory(&bad),
            Err(RsiError::NonIncreasingTime { index: 3, .. })
        ));
        let mut bad = t.clone();
        bad.points[3].q_rad[4] = f64::NAN;
        assert_eq!(
            s.load_trajectory(&bad),
            Err(RsiError::NonFinite {
                index: 3,
                joint: "A5"
            })
        );
    }

    #[test]
    fn invalid_configs_name_the_field() {
        let mut c = SessionConfig::new(kr210(), 0.0);
        assert!(matches!(
            Session::new(c.clone()),
            Err(RsiError::InvalidConfig {
                field: "cycle_s",
                ..
            })
        ));
        c.cycle_s = 0.004;
        c.speed_factor = 1.5;
        assert!(matches!(
            Session::new(c),
            Err(RsiError::InvalidConfig {
                field: "speed_factor",
                ..
            })
        ));
        let json = r#"{"cycle_s":0.004,"limits":{"min_deg":[-185,-140,-120,-350,-125,-350],"max_deg":[185,-5,168,350,125,350],"speed_deg_s":[116.8,111.4,112,179,172,220],"accel_rad_s2":[1.98271,1.26288,2.56508,7.03857,1.76397,1.87268]},"approach":{}}"#;
        let c: SessionConfig = serde_json::from_str(json).unwrap();
        assert_eq!(c.correction_range_deg, [90.0; 6]);
        assert_eq!(c.approach, Some(ApproachConfig::default()));
        assert!(
            serde_json::from_str::<SessionConfig>(&json.replace("\"approach\"", "\"bogus\""))
                .is_err()
        );
    }

    #[test]
    fn the_cycle_does_not_allocate_its_reply() {
        // The reply buffer lives on the caller's side and is reused; the session holds its
        // samples in one Vec allocated at load time.
        let mut s = started(SessionConfig::new(kr210(), 0.004));
        s.load_trajectory(&cosine(HOME_DEG, [3.0; 6], 0.5, 0.004))
            .unwrap();
        let cap = s.motion.as_ref().map(|m| m.points.capacity());
        run(&mut s, 200);
        assert_eq!(s.motion.as_ref().map(|m| m.points.capacity()), cap);
    }
}
