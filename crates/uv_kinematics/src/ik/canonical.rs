//! The canonical solve path: [`OpwSolver::solve_link6`] for arms whose axes 1 and 2 are
//! perpendicular and whose wrist is a KUKA/ABB/Fanuc one (axes 4 ⊥ 5 ⊥ 6, axis 6 along
//! axis 4 at zero), which is every arm this project ships.
//!
//! It is the general path's derivation, step for step and root for root, written in two
//! bases fixed at load so that each rotation of the chain is a rotation in a coordinate
//! plane (a few multiplications instead of Rodrigues' formula):
//! * the **arm basis**: origin on axis 1, z along axis 1, y along axis 2 at the zero
//!   configuration (then axes 2 and 3 stay y once joint 1 is undone), x = y × z;
//! * the **wrist basis**: x along axis 4, y along axis 5 at zero, z = x × y; axis 6 is ±x.
//!
//! The general path (`solve_general`) stays the reference: a test compares the two on
//! random poses, solution by solution.

use nalgebra::{Isometry3, Matrix3, Vector3};

use super::branches::{q1_roots, Arm, Collector};
use super::vec3::{dot, from_na};
use super::{
    atan2, atan2_batch, IkOptions, IkSolutions, KinematicsError, OpwSolver, Shoulder,
    SingularityKind, FLIP_SHORTCUT_TOL, PI, V3,
};

/// Load-time constants of the canonical path (see the module doc for the two bases).
#[derive(Debug, Clone)]
pub(super) struct Canonical {
    /// Rows: the arm basis's x, y and z in the root frame.
    arm_from_base: Matrix3<f64>,
    /// The arm basis's origin (a point of axis 1) in the root frame.
    origin_in_base: Vector3<f64>,
    /// The lateral offset of the arm plane ((w0 − p1)·ω2, the general path's).
    lateral_m: f64,
    /// Axis 2's point in the arm plane, in the arm basis.
    p2: V3,
    /// The general path's split of w0 − p3 about axis 3, in the arm basis.
    p3_plus_w0p3_along: V3,
    w0p3_across: V3,
    om2_cross_w0p3: V3,
    /// Direction from axis 1 to the wrist centre at zero (the shoulder's "front").
    front: V3,
    /// Rows: the wrist basis's x, y and z in the arm basis.
    wrist_from_arm: [V3; 3],
    /// Axis 6 at zero is `sigma` × the wrist basis's x.
    sigma: f64,
    /// The general path's x6 (⊥ axis 6) in the wrist basis: its y and z (x is 0).
    x6_y: f64,
    x6_z: f64,
}

impl Canonical {
    /// The constants, if the arm has the canonical form (to [`FLIP_SHORTCUT_TOL`]);
    /// `omega` are the joint axes at zero, the points as the general path has them.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        omega: &[Vector3<f64>; 6],
        p1: &Vector3<f64>,
        p2: &Vector3<f64>,
        p3_plus_w0p3_along: &Vector3<f64>,
        w0p3_across: &Vector3<f64>,
        om2_cross_w0p3: &Vector3<f64>,
        front: &Vector3<f64>,
        x6: &Vector3<f64>,
        lateral_m: f64,
        flip_is_half_turn: bool,
    ) -> Option<Canonical> {
        let perpendicular_12 = omega[0].dot(&omega[1]).abs() < FLIP_SHORTCUT_TOL;
        let parallel_23 = (omega[1] - omega[2]).norm() < FLIP_SHORTCUT_TOL;
        if !(perpendicular_12 && parallel_23 && flip_is_half_turn) {
            return None;
        }
        let z = omega[0];
        let y = omega[1];
        let x = y.cross(&z);
        let arm_from_base = Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]);
        let in_arm = |v: &Vector3<f64>| from_na(&(arm_from_base * v));
        let e1 = arm_from_base * omega[3];
        let e2 = arm_from_base * omega[4];
        let e3 = e1.cross(&e2);
        let x6_arm = arm_from_base * x6;
        Some(Canonical {
            arm_from_base,
            origin_in_base: *p1,
            lateral_m,
            p2: in_arm(&(p2 - p1)),
            p3_plus_w0p3_along: in_arm(&(p3_plus_w0p3_along - p1)),
            w0p3_across: in_arm(w0p3_across),
            om2_cross_w0p3: in_arm(om2_cross_w0p3),
            front: in_arm(front),
            wrist_from_arm: [from_na(&e1), from_na(&e2), from_na(&e3)],
            sigma: omega[5].dot(&omega[3]).signum(),
            x6_y: e2.dot(&x6_arm),
            x6_z: e3.dot(&x6_arm),
        })
    }
}

