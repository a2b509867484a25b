//! The session's configuration: [`SessionConfig`] (cycle, limits and the fractions of them
//! it may use, correction range, start tolerance, load bounds, reply layout) with its serde
//! defaults and [`SessionConfig::validate`], and the optional [`ApproachConfig`].

use crate::limits::JointLimits;
use crate::protocol::ReplyConfig;
use crate::RsiError;
use serde::{Deserialize, Serialize};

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
