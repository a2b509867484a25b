//! The one way a trajectory enters the bridge, whatever carried it (a `traj.json` file, a
//! `trajectory_msgs/JointTrajectory` message): joints mapped by name, then every static
//! check, each refusal naming the point, the joint and the limit. What depends on the
//! robot's pose (start tolerance, correction range, speed and acceleration as streamed) is
//! checked next by [`crate::Session::prepare`].
//!
//! Memory is bounded before anything is allocated: the point count is checked against
//! `max_points` first, and nothing is resampled (the session evaluates the motion cycle by
//! cycle).

use crate::limits::JointLimits;
use crate::session::{StreamPoint, Trajectory};
use crate::stream_config::StreamConfig;

/// Why a trajectory was refused at intake.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IntakeError {
    #[error("trajectory has {points} points, more than max_points = {max}")]
    TooManyPoints { points: usize, max: usize },
    #[error("trajectory has no points")]
    NoPoints,
    #[error("joint_names has {found} names {names:?}; the robot has 6: {expected:?}")]
    JointCount {
        found: usize,
        names: Vec<String>,
        expected: Vec<String>,
    },
    #[error("joint_names names {name} twice")]
    DuplicateJoint { name: String },
    #[error("joint_names names {name}, which the robot does not have (its joints: {expected:?})")]
    UnknownJoint { name: String, expected: Vec<String> },
    #[error("joint_names lacks {name} (given: {names:?})")]
    MissingJoint { name: String, names: Vec<String> },
    #[error("points[{index}] has {found} positions, joint_names has {expected}")]
    PositionCount {
        index: usize,
        found: usize,
        expected: usize,
    },
    #[error("points[{index}].time {t_s} s is not finite or does not increase over {prev_t_s} s")]
    Time {
        index: usize,
        t_s: f64,
        prev_t_s: f64,
    },
    #[error("points[{index}] joint {joint} is not finite")]
    NonFinite { index: usize, joint: String },
    #[error("points[{index}] has {found} velocities; give none or one per joint ({expected})")]
    VelocityCount {
        index: usize,
        found: usize,
        expected: usize,
    },
    #[error("points[{index}] velocity of joint {joint} is not finite")]
    NonFiniteVelocity { index: usize, joint: String },
    #[error("points[{index}] joint {joint} = {q_deg:.3}° is outside its limits [{min_deg:.1}°, {max_deg:.1}°]")]
    JointLimit {
        index: usize,
        joint: String,
        q_deg: f64,
        min_deg: f64,
        max_deg: f64,
    },
    #[error("trajectory lasts {duration_s:.1} s, more than max_duration_s = {max_s:.1} s")]
    TooLong { duration_s: f64, max_s: f64 },
}

/// The robot a trajectory must fit: its joint names (in the order of the RSI axes A1…A6)
/// and limits, with the stream's bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Intake {
    pub joint_names: [String; 6],
    pub limits: JointLimits,
    pub max_points: usize,
    pub max_duration_s: f64,
}

impl Intake {
    /// For a robot whose joints are `joint_names` (A1…A6 order), under `config`'s bounds.
    pub fn new(joint_names: [String; 6], limits: JointLimits, config: &StreamConfig) -> Intake {
        Intake {
            joint_names,
            limits,
            max_points: config.max_points,
            max_duration_s: config.max_duration_s,
        }
    }

    /// The axis (0–5) of each given name; refuses missing, unknown and duplicate names.
    pub fn axis_order(&self, names: &[String]) -> Result<[usize; 6], IntakeError> {
        let expected = || self.joint_names.to_vec();
        if names.len() != 6 {
            // a duplicate or unknown name explains more than the count does
            self.check_names_each(names)?;
            return Err(IntakeError::JointCount {
                found: names.len(),
                names: names.to_vec(),
                expected: expected(),
            });
        }
        self.check_names_each(names)?;
        let mut slot_of_axis = [usize::MAX; 6];
        for (slot, name) in names.iter().enumerate() {
            if let Some(axis) = self.joint_names.iter().position(|n| n == name) {
                slot_of_axis[axis] = slot;
            }
        }
        if let Some(axis) = slot_of_axis.iter().position(|&s| s == usize::MAX) {
            return Err(IntakeError::MissingJoint {
                name: self.joint_names[axis].clone(),
                names: names.to_vec(),
            });
        }
        Ok(slot_of_axis)
    }

