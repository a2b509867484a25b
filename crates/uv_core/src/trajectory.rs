//! The planners' output: a joint trajectory, `traj.json`.
//!
//! ```json
//! {"joint_names": ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"],
//!  "points": [{"t_s": 0.0, "positions_rad": [6 values],
//!              "velocities_rad_s": [6 values],   // optional
//!              "ref_index": 0}]}                 // optional
//! ```
//!
//! * `t_s`: time from the start, s, strictly increasing.
//! * `positions_rad`: joint values, rad, KUKA-native (as in the URDF), in `joint_names` order.
//! * `velocities_rad_s`: joint rates, rad/s; either on every point or on none (then the
//!   evaluator differentiates positions).
//! * `ref_index`: index of the `ref.json` point this sample is to be compared with; strictly
//!   increasing along the trajectory. Samples without it only count for smoothness, speed
//!   and feasibility. When no point has one, point k is compared with reference point k.
//!
//! Loading checks everything above except what needs the robot or the reference
//! ([`JointTrajectory::check_joint_names`], and `ref_index` bounds in the evaluator).

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{CoreError, Result};
use crate::{Joints, N_JOINTS};

/// One sample of the trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryPoint {
    /// Time from the start, s.
    pub t_s: f64,
    /// Joint values, rad.
    pub positions_rad: [f64; N_JOINTS],
    /// Joint rates, rad/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocities_rad_s: Option<[f64; N_JOINTS]>,
    /// The reference point this sample is compared with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ref_index: Option<usize>,
}

/// The whole `traj.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointTrajectory {
    /// Joint names in the order of `positions_rad`.
    pub joint_names: Vec<String>,
    /// Samples in time order.
    pub points: Vec<TrajectoryPoint>,
}

impl JointTrajectory {
    /// Reads and checks `traj.json`; errors name the file, line and column, or the point
    /// and field.
    pub fn load(path: &Path) -> Result<Self> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|os_error| CoreError::TrajectoryIo {
            file: file.clone(),
            action: "read the trajectory",
            os_error,
        })?;
        Self::from_json_slice(&file, &bytes)
    }

    /// Parses and checks JSON text; `file` names it in errors.
    pub fn from_json_slice(file: &str, bytes: &[u8]) -> Result<Self> {
        let traj: Self =
            serde_json::from_slice(bytes).map_err(|e| CoreError::TrajectoryDocument {
                file: file.to_owned(),
                line: e.line(),
                col: e.column(),
                why: crate::json_why(&e),
            })?;
        traj.check(file)?;
        Ok(traj)
    }

    /// Writes `traj.json` (compact), naming the file in errors.
    pub fn save(&self, path: &Path) -> Result<()> {
        let file = path.display().to_string();
        let io = |os_error| CoreError::TrajectoryIo {
            file: file.clone(),
            action: "write the trajectory",
            os_error,
        };
        let f = std::fs::File::create(path).map_err(io)?;
        let mut w = std::io::BufWriter::new(f);
        serde_json::to_writer(&mut w, self).map_err(|e| io(std::io::Error::other(e)))?;
        w.write_all(b"\n").map_err(io)?;
        w.flush().map_err(io)
    }

    /// Whether any point names its reference point.
    pub fn has_ref_index(&self) -> bool {
        self.points.iter().any(|p| p.ref_index.is_some())
    }

    /// Whether every point carries velocities (else none does, after [`Self::check`]).
    pub fn has_velocities(&self) -> bool {
        !self.points.is_empty() && self.points.iter().all(|p| p.velocities_rad_s.is_some())
    }

    /// The rules of the module doc that need neither robot nor reference: six joint names,
    /// at least one point, finite values, `t_s` strictly increasing, velocities on all
    /// points or none, `ref_index` strictly increasing.
    pub fn check(&self, file: &str) -> Result<()> {
        if self.joint_names.len() != N_JOINTS {
            return Err(value_error(
                file,
                "joint_names".into(),
                format!(
                    "{} names given, the arm has {N_JOINTS}",
                    self.joint_names.len()
                ),
            ));
        }
        if self.points.is_empty() {
            return Err(value_error(
                file,
                "points".into(),
                "is empty: at least one point is needed".into(),
            ));
        }
        let with_velocities = self.points[0].velocities_rad_s.is_some();
        let mut last_t = f64::NEG_INFINITY;
        let mut last_ref: Option<(usize, usize)> = None;
        for (k, p) in self.points.iter().enumerate() {
            check_point_time(file, k, p, last_t)?;
            last_t = p.t_s;
            check_point_values(file, k, p, with_velocities)?;
            if let Some(r) = p.ref_index {
                check_ref_index_after(file, k, r, last_ref)?;
                last_ref = Some((k, r));
            }
        }
        Ok(())
    }

    /// The joint values at each of `n_reference` reference points, from a trajectory whose
    /// points carry `ref_index` (the last sample on each index wins); an error names a
    /// `ref_index` beyond the reference or the first reference point no sample is on.
    pub fn joints_at_reference_points(
        &self,
        file: &str,
        n_reference: usize,
    ) -> Result<Vec<Joints>> {
        let mut q: Vec<Option<Joints>> = vec![None; n_reference];
        for (k, p) in self.points.iter().enumerate() {
            match p.ref_index {
                Some(i) if i < n_reference => q[i] = Some(p.positions_rad),
                Some(i) => {
                    return Err(CoreError::RefIndex {
                        file: file.to_owned(),
                        point: k,
                        ref_index: i,
                        why: format!("the reference has {n_reference} points"),
                    })
                }
                None => {}
            }
        }
        q.iter()
            .enumerate()
            .map(|(i, v)| {
                v.ok_or_else(|| CoreError::TrajectoryValue {
                    file: file.to_owned(),
                    field: "points[].ref_index".into(),
                    why: format!("no point carries ref_index {i}: every reference point needs one"),
                })
            })
            .collect()
    }

    /// `joint_names` must be the robot's (`expected`, in chain order).
    pub fn check_joint_names(&self, file: &str, expected: &[String]) -> Result<()> {
        if self.joint_names != expected {
            return Err(CoreError::JointNames {
                file: file.to_owned(),
                found: self.joint_names.clone(),
                expected: expected.to_vec(),
            });
        }
        Ok(())
    }
}

