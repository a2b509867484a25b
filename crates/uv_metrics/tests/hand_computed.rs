#![allow(clippy::unwrap_used)]
//! Hand-computed cases: each test builds a trajectory whose metrics are known on paper.

use approx::assert_relative_eq;
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use uv_kinematics::{default_robot_params_path, load_robot, IkOptions, Robot, N_JOINTS};
use uv_metrics::{Evaluator, JointTrajectory, MetricsError, TrajectoryPoint};
use uv_toolpath::reference::{Placement, RefFrame, ReferencePath, ReferencePoint};

const Q0: [f64; N_JOINTS] = [0.0, -1.2, 1.6, 0.0, 1.0, 0.0];

fn robot() -> Robot {
    load_robot(default_robot_params_path()).unwrap()
}

fn traj(robot: &Robot, qs: &[[f64; N_JOINTS]], dt: f64) -> JointTrajectory {
    JointTrajectory {
        joint_names: robot.joint_names(),
        points: qs
            .iter()
            .enumerate()
            .map(|(k, q)| TrajectoryPoint {
                t_s: k as f64 * dt,
                positions_rad: *q,
                velocities_rad_s: None,
                ref_index: None,
            })
            .collect(),
    }
}

/// Reference in base_link made of the TCP poses of `qs`, each shifted by `-offset_m`.
fn reference_from(robot: &Robot, qs: &[[f64; N_JOINTS]], offset_m: Vector3<f64>) -> ReferencePath {
    let tcp = robot.frame("tcp").unwrap();
    let mut s_m = 0.0;
    let mut prev: Option<Vector3<f64>> = None;
    let points = qs
        .iter()
        .map(|q| {
            let x = robot.fk(q, tcp);
            let p = x.translation.vector - offset_m;
            if let Some(q) = prev {
                s_m += (p - q).norm();
            }
            prev = Some(p);
            ReferencePoint {
                position_m: p,
                frame_from_tcp: x.rotation.to_rotation_matrix().into_inner(),
                s_m,
                print: true,
                source_line: 1,
            }
        })
        .collect();
    ReferencePath {
        frame_id: RefFrame::BaseLink,
        base_from_workpiece: Placement::identity(),
        points,
    }
}

fn joint_path(n: usize) -> Vec<[f64; N_JOINTS]> {
    (0..n)
        .map(|k| {
            let s = k as f64 / n as f64;
            [
                0.3 * s,
                -1.2 + 0.1 * s,
                1.6 - 0.2 * s,
                0.1 * s,
                1.0 + 0.05 * s,
                -0.2 * s,
            ]
        })
        .collect()
}

/// IK of TCP poses `tcp_in_base`, nearest solution to the previous one.
fn ik_path(robot: &Robot, tcp_in_base: &[Isometry3<f64>]) -> Vec<[f64; N_JOINTS]> {
    let tcp = robot.frame("tcp").unwrap();
    let kin = uv_kinematics::Kinematics::new(robot).unwrap();
    let mut prev = Q0;
    tcp_in_base
        .iter()
        .map(|x| {
            let sols = kin.solve(tcp, x, &IkOptions::default()).unwrap();
            let best = sols
                .iter()
                .min_by(|a, b| {
                    let d = |q: &[f64; 6]| {
                        q.iter()
                            .zip(&prev)
                            .map(|(a, b)| (a - b).powi(2))
                            .sum::<f64>()
                    };
                    d(&a.q_rad).total_cmp(&d(&b.q_rad))
                })
                .unwrap();
            prev = best.q_rad;
            best.q_rad
        })
        .collect()
}

#[test]
fn exact_trajectory_has_zero_error_and_full_completion() {
    let robot = robot();
    let tcp = robot.frame("tcp").unwrap();
    let qs = joint_path(50);
    let reference = reference_from(&robot, &qs, Vector3::zeros());
    let m = Evaluator::new(&robot, tcp, &reference)
        .unwrap()
        .evaluate(&traj(&robot, &qs, 0.1), "exact")
        .unwrap()
        .metrics;
    assert!(m.max_position_error_mm < 1e-9, "{m:?}");
    assert!(m.max_path_deviation_mm < 1e-9);
    assert!(m.mse_mm2.xz < 1e-18 && m.mse_mm2.xy < 1e-18 && m.mse_mm2.yz < 1e-18);
    assert!(m.max_orientation_error_deg < 1e-6);
    assert!(m.max_orientation_error_eq12_deg < 1e-6);
    assert_relative_eq!(m.completion, 1.0, epsilon = 1e-12);
    // AC_t = C_t for an exact trajectory
    assert_relative_eq!(m.ac_max, 1.0, epsilon = 1e-9);
    assert_eq!(m.joint_limit_violations, 0);
    assert_eq!(m.compared_points, 50);
}

