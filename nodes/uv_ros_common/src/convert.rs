//! Between the wire types (`uv_print_msgs`) and the libraries' types: reference paths
//! (`nav_msgs/Path` + print flags ↔ [`ReferencePath`]), joint trajectories
//! (`trajectory_msgs/JointTrajectory` ↔ [`uv_core::JointTrajectory`]) and metrics: the one
//! module where ROS messages meet the libraries' types. Every rejection is a
//! [`ConvertError`] naming the field (`reference.poses[12].pose.orientation`) and the reason.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use uv_core::reference::{Placement, RefFrame, ReferencePath, ReferencePoint};
use uv_core::{CoreError, JointTrajectory, TrajectoryPoint};
use uv_metrics::Metrics;
use uv_print_msgs::builtin_interfaces::{Duration, Time};
use uv_print_msgs::geometry_msgs::{Point, Pose, PoseStamped, Quaternion};
use uv_print_msgs::nav_msgs::Path;
use uv_print_msgs::std_msgs::Header;
use uv_print_msgs::trajectory_msgs::{JointTrajectory as JointTrajectoryMsg, JointTrajectoryPoint};
use uv_print_msgs::{PathMetrics, PrintFlags};

/// Why a message cannot become a reference path or a trajectory.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConvertError {
    /// A reference to be published is not in `base_link`.
    #[error("the reference path must be in base_link (import it with frame base_link)")]
    ReferenceNotInBase,
    /// A header names another frame.
    #[error("{field} = `{frame_id}`: must be base_link")]
    Frame {
        /// e.g. `reference.poses[3].header.frame_id`.
        field: String,
        /// The frame given.
        frame_id: String,
    },
    /// The print flags do not match the poses.
    #[error("print has {flags} flags for {poses} poses; give one per pose or none")]
    PrintFlags {
        /// Flags given.
        flags: usize,
        /// Poses given.
        poses: usize,
    },
    /// A value that breaks its rule.
    #[error("{field}{value}: {why}")]
    Value {
        /// e.g. `reference.poses[3].pose.position`.
        field: String,
        /// ` = (x, y, z)` or ` has norm n`: the value as the message shows it.
        value: String,
        /// The rule.
        why: String,
    },
    /// A trajectory point with the wrong number of values.
    #[error("trajectory.points[{point}].{field} has {found} values; {expected}")]
    Count {
        /// Index of the point.
        point: usize,
        /// `positions` or `velocities`.
        field: &'static str,
        /// Values given.
        found: usize,
        /// What is expected.
        expected: &'static str,
    },
    /// The converted path or trajectory breaks its file contract (`uv_core`'s checks).
    #[error(transparent)]
    Contract(#[from] CoreError),
}

/// The frame every pose on the wire is in.
pub const BASE_FRAME: &str = "base_link";

/// `geometry_msgs/Pose` of a reference point (which must be in `base_link`).
pub fn pose_of(p: &ReferencePoint) -> Pose {
    let x = p.pose();
    let (t, q) = (x.translation.vector, x.rotation);
    Pose {
        position: Point {
            x: t[0],
            y: t[1],
            z: t[2],
        },
        orientation: Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        },
    }
}

/// The path message and its print flags for a reference path in `base_link`.
pub fn path_to_msgs(
    reference: &ReferencePath,
    stamp: Time,
    source_file: &str,
) -> Result<(Path, PrintFlags), ConvertError> {
    if reference.frame_id != RefFrame::BaseLink {
        return Err(ConvertError::ReferenceNotInBase);
    }
    let header = Header {
        stamp,
        frame_id: BASE_FRAME.to_owned(),
    };
    let poses = reference
        .points
        .iter()
        .map(|p| PoseStamped {
            header: header.clone(),
            pose: pose_of(p),
        })
        .collect();
    let flags = PrintFlags {
        header: header.clone(),
        source_file: source_file.to_owned(),
        print: reference.points.iter().map(|p| p.print).collect(),
        source_line: reference.points.iter().map(|p| p.source_line).collect(),
    };
    Ok((Path { header, poses }, flags))
}

