//! The `--robot-params` option shared by every subcommand that needs the robot.

use std::path::PathBuf;

use anyhow::Context;
use uv_kinematics::{default_robot_params_path, Robot, RobotParams};

#[derive(clap::Args, Debug, Clone)]
pub struct RobotArgs {
    /// Robot parameter file (URDF path, print-head TCP, acceleration limits).
    /// Default: the repository's params/robot.yaml, or $UV_PRINT_ROBOT_PARAMS.
    #[arg(long, value_name = "FILE")]
    pub robot_params: Option<PathBuf>,
}

impl RobotArgs {
    pub fn load(&self) -> anyhow::Result<Robot> {
        let path = self
            .robot_params
            .clone()
            .unwrap_or_else(default_robot_params_path);
        let params = RobotParams::from_yaml_file(&path)?;
        params
            .load_robot()
            .with_context(|| format!("loading the robot described by {}", path.display()))
    }
}
