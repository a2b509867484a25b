//! The one stream configuration of the bridge: `params/rsi_stream.yaml` for `uv_print
//! stream`, the same keys as ROS 2 parameters of the `kuka_bridge` node. Both read it
//! through [`StreamConfig::from_yaml_value`], so both get the same defaults and the same
//! validation errors.
//!
//! Joint limits are not part of it: they come from the robot model (URDF +
//! params/robot.yaml) through [`crate::JointLimits::from_robot`].

use std::net::{IpAddr, SocketAddr};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::limits::JointLimits;
use crate::session::{ApproachConfig, SessionConfig};
use crate::RsiError;

/// What the bridge does with a new trajectory while one is streaming.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OnNewTrajectory {
    /// Refuse it (the running one goes on), with the reason on `/diagnostics`.
    #[default]
    Refuse,
    /// Ramp the running one down within the acceleration limits, then load the new one
    /// (from where the robot stopped: its first point must be within `start_tolerance_deg`
    /// or `allow_approach` must be set).
    ReplaceAfterStop,
}

impl OnNewTrajectory {
    /// The key's spelling.
    pub fn name(self) -> &'static str {
        match self {
            OnNewTrajectory::Refuse => "refuse",
            OnNewTrajectory::ReplaceAfterStop => "replace_after_stop",
        }
    }
}

/// Which packets come from the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobotAddress {
    /// Not configured: the first sender (IP and port) is the robot for the whole session.
    FirstSender,
    /// Any port of this IP.
    Ip(IpAddr),
    /// Exactly this IP and port.
    Socket(SocketAddr),
}

/// A `robot_address` that is neither empty, an IP address nor IP:PORT.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("\"{text}\" is neither an IP address nor IP:PORT")]
pub struct RobotAddressError {
    /// The text given (trimmed).
    pub text: String,
}

impl FromStr for RobotAddress {
    type Err = RobotAddressError;
    /// `""` (first sender), `IP` or `IP:PORT`.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let t = text.trim();
        if t.is_empty() {
            return Ok(RobotAddress::FirstSender);
        }
        if let Ok(ip) = IpAddr::from_str(t) {
            return Ok(RobotAddress::Ip(ip));
        }
        SocketAddr::from_str(t)
            .map(RobotAddress::Socket)
            .map_err(|_| RobotAddressError { text: t.to_owned() })
    }
}

impl RobotAddress {
    /// Does a packet from `from` come from the robot, given the robot latched so far?
    pub fn matches(&self, latched: Option<SocketAddr>, from: SocketAddr) -> bool {
        match self {
            RobotAddress::FirstSender => latched.is_none_or(|r| r == from),
            RobotAddress::Ip(ip) => from.ip() == *ip,
            RobotAddress::Socket(addr) => from == *addr,
        }
    }
}

/// Errors of the stream configuration: the file (or parameter source), and where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StreamConfigError {
    /// The YAML cannot be read, does not parse or has an unknown key or a value of the
    /// wrong type (file, line, column, field).
    #[error(transparent)]
    Yaml(#[from] uv_core::YamlError),
    /// A value is out of its range.
    #[error("{origin}: {field} = {value} is invalid: {reason}")]
    Invalid {
        origin: String,
        field: &'static str,
        value: String,
        reason: String,
    },
}

