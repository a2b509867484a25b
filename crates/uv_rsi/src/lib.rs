//! # uv_rsi — KUKA RSI streaming for the KR210 print cell
//!
//! A pure library (no ROS/DDS, no async runtime) with four parts:
//!
//! * [`protocol`]: parse the robot's `<Rob Type="KUKA">` packets into a [`RobotFrame`] with
//!   a small zero-allocation XML scanner, and write `<Sen Type="ImFree">` replies into a
//!   fixed buffer ([`Reply`]) from a [`ReplyTemplate`] that matches the controller's RSI
//!   ethernet config (Sen type, correction element, optional stop element, fixed fields).
//!   In parts: `protocol/walk` (the pass over a packet both parsers share),
//!   `protocol/robot_packet` (`<Rob>`), `protocol/reply` (`<Sen>`), `protocol/robot_side`
//!   (the simulator's side: parsing replies, writing robot packets).
//! * [`session`]: a ruckig-style cyclic API. Per robot packet call
//!   `session.update(&frame, &mut reply)` (or `update_packet(&bytes, &mut reply)`) and send
//!   the reply. The cycle allocates nothing, does no I/O and takes no locks (a stop request
//!   from another thread is one atomic flag). In parts: `session/config` (its
//!   configuration), `session/load` (checking a trajectory), `session/cycle` (the state
//!   machine).
//! * [`sim`]: a robot-side simulator on a real clock and a loopback driver
//!   ([`sim::run_loopback`]) that returns the `uv_print stream` summary.
//! * [`JointLimits`]: the robot's limits, always supplied by the caller (the crate ships a
//!   KR210 R2700-2 sample in `config/kr210_r2700_2_limits.json`; nothing is hard-coded).
//!
//! ```
//! use uv_rsi::{JointLimits, Reply, Session, SessionConfig};
//! let limits: JointLimits =
//!     serde_json::from_str(include_str!("../config/kr210_r2700_2_limits.json")).unwrap();
//! let mut session = Session::new(SessionConfig::new(limits, 0.004)).unwrap();
//! let mut reply = Reply::default();
//! let packet = br#"<Rob Type="KUKA"><AIPos A1="0" A2="-90" A3="90" A4="0" A5="45" A6="0"/><IPOC>4711</IPOC></Rob>"#;
//! session.update_packet(packet, &mut reply).unwrap();
//! assert!(reply.as_bytes().ends_with(b"<IPOC>4711</IPOC></Sen>"));
//! ```
//!
//! ## Safety model (what this crate does and does not guarantee)
//!
//! Corrections are **absolute offsets in degrees from the start pose**, the `AIPos` of the
//! first frame the session sees. Every commanded pose passes one limiter, in this order:
//!
//! 1. **Position**: clamp each axis into `[max(min_deg, start − range), min(max_deg, start +
//!    range)]` (joint limits ∩ RSI correction range, default ±90°), widened only to include
//!    the start pose itself. The commanded pose therefore never leaves the joint limits or
//!    the correction range (unless the robot *started* outside its limits, in which case it
//!    is never driven further out).
//! 2. **Speed**: if any axis would step more than `speed_deg_s × speed_factor × cycle_s`, the
//!    whole step is scaled down uniformly (the direction is kept). Because the previous
//!    command is inside the convex allowed box, the shortened step stays inside it too.
//!
//! Trajectories are validated **when loaded** (outside the cycle), and refused with a typed
//! error naming the axis, value, limit and time: empty, non-finite, non-increasing times,
//! longer than `max_duration_s`, outside the joint limits, outside the correction range,
//! faster than the speed limit × `speed_factor`, and (with `check_accel`, the default)
//! accelerating harder than the accel limit × `accel_factor` — counting the start and the
//! end at rest. The session follows the cubic Hermite interpolation of the points
//! ([`interp`]: exact at the input points, continuous velocity, zero velocity at both ends)
//! at the cycle period, **evaluated cycle by cycle**: nothing is resampled up front, so a
//! load's memory is its points (bounded by the intake's `max_points`), whatever its
//! duration. The load check walks exactly the samples the cycle will compute; the last
//! command is exactly the last point, and the session then holds there. The check can run
//! on another thread ([`Session::prepare`] against a [`LoadContext`]) and be swapped in
//! between two cycles ([`Session::commit`], which refuses if the session moved meanwhile).
//!
//! **Intake** ([`intake`]): what enters the bridge from a file or a ROS message goes through
//! one [`Intake`] first: joints mapped by name (any order; missing, unknown or duplicate
//! names refused by name), at most `max_points` points (checked before anything is
//! copied), finite values, increasing times, `max_duration_s`, joint limits at the points.
//!
//! **One robot** ([`bridge`]): a [`Bridge`] answers only the configured `robot_address` (or
//! the first sender); it counts what the controller counts as late (an answer sent after its
//! next packet, or none) apart from the robot's own timing gaps, and ends the session when
//! the robot has been silent for `robot_timeout_cycles`.
//!
//! **Start pose**: if the first point is farther than `start_tolerance_deg` (per axis) from
//! the robot's actual `AIPos`, the load is refused ([`RsiError::StartTooFar`]) unless
//! `approach` is configured, in which case a synchronised raised-cosine move at
//! `approach.speed_factor` / `approach.accel_factor` of the limits is prepended. Within
//! the tolerance, the (small) gap is closed by the same gentle move, never by a jump.
//!
//! **Stop**: [`Session::request_stop`] / [`StopHandle`] ramps the current velocity down
//! linearly, all axes synchronised, each within its acceleration limit × `accel_factor`,
//! along the current direction of motion (a straight line in joint space, so the last
//! centimetres may leave the planned path), then holds in `Stopped`.
//!
//! **Malformed frames** are counted and answered as a normal cycle whose actual pose is
//! unknown: the motion goes on (holding would be a velocity step no acceleration limit
//! allows). After `max_consecutive_malformed` (default 5) in a row, a moving session ramps
//! down as for a stop request. A packet whose IPOC cannot be found cannot be answered at
//! all; it is counted and `update_packet` returns the parse error with an empty reply.
//!
//! What this crate does **not** do: it does not check the robot's actual pose against the
//! command during streaming (no following-error monitor), does not know the robot's
//! kinematics (no Cartesian or collision checks), does not limit jerk, and the acceleration
//! limit is checked on the interpolated trajectory (at the cycle times) and used in the stop ramp but not enforced
//! cycle by cycle. The controller's own RSI limits (`AXISCORR` range) and the robot's
//! safety controller remain the last line of defence and must be configured.
//!
//! ## The simulators
//!
//! [`sim::run_simulator`] (Rust) and `tests/rsi_sim.py` (Python, written separately, stdlib
//! only) play the controller: a packet every cycle on a real clock, a cycle counted late when
//! the reply with its IPOC has not arrived by the next send, replies with another IPOC (or
//! after the deadline) ignored and counted as stale, stop after the late limit. Their axes are
//! ideal (the next `AIPos` is start + last accepted correction): no dynamics, no following
//! error, no controller-side filtering. Both refuse non-loopback addresses.
//!
//! A controller's clock and receive path are real-time; a simulator on a shared VM is not, and
//! its own stalls (tens of milliseconds when the hypervisor deschedules the vCPU) used to be
//! booked as the PC's late replies: after a stall it sent the missed packets back to back
//! and judged each one microseconds later (≈ 15 "late" cycles per 60 ms stall, now a test).
//! Both simulators now (1) re-anchor their schedule when their own send is more than
//! [`sim::OVERRUN_FRACTION`] of a cycle late, counting a `clock_overrun` instead of bursting,
//! so the PC always has ≥ 0.9 cycle, and (2) judge a reply by when it reached the robot's
//! socket, not by when the simulator got round to reading it: by the kernel's receive
//! timestamp (`SO_TIMESTAMPNS`; `recvmsg` in both). A late count is then the PC's: its
//! answer had not reached the robot's socket within the cycle.
//!
//! ## Timing
//!
//! Measured on the shared 2-core development VM while other builds were running (load 3–10),
//! so read them as upper bounds: parsing one 361-byte `<Rob>` packet ≈ 1.4–2 µs, `update` +
//! writing the reply ≈ 0.2–0.3 µs, `update_packet` (parse + update + build) ≈ 1.9 µs
//! (`cargo bench -p uv_rsi --bench cycle`). Over UDP on 127.0.0.1 (`cargo run --release -p
//! uv_rsi --example rsi_latency -- --cycles 100000`, 400 s at 4 ms, under `chrt -f 50`, nothing
//! else running; 2026-12-14) the PC side took p50 8.3 µs, p99 34 µs, **p99.9 122 µs**, max
//! 406 µs from `recv` returning to `send` returning: no answer took over 1 ms once the bridge
//! had the packet. Counted from the packet's kernel arrival at the PC's socket the figures are
//! p50 60 µs, p99 198 µs, p99.9 776 µs, max 55.9 ms: 26 packets waited longer than a cycle for
//! the bridge thread to be scheduled at all, at real-time priority on an otherwise idle
//! machine — most likely the VM's vCPU was not running (the simulator's own clock stalled 153
//! times, by up to 71 ms, in the same run). The simulated controller counted **18 late cycles** (0.018 %),
//! 14 of them closed at one of its own clock stalls and 4 while it kept time. Before the
//! simulator fix the same benchmark counted 199 (each stall booked ≈ 15 times). A stock kernel on
//! a shared VM is not a real-time host: run the bridge on an isolated core of a PREEMPT_RT
//! host with a real-time scheduling policy; the figures above bound what the bridge itself
//! costs.