/// A reference path from a path message; `print` / `source_line`: per pose, or empty
/// (every move prints; lines are the pose numbers).
pub fn reference_from_msg(
    path: &Path,
    print: &[bool],
    source_line: &[u32],
) -> Result<ReferencePath, ConvertError> {
    let frame_ok = |f: &str| f.is_empty() || f == BASE_FRAME || f == "/base_link";
    if !frame_ok(&path.header.frame_id) {
        return Err(ConvertError::Frame {
            field: "reference.header.frame_id".into(),
            frame_id: path.header.frame_id.clone(),
        });
    }
    if !print.is_empty() && print.len() != path.poses.len() {
        return Err(ConvertError::PrintFlags {
            flags: print.len(),
            poses: path.poses.len(),
        });
    }
    let mut points = Vec::with_capacity(path.poses.len());
    let mut s_m = 0.0;
    let mut previous: Option<Vector3<f64>> = None;
    for (k, ps) in path.poses.iter().enumerate() {
        if !frame_ok(&ps.header.frame_id) {
            return Err(ConvertError::Frame {
                field: format!("reference.poses[{k}].header.frame_id"),
                frame_id: ps.header.frame_id.clone(),
            });
        }
        let p = &ps.pose.position;
        let position = Vector3::new(p.x, p.y, p.z);
        if !position.iter().all(|v| v.is_finite()) {
            return Err(ConvertError::Value {
                field: format!("reference.poses[{k}].pose.position"),
                value: format!(" = ({}, {}, {})", p.x, p.y, p.z),
                why: "must be finite".into(),
            });
        }
        let o = &ps.pose.orientation;
        let q = nalgebra::Quaternion::new(o.w, o.x, o.y, o.z);
        let norm = q.norm();
        if !(norm.is_finite() && (norm - 1.0).abs() < 1e-3) {
            return Err(ConvertError::Value {
                field: format!("reference.poses[{k}].pose.orientation"),
                value: format!(" has norm {norm}"),
                why: "must be a unit quaternion".into(),
            });
        }
        let rot: Matrix3<f64> = UnitQuaternion::from_quaternion(q)
            .to_rotation_matrix()
            .into_inner();
        if let Some(prev) = previous {
            s_m += (position - prev).norm();
        }
        previous = Some(position);
        points.push(ReferencePoint {
            position_m: position,
            frame_from_tcp: rot,
            s_m,
            print: print.get(k).copied().unwrap_or(true),
            source_line: source_line
                .get(k)
                .copied()
                .unwrap_or_else(|| u32::try_from(k + 1).unwrap_or(u32::MAX)),
        });
    }
    let reference = ReferencePath {
        frame_id: RefFrame::BaseLink,
        base_from_workpiece: Placement::identity(),
        points,
    };
    reference.check("reference")?;
    Ok(reference)
}

/// The trajectory message of a planned trajectory (`header.frame_id` = base_link).
pub fn trajectory_to_msg(traj: &JointTrajectory, stamp: Time) -> JointTrajectoryMsg {
    JointTrajectoryMsg {
        header: Header {
            stamp,
            frame_id: BASE_FRAME.to_owned(),
        },
        joint_names: traj.joint_names.clone(),
        points: traj
            .points
            .iter()
            .map(|p| JointTrajectoryPoint {
                positions: p.positions_rad.to_vec(),
                velocities: p.velocities_rad_s.map(|v| v.to_vec()).unwrap_or_default(),
                accelerations: Vec::new(),
                effort: Vec::new(),
                time_from_start: Duration::from_secs_f64(p.t_s),
            })
            .collect(),
    }
}

/// A trajectory from a message: six positions per point, velocities six or none. Points
/// carry no `ref_index` (the evaluator pairs point k with reference point k).
pub fn trajectory_from_msg(msg: &JointTrajectoryMsg) -> Result<JointTrajectory, ConvertError> {
    let mut points = Vec::with_capacity(msg.points.len());
    for (k, p) in msg.points.iter().enumerate() {
        let positions_rad: [f64; 6] =
            p.positions
                .as_slice()
                .try_into()
                .map_err(|_| ConvertError::Count {
                    point: k,
                    field: "positions",
                    found: p.positions.len(),
                    expected: "the KR210 has 6 joints",
                })?;
        let velocities_rad_s = match p.velocities.len() {
            0 => None,
            6 => p.velocities.as_slice().try_into().ok(),
            n => {
                return Err(ConvertError::Count {
                    point: k,
                    field: "velocities",
                    found: n,
                    expected: "give 6 or none",
                })
            }
        };
        points.push(TrajectoryPoint {
            t_s: p.time_from_start.as_secs_f64(),
            positions_rad,
            velocities_rad_s,
            ref_index: None,
        });
    }
    let traj = JointTrajectory {
        joint_names: msg.joint_names.clone(),
        points,
    };
    traj.check("trajectory")?;
    Ok(traj)
}

fn per_plane(v: &uv_metrics::PerPlane) -> [f64; 3] {
    [v.xz, v.xy, v.yz]
}

