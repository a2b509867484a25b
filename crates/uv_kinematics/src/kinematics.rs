//! The robot model and its closed-form IK solver side by side, as openrr/k keeps a chain
//! and its solvers apart: [`Robot`] knows nothing of IK; [`OpwSolver`] is derived from a
//! robot ([`OpwSolver::from_robot`]) and solves for frames of it. [`Kinematics`] pairs the
//! two so that callers name the robot once:
//! `Kinematics::new(&robot)?.solve_within_limits(tcp, &target, &opts)`.

use nalgebra::Isometry3;

use crate::error::KinematicsError;
use crate::ik::{IkOptions, IkSolution, IkSolutions, OpwSolver};
use crate::robot::{FrameId, Robot};

/// A robot with its IK solver.
#[derive(Debug, Clone)]
pub struct Kinematics<'r> {
    robot: &'r Robot,
    ik: OpwSolver,
}

impl<'r> Kinematics<'r> {
    /// The solver of `robot`, or why the robot has none (not ortho-parallel with a
    /// spherical wrist: [`KinematicsError::NotOrthoParallel`]). Derives the solver's
    /// geometry from the model (microseconds): build it once per plan, not per point.
    pub fn new(robot: &'r Robot) -> Result<Self, KinematicsError> {
        Ok(Kinematics {
            robot,
            ik: OpwSolver::from_robot(robot)?,
        })
    }

    /// The robot model.
    pub fn robot(&self) -> &'r Robot {
        self.robot
    }

    /// The closed-form solver.
    pub fn ik(&self) -> &OpwSolver {
        &self.ik
    }

    /// All solutions (up to 8) for `frame` at `target` (pose in the root frame), joint
    /// values wrapped to (−π, π], not filtered by joint limits ([`OpwSolver::solve`]).
    pub fn solve(
        &self,
        frame: FrameId,
        target: &Isometry3<f64>,
        opts: &IkOptions,
    ) -> Result<IkSolutions, KinematicsError> {
        self.ik.solve(self.robot, frame, target, opts)
    }

    /// The solutions within the joint limits, whole-turn variants included
    /// ([`OpwSolver::solve_within_limits`]).
    pub fn solve_within_limits(
        &self,
        frame: FrameId,
        target: &Isometry3<f64>,
        opts: &IkOptions,
    ) -> Result<Vec<IkSolution>, KinematicsError> {
        self.ik.solve_within_limits(self.robot, frame, target, opts)
    }

    /// `sols` with joint 6 turned by `q6_turn_rad`, within the limits
    /// ([`OpwSolver::within_limits_turned`]).
    pub fn within_limits_turned(
        &self,
        sols: &IkSolutions,
        q6_turn_rad: f64,
    ) -> Result<Vec<IkSolution>, KinematicsError> {
        self.ik.within_limits_turned(self.robot, sols, q6_turn_rad)
    }

    /// Whether turning `frame` about its own z axis is turning joint 6
    /// ([`Robot::z_turn_is_last_joint`]).
    pub fn z_turn_is_last_joint(&self, frame: FrameId) -> Option<f64> {
        self.robot.z_turn_is_last_joint(frame)
    }
}
