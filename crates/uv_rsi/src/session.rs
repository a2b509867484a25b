//! The cyclic streaming session: one `update` per robot packet, no allocation, no I/O, no
//! locks. See the crate docs for the safety model.
//!
//! The session's parts: `config` ([`SessionConfig`], [`ApproachConfig`]), `load` (a
//! trajectory checked into a [`PreparedLoad`] by [`Session::prepare`], any thread) and
//! `cycle` (the [`Session`] itself, its states and the limiter every command goes through).

mod config;
mod cycle;
mod load;
#[cfg(test)]
mod tests;

pub use config::{ApproachConfig, SessionConfig, MAX_DURATION_LIMIT_S};
pub use cycle::{CycleStatus, Session, SessionCounters, SessionState, StopHandle};
pub use load::{LoadContext, LoadReport, PreparedLoad};

use crate::interp::Samples;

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
