//! [`PlanError`], the errors of the planners (its own module, so that [`crate::params`]
//! needs none of the planners to name it).

use uv_kinematics::KinematicsError;

/// Errors of the planners.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    #[error("{path}: {reason}")]
    Params { path: String, reason: String },
    /// A YAML file that cannot be read or decoded (file, line, column, field).
    #[error(transparent)]
    Yaml(#[from] uv_core::YamlError),
    #[error("reference path has no points")]
    EmptyReference,
    #[error("joint {joint} has no acceleration limit in the robot model; the print-grade planner needs one (set it in the robot parameter file)")]
    MissingAccelLimit { joint: String },
    #[error("no reference point is reachable inside the joint limits (first problem at point {index}: {reason})")]
    NothingReachable { index: usize, reason: String },
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
}
