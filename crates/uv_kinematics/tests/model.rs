#![allow(clippy::unwrap_used)]
//! The robot model read from the shipped URDF: hand-computed poses, Jacobian, DH agreement.

mod common;
use common::*;

use nalgebra::Vector3;
use proptest::prelude::*;
use uv_kinematics::{dh::DhChain, Kinematics, Robot, N_JOINTS};

fn deg(q: [f64; 6]) -> [f64; 6] {
    q.map(f64::to_radians)
}

#[test]
fn zero_pose_matches_published_dimensions() {
    // At A1..A6 = 0 the KR210 R2700-2 arm is stretched along +x: flange at
    // x = a1 + a2 + d4 + flange = 0.330 + 1.150 + 1.220 + 0.215, z = d1 + a3 = 0.645 + 0.115.
    let r = robot();
    let flange = r.fk(&[0.0; 6], r.frame("flange").unwrap());
    let p = flange.translation.vector;
    assert!((p - Vector3::new(2.915, 0.0, 0.760)).norm() < 1e-12, "{p}");
    // ROS-Industrial flange: x out of the flange; tool0: z out of the flange.
    let x = flange.rotation * Vector3::x();
    assert!((x - Vector3::x()).norm() < 1e-12);
    let tool0 = r.fk(&[0.0; 6], r.frame("tool0").unwrap());
    assert!((tool0.rotation * Vector3::z() - Vector3::x()).norm() < 1e-12);
    // TCP (params/robot.yaml): 150 mm out along tool0 z.
    let tcp = r.fk(&[0.0; 6], r.frame("tcp").unwrap());
    assert!((tcp.translation.vector - Vector3::new(3.065, 0.0, 0.760)).norm() < 1e-12);
}

#[test]
fn kuka_joint_directions() {
    let r = robot();
    let wc = |q: [f64; 6]| r.fk(&deg(q), r.frame("link_5").unwrap()).translation.vector;
    // A1 positive turns clockwise seen from above: the arm swings towards −y.
    assert!(wc([30.0, 0.0, 0.0, 0.0, 0.0, 0.0]).y < -1.0);
    // A2 = −90°: upper arm vertical; A3 = +90° then folds the forearm forward, horizontal.
    let home = wc([0.0, -90.0, 90.0, 0.0, 0.0, 0.0]);
    assert!(
        (home - Vector3::new(0.330 + 1.220, 0.0, 0.645 + 1.150 + 0.115)).norm() < 1e-12,
        "{home}"
    );
}

#[test]
fn limits_come_from_the_urdf() {
    let r = robot();
    let j = &r.joints()[2];
    assert_eq!(j.name, "joint_3");
    assert!((j.lower_rad.to_degrees() + 120.0).abs() < 1e-9);
    assert!((j.upper_rad.to_degrees() - 168.0).abs() < 1e-9);
    assert!((j.max_velocity_rad_s.to_degrees() - 112.0).abs() < 1e-6);
    assert_eq!(j.max_acceleration_rad_s2, Some(2.56508));
    let e = r
        .check_limits(&deg([0.0, -90.0, 171.2, 0.0, 0.0, 0.0]))
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "joint joint_3 = 171.200° is outside its limits [-120.000°, 168.000°]"
    );
}

#[test]
fn urdf_tcp_default_matches_params_default() {
    // The URDF's tcp joint documents the default head; params/robot.yaml must agree with it.
    let raw = Robot::from_urdf_file(repo_root().join("urdf/kr210_r2700_2_uv.urdf")).unwrap();
    let tuned = robot();
    let q = deg([10.0, -70.0, 80.0, 20.0, 30.0, 40.0]);
    let (dp, dr) = pose_diff(
        &raw.fk(&q, raw.frame("tcp").unwrap()),
        &tuned.fk(&q, tuned.frame("tcp").unwrap()),
    );
    assert!(dp < 1e-12 && dr < 1e-12);
}

#[test]
fn non_6r_urdf_is_rejected_with_reason() {
    let text = r#"<robot name="two"><link name="a"/><link name="b"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" velocity="1" effort="1"/></joint></robot>"#;
    let e = Robot::from_urdf_str(text, "two.urdf")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("not a serial 6R chain") && e.contains("1 actuated"),
        "{e}"
    );
}

#[test]
fn non_spherical_wrist_has_no_closed_form_ik() {
    let mut text = std::fs::read_to_string(repo_root().join("urdf/kr210_r2700_2_uv.urdf")).unwrap();
    // move joint 6 off the wrist centre by 5 cm
    text = text.replace(
        r#"<origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>"#,
        r#"<origin xyz="0.05 0 0" rpy="1.5707963267948966 0 0"/>"#,
    );
    let r = Robot::from_urdf_str(&text, "bent.urdf").unwrap();
    let e = Kinematics::new(&r).unwrap_err().to_string();
    assert!(
        e.contains("not an ortho-parallel arm") && e.contains("joint_6"),
        "{e}"
    );
}

#[test]
fn jacobian_matches_finite_differences() {
    let r = robot();
    let tcp = r.frame("tcp").unwrap();
    let q = deg([12.0, -75.0, 95.0, 30.0, 40.0, -20.0]);
    let jac = r.jacobian(&q, tcp);
    let h = 1e-7;
    for i in 0..N_JOINTS {
        let mut qp = q;
        qp[i] += h;
        let mut qm = q;
        qm[i] -= h;
        let tp = r.fk(&qp, tcp);
        let tm = r.fk(&qm, tcp);
        let v = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
        let dr = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
        for k in 0..3 {
            assert!(
                (jac[(k, i)] - v[k]).abs() < 1e-6,
                "J[{k},{i}] {} vs {}",
                jac[(k, i)],
                v[k]
            );
            assert!((jac[(k + 3, i)] - dr[k]).abs() < 1e-6);
        }
    }
}

fn dh() -> DhChain {
    DhChain::from_yaml_file(repo_root().join("params/kr210_r2700_2_dh.yaml")).unwrap()
}

proptest! {
    /// The paper's DH chain (Eq. 7-8) and the URDF chain describe the same robot:
    /// tool0 agrees to 1e-9 m and 1e-9 rad everywhere inside the limits.
    #[test]
    fn dh_and_urdf_agree(q in prop::array::uniform6(-1.0f64..1.0)) {
        let r = robot();
        let qr: [f64; 6] = std::array::from_fn(|i| {
            let j = &r.joints()[i];
            j.lower_rad + (q[i] + 1.0) * 0.5 * (j.upper_rad - j.lower_rad)
        });
        let (dp, dr) = pose_diff(&r.fk(&qr, r.frame("tool0").unwrap()), &dh().fk_tool0(&qr));
        prop_assert!(dp <= 1e-9, "position differs by {dp} m");
        prop_assert!(dr <= 1e-9, "rotation differs by {dr} rad");
    }
}
