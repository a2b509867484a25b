//! The reference path handed to the planners: `ref.json`.
//!
//! ```json
//! {"frame_id": "workpiece" | "base_link",
//!  "base_from_workpiece": {"position_m": [x, y, z], "rotation": [[..],[..],[..]]},
//!  "points": [{"position_m": [x, y, z], "rotation": [[..],[..],[..]],
//!              "s_m": 0.0, "print": true, "source_line": 12}]}
//! ```
//!
//! `rotation` is row-major (`rotation[row][col]`) and its **columns** are the TCP frame's
//! X, Y, Z axes expressed in `frame_id`, i.e. it is `frame_from_tcp`. `s_m` is the arc
//! length of the TCP path from the first point, m. `print` is true when the move arriving
//! at the point prints (so a print segment runs from the point before the first `true`).

use std::io::Write;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{CoreError, Result};

/// Which frame a reference path's points are expressed in (`frame_id` in ref.json). Not
/// uv_kinematics' `FrameId`, which names a frame of the robot model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RefFrame {
    /// The workpiece (CAM) frame.
    #[serde(rename = "workpiece")]
    Workpiece,
    /// The robot base.
    #[serde(rename = "base_link")]
    BaseLink,
}

/// A rigid transform: `base_from_workpiece`, m. In JSON `{"position_m": [x, y, z],
/// "rotation": [[..],[..],[..]]}` (row-major), through [`PlacementJson`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "PlacementJson", into = "PlacementJson")]
pub struct Placement {
    /// Translation, m.
    pub position_m: Vector3<f64>,
    /// Rotation.
    pub rotation: Matrix3<f64>,
}

/// [`Placement`]'s JSON layout: arrays, the rotation row-major.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacementJson {
    /// Translation, m.
    pub position_m: [f64; 3],
    /// Rotation, row-major.
    pub rotation: [[f64; 3]; 3],
}

impl From<PlacementJson> for Placement {
    fn from(j: PlacementJson) -> Self {
        Self {
            position_m: Vector3::from(j.position_m),
            rotation: matrix(&j.rotation),
        }
    }
}

impl From<Placement> for PlacementJson {
    fn from(p: Placement) -> Self {
        Self {
            position_m: p.position_m.into(),
            rotation: rows(&p.rotation),
        }
    }
}

impl Placement {
    /// The identity transform.
    pub fn identity() -> Self {
        Self {
            position_m: Vector3::zeros(),
            rotation: Matrix3::identity(),
        }
    }
}

/// One TCP frame of the reference path. In JSON through [`ReferencePointJson`] (the layout
/// in the module docs): the typed fields here convert bit for bit from and to its arrays.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "ReferencePointJson", into = "ReferencePointJson")]
pub struct ReferencePoint {
    /// TCP origin in `frame_id`, m.
    pub position_m: Vector3<f64>,
    /// The TCP frame's rotation in `frame_id`: its columns are the TCP's X, Y, Z axes.
    /// JSON's row-major `rotation`.
    pub frame_from_tcp: Matrix3<f64>,
    /// Arc length from the first point, m.
    pub s_m: f64,
    /// The move arriving here prints.
    pub print: bool,
    /// Line of the source file this point comes from.
    pub source_line: u32,
}

/// [`ReferencePoint`]'s JSON layout.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferencePointJson {
    /// TCP origin in `frame_id`, m.
    pub position_m: [f64; 3],
    /// `frame_from_tcp`, row-major; columns are the TCP axes.
    pub rotation: [[f64; 3]; 3],
    /// Arc length from the first point, m.
    pub s_m: f64,
    /// The move arriving here prints.
    pub print: bool,
    /// Line of the source file this point comes from.
    pub source_line: u32,
}

impl From<ReferencePointJson> for ReferencePoint {
    fn from(j: ReferencePointJson) -> Self {
        Self {
            position_m: Vector3::from(j.position_m),
            frame_from_tcp: matrix(&j.rotation),
            s_m: j.s_m,
            print: j.print,
            source_line: j.source_line,
        }
    }
}

impl From<ReferencePoint> for ReferencePointJson {
    fn from(p: ReferencePoint) -> Self {
        Self {
            position_m: p.position_m.into(),
            rotation: rows(&p.frame_from_tcp),
            s_m: p.s_m,
            print: p.print,
            source_line: p.source_line,
        }
    }
}

