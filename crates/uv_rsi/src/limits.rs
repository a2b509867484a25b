//! Joint limits, passed in by the caller (never hard-coded here).

use std::path::Path;

use crate::{RsiError, JOINT_NAMES};
use serde::{Deserialize, Serialize};

/// The largest limits file read: 64 KiB (the KR210's is about 300 bytes).
pub const MAX_LIMITS_FILE_BYTES: u64 = 64 * 1024;

/// A limits file (JSON, [`JointLimits`]' fields) that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LimitsFileError {
    /// The file cannot be read.
    #[error("{file}: cannot read it: {os_error}")]
    Read {
        /// File name.
        file: String,
        /// The operating system's error message.
        os_error: String,
    },
    /// Not JSON, or not of [`JointLimits`]' shape (unknown or missing field, wrong type,
    /// not six values).
    #[error("{file}:{line}:{column}: {why}")]
    Decode {
        /// File name.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The decoder's message.
        why: String,
    },
    /// Larger than any limits file (a few hundred bytes): not read.
    #[error("{file}: {bytes} bytes, more than a limits file has (at most {max_bytes})")]
    TooLarge {
        /// File name.
        file: String,
        /// Its size.
        bytes: u64,
        /// [`MAX_LIMITS_FILE_BYTES`].
        max_bytes: u64,
    },
    /// Decoded, but a limit is unusable ([`JointLimits::validate`]: names the axis).
    #[error("{file}: {error}")]
    Invalid {
        /// File name.
        file: String,
        /// Which axis and what is wrong with it.
        error: RsiError,
    },
}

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

    /// The limits in the JSON file `path`, checked ([`JointLimits::validate`]); errors name
    /// the file and the line and column, or the axis.
    pub fn read_json(path: &Path) -> Result<JointLimits, LimitsFileError> {
        let file = path.display().to_string();
        let read_error = |e: std::io::Error| LimitsFileError::Read {
            file: file.clone(),
            os_error: e.to_string(),
        };
        let size = std::fs::metadata(path).map_err(read_error)?.len();
        if size > MAX_LIMITS_FILE_BYTES {
            return Err(LimitsFileError::TooLarge {
                file,
                bytes: size,
                max_bytes: MAX_LIMITS_FILE_BYTES,
            });
        }
        let bytes = std::fs::read(path).map_err(read_error)?;
        let limits: JointLimits =
            serde_json::from_slice(&bytes).map_err(|e| LimitsFileError::Decode {
                file: file.clone(),
                line: e.line(),
                column: e.column(),
                why: uv_core::json_why(&e),
            })?;
        limits
            .validate()
            .map_err(|error| LimitsFileError::Invalid { file, error })?;
        Ok(limits)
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

    /// A limits file is read and checked; what is wrong with one is named with the file and
    /// its line and column, or the axis.
    #[test]
    fn limits_files_are_read_and_their_faults_located() {
        let dir = std::env::temp_dir().join(format!("uv_rsi_limits_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/kr210_r2700_2_limits.json");
        let l = JointLimits::read_json(&sample).unwrap();
        assert_eq!(l.max_deg[2], 168.0);

        let missing = dir.join("none.json");
        let e = JointLimits::read_json(&missing).unwrap_err();
        assert!(matches!(e, LimitsFileError::Read { .. }), "{e}");
        assert!(
            e.to_string()
                .starts_with(&format!("{}: cannot read it: ", missing.display())),
            "{e}"
        );

        let text = include_str!("../config/kr210_r2700_2_limits.json");
        let unknown = dir.join("unknown_field.json");
        std::fs::write(
            &unknown,
            text.replacen("\"speed_deg_s\"", "\"speed_dps\"", 1),
        )
        .unwrap();
        let e = JointLimits::read_json(&unknown).unwrap_err();
        let LimitsFileError::Decode { line, why, .. } = &e else {
            panic!("{e}")
        };
        assert!(*line > 0 && why.contains("speed_dps"), "{e}");
        // the location once, in front
        assert!(!why.contains(" at line "), "{e}");

        let huge = dir.join("huge.json");
        std::fs::write(&huge, " ".repeat(100_000)).unwrap();
        let e = JointLimits::read_json(&huge).unwrap_err();
        assert!(
            matches!(e, LimitsFileError::TooLarge { bytes: 100_000, .. }),
            "{e}"
        );

        let five = dir.join("five.json");
        let v: serde_json::Value = serde_json::from_str(text).unwrap();
        let mut v = v;
        v["max_deg"].as_array_mut().unwrap().pop();
        std::fs::write(&five, serde_json::to_string_pretty(&v).unwrap()).unwrap();
        let e = JointLimits::read_json(&five).unwrap_err();
        assert!(matches!(e, LimitsFileError::Decode { .. }), "{e}");

        let zero_speed = dir.join("zero_speed.json");
        let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
        v["speed_deg_s"][3] = serde_json::json!(0.0);
        std::fs::write(&zero_speed, serde_json::to_string(&v).unwrap()).unwrap();
        let e = JointLimits::read_json(&zero_speed).unwrap_err();
        assert!(
            matches!(
                &e,
                LimitsFileError::Invalid {
                    error: RsiError::InvalidLimits { joint: "A4", .. },
                    ..
                }
            ),
            "{e}"
        );
        assert!(
            e.to_string()
                .starts_with(&format!("{}: ", zero_speed.display())),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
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
