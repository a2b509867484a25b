//! The crate's one error type. Every variant names the file (or input), the point and the
//! field at fault, and the limit or expectation it broke.

/// Errors of the evaluator.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MetricsError {
    /// `traj.json` could not be read, written or checked (`uv_core`'s error, same text).
    #[error(transparent)]
    Core(#[from] uv_core::CoreError),
    /// A file could not be read or written. The OS error is part of the message (and not
    /// a `source()`, so that `{:#}` chains do not print it twice).
    #[error("{file}: cannot {action}: {os_error}")]
    Io {
        file: String,
        action: &'static str,
        os_error: std::io::Error,
    },
    /// Without `ref_index`, point k is compared with reference point k: counts must match.
    #[error(
        "{file}: {trajectory_points} trajectory points but {reference_points} reference points; \
         without ref_index the counts must match (or give each compared point its ref_index)"
    )]
    LengthMismatch {
        file: String,
        trajectory_points: usize,
        reference_points: usize,
    },
    /// The reference path cannot be used (empty, non-finite).
    #[error("reference path: {why}")]
    Reference { why: String },
    /// The reference path breaks its file contract (uv_core's check, which names the point
    /// and field).
    #[error("reference path: {0}")]
    ReferenceContract(uv_core::CoreError),
    /// Forward kinematics gave a non-finite pose (joint values are checked before).
    #[error("points[{point}]: forward kinematics of the TCP is not finite")]
    NonFiniteFk { point: usize },
    /// A figure could not be drawn or written.
    #[error("{file}: cannot draw the figure: {why}")]
    Plot { file: String, why: String },
}

/// Result with [`MetricsError`].
pub type Result<T, E = MetricsError> = std::result::Result<T, E>;