#[test]
fn known_offset_gives_known_mse_per_plane_in_both_frames() {
    let robot = robot();
    let tcp = robot.frame("tcp").unwrap();
    let qs = joint_path(40);
    // e = p - p_ref = (1, 2, 3) mm
    let mut reference = reference_from(&robot, &qs, Vector3::new(1e-3, 2e-3, 3e-3));
    let t = traj(&robot, &qs, 0.1);
    let check = |reference: &ReferencePath| {
        let m = Evaluator::new(&robot, tcp, reference)
            .unwrap()
            .evaluate(&t, "offset")
            .unwrap()
            .metrics;
        assert_relative_eq!(m.mse_mm2.xz, 1.0 + 9.0, epsilon = 1e-6);
        assert_relative_eq!(m.mse_mm2.xy, 1.0 + 4.0, epsilon = 1e-6);
        assert_relative_eq!(m.mse_mm2.yz, 4.0 + 9.0, epsilon = 1e-6);
        assert_relative_eq!(m.max_error_mm.xz, 10f64.sqrt(), epsilon = 1e-6);
        assert_relative_eq!(m.max_error_mm.xy, 5f64.sqrt(), epsilon = 1e-6);
        assert_relative_eq!(m.max_error_mm.yz, 13f64.sqrt(), epsilon = 1e-6);
        assert_relative_eq!(m.max_position_error_mm, 14f64.sqrt(), epsilon = 1e-6);
        assert_relative_eq!(m.rms_position_error_mm, 14f64.sqrt(), epsilon = 1e-6);
        // the nearest point of the polyline is never farther than the corresponding one
        assert!(m.max_path_deviation_mm <= m.max_position_error_mm + 1e-9);
        assert!(m.max_orientation_error_deg < 1e-6);
    };
    check(&reference);
    // Same reference expressed in a workpiece frame placed by base_from_workpiece.
    let base_from_wp = Isometry3::from_parts(
        Translation3::new(1.7, -0.2, 0.4),
        UnitQuaternion::from_euler_angles(0.1, -0.2, 0.7),
    );
    let wp_from_base = base_from_wp.inverse();
    let r_wb = wp_from_base.rotation.to_rotation_matrix();
    for p in &mut reference.points {
        p.position_m = (wp_from_base * nalgebra::Point3::from(p.position_m)).coords;
        p.frame_from_tcp = (r_wb * Rotation3::from_matrix_unchecked(p.frame_from_tcp)).into_inner();
    }
    reference.frame_id = RefFrame::Workpiece;
    reference.base_from_workpiece = Placement {
        position_m: base_from_wp.translation.vector,
        rotation: base_from_wp.rotation.to_rotation_matrix().into_inner(),
    };
    check(&reference);
}

