#![allow(clippy::unwrap_used)]
//! Closed-form IK: round trips, configurations, singular and unreachable poses.

mod common;
use common::*;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use proptest::prelude::*;
use uv_kinematics::{IkOptions, Kinematics, KinematicsError, SingularityKind, N_JOINTS};

fn in_limits(u: [f64; 6]) -> [f64; 6] {
    let r = robot();
    std::array::from_fn(|i| {
        let j = &r.joints()[i];
        j.lower_rad + u[i] * (j.upper_rad - j.lower_rad)
    })
}

fn same_angle(a: f64, b: f64) -> f64 {
    uv_kinematics::ik::wrap_pi(a - b).abs()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]
    /// For any configuration inside the limits (away from singularities): every IK
    /// solution reproduces the pose to 1e-9 m / 1e-9 rad, and the original
    /// configuration is among the solutions.
    #[test]
    fn every_solution_reproduces_the_pose(u in prop::array::uniform6(0.0f64..1.0), frame_i in 0usize..3) {
        let r = robot();
        let frame = r.frame(["tcp", "tool0", "flange"][frame_i]).unwrap();
        let q = in_limits(u);
        let target = r.fk(&q, frame);
        let sols = match Kinematics::new(&r).unwrap().solve(frame, &target, &IkOptions::default()) {
            Ok(s) => s,
            Err(KinematicsError::Singular { .. }) => return Ok(()),
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        };
        let mut found = false;
        for s in sols.iter() {
            let (dp, dr) = pose_diff(&r.fk(&s.q_rad, frame), &target);
            prop_assert!(dp <= 1e-9 && dr <= 1e-9, "solution {:?} off by {dp} m, {dr} rad", s.q_rad);
            prop_assert!(s.q_rad.iter().all(|x| x.is_finite()));
            if (0..N_JOINTS).all(|i| same_angle(s.q_rad[i], q[i]) < 1e-7) {
                found = true;
            }
        }
        // Near a singularity the original branch may be dropped on purpose.
        let m = sols.iter().map(|s| s.singularity.wrist.min(s.singularity.elbow)).fold(1.0, f64::min);
        prop_assert!(found || m < 1e-4, "original {:?} not among {:?}", q, sols.to_vec());
    }

    /// Never NaN, never a panic: arbitrary (possibly absurd) targets give solutions that
    /// reproduce the pose, or a typed error.
    #[test]
    fn arbitrary_targets_are_solved_or_rejected(
        xyz in prop::array::uniform3(-4.0f64..4.0),
        rpy in prop::array::uniform3(-3.2f64..3.2),
    ) {
        let r = robot();
        let tcp = r.frame("tcp").unwrap();
        let target = Isometry3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]),
            UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]));
        match Kinematics::new(&r).unwrap().solve(tcp, &target, &IkOptions::default()) {
            Ok(sols) => for s in sols.iter() {
                let (dp, dr) = pose_diff(&r.fk(&s.q_rad, tcp), &target);
                prop_assert!(dp <= 1e-9 && dr <= 1e-9);
            },
            Err(KinematicsError::OutOfReach { .. }) | Err(KinematicsError::Singular { .. }) => {}
            Err(e) => return Err(TestCaseError::fail(format!("unexpected {e}"))),
        }
    }
}

#[test]
fn eight_distinct_labelled_solutions_for_a_generic_pose() {
    let r = robot();
    let tcp = r.frame("tcp").unwrap();
    let q = [10.0f64, -80.0, 100.0, 20.0, 45.0, -30.0].map(f64::to_radians);
    let sols = Kinematics::new(&r)
        .unwrap()
        .solve(tcp, &r.fk(&q, tcp), &IkOptions::default())
        .unwrap();
    assert_eq!(sols.len(), 8);
    let mut statuses: Vec<u8> = sols.iter().map(|s| s.config.kuka_status()).collect();
    statuses.sort();
    assert_eq!(statuses, (0..8).collect::<Vec<u8>>());
}

#[test]
fn kuka_home_has_status_b010() {
    // KUKA home A1..A6 = 0, -90, 90, 0, 0, 0 is S = 'B010' on the controller; A5 = 0 is a
    // wrist singularity, so test a hair away from it.
    let r = robot();
    let tcp = r.frame("tcp").unwrap();
    let q = [0.0, -90f64.to_radians(), 90f64.to_radians(), 0.0, 0.2, 0.0];
    let sols = Kinematics::new(&r)
        .unwrap()
        .solve(tcp, &r.fk(&q, tcp), &IkOptions::default())
        .unwrap();
    let me = sols
        .iter()
        .find(|s| (0..6).all(|i| same_angle(s.q_rad[i], q[i]) < 1e-9))
        .expect("home among solutions");
    assert_eq!(me.config.kuka_status(), 2);
    assert_eq!(me.config.to_string(), "front/up/noflip");
}