    fn check_names_each(&self, names: &[String]) -> Result<(), IntakeError> {
        for (k, name) in names.iter().enumerate() {
            if names[..k].contains(name) {
                return Err(IntakeError::DuplicateJoint { name: name.clone() });
            }
            if !self.joint_names.contains(name) {
                return Err(IntakeError::UnknownJoint {
                    name: name.clone(),
                    expected: self.joint_names.to_vec(),
                });
            }
        }
        Ok(())
    }

    /// Check a planner's trajectory (`traj.json`): the one conversion of
    /// [`uv_core::JointTrajectory`] into the session's [`Trajectory`] (axis order, bounds).
    pub fn check_joint_trajectory(
        &self,
        traj: &uv_core::JointTrajectory,
    ) -> Result<Trajectory, IntakeError> {
        self.check_with_velocities(
            &traj.joint_names,
            traj.points.len(),
            traj.points.iter().map(|p| {
                let v = p.velocities_rad_s.as_ref().map_or(&[][..], |v| &v[..]);
                (p.t_s, &p.positions_rad[..], v)
            }),
        )
    }

    /// Check a trajectory given as `joint_names` and `n_points` points of (time in s,
    /// positions in rad in the order of `joint_names`), and return it in axis order.
    pub fn check<'p, I>(
        &self,
        joint_names: &[String],
        n_points: usize,
        points: I,
    ) -> Result<Trajectory, IntakeError>
    where
        I: IntoIterator<Item = (f64, &'p [f64])>,
    {
        self.check_with_velocities(
            joint_names,
            n_points,
            points.into_iter().map(|(t, q)| (t, q, &[][..])),
        )
    }

    /// [`Intake::check`] with each point's velocities (rad/s, in the order of `joint_names`;
    /// empty: none given there), which the bridge's interpolation follows at inner points
    /// ([`crate::interp`]).
    pub fn check_with_velocities<'p, I>(
        &self,
        joint_names: &[String],
        n_points: usize,
        points: I,
    ) -> Result<Trajectory, IntakeError>
    where
        I: IntoIterator<Item = (f64, &'p [f64], &'p [f64])>,
    {
        if n_points > self.max_points {
            return Err(IntakeError::TooManyPoints {
                points: n_points,
                max: self.max_points,
            });
        }
        if n_points == 0 {
            return Err(IntakeError::NoPoints);
        }
        let order = self.axis_order(joint_names)?;
        let mut out = Vec::with_capacity(n_points);
        let mut times = PointTimes::new(self.max_duration_s);
        for (index, (t_s, positions, velocities)) in points.into_iter().take(n_points).enumerate() {
            if positions.len() != 6 {
                return Err(IntakeError::PositionCount {
                    index,
                    found: positions.len(),
                    expected: 6,
                });
            }
            times.next(index, t_s)?;
            let q_rad = self.positions_in_axis_order(&order, index, positions)?;
            let qd_rad_s = self.velocities_in_axis_order(&order, index, velocities)?;
            out.push(StreamPoint {
                t_s,
                q_rad,
                qd_rad_s,
            });
        }
        if out.len() < n_points {
            // the iterator was shorter than announced: what came is all there is
            out.shrink_to_fit();
        }
        if out.is_empty() {
            return Err(IntakeError::NoPoints);
        }
        Ok(Trajectory { points: out })
    }

    /// Point `index`'s six positions (rad, in the given names' order, `order` mapping axis
    /// to slot) in axis order, each finite and inside its joint limits.
    fn positions_in_axis_order(
        &self,
        order: &[usize; 6],
        index: usize,
        positions: &[f64],
    ) -> Result<[f64; 6], IntakeError> {
        let mut q_rad = [0.0; 6];
        for axis in 0..6 {
            let v = positions[order[axis]];
            let joint = || self.joint_names[axis].clone();
            if !v.is_finite() {
                return Err(IntakeError::NonFinite {
                    index,
                    joint: joint(),
                });
            }
            let q_deg = v.to_degrees();
            let (lo, hi) = (self.limits.min_deg[axis], self.limits.max_deg[axis]);
            if q_deg < lo - 1e-9 || q_deg > hi + 1e-9 {
                return Err(IntakeError::JointLimit {
                    index,
                    joint: joint(),
                    q_deg,
                    min_deg: lo,
                    max_deg: hi,
                });
            }
            q_rad[axis] = v;
        }
        Ok(q_rad)
    }

    /// Point `index`'s velocities (rad/s, in the given names' order) in axis order: `None`
    /// when none were given, else six finite values.
    fn velocities_in_axis_order(
        &self,
        order: &[usize; 6],
        index: usize,
        velocities: &[f64],
    ) -> Result<Option<[f64; 6]>, IntakeError> {
        match velocities.len() {
            0 => Ok(None),
            6 => {
                let mut qd = [0.0; 6];
                for axis in 0..6 {
                    qd[axis] = velocities[order[axis]];
                    if !qd[axis].is_finite() {
                        return Err(IntakeError::NonFiniteVelocity {
                            index,
                            joint: self.joint_names[axis].clone(),
                        });
                    }
                }
                Ok(Some(qd))
            }
            found => Err(IntakeError::VelocityCount {
                index,
                found,
                expected: 6,
            }),
        }
    }
}