/// Rotate `v` about the basis's z by the angle with cosine `c` and sine `s`.
#[inline(always)]
fn rot_z(c: f64, s: f64, v: &V3) -> V3 {
    [c * v[0] - s * v[1], c * v[1] + s * v[0], v[2]]
}

/// Rotate `v` about the basis's y by the angle with cosine `c` and sine `s`.
#[inline(always)]
fn rot_y(c: f64, s: f64, v: &V3) -> V3 {
    [c * v[0] + s * v[2], v[1], c * v[2] - s * v[0]]
}

/// Rotate `v` about the basis's x by the angle with cosine `c` and sine `s`.
#[inline(always)]
fn rot_x(c: f64, s: f64, v: &V3) -> V3 {
    [v[0], c * v[1] - s * v[2], c * v[2] + s * v[1]]
}

/// `v` in the basis whose rows are `rows`.
#[inline(always)]
fn in_basis(rows: &[V3; 3], v: &V3) -> V3 {
    [dot(&rows[0], v), dot(&rows[1], v), dot(&rows[2], v)]
}

impl OpwSolver {
    /// The canonical path of [`OpwSolver::solve_link6`] (see the module doc); the input
    /// is already checked to be finite.
    ///
    /// Long on purpose: it is `solve_general` line for line in the two bases (the
    /// comments name the general path's step each line replaces), so that the two can be
    /// read side by side.
    pub(super) fn solve_canonical(
        &self,
        c: &Canonical,
        base_from_link6: &Isometry3<f64>,
        opts: &IkOptions,
    ) -> Result<IkSolutions, KinematicsError> {
        let h = &self.hot;
        // the target in the arm basis: wrist centre, then R_target R_M^T applied to ω6, x6
        let arm_from_link6 = c.arm_from_base * base_from_link6.rotation.to_rotation_matrix();
        let wrist = from_na(
            &(arm_from_link6 * self.wrist_in_link6
                + c.arm_from_base * (base_from_link6.translation.vector - c.origin_in_base)),
        );
        let target_omega6 = from_na(&(arm_from_link6 * Vector3::from(h.m_inv_omega6)));
        let target_x6 = from_na(&(arm_from_link6 * Vector3::from(h.m_inv_x6)));

        // --- joint 1: ω1 = z and ω2 = y, so a = w·y, b = w·(z × y) = −w·x
        let shoulder_m = (wrist[1] * wrist[1] + wrist[0] * wrist[0]).sqrt();
        let q1_cs = q1_roots(wrist[1], -wrist[0], c.lateral_m, shoulder_m, opts)?;

        let mut col = Collector::new();
        // The angles of joints 2, 4, 5 and 6 are taken last, in one batch: the loop below
        // records the two numbers each is the atan2 of (their cos and sin, or multiples of
        // them), per branch k of joints 1–3 (at most 4), in lanes k, 4 + k, 8 + k, 12 + k,
        // and for each solution its branch and wrist root. Nothing in the loop needs an
        // angle of those joints, only their cos and sin.
        let mut atan2_y = [0.0; 16];
        let mut atan2_x = [1.0; 16];
        let mut arms = [Arm::UNUSED; 4];
        let mut n_arms = 0;
        // (branch, second wrist root, wrist measure)
        let mut roots = [(0usize, false, 0.0); 8];
        let mut n_roots = 0;
        for (q1, cos_q1, sin_q1) in q1_cs {
            // joint 1 undone: a rotation about z by −q1
            let w1 = rot_z(cos_q1, -sin_q1, &wrist);
            let w1_from_p2 = [w1[0] - c.p2[0], w1[1] - c.p2[1], w1[2] - c.p2[2]];
            let Some((kappa, elbow)) = self.elbow_triangle(&w1_from_p2, opts, &mut col) else {
                continue;
            };
            let shoulder = if w1[0] * c.front[0] + w1[1] * c.front[1] >= 0.0 {
                Shoulder::Front
            } else {
                Shoulder::Back
            };
            // joint 2's angle comes from x − p2 and w1 − p2 (below), whose lengths are equal
            // where q3 solves the triangle: the product that normalises its cos and sin is
            // |w1 − p2|² in the arm plane, one division per shoulder root
            let inv_len2_q2 = 1.0 / (w1_from_p2[0] * w1_from_p2[0] + w1_from_p2[2] * w1_from_p2[2]);
            let g1_omega6 = rot_z(cos_q1, -sin_q1, &target_omega6);
            let g1_x6 = rot_z(cos_q1, -sin_q1, &target_x6);
            for (q3, cos_q3, sin_q3) in self.q3_roots(kappa, elbow) {
                // two q1 roots × two q3 roots: k < 4
                let k = n_arms;
                let x = [0, 1, 2].map(|k| {
                    c.p3_plus_w0p3_along[k]
                        + cos_q3 * c.w0p3_across[k]
                        + sin_q3 * c.om2_cross_w0p3[k]
                });
                // joint 2: the signed angle about y from x − p2 to w1 − p2 (a plane one)
                let (ax, az) = (x[0] - c.p2[0], x[2] - c.p2[2]);
                let (bx, bz) = (w1_from_p2[0], w1_from_p2[2]);
                let (y_q2, x_q2) = (az * bx - ax * bz, ax * bx + az * bz);
                (atan2_y[k], atan2_x[k]) = (y_q2, x_q2);
                let (cos_q2, sin_q2) = (x_q2 * inv_len2_q2, y_q2 * inv_len2_q2);
                // joints 2 and 3 turn about the same axis y: undo both by −(q2 + q3)
                let cos_q23 = cos_q2 * cos_q3 - sin_q2 * sin_q3;
                let sin_q23 = sin_q2 * cos_q3 + cos_q2 * sin_q3;
                let u = in_basis(&c.wrist_from_arm, &rot_y(cos_q23, -sin_q23, &g1_omega6));
                let g_x6 = in_basis(&c.wrist_from_arm, &rot_y(cos_q23, -sin_q23, &g1_x6));
                // --- wrist, in the wrist basis: ω4 = x, ω5 = y, ω6 = σx, so the general
                // path's α = u·x, β = 0 and |ω4 × ω5| = 1
                let al = u[0];
                let ga = (1.0 - al * al).max(0.0).sqrt();
                arms[k] = Arm {
                    // q2 is set from the batch
                    q: [q1, 0.0, q3],
                    shoulder,
                    elbow: self.elbow_config(q3),
                    shoulder_m,
                    elbow_measure: elbow,
                };
                n_arms += 1;
                // cvec = (α, 0, ±γ): its distance from ω4 is |γ| for both wrist roots
                let wrist_m = ga;
                if wrist_m < opts.wrist_tolerance {
                    col.note_singular(SingularityKind::Wrist, wrist_m, opts.wrist_tolerance);
                    continue;
                }
                // the first root (cvec's z = +γ); the second is (q4 + π, −q5, q6 + π)
                // q5: ω6 → cvec about y; q4: cvec → u about x
                // (α, γ) is a unit vector (γ = √(1 − α²)): it is q5's cos/sin
                let (cos_q5, sin_q5) = (c.sigma * al, -c.sigma * ga);
                (atan2_y[8 + k], atan2_x[8 + k]) = (sin_q5, cos_q5);
                // (−u1, u2) has the length γ (u is a unit vector; to rounding: with
                // δ = |u|² − 1 ≈ 1e-15 the pair is off unit length by δ/(2γ²), 5e-4 at the
                // default wrist tolerance 1e-6, which moves q6 by ≈ δ/(2γ), 5e-10 rad, as
                // much as q4's own conditioning there): q4's cos and sin without a second
                // square root
                (atan2_y[4 + k], atan2_x[4 + k]) = (-ga * u[1], ga * u[2]);
                let (cos_q4, sin_q4) = if ga > 0.0 {
                    let inv_ga = 1.0 / ga;
                    (u[2] * inv_ga, -u[1] * inv_ga)
                } else {
                    // only with a wrist tolerance of 0, on the singularity itself
                    let (s, c) = atan2(-ga * u[1], ga * u[2]).sin_cos();
                    (c, s)
                };
                // y = (R4 R5)^T g x6, then q6: x6 → y about σx
                let y = rot_y(cos_q5, -sin_q5, &rot_x(cos_q4, -sin_q4, &g_x6));
                (atan2_y[12 + k], atan2_x[12 + k]) = (
                    c.sigma * (c.x6_y * y[2] - c.x6_z * y[1]),
                    c.x6_y * y[1] + c.x6_z * y[2],
                );
                roots[n_roots] = (k, false, wrist_m);
                roots[n_roots + 1] = (k, true, wrist_m);
                n_roots += 2;
            }
        }
        let angle = atan2_batch(&atan2_y, &atan2_x);
        for (arm, q2) in arms[..n_arms].iter_mut().zip(angle) {
            arm.q[1] = q2;
        }
        for &(k, second, wrist_m) in &roots[..n_roots] {
            let (q4, q5, q6) = (angle[4 + k], angle[8 + k], angle[12 + k]);
            let wrist = if second {
                [q4 + PI, -q5, q6 + PI]
            } else {
                [q4, q5, q6]
            };
            col.push(&arms[k], wrist, wrist_m);
        }
        col.finish(self.reach_m())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::{default_robot_params_path, load_robot};
    use nalgebra::{Translation3, UnitQuaternion};
    use proptest::prelude::*;

    fn solver() -> (crate::Robot, OpwSolver) {
        let robot = load_robot(default_robot_params_path()).unwrap();
        let ik = OpwSolver::from_robot(&robot).unwrap();
        (robot, ik)
    }

    /// The two paths agree on a solve: the same solutions in the same order, with the
    /// same labels and measures, or the same kind of error.
    fn assert_paths_agree(ik: &OpwSolver, pose: &Isometry3<f64>) -> Result<(), TestCaseError> {
        let opts = IkOptions::default();
        let fast = ik.solve_link6(pose, &opts);
        let general = ik.solve_link6_general(pose, &opts);
        match (fast, general) {
            (Ok(f), Ok(g)) => {
                prop_assert_eq!(f.len(), g.len());
                for (a, b) in f.iter().zip(g.iter()) {
                    prop_assert_eq!(a.config, b.config);
                    // near the elbow or wrist singularity the split of the angles is
                    // ill-conditioned: a rounding δ of a cosine moves them by δ / sin, and
                    // an arm that moved by ε turns the wrist's angles by ε / sin too
                    let (ma, mb) = (a.singularity, b.singularity);
                    let tol_arm = 1e-11 + 2e-14 / ma.elbow;
                    let tol_wrist = tol_arm * (1.0 + 1.0 / ma.wrist) + 2e-14 / ma.wrist;
                    for k in 0..6 {
                        let tol = if k < 3 { tol_arm } else { tol_wrist };
                        let d = super::super::wrap_pi(a.q_rad[k] - b.q_rad[k]).abs();
                        prop_assert!(
                            d < tol,
                            "joint {}: {:?} vs {:?} ({:?})",
                            k + 1,
                            a.q_rad,
                            b.q_rad,
                            ma
                        );
                    }
                    prop_assert!((ma.shoulder_m - mb.shoulder_m).abs() < 1e-12);
                    prop_assert!(
                        (ma.elbow - mb.elbow).abs() < tol_arm,
                        "elbow {} vs {}",
                        ma.elbow,
                        mb.elbow
                    );
                    prop_assert!(
                        (ma.wrist - mb.wrist).abs() < tol_wrist,
                        "wrist {} vs {}",
                        ma.wrist,
                        mb.wrist
                    );
                }
            }
            (Err(f), Err(g)) => {
                prop_assert_eq!(std::mem::discriminant(&f), std::mem::discriminant(&g));
            }
            (f, g) => prop_assert!(false, "canonical {:?} vs general {:?}", f, g),
        }
        Ok(())
    }

    #[test]
    fn the_shipped_arm_takes_the_canonical_path() {
        assert!(solver().1.has_canonical_path());
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]
        /// Reachable poses (FK of joint values over the whole circle), near-singular ones
        /// included by the draw of q5 and q3.
        #[test]
        fn canonical_and_general_paths_agree_on_reachable_poses(
            q in prop::array::uniform6(-3.2f64..3.2),
            near_singular in 0usize..3,
        ) {
            let (robot, ik) = solver();
            let mut q = q;
            match near_singular {
                1 => q[4] *= 1e-7,
                2 => q[2] = ik.stretched_q3_rad() + q[2] * 1e-7,
                _ => {}
            }
            let l6 = robot.frame("tool0").unwrap();
            let pose = robot.fk(&q, l6) * *robot.frame_from_link6(l6).unwrap();
            assert_paths_agree(&ik, &pose)?;
        }

        /// Arbitrary poses: out of reach, beyond the lateral offset, on axis 1.
        #[test]
        fn canonical_and_general_paths_agree_on_arbitrary_poses(
            xyz in prop::array::uniform3(-4.0f64..4.0),
            rpy in prop::array::uniform3(-3.2f64..3.2),
            on_axis in any::<bool>(),
        ) {
            let (_, ik) = solver();
            let (x, y) = if on_axis { (0.0, 0.0) } else { (xyz[0], xyz[1]) };
            let pose = Isometry3::from_parts(Translation3::new(x, y, xyz[2]),
                UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]));
            assert_paths_agree(&ik, &pose)?;
        }
    }

    // the basis helpers are right-handed rotations, as Rodrigues' formula is

    #[test]
    fn plane_rotations_match_rodrigues() {
        let v = [0.3, -1.2, 0.7];
        let (s, c) = 0.83f64.sin_cos();
        for (axis, got) in [
            ([1.0, 0.0, 0.0], rot_x(c, s, &v)),
            ([0.0, 1.0, 0.0], rot_y(c, s, &v)),
            ([0.0, 0.0, 1.0], rot_z(c, s, &v)),
        ] {
            let want = super::super::vec3::rotate(&axis, c, s, &v);
            for k in 0..3 {
                assert!(
                    (got[k] - want[k]).abs() < 1e-15,
                    "{axis:?}: {got:?} vs {want:?}"
                );
            }
        }
    }
}
