//! The crate's one error type. Every variant carries the evidence a user needs to act.

use std::fmt;

/// Which kind of kinematic singularity a pose is near.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SingularityKind {
    /// Wrist centre on the axis of joint 1: joint 1 is undetermined.
    Shoulder,
    /// Upper arm and forearm aligned (arm stretched or folded): the elbow branches merge.
    Elbow,
    /// Axes 4 and 6 aligned: only the sum of joints 4 and 6 is determined.
    Wrist,
}

impl fmt::Display for SingularityKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SingularityKind::Shoulder => "shoulder",
            SingularityKind::Elbow => "elbow",
            SingularityKind::Wrist => "wrist",
        })
    }
}

/// Errors of the kinematics crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// The URDF could not be read or parsed.
    #[error("{path}: cannot read URDF: {reason}")]
    Urdf { path: String, reason: String },
    /// A parameter file could not be applied.
    #[error("{path}: {reason}")]
    Params { path: String, reason: String },
    /// A YAML file that cannot be read or decoded (file, line, column, field).
    #[error(transparent)]
    Yaml(#[from] uv_core::YamlError),
    /// The URDF is not a serial chain of six revolute joints.
    #[error("robot '{robot}' is not a serial 6R chain: {reason}")]
    NotSerial6R { robot: String, reason: String },
    /// The chain is 6R but not ortho-parallel with a spherical wrist, so the
    /// closed-form solver does not apply.
    #[error("robot '{robot}' is not an ortho-parallel arm with a spherical wrist: {reason}")]
    NotOrthoParallel { robot: String, reason: String },
    /// A frame name that the robot does not have.
    #[error("unknown frame '{frame}' (known: {known})")]
    UnknownFrame { frame: String, known: String },
    /// A frame that sits before the wrist cannot be an IK target.
    #[error("frame '{frame}' is not carried by joint 6 and cannot be an IK target")]
    FrameNotOnFlange { frame: String },
    /// A joint value outside its position limits.
    #[error(
        "joint {joint} = {value_deg:.3}° is outside its limits [{min_deg:.3}°, {max_deg:.3}°]"
    )]
    JointLimit {
        joint: String,
        value_deg: f64,
        min_deg: f64,
        max_deg: f64,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("{what} is not finite ({value})")]
    NonFinite { what: String, value: f64 },
    /// A rotation matrix that is not orthonormal with determinant +1.
    #[error("rotation is not orthonormal: |R^T R - I| = {deviation:.3e} (tolerance {tolerance:.1e}), det = {determinant:.6}")]
    NotOrthonormal {
        deviation: f64,
        determinant: f64,
        tolerance: f64,
    },
    /// The wrist centre of the requested pose cannot be reached by the arm.
    #[error("pose out of reach: wrist centre is {distance_m:.4} m from joint 2, the arm reaches {min_m:.4}..{max_m:.4} m")]
    OutOfReach {
        distance_m: f64,
        min_m: f64,
        max_m: f64,
    },
    /// Every solution of the requested pose is within tolerance of a singularity.
    #[error(
        "pose is at a {kind} singularity (measure {measure:.3e} below tolerance {tolerance:.1e})"
    )]
    Singular {
        kind: SingularityKind,
        measure: f64,
        tolerance: f64,
    },
    /// Solutions exist but none lies within the joint limits.
    #[error("no IK solution within joint limits ({candidates} candidates; closest: {closest})")]
    NoSolutionWithinLimits { candidates: usize, closest: String },
    /// A joint vector of the wrong length.
    #[error("expected {expected} joint values, got {got}")]
    JointCount { expected: usize, got: usize },
}