fn count(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

/// The message of the evaluator's metrics; undefined values are NaN.
pub fn metrics_to_msg(m: &Metrics, header: Header, method: &str) -> PathMetrics {
    PathMetrics {
        header,
        method: method.to_owned(),
        max_position_error_mm: m.max_position_error_mm,
        rms_position_error_mm: m.rms_position_error_mm,
        max_path_deviation_mm: m.max_path_deviation_mm,
        mean_path_deviation_mm: m.mean_path_deviation_mm,
        mse_mm2: per_plane(&m.mse_mm2),
        max_error_mm: per_plane(&m.max_error_mm),
        max_orientation_error_deg: m.max_orientation_error_deg,
        mean_orientation_error_deg: m.mean_orientation_error_deg,
        max_orientation_error_eq12_deg: m.max_orientation_error_eq12_deg,
        completion: m.completion,
        ac_mean: m.ac_mean,
        ac_max: m.ac_max,
        joint_smoothness: m.joint_smoothness,
        joint_velocity_std: m.joint_velocity_std,
        joint_velocity_change_std: m.joint_velocity_change_std,
        cartesian_velocity_variation_std: [
            m.cartesian_velocity_variation_std.x,
            m.cartesian_velocity_variation_std.y,
            m.cartesian_velocity_variation_std.z,
        ],
        tcp_speed_cv: m.tcp_speed_cv.unwrap_or(f64::NAN),
        tcp_print_speed_mean_mm_s: m.tcp_print_speed_mean_mm_s.unwrap_or(f64::NAN),
        joint_limit_violations: count(m.joint_limit_violations),
        max_joint_speed_ratio: m.max_joint_speed_ratio,
        max_joint_accel_ratio: m.max_joint_accel_ratio.unwrap_or(f64::NAN),
        joint_speed_ratio: m.joint_speed_ratio,
        joint_accel_ratio: m.joint_accel_ratio.map(|v| v.unwrap_or(f64::NAN)),
        path_length_mm: m.path_length_mm,
        reference_length_mm: m.reference_length_mm,
        duration_s: m.duration_s,
        trajectory_samples: count(m.trajectory_samples),
        reference_points: count(m.reference_points),
        compared_points: count(m.compared_points),
        max_print_position_error_mm: m.max_print_position_error_mm.unwrap_or(f64::NAN),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use nalgebra::Rotation3;

    fn sample() -> ReferencePath {
        let r = Rotation3::from_euler_angles(0.3, -2.0, 1.0).into_inner();
        ReferencePath {
            frame_id: RefFrame::BaseLink,
            base_from_workpiece: Placement::identity(),
            points: vec![
                ReferencePoint {
                    position_m: Vector3::new(1.0, 0.0, 0.5),
                    frame_from_tcp: r,
                    s_m: 0.0,
                    print: false,
                    source_line: 3,
                },
                ReferencePoint {
                    position_m: Vector3::new(1.0, 0.1, 0.5),
                    frame_from_tcp: r,
                    s_m: 0.1,
                    print: true,
                    source_line: 4,
                },
            ],
        }
    }

    #[test]
    fn reference_round_trips_through_the_messages() {
        let r = sample();
        let (path, flags) = path_to_msgs(&r, Time::from_secs_f64(5.0), "x.nc").unwrap();
        let back = reference_from_msg(&path, &flags.print, &flags.source_line).unwrap();
        for (a, b) in r.points.iter().zip(&back.points) {
            assert_eq!(a.position_m, b.position_m);
            assert_eq!((a.print, a.source_line), (b.print, b.source_line));
            assert!((a.s_m - b.s_m).abs() < 1e-12);
            assert!((a.frame_from_tcp - b.frame_from_tcp).amax() < 1e-12);
        }
    }

    #[test]
    fn bad_paths_are_named() {
        let (mut path, _) = path_to_msgs(&sample(), Time::default(), "").unwrap();
        path.poses[1].pose.orientation = Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 0.0,
        };
        let e = reference_from_msg(&path, &[], &[]).unwrap_err();
        assert!(
            matches!(&e, ConvertError::Value { field, .. } if field == "reference.poses[1].pose.orientation"),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "reference.poses[1].pose.orientation has norm 0: must be a unit quaternion"
        );
        path.header.frame_id = "map".into();
        assert_eq!(
            reference_from_msg(&path, &[], &[]).unwrap_err().to_string(),
            "reference.header.frame_id = `map`: must be base_link"
        );
        let (path, _) = path_to_msgs(&sample(), Time::default(), "").unwrap();
        assert!(matches!(
            reference_from_msg(&path, &[true], &[]).unwrap_err(),
            ConvertError::PrintFlags { flags: 1, poses: 2 }
        ));
    }

    #[test]
    fn trajectories_need_six_joints() {
        let msg = JointTrajectoryMsg {
            points: vec![JointTrajectoryPoint {
                positions: vec![0.0; 5],
                ..Default::default()
            }],
            ..Default::default()
        };
        assert_eq!(
            trajectory_from_msg(&msg).unwrap_err().to_string(),
            "trajectory.points[0].positions has 5 values; the KR210 has 6 joints"
        );
    }
}