/// A [`CoreError::TrajectoryValue`] naming `file` and the offending `field`.
fn value_error(file: &str, field: String, why: String) -> CoreError {
    CoreError::TrajectoryValue {
        file: file.to_owned(),
        field,
        why,
    }
}

/// Point `k`'s `t_s` is finite and after `last_t` (the previous point's time, s).
fn check_point_time(file: &str, k: usize, p: &TrajectoryPoint, last_t: f64) -> Result<()> {
    if !p.t_s.is_finite() {
        return Err(value_error(
            file,
            format!("points[{k}].t_s"),
            format!("{} is not finite", p.t_s),
        ));
    }
    if p.t_s <= last_t {
        return Err(value_error(
            file,
            format!("points[{k}].t_s"),
            format!("{} s is not after the previous point's {last_t} s", p.t_s),
        ));
    }
    Ok(())
}

/// Point `k`'s positions are finite, and its velocities are finite and present exactly
/// when point 0 has them (`with_velocities`).
fn check_point_values(
    file: &str,
    k: usize,
    p: &TrajectoryPoint,
    with_velocities: bool,
) -> Result<()> {
    if let Some(j) = p.positions_rad.iter().position(|v| !v.is_finite()) {
        return Err(value_error(
            file,
            format!("points[{k}].positions_rad[{j}]"),
            format!("{} is not finite", p.positions_rad[j]),
        ));
    }
    match (&p.velocities_rad_s, with_velocities) {
        (Some(v), true) => {
            if let Some(j) = v.iter().position(|v| !v.is_finite()) {
                return Err(value_error(
                    file,
                    format!("points[{k}].velocities_rad_s[{j}]"),
                    format!("{} is not finite", v[j]),
                ));
            }
        }
        (None, false) => {}
        (_, had) => {
            return Err(value_error(
                file,
                format!("points[{k}].velocities_rad_s"),
                format!(
                    "is {} but points[0] {} them: give velocities on every point or on none",
                    if had { "missing" } else { "present" },
                    if had { "has" } else { "has not" }
                ),
            ));
        }
    }
    Ok(())
}