/// The whole `ref.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferencePath {
    /// Frame of `points`.
    pub frame_id: RefFrame,
    /// Workpiece placement in the robot base.
    pub base_from_workpiece: Placement,
    /// The TCP frames in path order.
    pub points: Vec<ReferencePoint>,
}

/// Row-major array of a matrix.
pub fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// Matrix of a row-major array.
pub fn matrix(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    )
}

/// A pose from a rotation and a translation (m), the rotation re-orthonormalised
/// ([`ReferencePath::check`] has verified it is one; this takes the rounding away).
fn isometry(m: &Matrix3<f64>, t: &Vector3<f64>) -> nalgebra::Isometry3<f64> {
    let m = *m;
    // the iteration starts from the matrix itself, which is a rotation to the check's
    // tolerance, so it stops after a step or two (from the identity it took up to 50)
    let rot = nalgebra::Rotation3::from_matrix_eps(
        &m,
        1e-12,
        50,
        nalgebra::Rotation3::from_matrix_unchecked(m),
    );
    nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::from(*t),
        nalgebra::UnitQuaternion::from_rotation_matrix(&rot),
    )
}

impl ReferencePoint {
    /// The TCP pose in the path's `frame_id` (the rotation re-orthonormalised, as
    /// [`ReferencePath::poses_in_base`] takes it).
    pub fn pose(&self) -> nalgebra::Isometry3<f64> {
        isometry(&self.frame_from_tcp, &self.position_m)
    }
}

impl ReferencePath {
    /// The TCP pose of every point in `base_link` (`base_from_workpiece` applied when the
    /// points are in the workpiece frame): the one conversion of the reference into poses,
    /// which the planners, the RL environment and the evaluator's checks share.
    pub fn poses_in_base(&self) -> Vec<nalgebra::Isometry3<f64>> {
        let b = &self.base_from_workpiece;
        let base_from_frame = match self.frame_id {
            RefFrame::BaseLink => nalgebra::Isometry3::identity(),
            RefFrame::Workpiece => isometry(&b.rotation, &b.position_m),
        };
        self.points
            .iter()
            .map(|p| base_from_frame * p.pose())
            .collect()
    }

    /// Writes `ref.json` (compact), naming the file in errors.
    pub fn save(&self, path: &Path) -> Result<()> {
        let file = path.display().to_string();
        let io = |os_error| CoreError::ReferenceIo {
            file: file.clone(),
            action: "write the reference path",
            os_error,
        };
        let f = std::fs::File::create(path).map_err(io)?;
        let mut w = std::io::BufWriter::new(f);
        serde_json::to_writer(&mut w, self).map_err(|e| io(std::io::Error::other(e)))?;
        w.write_all(b"\n").map_err(io)?;
        w.flush().map_err(io)
    }

