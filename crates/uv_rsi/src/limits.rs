//! Joint limits, passed in by the caller (never hard-coded here).

use crate::{RsiError, JOINT_NAMES};
use serde::{Deserialize, Serialize};

/// Position, speed and acceleration limits of the six axes.
///
/// The crate ships a sample for the KR210 R2700-2 in `config/kr210_r2700_2_limits.json`; the
/// library itself never assumes a robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLimits {
    /// Lower position limit per axis in degrees.
    pub min_deg: [f64; 6],
    /// Upper position limit per axis in degrees.
    pub max_deg: [f64; 6],
    /// Maximum speed per axis in °/s.
    pub speed_deg_s: [f64; 6],
    /// Maximum acceleration per axis in rad/s² (the unit robot data sheets use).
    pub accel_rad_s2: [f64; 6],
}

impl JointLimits {
    /// The limits of a robot model (URDF position and speed limits, acceleration limits
    /// from the robot parameter file), so the bridge and the planners share one source.
    /// A joint without an acceleration limit is an error naming it: the stop ramp and the
    /// trajectory check need a real number, not a guess.
    pub fn from_robot(robot: &uv_kinematics::Robot) -> Result<JointLimits, RsiError> {
        let j = robot.joints();
        let mut accel_rad_s2 = [0.0; 6];
        for (i, a) in accel_rad_s2.iter_mut().enumerate() {
            *a = j[i].max_acceleration_rad_s2.ok_or(RsiError::InvalidLimits {
                joint: JOINT_NAMES[i],
                reason: "the robot model has no acceleration limit for it (set acceleration limits in the robot parameter file)",
            })?;
        }
        Ok(JointLimits {
            min_deg: std::array::from_fn(|i| j[i].lower_rad.to_degrees()),
            max_deg: std::array::from_fn(|i| j[i].upper_rad.to_degrees()),
            speed_deg_s: std::array::from_fn(|i| j[i].max_velocity_rad_s.to_degrees()),
            accel_rad_s2,
        })
    }

    /// Check that every axis has finite limits with min < max and positive speed and
    /// acceleration.
    pub fn validate(&self) -> Result<(), RsiError> {
        for (i, joint) in JOINT_NAMES.iter().enumerate() {
            let (lo, hi) = (self.min_deg[i], self.max_deg[i]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(RsiError::InvalidLimits {
                    joint,
                    reason: "position limits must be finite with min_deg < max_deg",
                });
            }
            if !(self.speed_deg_s[i].is_finite() && self.speed_deg_s[i] > 0.0) {
                return Err(RsiError::InvalidLimits {
                    joint,
                    reason: "speed_deg_s must be finite and positive",
                });
            }
            if !(self.accel_rad_s2[i].is_finite() && self.accel_rad_s2[i] > 0.0) {
                return Err(RsiError::InvalidLimits {
                    joint,
                    reason: "accel_rad_s2 must be finite and positive",
                });
            }
        }
        Ok(())
    }

    /// Acceleration limits converted to °/s².
    pub fn accel_deg_s2(&self) -> [f64; 6] {
        self.accel_rad_s2.map(f64::to_degrees)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_robot_model_gives_the_sample_limits() {
        let robot = uv_kinematics::load_robot(uv_kinematics::default_robot_params_path()).unwrap();
        let from_model = JointLimits::from_robot(&robot).unwrap();
        from_model.validate().unwrap();
        let sample: JointLimits =
            serde_json::from_str(include_str!("../config/kr210_r2700_2_limits.json")).unwrap();
        for i in 0..6 {
            assert!((from_model.min_deg[i] - sample.min_deg[i]).abs() < 1e-9);
            assert!((from_model.max_deg[i] - sample.max_deg[i]).abs() < 1e-9);
            assert!((from_model.speed_deg_s[i] - sample.speed_deg_s[i]).abs() < 1e-6);
            assert!((from_model.accel_rad_s2[i] - sample.accel_rad_s2[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn a_robot_model_without_acceleration_limits_is_refused_naming_the_joint() {
        // the bare URDF: position and speed limits, but no acceleration limits
        let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../urdf/kr210_r2700_2_uv.urdf");
        let robot = uv_kinematics::Robot::from_urdf_file(urdf).unwrap();
        let err = JointLimits::from_robot(&robot).unwrap_err();
        assert!(
            matches!(err, RsiError::InvalidLimits { joint: "A1", .. }),
            "{err}"
        );
        assert!(err.to_string().contains("acceleration limit"), "{err}");
    }

    #[test]
    fn sample_config_loads_and_validates() {
        let l: JointLimits =
            serde_json::from_str(include_str!("../config/kr210_r2700_2_limits.json")).unwrap();
        l.validate().unwrap();
        assert_eq!(l.max_deg[2], 168.0);
        assert!((l.accel_deg_s2()[0] - 113.6).abs() < 0.1);
    }

    #[test]
    fn invalid_limits_name_the_joint() {
        let mut l: JointLimits =
            serde_json::from_str(include_str!("../config/kr210_r2700_2_limits.json")).unwrap();
        l.min_deg[1] = -4.0;
        l.max_deg[1] = -5.0;
        assert!(matches!(
            l.validate(),
            Err(RsiError::InvalidLimits { joint: "A2", .. })
        ));
    }
}
