//! The solver's geometry derived from a robot at load ([`OpwSolver::from_robot`]): the OPW
//! form's conditions checked one by one, then the parameters and the constants of both
//! solve paths read off the same geometry.

use nalgebra::Vector3;

use super::vec3::from_na;
use super::{
    canonical, wrap_pi, HotGeometry, KinematicsError, OpwSolver, Robot, FLIP_SHORTCUT_TOL,
    N_JOINTS, PI,
};

fn perp(v: Vector3<f64>, axis: &Vector3<f64>) -> Vector3<f64> {
    v - axis * axis.dot(&v)
}

/// Closest points of two lines (p + s·u, q + t·v); None if parallel.
fn closest_points(
    p: &Vector3<f64>,
    u: &Vector3<f64>,
    q: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let w = p - q;
    let a = u.dot(u);
    let b = u.dot(v);
    let c = v.dot(v);
    let d = u.dot(&w);
    let e = v.dot(&w);
    let den = a * c - b * b;
    if den.abs() < 1e-12 {
        return None;
    }
    let s = (b * e - c * d) / den;
    let t = (a * e - b * d) / den;
    Some((p + u * s, q + v * t))
}

impl OpwSolver {
    /// Derive the solver's geometry from the robot, or say why the robot is not of
    /// the ortho-parallel / spherical-wrist kind.
    ///
    /// Long on purpose: each geometric condition of the OPW form is checked in turn with
    /// its own message, then the parameters are read off the same geometry.
    pub fn from_robot(robot: &Robot) -> Result<Self, KinematicsError> {
        let bad = |reason: String| KinematicsError::NotOrthoParallel {
            robot: robot.name().to_string(),
            reason,
        };
        let (omega, p) = robot.axes_at_zero();
        let names = robot.joint_names();
        let scale_m = p.iter().map(|x| x.norm()).fold(1.0_f64, f64::max);
        let geo_tol = 1e-9 * scale_m;
        let par = |a: usize, b: usize| omega[a].cross(&omega[b]).norm() < 1e-9;
        if !par(1, 2) {
            return Err(bad(format!(
                "axes of {} and {} are not parallel (angle {:.4}°)",
                names[1],
                names[2],
                omega[1].angle(&omega[2]).to_degrees()
            )));
        }
        if par(0, 1) {
            return Err(bad(format!(
                "axes of {} and {} are parallel",
                names[0], names[1]
            )));
        }
        if par(3, 4) || par(4, 5) {
            return Err(bad(format!(
                "wrist axes {} / {} / {} include a parallel pair",
                names[3], names[4], names[5]
            )));
        }
        let (c4, c5) = closest_points(&p[3], &omega[3], &p[4], &omega[4])
            .ok_or_else(|| bad("axes 4 and 5 are parallel".into()))?;
        if (c4 - c5).norm() > geo_tol {
            return Err(bad(format!(
                "axes of {} and {} do not meet (they pass {:.6} m apart)",
                names[3],
                names[4],
                (c4 - c5).norm()
            )));
        }
        let w0 = (c4 + c5) * 0.5;
        let d6 = perp(w0 - p[5], &omega[5]).norm();
        if d6 > geo_tol {
            return Err(bad(format!(
                "axis of {} misses the wrist centre of {} and {} by {:.6} m",
                names[5], names[3], names[4], d6
            )));
        }
        let m = robot.joint_frames(&[0.0; N_JOINTS])[N_JOINTS - 1];
        let wrist_in_link6 = m.inverse_transform_point(&w0.into()).coords;

        let p1 = p[0];
        let o2 = omega[1];
        let o3 = omega[2];
        let p2 = p[1] + o2 * o2.dot(&(w0 - p[1]));
        let p3 = p[2];
        let u = perp(w0 - p3, &o3);
        let v = perp(p2 - p3, &o3);
        let u_norm = u.norm();
        let v_norm = v.norm();
        if u_norm < geo_tol || v_norm < geo_tol {
            return Err(bad("wrist centre or axis 2 lies on axis 3".into()));
        }
        let e1 = u / u_norm;
        let e2 = o3.cross(&e1);
        let psi = v.dot(&e2).atan2(v.dot(&e1));
        let stretched_q3 = wrap_pi(psi + PI);
        let x6 = {
            let t = if omega[5].x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            perp(t, &omega[5]).normalize()
        };
        let front = perp(w0 - p1, &omega[0]);
        if front.norm() < geo_tol {
            return Err(bad(
                "wrist centre lies on axis 1 at the zero configuration".into()
            ));
        }
        let mut limits = [(0.0, 0.0); N_JOINTS];
        for (l, j) in limits.iter_mut().zip(robot.joints()) {
            *l = (j.lower_rad, j.upper_rad);
        }
        let rot_link6_zero = m.rotation.to_rotation_matrix();
        let front = front.normalize();
        let w0p3 = w0 - p3;
        let w0p3_along = o3 * o3.dot(&w0p3);
        let cr45 = omega[3].cross(&omega[4]);
        let k45 = omega[3].dot(&omega[4]);
        let flip_is_half_turn = k45.abs() < FLIP_SHORTCUT_TOL
            && omega[4].dot(&omega[5]).abs() < FLIP_SHORTCUT_TOL
            && omega[3].cross(&omega[5]).norm() < FLIP_SHORTCUT_TOL;
        let lateral_offset = (w0 - p1).dot(&o2);
        let canonical = canonical::Canonical::new(
            &omega,
            &p1,
            &p2,
            &(p3 + w0p3_along),
            &(w0p3 - w0p3_along),
            &o3.cross(&w0p3),
            &front,
            &x6,
            lateral_offset,
            flip_is_half_turn,
        );
        let hot = HotGeometry {
            omega: omega.map(|w| from_na(&w)),
            p1: from_na(&p1),
            p2: from_na(&p2),
            k12: omega[0].dot(&omega[1]),
            om0_cross_om1: from_na(&omega[0].cross(&omega[1])),
            k45,
            den45: 1.0 - k45 * k45,
            cr45: from_na(&cr45),
            cr45_norm2: cr45.norm_squared(),
            om4_dot_om5: omega[4].dot(&omega[5]),
            cos_psi: psi.cos(),
            sin_psi: psi.sin(),
            p3_plus_w0p3_along: from_na(&(p3 + w0p3_along)),
            w0p3_across: from_na(&(w0p3 - w0p3_along)),
            om2_cross_w0p3: from_na(&o3.cross(&w0p3)),
            m_inv_omega6: from_na(&(rot_link6_zero.inverse() * omega[5])),
            m_inv_x6: from_na(&(rot_link6_zero.inverse() * x6)),
            x6: from_na(&x6),
            front: from_na(&front),
            flip_is_half_turn,
        };
        Ok(OpwSolver {
            wrist_in_link6,
            lateral_offset,
            u_norm,
            v_norm,
            psi,
            stretched_q3,
            limits,
            scale_m,
            hot,
            canonical,
        })
    }
}
