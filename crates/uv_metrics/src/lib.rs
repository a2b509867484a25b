//! # uv_metrics — the evaluator
//!
//! The one place where "how good is this trajectory" is defined: the paper's path accuracy
//! (§3.2, Eq. 10–16; §5.4, Eq. 29, Table 4, Fig. 11) and smoothness (Eq. 30, Fig. 12–13,
//! 16–17) metrics of a joint trajectory ([`trajectory::JointTrajectory`], `traj.json`)
//! against a reference path (`ref.json`, [`uv_core::ReferencePath`]) through the robot
//! model's forward kinematics, plus feasibility against the KR210's limits. Every definition
//! is written in [`metrics`]; figures like the paper's are drawn by [`plot`].
//!
//! ```no_run
//! use uv_metrics::{Evaluator, JointTrajectory};
//! let robot = uv_kinematics::load_robot(uv_kinematics::default_robot_params_path())?;
//! let tcp = robot.frame("tcp")?;
//! let reference = uv_core::ReferencePath::load("ref.json".as_ref())?;
//! let traj = JointTrajectory::load("traj.json".as_ref())?;
//! let evaluation = Evaluator::new(&robot, tcp, &reference)?.evaluate(&traj, "traj.json")?;
//! println!("{}", serde_json::to_string(&evaluation.metrics)?);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Pure library: no ROS, no I/O beyond reading/writing the files it is given.
//!
//! # Scale
//! Cost is linear in the number of points: FK and the per-point accuracy in parallel
//! chunks, the nearest-point search (Eq. 11) through a hierarchy over runs of the
//! reference's consecutive segments, O(1) per point on the path and independent of the
//! path's length off it ([`polyline`]). `cargo run --release -p uv_metrics --example scale` times
//! [`Evaluator::new`] + [`Evaluator::evaluate`] on a windshield raster with swaths 2.6 mm
//! apart (3 mm point spacing), one sample per reference point, and reports the peak
//! memory of each case's process (VmHWM: reference, trajectories, evaluator, evaluation).
//! On the project's 2-core VM (shared, other builds running; ms, in process):
//!
//! | points | on-path | off-path (2–5 mm) | far-off (220–270 mm) | peak |
//! |-------:|--------:|------------------:|---------------------:|-----:|
//! | 10,001 | 12–16 (before: 24) | 16–21 (33) | 35–48 (187) | 47 MiB |
//! | 100,243 | 129–185 (280) | 226–262 (402) | 930–1030 (≈ 30,000) | 93 MiB |
//! | 387,125 | 610–790 (1,123) | 990–1,140 (1,665) | 5,100–5,300 (≈ 200,000) | 349 MiB |
//!
//! "before": the sampled grid the hierarchy replaced (issue 19), same inputs; its far-off
//! cases are `uv_print evaluate` times (30.6 s and 204.5 s), quadratic. The results are
//! identical to the bit. `uv_print evaluate` adds ≈ 0.4 s of start-up and the JSON
//! parsing (≈ 1 s for the 387k-point ref.json and traj.json, 190 MB; the trajectory is
//! read while the reference is).
//!
//! The same machine quiet (session 17; 387,090 points, ms): in process 388 / 567 / 2,706
//! (on / off / far-off, new + evaluate); `uv_print evaluate` wall time 1.23–1.24 s /
//! 1.50–1.54 s / 3.36–3.45 s (1.49–1.54 / 1.77–1.80 / 3.65–3.69 s before reading the
//! two files at once), peak 372 MiB (353 before).
//!
//! Session 19, quiet, the hierarchy split by space above its leaves ([`polyline`]; the tree
//! before it in the same run in brackets; ms, in process, new + evaluate): 10,001 points
//! 10 (10) / 10 (12) / 15 (21); 100,309 points 101 (105) / 104 (119) / 243 (447); 387,090
//! points 367 (403) / 477 (569) / 1,151 (2,542). `uv_print evaluate` of the 387k-point
//! files: 1.16 s (1.27) / 1.28 s (1.38) / 2.00–2.15 s (3.34–3.47), peak 373 MiB, output
//! byte-identical.

pub mod error;
pub mod metrics;
#[cfg(feature = "plot")]
pub mod plot;
pub mod polyline;
pub mod report;

pub use error::{MetricsError, Result};
pub use metrics::{evaluate, Evaluation, Evaluator, Metrics, PerAxis, PerPlane, Series};
pub use uv_core::trajectory::{self, JointTrajectory, TrajectoryPoint};
