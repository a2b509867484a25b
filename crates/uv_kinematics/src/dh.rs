//! The paper's Denavit–Hartenberg form (Eq. 7–8) as a second description of the robot.
//!
//! Eq. 7: ^{i−1}_iT = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i) (standard DH), with
//! θ_i = q_i + offset_i; Eq. 8: ^0_6T = Π ^{i−1}_iT. The table is data
//! (`params/kr210_r2700_2_dh.yaml`); a test checks it against the URDF chain.

use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;

use crate::error::KinematicsError;
use crate::robot::{isometry_from_xyz_rpy_m, Joints, N_JOINTS};

/// A transform in parameter files: translation (m) and URDF roll/pitch/yaw (rad).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct XyzRpy {
    pub xyz_m: [f64; 3],
    pub rpy_rad: [f64; 3],
}

impl XyzRpy {
    pub fn isometry(&self) -> Isometry3<f64> {
        isometry_from_xyz_rpy_m(self.xyz_m, self.rpy_rad)
    }
}

/// One row of the DH table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhRow {
    pub joint: String,
    pub a_m: f64,
    pub alpha_rad: f64,
    pub d_m: f64,
    pub theta_offset_rad: f64,
}

impl DhRow {
    /// Eq. 7 for joint value `q_rad`.
    pub fn transform(&self, q_rad: f64) -> Isometry3<f64> {
        let theta = q_rad + self.theta_offset_rad;
        Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
        ) * Isometry3::translation(self.a_m, 0.0, self.d_m)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), self.alpha_rad)
    }
}

/// A DH chain with fixed transforms before the first and after the last frame.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhChain {
    pub base_from_dh0: XyzRpy,
    pub rows: Vec<DhRow>,
    pub dh6_from_tool0: XyzRpy,
}

impl DhChain {
    /// Load a DH table from YAML.
    pub fn from_yaml_file(path: impl AsRef<Path>) -> Result<Self, KinematicsError> {
        let path = path.as_ref();
        let chain: DhChain = uv_core::yaml::read(path)?;
        if chain.rows.len() != N_JOINTS {
            return Err(KinematicsError::Params {
                path: path.display().to_string(),
                reason: format!(
                    "rows: expected {N_JOINTS} DH rows, found {}",
                    chain.rows.len()
                ),
            });
        }
        Ok(chain)
    }

    /// Eq. 8: pose of tool0 in the base frame.
    pub fn fk_tool0(&self, q_rad: &Joints) -> Isometry3<f64> {
        let mut t = self.base_from_dh0.isometry();
        for (row, q) in self.rows.iter().zip(q_rad) {
            t *= row.transform(*q);
        }
        t * self.dh6_from_tool0.isometry()
    }
}
