//! The general solve path for any OPW arm: vectors in the root frame, rotations by
//! Rodrigues' formula; and the elbow steps both paths share.

use nalgebra::Isometry3;

use super::branches::{q1_roots, Arm, Collector};
use super::vec3::{
    add, dot, from_na, norm, perp_a, rotate, signed_angle, signed_angle_cs, sub, to_na,
};
use super::{
    wrap_pi, Elbow, IkOptions, IkSolutions, KinematicsError, OpwSolver, Shoulder, SingularityKind,
    PI, V3,
};

impl OpwSolver {
    /// The general path: vectors in the root frame, rotations by Rodrigues' formula.
    ///
    /// Long on purpose: the closed-form solution is one derivation (wrist centre, the
    /// shoulder's two choices, the elbow's two, the wrist's two), read top to bottom beside
    /// the OPW paper's steps; split, its intermediate terms would travel between the pieces
    /// as long argument lists. The steps both paths share are [`q1_roots`],
    /// [`OpwSolver::elbow_triangle`], [`OpwSolver::q3_roots`] and [`Collector`].
    pub(super) fn solve_general(
        &self,
        base_from_link6: &Isometry3<f64>,
        opts: &IkOptions,
    ) -> Result<IkSolutions, KinematicsError> {
        // Everything below works on plain f64 arrays with the constants of `self.hot`; the
        // rotations of the chain are applied to the two vectors the wrist needs, never built
        // as matrices (see `HotGeometry`).
        let h = &self.hot;
        let om = &h.omega;
        let wrist_in_base = from_na(
            &base_from_link6
                .transform_point(&self.wrist_in_link6.into())
                .coords,
        );
        // (R_target · R_M^T) applied to ω6 and x6: the branch-free right-hand side of
        // R4 R5 R6 = (R1 R2 R3)^T · R_target · R_M^T, restricted to what the wrist uses
        let target_omega6 = from_na(&(base_from_link6.rotation * to_na(&h.m_inv_omega6)));
        let target_x6 = from_na(&(base_from_link6.rotation * to_na(&h.m_inv_x6)));

        // --- joint 1: (w − p1)·R1(q1)ω2 = lateral offset
        let d = sub(&wrist_in_base, &h.p1);
        let d_om0 = dot(&d, &om[0]);
        let a = dot(&d, &om[1]) - d_om0 * h.k12;
        let b = dot(&d, &h.om0_cross_om1);
        let c = self.lateral_offset - d_om0 * h.k12;
        let shoulder_m = norm(&perp_a(&d, &om[0]));
        let q1_cs = q1_roots(a, b, c, shoulder_m, opts)?;

        let mut col = Collector::new();
        for (q1, cos_q1, sin_q1) in q1_cs {
            // wrist centre with joint 1 undone
            let w1 = add(&rotate(&om[0], cos_q1, -sin_q1, &d), &h.p1);
            // --- joint 3 from the elbow triangle
            let w1_from_p2 = sub(&w1, &h.p2);
            let Some((kappa, elbow)) = self.elbow_triangle(&w1_from_p2, opts, &mut col) else {
                continue;
            };
            let shoulder = if dot(&sub(&w1, &h.p1), &h.front) >= 0.0 {
                Shoulder::Front
            } else {
                Shoulder::Back
            };
            // R1^T applied to the wrist's right-hand side vectors
            let g1_omega6 = rotate(&om[0], cos_q1, -sin_q1, &target_omega6);
            let g1_x6 = rotate(&om[0], cos_q1, -sin_q1, &target_x6);
            for (q3, cos_q3, sin_q3) in self.q3_roots(kappa, elbow) {
                // wrist centre after joint 3 alone: p3 + R3 (w0 − p3), Rodrigues on the
                // precomputed split of w0 − p3 along/across/around ω3
                let x = [0, 1, 2].map(|k| {
                    h.p3_plus_w0p3_along[k]
                        + cos_q3 * h.w0p3_across[k]
                        + sin_q3 * h.om2_cross_w0p3[k]
                });
                let (q2, cos_q2, sin_q2) = signed_angle_cs(&sub(&x, &h.p2), &w1_from_p2, &om[1]);
                // g = (R1 R2 R3)^T (R_target R_M^T), applied to ω6 and x6
                let u = rotate(
                    &om[2],
                    cos_q3,
                    -sin_q3,
                    &rotate(&om[1], cos_q2, -sin_q2, &g1_omega6),
                );
                let g_x6 = rotate(
                    &om[2],
                    cos_q3,
                    -sin_q3,
                    &rotate(&om[1], cos_q2, -sin_q2, &g1_x6),
                );
                // --- wrist: R4 R5 R6 = g
                let v = &om[5];
                let om3_u = dot(&om[3], &u);
                let al = (om3_u - h.k45 * h.om4_dot_om5) / h.den45;
                let be = (h.om4_dot_om5 - h.k45 * om3_u) / h.den45;
                let g2 = (1.0 - al * al - be * be - 2.0 * al * be * h.k45) / h.cr45_norm2;
                let ga = g2.max(0.0).sqrt();
                let arm = Arm {
                    q: [q1, q2, q3],
                    shoulder,
                    elbow: self.elbow_config(q3),
                    shoulder_m,
                    elbow_measure: elbow,
                };
                // (q4, q5, q6) of the first (no-flip) root, for the flip shortcut
                let mut first_root: Option<(f64, f64, f64)> = None;
                for sgn in [1.0, -1.0] {
                    let gs = ga * sgn;
                    let cvec = [0, 1, 2].map(|k| om[3][k] * al + om[4][k] * be + h.cr45[k] * gs);
                    let wrist_m = norm(&perp_a(&cvec, &om[3]));
                    if wrist_m < opts.wrist_tolerance {
                        col.note_singular(SingularityKind::Wrist, wrist_m, opts.wrist_tolerance);
                        continue;
                    }
                    let (q4, q5, q6) = match first_root {
                        // see `HotGeometry::flip_is_half_turn`
                        Some((q4, q5, q6)) if h.flip_is_half_turn => (q4 + PI, -q5, q6 + PI),
                        _ => {
                            let (q5, cos_q5, sin_q5) = signed_angle_cs(v, &cvec, &om[4]);
                            let (q4, cos_q4, sin_q4) = signed_angle_cs(&cvec, &u, &om[3]);
                            // y = (R4 R5)^T g x6
                            let y = rotate(
                                &om[4],
                                cos_q5,
                                -sin_q5,
                                &rotate(&om[3], cos_q4, -sin_q4, &g_x6),
                            );
                            let q6 = signed_angle(&h.x6, &y, &om[5]);
                            (q4, q5, q6)
                        }
                    };
                    first_root.get_or_insert((q4, q5, q6));
                    col.push(&arm, [q4, q5, q6], wrist_m);
                }
            }
        }
        col.finish(self.reach_m())
    }