/// The time checks along a trajectory: each point's time finite and after the previous
/// one, and no point more than `max_duration_s` after the first.
struct PointTimes {
    max_duration_s: f64,
    /// The previous point's time, s (−∞ before the first).
    prev_t_s: f64,
    /// The first point's time, s.
    t0_s: Option<f64>,
}

impl PointTimes {
    /// Before the first point, for a trajectory of at most `max_duration_s`.
    fn new(max_duration_s: f64) -> PointTimes {
        PointTimes {
            max_duration_s,
            prev_t_s: f64::NEG_INFINITY,
            t0_s: None,
        }
    }

    /// Check point `index`'s time `t_s` and take it as the previous one.
    fn next(&mut self, index: usize, t_s: f64) -> Result<(), IntakeError> {
        if !(t_s.is_finite() && t_s > self.prev_t_s) {
            return Err(IntakeError::Time {
                index,
                t_s,
                prev_t_s: self.prev_t_s,
            });
        }
        let start = *self.t0_s.get_or_insert(t_s);
        if t_s - start > self.max_duration_s {
            return Err(IntakeError::TooLong {
                duration_s: t_s - start,
                max_s: self.max_duration_s,
            });
        }
        self.prev_t_s = t_s;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn intake() -> Intake {
        let limits: JointLimits =
            serde_json::from_str(include_str!("../config/kr210_r2700_2_limits.json")).unwrap();
        Intake::new(
            std::array::from_fn(|i| format!("joint_{}", i + 1)),
            limits,
            &StreamConfig::default(),
        )
    }

    fn names(order: &[usize]) -> Vec<String> {
        order.iter().map(|i| format!("joint_{}", i + 1)).collect()
    }

    #[test]
    fn joints_are_mapped_by_name_in_any_order() {
        let n = names(&[5, 4, 3, 2, 1, 0]);
        let p = [0.6, 0.5, 0.4, 1.5, -1.5, 0.1];
        let t = intake()
            .check(&n, 2, [(0.0, &p[..]), (1.0, &p[..])])
            .unwrap();
        assert_eq!(t.points[0].q_rad, [0.1, -1.5, 1.5, 0.4, 0.5, 0.6]);
        assert_eq!(t.points[1].t_s, 1.0);
    }

    #[test]
    fn velocities_are_reordered_like_positions_and_refused_when_bad() {
        let i = intake();
        let n = names(&[5, 4, 3, 2, 1, 0]);
        let p = [0.6, 0.5, 0.4, 1.5, -1.5, 0.1];
        let v = [6.0, 5.0, 4.0, 3.0, 2.0, 1.0];
        let t = i
            .check_with_velocities(&n, 2, [(0.0, &p[..], &v[..]), (1.0, &p[..], &[][..])])
            .unwrap();
        assert_eq!(t.points[0].qd_rad_s, Some([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]));
        assert_eq!(t.points[1].qd_rad_s, None);
        let e = i
            .check_with_velocities(&n, 1, [(0.0, &p[..], &v[..3])])
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "points[0] has 3 velocities; give none or one per joint (6)"
        );
        let mut nan = v;
        nan[0] = f64::NAN; // joint_6 in this order
        let e = i
            .check_with_velocities(&n, 1, [(0.0, &p[..], &nan[..])])
            .unwrap_err();
        assert_eq!(
            e,
            IntakeError::NonFiniteVelocity {
                index: 0,
                joint: "joint_6".into()
            }
        );
    }

