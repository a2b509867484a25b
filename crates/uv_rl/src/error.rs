//! The crate's error type.

/// Errors of environments, trainers, checkpoints and policy rollouts.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RlError {
    #[error("{file}: {reason}")]
    Params { file: String, reason: String },
    /// A YAML file that cannot be read or decoded (file, line, column, field).
    #[error(transparent)]
    Yaml(#[from] uv_core::YamlError),
    #[error("{file}: cannot {action}: {reason}")]
    Io {
        file: String,
        action: &'static str,
        reason: String,
    },
    #[error("checkpoint {file}: {reason}")]
    Checkpoint { file: String, reason: String },
    #[error("environment check failed: {what}")]
    EnvCheck { what: String },
    #[error("expert demonstrations: {reason}")]
    Expert { reason: String },
    /// A reference path or trajectory that breaks its contract (`uv_core`'s error).
    #[error(transparent)]
    Core(#[from] uv_core::CoreError),
    #[error("reference path: {reason}")]
    Reference { reason: String },
    /// The planners' timing refused the policy's joint path (the planner's own error, in the
    /// message rather than as a `source()`, so that `{:#}` chains name it once).
    #[error("timing the policy's joint path: {0}")]
    Plan(uv_planning::PlanError),
    #[error("{what}: expected {expected} values, got {got}")]
    Shape {
        what: String,
        expected: usize,
        got: usize,
    },
    #[error(transparent)]
    Net(#[from] crate::nets::NetError),
    #[error("libtorch: {0}")]
    Torch(#[from] tch::TchError),
    #[error(transparent)]
    Kinematics(#[from] uv_kinematics::KinematicsError),
}

/// Result with [`RlError`].
pub type Result<T> = std::result::Result<T, RlError>;

pub(crate) fn io_err(
    file: &std::path::Path,
    action: &'static str,
    e: impl std::fmt::Display,
) -> RlError {
    RlError::Io {
        file: file.display().to_string(),
        action,
        reason: e.to_string(),
    }
}