    /// The elbow triangle for the wrist centre at `w1_from_p2` from axis 2 (joint 1
    /// undone): cos and sin of the angle at the elbow (κ, sin γ), or None when the centre
    /// is out of the arm's reach or the elbow is singular (the reason goes to `col`).
    #[inline(always)]
    pub(super) fn elbow_triangle(
        &self,
        w1_from_p2: &V3,
        opts: &IkOptions,
        col: &mut Collector,
    ) -> Option<(f64, f64)> {
        let delta2 = dot(w1_from_p2, w1_from_p2);
        let two_uv = 2.0 * self.u_norm * self.v_norm;
        let uu_vv = self.u_norm * self.u_norm + self.v_norm * self.v_norm;
        let kappa = (uu_vv - delta2) / two_uv;
        if kappa.abs() > 1.0 + 1e-12 {
            col.wrist_distance_m = Some(delta2.sqrt());
            return None;
        }
        let kappa = kappa.clamp(-1.0, 1.0);
        // = sin γ (γ ∈ [0, π])
        let elbow = (1.0 - kappa * kappa).max(0.0).sqrt();
        if elbow < opts.elbow_tolerance {
            col.note_singular(SingularityKind::Elbow, elbow, opts.elbow_tolerance);
            // both elbow roots coincide here; still skip the degenerate branch
            return None;
        }
        Some((kappa, elbow))
    }

    /// The two roots of joint 3, q3 = ψ ± γ, with their cos and sin from κ = cos γ and
    /// sin γ (no trig calls).
    #[inline(always)]
    pub(super) fn q3_roots(&self, kappa: f64, elbow: f64) -> [(f64, f64, f64); 2] {
        // libm's acos: as atan2(sin γ, κ) inlined, the solve took 6 % longer
        let gamma = kappa.acos();
        let (cos_psi, sin_psi) = (self.hot.cos_psi, self.hot.sin_psi);
        [
            (
                self.psi + gamma,
                cos_psi * kappa - sin_psi * elbow,
                sin_psi * kappa + cos_psi * elbow,
            ),
            (
                self.psi - gamma,
                cos_psi * kappa + sin_psi * elbow,
                sin_psi * kappa - cos_psi * elbow,
            ),
        ]
    }

    /// Elbow label of joint 3's value (KUKA's "A3 ≥ φ").
    #[inline(always)]
    pub(super) fn elbow_config(&self, q3: f64) -> Elbow {
        if wrap_pi(q3 - self.stretched_q3) >= 0.0 {
            Elbow::Up
        } else {
            Elbow::Down
        }
    }
}