    #[test]
    fn missing_extra_duplicate_and_unknown_names_are_refused_by_name() {
        let i = intake();
        let p = [0.0; 6];
        let one = |n: Vec<String>| i.check(&n, 1, [(0.0, &p[..])]).unwrap_err();
        let mut dup = names(&[0, 1, 2, 3, 4, 4]);
        assert_eq!(
            one(dup.clone()),
            IntakeError::DuplicateJoint {
                name: "joint_5".into()
            }
        );
        dup[5] = "A6".into();
        assert!(matches!(one(dup), IntakeError::UnknownJoint { name, .. } if name == "A6"));
        let five = names(&[0, 1, 2, 3, 4]);
        assert!(matches!(
            one(five),
            IntakeError::JointCount { found: 5, .. }
        ));
        let mut seven = names(&[0, 1, 2, 3, 4, 5]);
        seven.push("rail".into());
        assert!(matches!(one(seven), IntakeError::UnknownJoint { name, .. } if name == "rail"));
    }

    #[test]
    fn values_times_limits_and_sizes_are_refused_with_the_point() {
        let i = intake();
        let n = names(&[0, 1, 2, 3, 4, 5]);
        let ok = [0.0, -1.5, 1.5, 0.0, 0.5, 0.0];
        let mut nan = ok;
        nan[4] = f64::NAN;
        let e = i
            .check(&n, 2, [(0.0, &ok[..]), (0.1, &nan[..])])
            .unwrap_err();
        assert_eq!(
            e,
            IntakeError::NonFinite {
                index: 1,
                joint: "joint_5".into()
            }
        );
        let e = i
            .check(&n, 2, [(0.0, &ok[..]), (0.0, &ok[..])])
            .unwrap_err();
        assert!(matches!(e, IntakeError::Time { index: 1, .. }), "{e}");
        let mut far = ok;
        far[1] = 0.5; // A2 above -5°
        let e = i.check(&n, 1, [(0.0, &far[..])]).unwrap_err();
        assert!(
            e.to_string().contains("points[0] joint joint_2 = 28.648°"),
            "{e}"
        );
        let short = [0.0; 5];
        let e = i.check(&n, 1, [(0.0, &short[..])]).unwrap_err();
        assert!(matches!(e, IntakeError::PositionCount { found: 5, .. }));
        // the hostile case: two points 1e7 s apart, refused with its figures
        let e = i
            .check(&n, 2, [(0.0, &ok[..]), (1e7, &ok[..])])
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "trajectory lasts 10000000.0 s, more than max_duration_s = 3600.0 s"
        );
        // more points than allowed: refused before anything is read
        let e = i
            .check(&n, 2_000_000, std::iter::repeat((0.0, &ok[..])))
            .unwrap_err();
        assert_eq!(
            e,
            IntakeError::TooManyPoints {
                points: 2_000_000,
                max: 1_000_000
            }
        );
        assert_eq!(
            i.check(&n, 0, std::iter::empty()).unwrap_err(),
            IntakeError::NoPoints
        );
    }
}
