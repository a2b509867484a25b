//! The types every uv_print crate shares, defined once (issue 22): the importer writes a
//! [`ReferencePath`] (`ref.json`), the planners write a [`JointTrajectory`]
//! (`traj.json`), the evaluator, the RL environments, the RSI bridge and the ROS nodes
//! read them. Also the joint array ([`Joints`]), the one conversion of the reference into
//! poses ([`ReferencePath::poses_in_base`]), central differences and the one seeded
//! generator ([`SplitMix64`]), and the one way YAML files are read ([`yaml`]).
//!
//! This crate sits at the bottom: it depends on nalgebra, serde (JSON, YAML) and thiserror only, so every other
//! crate may use it without a cycle.

pub mod diff;
pub mod error;
pub mod reference;
pub mod rng;
pub mod trajectory;
pub mod yaml;

pub use diff::central_velocities;
pub use error::{json_why, CoreError, OutOfRange, Result};
pub use reference::{Placement, RefFrame, ReferencePath, ReferencePoint};
pub use rng::SplitMix64;
pub use trajectory::{JointTrajectory, TrajectoryPoint};
pub use yaml::YamlError;

/// The arm's number of actuated joints.
pub const N_JOINTS: usize = 6;

/// One value per joint, in chain order (KUKA-native A1…A6), rad unless the name says
/// otherwise.
pub type Joints = [f64; N_JOINTS];