/// Every parameter of an RSI stream but the joint limits. Keys, defaults and meaning are
/// the same in `params/rsi_stream.yaml` and in the `kuka_bridge` node's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StreamConfig {
    /// RSI cycle: 0.004 (IPO_FAST) or 0.012 (IPO) s.
    pub cycle_s: f64,
    /// Share of the joint speed limits a commanded step may use, (0, 1].
    pub speed_factor: f64,
    /// Share of the acceleration limits the trajectory check and the stop ramp use, (0, 1].
    pub accel_factor: f64,
    /// The controller's RSI correction range per axis (AXISCORR), degrees.
    pub correction_range_deg: [f64; 6],
    /// The first trajectory point vs the robot's actual pose, per axis, degrees.
    pub start_tolerance_deg: f64,
    /// `uv_print stream`: cycles held at the last point before exiting.
    pub settle_cycles: u64,
    /// Approach a far first point with a slow explicit move instead of refusing it.
    pub allow_approach: bool,
    /// Share of the speed limits the approach uses, (0, 1].
    pub approach_speed_factor: f64,
    /// Share of the acceleration limits the approach uses, (0, 1].
    pub approach_accel_factor: f64,
    /// Check accelerations as streamed (refuse above accel × accel_factor).
    pub check_accel: bool,
    /// Malformed frames in a row after which a moving session ramps down.
    pub max_consecutive_malformed: u32,
    /// The robot: "" (the first sender, latched), "IP" or "IP:PORT". Packets from any other
    /// sender are never answered and never touch the session; they are counted.
    pub robot_address: String,
    /// Cycles without a robot packet after which the robot counts as gone (its controller
    /// has ended the RSI context: ~100 late cycles stop it): the next packet starts a new
    /// session with a new start pose. Must exceed the controller's late limit.
    pub robot_timeout_cycles: u64,
    /// The most points a trajectory may have (memory: 56 bytes a point).
    pub max_points: usize,
    /// The longest trajectory (with its approach), seconds.
    pub max_duration_s: f64,
    /// A new trajectory while one streams: refuse | replace_after_stop.
    pub on_new_trajectory: OnNewTrajectory,
    /// SCHED_FIFO priority of the RSI thread, 1–99; 0 leaves the scheduling as it is.
    pub rt_priority: u32,
    /// The CPU the RSI thread is pinned to (an isolated core); -1 leaves it unpinned.
    pub rt_cpu: i64,
}

impl Default for StreamConfig {
    fn default() -> Self {
        StreamConfig {
            cycle_s: 0.004,
            speed_factor: 1.0,
            accel_factor: 1.0,
            correction_range_deg: [90.0; 6],
            start_tolerance_deg: 0.5,
            settle_cycles: 25,
            allow_approach: false,
            approach_speed_factor: ApproachConfig::default().speed_factor,
            approach_accel_factor: ApproachConfig::default().accel_factor,
            check_accel: true,
            max_consecutive_malformed: 5,
            robot_address: String::new(),
            robot_timeout_cycles: 125,
            max_points: 1_000_000,
            max_duration_s: 3600.0,
            on_new_trajectory: OnNewTrajectory::Refuse,
            rt_priority: 0,
            rt_cpu: -1,
        }
    }
}

impl StreamConfig {
    /// The keys, in file order (what the node declares as parameters).
    pub fn keys() -> Vec<String> {
        match serde_yaml::to_value(StreamConfig::default()) {
            Ok(serde_yaml::Value::Mapping(m)) => m
                .keys()
                .filter_map(|k| k.as_str().map(str::to_owned))
                .collect(),
            _ => Vec::new(),
        }
    }

    /// Parse and validate YAML text; `origin` names the file in errors.
    pub fn from_yaml_str(text: &str, origin: &str) -> Result<StreamConfig, StreamConfigError> {
        let config: StreamConfig = uv_core::yaml::from_str(origin, text)?;
        config.validate(origin)?;
        Ok(config)
    }