/// Point `k`'s `ref_index` `r` comes after `last_ref`, the (point, ref_index) of the last
/// earlier point that had one.
fn check_ref_index_after(
    file: &str,
    k: usize,
    r: usize,
    last_ref: Option<(usize, usize)>,
) -> Result<()> {
    if let Some((k0, r0)) = last_ref {
        if r <= r0 {
            return Err(CoreError::RefIndex {
                file: file.to_owned(),
                point: k,
                ref_index: r,
                why: format!("not after points[{k0}].ref_index = {r0}: ref_index must increase"),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn names() -> String {
        r#"["joint_1","joint_2","joint_3","joint_4","joint_5","joint_6"]"#.into()
    }

    fn parse(points: &str) -> Result<JointTrajectory> {
        let text = format!(r#"{{"joint_names": {}, "points": [{points}]}}"#, names());
        JointTrajectory::from_json_slice("traj.json", text.as_bytes())
    }

    #[test]
    fn round_trips_the_documented_layout() {
        let t = parse(
            r#"{"t_s": 0.0, "positions_rad": [0,1,2,3,4,5], "ref_index": 0},
               {"t_s": 0.1, "positions_rad": [0,1,2,3,4,5.5]}"#,
        )
        .unwrap();
        assert_eq!(t.points.len(), 2);
        assert_eq!(t.points[0].ref_index, Some(0));
        let v = serde_json::to_value(&t).unwrap();
        assert_eq!(v["points"][1].get("ref_index"), None);
        assert_eq!(v["points"][1].get("velocities_rad_s"), None);
        let back: JointTrajectory = serde_json::from_value(v).unwrap();
        assert_eq!(back, t);
    }

    #[test]
    fn errors_name_file_point_and_field() {
        let e = parse(r#"{"t_s": 0.0, "positions_rad": [0,1,2,3,4]}"#).unwrap_err();
        assert!(e.to_string().starts_with("traj.json:1:"), "{e}");
        let e = parse(
            r#"{"t_s": 0.0, "positions_rad": [0,1,2,3,4,5]},
               {"t_s": 0.0, "positions_rad": [0,1,2,3,4,5]}"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("points[1].t_s"), "{e}");
        let e = parse(
            r#"{"t_s": 0.0, "positions_rad": [0,1,2,3,4,5], "velocities_rad_s": [0,0,0,0,0,0]},
               {"t_s": 0.1, "positions_rad": [0,1,2,3,4,5]}"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("points[1].velocities_rad_s"), "{e}");
        let e = parse(
            r#"{"t_s": 0.0, "positions_rad": [0,1,2,3,4,5], "ref_index": 3},
               {"t_s": 0.1, "positions_rad": [0,1,2,3,4,5], "ref_index": 3}"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("points[1].ref_index = 3"), "{e}");
        let e = parse(r#"{"t_s": 0.0, "positions_rad": [0,1,2,3,4,5], "speed": 1}"#).unwrap_err();
        assert!(e.to_string().contains("speed"), "{e}");
    }

    #[test]
    fn joints_at_reference_points_take_the_last_sample_of_each_index() {
        let t = parse(
            r#"{"t_s": 0.0, "positions_rad": [0,0,0,0,0,0], "ref_index": 0},
               {"t_s": 0.1, "positions_rad": [1,0,0,0,0,0]},
               {"t_s": 0.2, "positions_rad": [2,0,0,0,0,0], "ref_index": 1},
               {"t_s": 0.3, "positions_rad": [3,0,0,0,0,0], "ref_index": 2}"#,
        )
        .unwrap();
        let q = t.joints_at_reference_points("traj.json", 3).unwrap();
        assert_eq!(q.iter().map(|q| q[0]).collect::<Vec<_>>(), [0.0, 2.0, 3.0]);
        let e = t
            .joints_at_reference_points("traj.json", 2)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("points[3].ref_index = 2") && e.contains("2 points"),
            "{e}"
        );
        let e = t
            .joints_at_reference_points("traj.json", 4)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no point carries ref_index 3"), "{e}");
    }

    #[test]
    fn nan_is_rejected_with_its_field() {
        let mut t = parse(r#"{"t_s": 0.0, "positions_rad": [0,1,2,3,4,5]}"#).unwrap();
        t.points[0].positions_rad[4] = f64::NAN;
        let e = t.check("traj.json").unwrap_err().to_string();
        assert!(
            e.contains("points[0].positions_rad[4]") && e.contains("NaN"),
            "{e}"
        );
    }
}