#[test]
fn known_joint_velocity_profile_gives_known_std() {
    let robot = robot();
    let tcp = robot.frame("tcp").unwrap();
    // Given velocities: A1 alternates 0.1, 0.3 rad/s (6 samples) → std 0.1; changes
    // +0.2, −0.2, +0.2, −0.2, +0.2: mean 0.04, mean square 0.04 → std sqrt(0.0384).
    let qs = joint_path(6);
    let reference = reference_from(&robot, &qs, Vector3::zeros());
    let mut t = traj(&robot, &qs, 0.5);
    for (k, p) in t.points.iter_mut().enumerate() {
        let a1 = if k % 2 == 0 { 0.1 } else { 0.3 };
        p.velocities_rad_s = Some([a1, 0.0, 0.0, 0.0, 0.0, -0.5]);
    }
    let ev = Evaluator::new(&robot, tcp, &reference).unwrap();
    let m = ev.evaluate(&t, "given").unwrap().metrics;
    assert_relative_eq!(m.joint_velocity_std[0], 0.1, epsilon = 1e-12);
    assert_relative_eq!(
        m.joint_velocity_change_std[0],
        0.0384f64.sqrt(),
        epsilon = 1e-12
    );
    assert_relative_eq!(m.joint_velocity_std[5], 0.0, epsilon = 1e-12);
    // speed ratio: |-0.5| / v_max(A6); accel: 0.2 rad/s / 0.5 s = 0.4 rad/s² on A1
    let j = robot.joints();
    let want_speed = (0.3 / j[0].max_velocity_rad_s).max(0.5 / j[5].max_velocity_rad_s);
    assert_relative_eq!(m.max_joint_speed_ratio, want_speed, epsilon = 1e-12);
    let a1 = j[0].max_acceleration_rad_s2.unwrap();
    assert_relative_eq!(m.joint_accel_ratio[0].unwrap(), 0.4 / a1, epsilon = 1e-9);

    // Differentiated: q1 = c k², dt = 1 → v = c(2k+1) = c, 3c, 5c, 7c: std √5·c; Δv = 2c: std 0;
    // Eq. 30: each second difference is 2c, (5 − 2) of them.
    let c = 0.01;
    let qs: Vec<[f64; 6]> = (0..5)
        .map(|k| {
            let mut q = Q0;
            q[0] = c * (k * k) as f64;
            q
        })
        .collect();
    let m = Evaluator::new(&robot, tcp, &reference_from(&robot, &qs, Vector3::zeros()))
        .unwrap()
        .evaluate(&traj(&robot, &qs, 1.0), "differentiated")
        .unwrap()
        .metrics;
    assert_relative_eq!(m.joint_velocity_std[0], 5f64.sqrt() * c, epsilon = 1e-12);
    assert_relative_eq!(m.joint_velocity_change_std[0], 0.0, epsilon = 1e-12);
    assert_relative_eq!(
        m.joint_smoothness,
        3.0 * (2.0 * c) * (2.0 * c),
        epsilon = 1e-14
    );
}

#[test]
fn known_tcp_velocity_profile_gives_known_variation_std_and_speed_cv() {
    let robot = robot();
    let tcp = robot.frame("tcp").unwrap();
    let start = robot.fk(&Q0, tcp);
    // x = 0, 1, 4, 5, 8, 9 mm at dt = 0.1 s: u = 10, 30, 10, 30, 10 mm/s;
    // rate = ±200 mm/s² → std 200 on x, 0 on y, z; speed mean 18, values {10, 30}.
    let xs_mm = [0.0, 1.0, 4.0, 5.0, 8.0, 9.0];
    let poses: Vec<Isometry3<f64>> = xs_mm
        .iter()
        .map(|x| {
            Isometry3::from_parts(
                Translation3::from(start.translation.vector + Vector3::<f64>::x() * (*x * 1e-3)),
                start.rotation,
            )
        })
        .collect();
    let qs = ik_path(&robot, &poses);
    let reference = reference_from(&robot, &qs, Vector3::zeros());
    let m = Evaluator::new(&robot, tcp, &reference)
        .unwrap()
        .evaluate(&traj(&robot, &qs, 0.1), "tcp")
        .unwrap()
        .metrics;
    assert_relative_eq!(m.cartesian_velocity_variation_std.x, 200.0, epsilon = 1e-5);
    assert!(
        m.cartesian_velocity_variation_std.y < 1e-5 && m.cartesian_velocity_variation_std.z < 1e-5
    );
    // speeds 10, 30, 10, 30, 10: mean 18, std sqrt((3·64 + 2·144)/5) = sqrt(96)
    assert_relative_eq!(m.tcp_print_speed_mean_mm_s.unwrap(), 18.0, epsilon = 1e-6);
    assert_relative_eq!(m.tcp_speed_cv.unwrap(), 96f64.sqrt() / 18.0, epsilon = 1e-6);
    assert_relative_eq!(m.path_length_mm, 9.0, epsilon = 1e-6);
}