    /// Read, parse and validate a file.
    pub fn load(path: &std::path::Path) -> Result<StreamConfig, StreamConfigError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| uv_core::YamlError::Read {
            file: origin.clone(),
            os_error: e.to_string(),
        })?;
        StreamConfig::from_yaml_str(&text, &origin)
    }

    /// From a YAML mapping of some of the keys (the node's parameters); the rest take their
    /// defaults. `origin` names where the values came from.
    pub fn from_yaml_value(
        value: serde_yaml::Value,
        origin: &str,
    ) -> Result<StreamConfig, StreamConfigError> {
        let config: StreamConfig = uv_core::yaml::from_value(origin, value)?;
        config.validate(origin)?;
        Ok(config)
    }

    /// The robot address, parsed.
    pub fn robot(&self) -> Result<RobotAddress, RobotAddressError> {
        RobotAddress::from_str(&self.robot_address)
    }

    /// Check every value (the session's own checks included); the error names the field.
    pub fn validate(&self, origin: &str) -> Result<(), StreamConfigError> {
        let invalid = |field: &'static str, value: String, reason: String| {
            Err(StreamConfigError::Invalid {
                origin: origin.to_owned(),
                field,
                value,
                reason,
            })
        };
        if self.cycle_s != 0.004 && self.cycle_s != 0.012 {
            return invalid(
                "cycle_s",
                self.cycle_s.to_string(),
                "RSI cycles are 0.004 (IPO_FAST) or 0.012 (IPO) s".into(),
            );
        }
        if let Err(e) = self.robot() {
            return invalid("robot_address", self.robot_address.clone(), e.to_string());
        }
        if self.robot_timeout_cycles == 0 {
            return invalid("robot_timeout_cycles", "0".into(), "must be ≥ 1".into());
        }
        if self.max_points == 0 {
            return invalid("max_points", "0".into(), "must be ≥ 1".into());
        }
        if self.rt_priority > 99 {
            return invalid(
                "rt_priority",
                self.rt_priority.to_string(),
                "SCHED_FIFO priorities are 1–99 (0: leave the scheduling as it is)".into(),
            );
        }
        if self.rt_cpu < -1 {
            return invalid(
                "rt_cpu",
                self.rt_cpu.to_string(),
                "a CPU index ≥ 0, or -1 to leave the thread unpinned".into(),
            );
        }
        // The session's checks, on a stand-in for the limits (they are checked with the
        // robot model where the session is built).
        let stand_in = JointLimits {
            min_deg: [-1.0; 6],
            max_deg: [1.0; 6],
            speed_deg_s: [1.0; 6],
            accel_rad_s2: [1.0; 6],
        };
        let mut session = self.session_config(stand_in);
        // the approach factors are checked even while the approach is off
        session.approach = Some(ApproachConfig {
            speed_factor: self.approach_speed_factor,
            accel_factor: self.approach_accel_factor,
        });
        match session.validate() {
            Ok(()) => Ok(()),
            Err(RsiError::InvalidConfig {
                field,
                value,
                reason,
            }) => invalid(session_key(field), value.to_string(), reason.to_owned()),
            Err(e) => invalid("stream", String::new(), e.to_string()),
        }
    }

    /// The session configuration for a robot with `limits`.
    pub fn session_config(&self, limits: JointLimits) -> SessionConfig {
        let mut c = SessionConfig::new(limits, self.cycle_s);
        c.speed_factor = self.speed_factor;
        c.accel_factor = self.accel_factor;
        c.correction_range_deg = self.correction_range_deg;
        c.start_tolerance_deg = self.start_tolerance_deg;
        c.approach = self.allow_approach.then_some(ApproachConfig {
            speed_factor: self.approach_speed_factor,
            accel_factor: self.approach_accel_factor,
        });
        c.check_accel = self.check_accel;
        c.max_consecutive_malformed = self.max_consecutive_malformed;
        c.max_duration_s = self.max_duration_s;
        c
    }
}

