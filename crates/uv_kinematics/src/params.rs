//! The robot parameter file (`params/robot.yaml`): which URDF, the print-head TCP and
//! the acceleration limits that URDF cannot hold.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::KinematicsError;
use crate::robot::{isometry_from_xyz_rpy_m, Robot};

/// The tool (print head TCP) placed on the robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolParams {
    /// Name of the TCP frame (added or replaced).
    #[serde(default = "default_tcp")]
    pub frame: String,
    /// Frame the TCP is given relative to.
    #[serde(default = "default_parent")]
    pub parent_frame: String,
    /// Translation of the TCP in the parent frame, metres.
    pub xyz_m: [f64; 3],
    /// Orientation of the TCP in the parent frame, URDF roll/pitch/yaw, radians.
    #[serde(default)]
    pub rpy_rad: [f64; 3],
}

fn default_tcp() -> String {
    "tcp".into()
}
fn default_parent() -> String {
    "tool0".into()
}

impl Default for ToolParams {
    fn default() -> Self {
        ToolParams {
            frame: default_tcp(),
            parent_frame: default_parent(),
            xyz_m: [0.0, 0.0, 0.150],
            rpy_rad: [0.0; 3],
        }
    }
}

/// Contents of `params/robot.yaml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotParams {
    /// URDF path, relative to the parameter file.
    pub urdf: PathBuf,
    #[serde(default)]
    pub tool: ToolParams,
    /// Per-joint acceleration limit, rad/s², keyed by URDF joint name.
    #[serde(default)]
    pub acceleration_limits_rad_s2: BTreeMap<String, f64>,
}

/// The parameter file shipped in this repository (`params/robot.yaml`), unless
/// `UV_PRINT_ROBOT_PARAMS` names another.
pub fn default_robot_params_path() -> PathBuf {
    if let Some(p) = std::env::var_os("UV_PRINT_ROBOT_PARAMS") {
        return PathBuf::from(p);
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../params/robot.yaml")
}

impl RobotParams {
    /// Read the parameter file.
    pub fn from_yaml_file(path: impl AsRef<Path>) -> Result<Self, KinematicsError> {
        let path = path.as_ref();
        let err = |reason: String| KinematicsError::Params {
            path: path.display().to_string(),
            reason,
        };
        let mut p: RobotParams = uv_core::yaml::read(path)?;
        if p.urdf.is_relative() {
            let dir = path.parent().unwrap_or(Path::new("."));
            p.urdf = dir.join(&p.urdf);
        }
        for (i, v) in p.tool.xyz_m.iter().chain(p.tool.rpy_rad.iter()).enumerate() {
            if !v.is_finite() {
                let field = if i < 3 { "tool.xyz_m" } else { "tool.rpy_rad" };
                return Err(err(format!("{field}[{}] is not a finite number", i % 3)));
            }
        }
        Ok(p)
    }

    /// Load the robot these parameters describe: URDF, then TCP, then acceleration limits.
    pub fn load_robot(&self) -> Result<Robot, KinematicsError> {
        let mut robot = Robot::from_urdf_file(&self.urdf)?;
        robot.set_frame(
            &self.tool.frame,
            &self.tool.parent_frame,
            isometry_from_xyz_rpy_m(self.tool.xyz_m, self.tool.rpy_rad),
        )?;
        for (name, a) in &self.acceleration_limits_rad_s2 {
            robot.set_acceleration_limit(name, *a)?;
        }
        Ok(robot)
    }
}

/// Read `path` (see [`RobotParams`]) and load the robot it describes.
pub fn load_robot(path: impl AsRef<Path>) -> Result<Robot, KinematicsError> {
    RobotParams::from_yaml_file(path)?.load_robot()
}
