//! # uv_kinematics
//!
//! The robot model of uv_print: a serial six-axis arm read from its URDF (KUKA KR210
//! R2700-2 with the UV print head in this repository), with
//! * forward kinematics of any frame ([`Robot::fk`]) and the geometric Jacobian
//!   ([`Robot::jacobian`]),
//! * the paper's Denavit–Hartenberg form (Eq. 7–8) as a second description ([`dh`]),
//! * closed-form inverse kinematics for ortho-parallel arms with a spherical wrist
//!   ([`ik::OpwSolver`], paired with its robot in [`Kinematics`]): all 8 solutions, labelled like KUKA's Status bits, filtered by
//!   joint limits with the whole-turn variants of A1/A4/A6, with singularity measures.
//!
//! Nothing about a particular robot is written in this code; it all comes from the URDF
//! and `params/robot.yaml`. No ROS, no DDS.
//!
//! ```no_run
//! use uv_kinematics::{load_robot, default_robot_params_path, IkOptions, Kinematics};
//! let robot = load_robot(default_robot_params_path()).unwrap();
//! let tcp = robot.frame("tcp").unwrap();
//! let q_rad = [0.0, -1.2, 1.6, 0.0, 1.0, 0.0];
//! let tcp_in_base = robot.fk(&q_rad, tcp);
//! let sols = Kinematics::new(&robot).unwrap().solve(tcp, &tcp_in_base, &IkOptions::default()).unwrap();
//! assert!(sols.len() >= 1);
//! ```

mod atan2;
pub mod dh;
pub mod error;
pub mod ik;
pub mod kinematics;
pub mod params;
pub mod robot;
mod sincos;

pub use error::{KinematicsError, SingularityKind};
pub use ik::{
    Config, Elbow, IkOptions, IkSolution, IkSolutions, OpwSolver, Shoulder, SingularityMeasures,
    Wrist,
};
pub use kinematics::Kinematics;
pub use params::{default_robot_params_path, load_robot, RobotParams, ToolParams};
pub use robot::{rotation_from_rows, rotation_rows, FrameId, JointSpec, Joints, Robot, N_JOINTS};