#[test]
fn wrist_singular_pose_gives_typed_error_or_other_branches() {
    let r = robot();
    let tcp = r.frame("tcp").unwrap();
    let q = [0.2, -1.2, 1.3, 0.4, 0.0, 0.3]; // A5 = 0: axes 4 and 6 aligned
    let res = Kinematics::new(&r)
        .unwrap()
        .solve(tcp, &r.fk(&q, tcp), &IkOptions::default());
    match res {
        Ok(sols) => {
            for s in sols.iter() {
                assert!(s.q_rad.iter().all(|x| x.is_finite()));
                assert!(s.singularity.wrist >= 1e-6);
                // the singular front/up pair is not among them
                assert!(!(0..3).all(|i| same_angle(s.q_rad[i], q[i]) < 1e-6));
            }
        }
        Err(e) => assert!(matches!(
            e,
            KinematicsError::Singular {
                kind: SingularityKind::Wrist,
                ..
            }
        )),
    }
    // All branches singular: wrist centre on axis 1 is a shoulder singularity.
    let target =
        Isometry3::from_parts(Translation3::new(0.0, 0.0, 2.3), UnitQuaternion::identity());
    let link6_target = target; // for link_6 frame itself
    let l6 = r.frame("link_6").unwrap();
    let e = Kinematics::new(&r)
        .unwrap()
        .solve(l6, &link6_target, &IkOptions::default())
        .unwrap_err();
    assert!(
        matches!(
            e,
            KinematicsError::Singular {
                kind: SingularityKind::Shoulder,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn out_of_reach_is_a_typed_error() {
    let r = robot();
    let tcp = r.frame("tcp").unwrap();
    let target =
        Isometry3::from_parts(Translation3::new(5.0, 0.0, 1.0), UnitQuaternion::identity());
    let e = Kinematics::new(&r)
        .unwrap()
        .solve(tcp, &target, &IkOptions::default())
        .unwrap_err();
    assert!(matches!(e, KinematicsError::OutOfReach { .. }), "{e}");
    assert!(e.to_string().starts_with("pose out of reach"), "{e}");
}

#[test]
fn within_limits_adds_turns_of_a4_and_a6() {
    let r = robot();
    let tcp = r.frame("tcp").unwrap();
    let q = [0.1, -1.2, 1.5, 0.5, 0.8, 0.4];
    let sols = Kinematics::new(&r)
        .unwrap()
        .solve_within_limits(tcp, &r.fk(&q, tcp), &IkOptions::default())
        .unwrap();
    // A4 and A6 have ±350°: each value has a second turn inside the limits.
    assert!(sols.iter().any(|s| s.turns[3] != 0));
    assert!(sols.iter().any(|s| s.turns[5] != 0));
    for s in &sols {
        r.check_limits(&s.q_rad).unwrap();
        let (dp, dr) = pose_diff(&r.fk(&s.q_rad, tcp), &r.fk(&q, tcp));
        assert!(dp < 1e-9 && dr < 1e-9);
    }
    // no solution inside the limits: evidence names a joint
    let unreachable_in_limits = r.fk(&[0.0, -0.02, 0.0, 0.0, 0.5, 0.0], tcp); // A2 = −1.1°, beyond −5°
    match Kinematics::new(&r).unwrap().solve_within_limits(
        tcp,
        &unreachable_in_limits,
        &IkOptions::default(),
    ) {
        Err(KinematicsError::NoSolutionWithinLimits { closest, .. }) => {
            assert!(closest.contains("joint_"), "{closest}")
        }
        Ok(v) => {
            for s in &v {
                r.check_limits(&s.q_rad).unwrap();
            }
        }
        Err(e) => panic!("unexpected {e}"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]
    /// The print head's TCP lies along tool0's z, so turning it about its own axis is
    /// turning joint 6: the solutions of the turned pose are those of the pose with q6
    /// turned (same order, labels and whole turns).
    #[test]
    fn a_tcp_turned_about_its_axis_is_joint_6_turned(
        u in prop::array::uniform6(0.0f64..1.0),
        delta_rad in -0.1f64..0.1,
    ) {
        let r = robot();
        let tcp = r.frame("tcp").unwrap();
        let kin = Kinematics::new(&r).unwrap();
        let sign = kin.z_turn_is_last_joint(tcp).expect("the shipped TCP is on axis 6");
        let target = r.fk(&in_limits(u), tcp);
        let turned = target
            * Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_euler_angles(0.0, 0.0, delta_rad));
        let opts = IkOptions::default();
        let (Ok(sols), Ok(want)) = (kin.solve(tcp, &target, &opts), kin.solve_within_limits(tcp, &turned, &opts)) else {
            return Ok(());
        };
        let got = match kin.within_limits_turned(&sols, sign * delta_rad) {
            Ok(g) => g,
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        };
        prop_assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            prop_assert_eq!(g.config, w.config);
            prop_assert_eq!(g.turns, w.turns);
            for k in 0..N_JOINTS {
                prop_assert!((g.q_rad[k] - w.q_rad[k]).abs() < 1e-9, "{:?} vs {:?}", g.q_rad, w.q_rad);
            }
        }
    }
}

#[test]
fn a_frame_off_axis_6_is_not_a_joint_6_turn() {
    let mut r = robot();
    let off = r
        .set_frame(
            "off_axis",
            "tool0",
            Isometry3::from_parts(
                Translation3::new(0.01, 0.0, 0.1),
                UnitQuaternion::identity(),
            ),
        )
        .unwrap();
    assert!(r.z_turn_is_last_joint(off).is_none());
    let tilted = r
        .set_frame(
            "tilted",
            "tool0",
            Isometry3::from_parts(
                Translation3::new(0.0, 0.0, 0.1),
                UnitQuaternion::from_euler_angles(0.2, 0.0, 0.0),
            ),
        )
        .unwrap();
    assert!(r.z_turn_is_last_joint(tilted).is_none());
    let tcp = r.frame("tcp").unwrap();
    assert!(r.z_turn_is_last_joint(tcp).is_some());
}
