//! # uv_metrics — the evaluator
//!
//! The one place where "how good is this trajectory" is defined: the paper's path accuracy
//! (§3.2, Eq. 10–16; §5.4, Eq. 29, Table 4, Fig. 11) and smoothness (Eq. 30, Fig. 12–13,
//! 16–17) metrics of a joint trajectory ([`trajectory::JointTrajectory`], `traj.json`)
//! against a reference path (`ref.json`, [`uv_toolpath::ReferencePath`]) through the robot
//! model's forward kinematics, plus feasibility against the KR210's limits. Every definition
//! is written in [`metrics`]; figures like the paper's are drawn by [`plot`].
//!
//! ```no_run
//! use uv_metrics::{Evaluator, JointTrajectory};
//! let robot = uv_kinematics::load_robot(uv_kinematics::default_robot_params_path())?;
//! let tcp = robot.frame("tcp")?;
//! let reference = uv_toolpath::ReferencePath::load("ref.json".as_ref())?;
//! let traj = JointTrajectory::load("traj.json".as_ref())?;
//! let evaluation = Evaluator::new(&robot, tcp, &reference)?.evaluate(&traj, "traj.json")?;
//! println!("{}", serde_json::to_string(&evaluation.metrics)?);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Pure library: no ROS, no I/O beyond reading/writing the files it is given.

pub mod error;
pub mod metrics;
#[cfg(feature = "plot")]
pub mod plot;
pub mod polyline;
pub mod report;
pub mod trajectory;

pub use error::{MetricsError, Result};
pub use metrics::{evaluate, Evaluation, Evaluator, Metrics, PerAxis, PerPlane, Series};
pub use trajectory::{JointTrajectory, TrajectoryPoint};
