//! The cycle state machine: the [`Session`] that answers every robot frame (one `update`
//! per packet, no allocation, no I/O, no locks), its [`SessionState`]s, what a cycle
//! returns ([`CycleStatus`]), its [`SessionCounters`], the [`StopHandle`], and the limiter
//! every commanded pose goes through.

use super::config::SessionConfig;
use super::load::{LoadContext, LoadReport, Motion, PreparedLoad};
use super::Trajectory;
use crate::interp::per_axis;
use crate::protocol::{salvage_ipoc, Reply, ReplyTemplate, RobotFrame};
use crate::RsiError;
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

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
    pub(super) cmd_deg: [f64; 6],
    step_deg: [f64; 6],
    actual_deg: [f64; 6],
    state: SessionState,
    /// The loaded motion (approach, then trajectory), evaluated cycle by cycle: nothing is
    /// resampled up front, so memory is the trajectory's own points, whatever its duration.
    pub(super) motion: Option<Motion>,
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
        super::load::prepare(config, context, trajectory)
    }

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
    pub(super) fn apply(&mut self, target_deg: [f64; 6]) {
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