/// The stream key of a session field (the session says `approach.speed_factor`).
fn session_key(field: &'static str) -> &'static str {
    match field {
        "approach.speed_factor" => "approach_speed_factor",
        "approach.accel_factor" => "approach_accel_factor",
        f => f,
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn the_shipped_file_is_the_defaults_and_every_key_is_in_it() {
        let text = include_str!("../../../params/rsi_stream.yaml");
        let c = StreamConfig::from_yaml_str(text, "params/rsi_stream.yaml").unwrap();
        assert_eq!(c, StreamConfig::default());
        for key in StreamConfig::keys() {
            assert!(
                text.lines().any(|l| l.starts_with(&format!("{key}:"))),
                "params/rsi_stream.yaml lacks {key}"
            );
        }
    }

    #[test]
    fn errors_name_the_file_the_line_and_the_field() {
        let e = StreamConfig::from_yaml_str("cycle_s: 0.004\nbogus: 1\n", "s.yaml").unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with("s.yaml:2:"), "{text}");
        assert!(text.contains("bogus"), "{text}");
        let e = StreamConfig::from_yaml_str("speed_factor: 1.5\n", "s.yaml").unwrap_err();
        assert!(
            matches!(
                &e,
                StreamConfigError::Invalid {
                    field: "speed_factor",
                    ..
                }
            ),
            "{e}"
        );
        let e = StreamConfig::from_yaml_str("approach_accel_factor: 0\n", "s.yaml").unwrap_err();
        assert!(
            matches!(
                &e,
                StreamConfigError::Invalid {
                    field: "approach_accel_factor",
                    ..
                }
            ),
            "{e}"
        );
        let e = StreamConfig::from_yaml_str("robot_address: robot\n", "s.yaml").unwrap_err();
        assert!(e.to_string().contains("robot_address"), "{e}");
        let e = StreamConfig::from_yaml_str("max_duration_s: -1\n", "s.yaml").unwrap_err();
        assert!(e.to_string().contains("max_duration_s = -1"), "{e}");
        let e = StreamConfig::from_yaml_str("max_duration_s: 1e300\n", "s.yaml").unwrap_err();
        assert!(e.to_string().contains("≤ 86400 s"), "{e}");
        let e = StreamConfig::from_yaml_str("on_new_trajectory: queue\n", "s.yaml").unwrap_err();
        assert!(e.to_string().contains("on_new_trajectory"), "{e}");
        let e = StreamConfig::from_yaml_str("cycle_s: 0.01\n", "s.yaml").unwrap_err();
        assert!(
            e.to_string().contains("0.004 (IPO_FAST) or 0.012 (IPO)"),
            "{e}"
        );
        let e = StreamConfig::from_yaml_str("rt_priority: 120\n", "s.yaml").unwrap_err();
        assert!(e.to_string().contains("rt_priority = 120"), "{e}");
    }

    #[test]
    fn a_partial_mapping_takes_the_defaults() {
        let v: serde_yaml::Value =
            serde_yaml::from_str("robot_address: 127.0.0.2\non_new_trajectory: replace_after_stop")
                .unwrap();
        let c = StreamConfig::from_yaml_value(v, "ROS parameters").unwrap();
        assert_eq!(
            c.robot().unwrap(),
            RobotAddress::Ip("127.0.0.2".parse().unwrap())
        );
        assert_eq!(c.on_new_trajectory, OnNewTrajectory::ReplaceAfterStop);
        assert_eq!(c.cycle_s, 0.004);
    }

    #[test]
    fn robot_addresses() {
        let a: SocketAddr = "127.0.0.1:6008".parse().unwrap();
        let b: SocketAddr = "127.0.0.2:6008".parse().unwrap();
        let first = RobotAddress::FirstSender;
        assert!(first.matches(None, a));
        assert!(first.matches(Some(a), a));
        assert!(!first.matches(Some(a), b));
        let ip: RobotAddress = "127.0.0.1".parse().unwrap();
        assert!(ip.matches(None, a) && !ip.matches(None, b));
        let sock: RobotAddress = "127.0.0.1:6008".parse().unwrap();
        assert!(sock.matches(None, a));
        assert!(!sock.matches(None, "127.0.0.1:6009".parse().unwrap()));
        assert!("127.0.0.1:x".parse::<RobotAddress>().is_err());
    }
}