#[test]
fn ref_index_compares_only_marked_samples() {
    let robot = robot();
    let tcp = robot.frame("tcp").unwrap();
    let qs = joint_path(21);
    // reference = every other sample; the samples in between are off the reference points
    let ref_qs: Vec<_> = qs.iter().step_by(2).copied().collect();
    let reference = reference_from(&robot, &ref_qs, Vector3::zeros());
    let mut t = traj(&robot, &qs, 0.05);
    for (k, p) in t.points.iter_mut().enumerate() {
        p.ref_index = (k % 2 == 0).then_some(k / 2);
    }
    let e = Evaluator::new(&robot, tcp, &reference)
        .unwrap()
        .evaluate(&t, "t")
        .unwrap();
    assert_eq!(e.metrics.compared_points, 11);
    assert_eq!(e.metrics.trajectory_samples, 21);
    assert!(e.metrics.max_position_error_mm < 1e-9);
    assert_eq!(e.series.tcp_velocity_mm_s.len(), 20);
    // a ref_index past the end is named
    t.points[20].ref_index = Some(11);
    let msg = Evaluator::new(&robot, tcp, &reference)
        .unwrap()
        .evaluate(&t, "t.json")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("points[20].ref_index = 11") && msg.contains("11 points"),
        "{msg}"
    );
}

#[test]
fn mismatched_length_nan_and_wrong_names_are_clear_errors() {
    let robot = robot();
    let tcp = robot.frame("tcp").unwrap();
    let qs = joint_path(10);
    let reference = reference_from(&robot, &qs, Vector3::zeros());
    let ev = Evaluator::new(&robot, tcp, &reference).unwrap();

    let short = traj(&robot, &qs[..9], 0.1);
    let e = ev.evaluate(&short, "short.json").unwrap_err();
    assert!(matches!(
        e,
        MetricsError::LengthMismatch {
            trajectory_points: 9,
            reference_points: 10,
            ..
        }
    ));
    assert!(
        e.to_string()
            .starts_with("short.json: 9 trajectory points but 10 reference points"),
        "{e}"
    );

    let mut nan = traj(&robot, &qs, 0.1);
    nan.points[3].positions_rad[2] = f64::NAN;
    let e = ev.evaluate(&nan, "nan.json").unwrap_err().to_string();
    assert!(
        e.contains("nan.json") && e.contains("points[3].positions_rad[2]"),
        "{e}"
    );

    let mut names = traj(&robot, &qs, 0.1);
    names.joint_names[0] = "A1".into();
    let e = ev.evaluate(&names, "names.json").unwrap_err().to_string();
    assert!(e.contains("joint_names") && e.contains("joint_1"), "{e}");

    let mut out = traj(&robot, &qs, 0.1);
    out.points[2].positions_rad[1] = 0.5; // A2 upper limit is -5°
    assert_eq!(
        ev.evaluate(&out, "out")
            .unwrap()
            .metrics
            .joint_limit_violations,
        1
    );
}

#[test]
fn json_has_the_issue_keys() {
    let robot = robot();
    let tcp = robot.frame("tcp").unwrap();
    let qs = joint_path(5);
    let reference = reference_from(&robot, &qs, Vector3::zeros());
    let m = Evaluator::new(&robot, tcp, &reference)
        .unwrap()
        .evaluate(&traj(&robot, &qs, 0.1), "t")
        .unwrap()
        .metrics;
    let v = serde_json::to_value(&m).unwrap();
    for key in [
        "max_position_error_mm",
        "max_path_deviation_mm",
        "mse_mm2",
        "max_error_mm",
        "max_orientation_error_deg",
        "completion",
        "ac_mean",
        "ac_max",
        "joint_smoothness",
        "joint_velocity_std",
        "joint_velocity_change_std",
        "cartesian_velocity_variation_std",
        "tcp_speed_cv",
        "joint_limit_violations",
        "max_joint_speed_ratio",
        "max_joint_accel_ratio",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    for plane in ["xz", "xy", "yz"] {
        assert!(v["mse_mm2"][plane].is_number() && v["max_error_mm"][plane].is_number());
    }
    for axis in ["x", "y", "z"] {
        assert!(v["cartesian_velocity_variation_std"][axis].is_number());
    }
    assert_eq!(v["joint_velocity_std"].as_array().unwrap().len(), 6);
}