    /// Reads and checks `ref.json`, naming the file, line and column in errors.
    pub fn load(path: &Path) -> Result<Self> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|os_error| CoreError::ReferenceIo {
            file: file.clone(),
            action: "read the reference path",
            os_error,
        })?;
        Self::from_json_slice(&file, &bytes)
    }

    /// Parses and checks JSON text; `file` names it in errors.
    pub fn from_json_slice(file: &str, bytes: &[u8]) -> Result<Self> {
        let path: Self = serde_json::from_slice(bytes).map_err(|e| CoreError::Reference {
            file: file.to_owned(),
            line: u32::try_from(e.line()).unwrap_or(u32::MAX),
            col: u32::try_from(e.column()).unwrap_or(u32::MAX),
            field: "ref.json".into(),
            why: crate::json_why(&e),
        })?;
        path.check(file)?;
        Ok(path)
    }

    /// Every rotation orthonormal and right-handed (1e-6), values finite, `s_m`
    /// non-decreasing.
    pub fn check(&self, file: &str) -> Result<()> {
        let bad = |field: String, why: String| CoreError::Reference {
            file: file.to_owned(),
            line: 0,
            col: 0,
            field,
            why,
        };
        let rot_ok = |m: &Matrix3<f64>| {
            m.iter().all(|v| v.is_finite())
                && (m.transpose() * m - Matrix3::identity()).norm() < 1e-6
                && (m.determinant() - 1.0).abs() < 1e-6
        };
        if !rot_ok(&self.base_from_workpiece.rotation)
            || !self
                .base_from_workpiece
                .position_m
                .iter()
                .all(|v| v.is_finite())
        {
            return Err(bad(
                "base_from_workpiece".into(),
                "must be a finite rigid transform".into(),
            ));
        }
        let mut last_s = f64::NEG_INFINITY;
        for (k, p) in self.points.iter().enumerate() {
            if !rot_ok(&p.frame_from_tcp) {
                return Err(bad(
                    format!("points[{k}].rotation"),
                    "must be orthonormal and right-handed".into(),
                ));
            }
            if !p.position_m.iter().all(|v| v.is_finite()) {
                return Err(bad(
                    format!("points[{k}].position_m"),
                    "must be finite".into(),
                ));
            }
            if !(p.s_m.is_finite() && p.s_m >= last_s) {
                return Err(bad(
                    format!("points[{k}].s_m"),
                    "must be finite and non-decreasing".into(),
                ));
            }
            last_s = p.s_m;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> ReferencePath {
        ReferencePath {
            frame_id: RefFrame::BaseLink,
            base_from_workpiece: Placement {
                position_m: Vector3::new(1.7, 0.0, 0.2),
                rotation: Matrix3::identity(),
            },
            points: vec![ReferencePoint {
                position_m: Vector3::new(0.1, 0.2, 0.3),
                frame_from_tcp: Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0),
                s_m: 0.0,
                print: false,
                source_line: 7,
            }],
        }
    }

    #[test]
    fn json_layout_is_exactly_the_documented_one() {
        let v: serde_json::Value = serde_json::to_value(sample()).unwrap();
        let want = serde_json::json!({
            "frame_id": "base_link",
            "base_from_workpiece": {"position_m": [1.7, 0.0, 0.2], "rotation": [[1.0,0.0,0.0],[0.0,1.0,0.0],[0.0,0.0,1.0]]},
            "points": [{"position_m": [0.1,0.2,0.3], "rotation": [[1.0,0.0,0.0],[0.0,-1.0,0.0],[0.0,0.0,-1.0]],
                        "s_m": 0.0, "print": false, "source_line": 7}]
        });
        assert_eq!(v, want);
    }

    #[test]
    fn json_rotation_rows_are_the_matrix_rows_and_round_trip_bit_for_bit() {
        // a turn of 90 degrees about Z: the TCP's X axis is the frame's Y axis
        let text = r#"{"frame_id": "workpiece",
            "base_from_workpiece": {"position_m": [0.1, 0.2, 0.3],
                                    "rotation": [[0.0,-1.0,0.0],[1.0,0.0,0.0],[0.0,0.0,1.0]]},
            "points": [{"position_m": [0.1, 0.30000000000000004, 1e-300],
                        "rotation": [[0.0,-1.0,0.0],[1.0,0.0,0.0],[0.0,0.0,1.0]],
                        "s_m": 0.0, "print": true, "source_line": 3}]}"#;
        let path = ReferencePath::from_json_slice("t.json", text.as_bytes()).unwrap();
        let p = &path.points[0];
        assert_eq!(p.frame_from_tcp.column(0), Vector3::new(0.0, 1.0, 0.0));
        assert_eq!(path.base_from_workpiece.rotation[(0, 1)], -1.0);
        assert_eq!(p.position_m[1].to_bits(), 0.30000000000000004f64.to_bits());
        let back = serde_json::to_string(&path).unwrap();
        assert_eq!(
            ReferencePath::from_json_slice("t.json", back.as_bytes()).unwrap(),
            path
        );
        let unknown = text.replace("\"s_m\"", "\"bogus\": 1, \"s_m\"");
        let msg = ReferencePath::from_json_slice("t.json", unknown.as_bytes())
            .unwrap_err()
            .to_string();
        assert!(msg.contains("bogus"), "{msg}");
        // the location once, in front (`t.json:L:C: …`), not again at the end
        assert!(
            msg.starts_with("t.json:") && !msg.contains(" at line "),
            "{msg}"
        );
    }

    #[test]
    fn save_load_round_trip_and_errors_name_file() {
        let dir = std::env::temp_dir().join(format!("uv_core_ref_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("ref.json");
        sample().save(&path).unwrap();
        assert_eq!(ReferencePath::load(&path).unwrap(), sample());
        std::fs::write(&path, "{\"frame_id\": \"workpiece\",\n \"bogus\": 1}").unwrap();
        let msg = ReferencePath::load(&path).unwrap_err().to_string();
        assert!(msg.starts_with(&format!("{}:2:", path.display())), "{msg}");
        let missing = dir.join("missing.json");
        let msg = ReferencePath::load(&missing).unwrap_err().to_string();
        assert!(msg.starts_with(&missing.display().to_string()), "{msg}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