//! ## Testing
//!
//! Unit tests beside the code (one per safety rule in `session`), integration tests in
//! `tests/` (loopback against the Rust simulator, against the Python simulator when
//! `python3` exists, proptest properties of the parser and the session), an ignored
//! long random-bytes stress test (`--ignored`), and the cargo-fuzz target
//! `fuzz/fuzz_targets/rsi_xml.rs` (`cd fuzz && cargo +nightly fuzz run rsi_xml`).

// `rt` holds the one unsafe call (sched_setscheduler); everything else is safe code.
#![deny(unsafe_code)]

pub mod bridge;
mod error;
pub mod intake;
pub mod interp;
mod limits;
pub mod protocol;
pub mod rt;
pub mod session;
pub mod sim;
pub mod stream_config;
mod xml;

pub use bridge::{Bridge, LinkCounters, Packet};
pub use error::{RsiError, JOINT_NAMES};
pub use intake::{Intake, IntakeError};
pub use limits::{JointLimits, LimitsFileError};
pub use protocol::{
    CartesianPose, FixedElement, Reply, ReplyConfig, ReplyFrame, ReplyTemplate, RobotFrame,
    StopElement,
};
pub use session::{
    ApproachConfig, CycleStatus, LoadContext, LoadReport, PreparedLoad, Session, SessionConfig,
    SessionCounters, SessionState, StopHandle, StreamPoint, Trajectory,
};
pub use sim::{LoopbackConfig, LoopbackReport, LoopbackSummary, SimConfig, SimStats};
pub use stream_config::{
    OnNewTrajectory, RobotAddress, RobotAddressError, StreamConfig, StreamConfigError,
};

/// Parse a robot packet (same as [`RobotFrame::parse`]); exposed for the fuzz target.
pub fn parse_robot_frame(buf: &[u8]) -> Result<RobotFrame, RsiError> {
    RobotFrame::parse(buf)
}
