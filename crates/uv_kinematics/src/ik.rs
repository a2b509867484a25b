//! Closed-form inverse kinematics for ortho-parallel 6R arms with a spherical wrist
//! (the "OPW" class: KUKA, ABB, Fanuc, … industrial arms).
//!
//! The solver does not use a hand-written parameter table. At load it reads the joint
//! axes of the URDF chain at the zero configuration (product-of-exponentials form, with
//! the URDF's own joint variables, so no sign or offset mapping is needed) and checks the
//! structure it relies on:
//! * axes 2 and 3 are parallel (the arm moves in one plane), axis 1 is not parallel to them;
//! * axes 4, 5 and 6 meet in one point, the wrist centre (spherical wrist);
//! * axis 4 is not parallel to axis 5, nor axis 5 to axis 6.
//!
//! It then solves, in closed form, with Paden–Kahan sub-problems:
//! 1. joint 1 from the arm plane's lateral offset (two roots: shoulder front/back),
//! 2. joint 3 from the distance between axis 2 and the wrist centre (two roots: elbow
//!    up/down), then joint 2 by a rotation about axis 2,
//! 3. joints 4 and 5 by two rotations that carry axis 6 onto its target (two roots:
//!    wrist flip/no-flip), then joint 6 about its own axis.
//!
//! That gives up to 8 solutions, each labelled with its configuration like KUKA's Status
//! bits and with a measure of its distance to the shoulder, elbow and wrist singularities.
//! Branches within tolerance of a singularity (where the solution stops being isolated or
//! numerically meaningful) are dropped; when none is left the pose gets a typed error.
//!
//! The derivation is written twice: once for any OPW arm (vectors in the root frame,
//! Rodrigues rotations), and once in `canonical` bases where each rotation is a plane
//! one, for arms whose axes 1 and 2 are perpendicular and whose wrist is KUKA-like (the
//! shipped KR210; 1.2 µs against 1.9 µs per 8-solution solve). The general one is the
//! reference: a property test compares both, solution by solution.

use nalgebra::{Isometry3, Vector3};

use crate::atan2::atan2;
use crate::error::{KinematicsError, SingularityKind};
use crate::robot::{FrameId, Joints, Robot, N_JOINTS};

use std::f64::consts::{PI, TAU};

mod canonical;

/// Shoulder: wrist centre in front of axis 1 or behind it (reaching over the top).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shoulder {
    Front,
    Back,
}
/// Elbow above (up) or below (down) the line from axis 2 to the wrist centre.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Elbow {
    Up,
    Down,
}
/// Wrist: joint 5 positive (no flip) or negative (flip).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrist {
    NoFlip,
    Flip,
}

/// The arm configuration of one IK solution.
///
/// Its [`Config::kuka_status`] follows KUKA's Status bits: bit 0 = wrist centre behind
/// axis 1 ("overhead area"), bit 1 = joint 3 at or beyond the stretched angle φ
/// (elbow up, KUKA's "A3 ≥ φ"), bit 2 = joint 5 negative. For the KUKA home position
/// (A2 = −90°, A3 = 90°, A5 = 0°) this gives Status 2 ('B010'), as on the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Config {
    pub shoulder: Shoulder,
    pub elbow: Elbow,
    pub wrist: Wrist,
}

impl Config {
    /// KUKA Status bits (see the type's doc).
    pub fn kuka_status(&self) -> u8 {
        (self.shoulder == Shoulder::Back) as u8
            | ((self.elbow == Elbow::Up) as u8) << 1
            | ((self.wrist == Wrist::Flip) as u8) << 2
    }
}

impl std::fmt::Display for Config {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = match self.shoulder {
            Shoulder::Front => "front",
            Shoulder::Back => "back",
        };
        let e = match self.elbow {
            Elbow::Up => "up",
            Elbow::Down => "down",
        };
        let w = match self.wrist {
            Wrist::NoFlip => "noflip",
            Wrist::Flip => "flip",
        };
        write!(f, "{s}/{e}/{w}")
    }
}

/// Distance of a solution to each singularity; small means close.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularityMeasures {
    /// Distance of the wrist centre from axis 1, metres.
    pub shoulder_m: f64,
    /// |sin| of the elbow angle away from the stretched/folded arm (0 = singular).
    pub elbow: f64,
    /// |sin| of the angle between axes 4 and 6 (0 = singular; = |sin q5| for KUKA).
    pub wrist: f64,
}

impl SingularityMeasures {
    /// The smallest normalised measure and its kind (shoulder measured against `scale_m`).
    pub fn closest(&self, scale_m: f64) -> (SingularityKind, f64) {
        let s = self.shoulder_m / scale_m;
        let mut best = (SingularityKind::Shoulder, s);
        if self.elbow < best.1 {
            best = (SingularityKind::Elbow, self.elbow);
        }
        if self.wrist < best.1 {
            best = (SingularityKind::Wrist, self.wrist);
        }
        best
    }
}

/// One IK solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// Joint values, radians. [`OpwSolver::solve`] wraps them to (−π, π];
    /// [`OpwSolver::solve_within_limits`] may add whole turns where the limits allow.
    pub q_rad: Joints,
    pub config: Config,
    pub singularity: SingularityMeasures,
    /// Whole turns added to each joint relative to the (−π, π] solution.
    pub turns: [i8; N_JOINTS],
}

/// Tolerances of the solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Branches whose wrist centre is closer than this to axis 1 are dropped (m).
    pub shoulder_tolerance_m: f64,
    /// Branches whose elbow measure is below this are dropped.
    pub elbow_tolerance: f64,
    /// Branches whose wrist measure is below this are dropped.
    pub wrist_tolerance: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            shoulder_tolerance_m: 1e-6,
            elbow_tolerance: 1e-6,
            wrist_tolerance: 1e-6,
        }
    }
}

/// Up to eight IK solutions, stored inline (no allocation on the solve path).
#[derive(Clone, Copy)]
pub struct IkSolutions {
    /// The first `len` entries are the solutions; the rest are [`IkSolutions::UNUSED`]
    /// fillers (a plain array, not `Option`s, so that moving the result is one memcpy).
    items: [IkSolution; 8],
    len: usize,
}

impl std::fmt::Debug for IkSolutions {
    /// Same text as the former `[Option<IkSolution>; 8]` storage printed: `Some(..)` for
    /// the solutions, `None` for the unused slots.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let items: [Option<&IkSolution>; 8] =
            std::array::from_fn(|i| self.items[..self.len].get(i));
        f.debug_struct("IkSolutions")
            .field("items", &items)
            .field("len", &self.len)
            .finish()
    }
}

impl IkSolutions {
    /// Filler of the unused slots; never handed out.
    const UNUSED: IkSolution = IkSolution {
        q_rad: [0.0; N_JOINTS],
        config: Config {
            shoulder: Shoulder::Front,
            elbow: Elbow::Up,
            wrist: Wrist::NoFlip,
        },
        singularity: SingularityMeasures {
            shoulder_m: 0.0,
            elbow: 0.0,
            wrist: 0.0,
        },
        turns: [0; N_JOINTS],
    };
    fn new() -> Self {
        IkSolutions {
            items: [Self::UNUSED; 8],
            len: 0,
        }
    }
    #[inline]
    fn push(&mut self, s: IkSolution) {
        if self.len < self.items.len() {
            self.items[self.len] = s;
            self.len += 1;
        }
    }
    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    pub fn iter(&self) -> impl Iterator<Item = &IkSolution> {
        self.items[..self.len].iter()
    }
    pub fn to_vec(&self) -> Vec<IkSolution> {
        self.iter().copied().collect()
    }
}

/// Geometry of an ortho-parallel arm, derived from the robot's URDF at load.
#[derive(Debug, Clone)]
pub struct OpwSolver {
    /// Wrist centre in link 6.
    wrist_in_link6: Vector3<f64>,
    /// Right-hand side of the joint-1 equation: (w0 − p1)·ω2.
    lateral_offset: f64,
    /// In-plane vectors of the elbow triangle at zero: u = w0 − p3, v = p2 − p3 (⊥ ω3).
    u_norm: f64,
    v_norm: f64,
    psi: f64,
    /// Joint-3 value at which the arm is stretched (KUKA's φ).
    stretched_q3: f64,
    limits: [(f64, f64); N_JOINTS],
    scale_m: f64,
    /// Constants of the solve path, as plain arrays.
    hot: HotGeometry,
    /// Constants of the canonical solve path, where the arm has its form.
    canonical: Option<canonical::Canonical>,
}

/// A 3-vector as plain f64s (the solve path's own representation, free of nalgebra).
type V3 = [f64; 3];

/// The load-time constants [`OpwSolver::solve_link6`] needs, precomputed once so that a
/// solve does no trig of constants and no matrix products. Indices are 0-based joints
/// (`omega[0]` is axis 1); all vectors in the root frame at the zero configuration.
#[derive(Debug, Clone)]
struct HotGeometry {
    /// Joint axes, unit.
    omega: [V3; N_JOINTS],
    /// Point of axis 1.
    p1: V3,
    /// Point of axis 2 in the arm plane (the plane through the wrist centre ⊥ axis 2).
    p2: V3,
    /// ω1 · ω2.
    k12: f64,
    /// ω1 × ω2.
    om0_cross_om1: V3,
    /// ω4 · ω5, 1 − (ω4 · ω5)², ω4 × ω5 and its squared norm (wrist sub-problem 2).
    k45: f64,
    den45: f64,
    cr45: V3,
    cr45_norm2: f64,
    /// ω5 · ω6.
    om4_dot_om5: f64,
    /// cos ψ, sin ψ of the elbow-triangle offset angle.
    cos_psi: f64,
    sin_psi: f64,
    /// w0 − p3 split for Rodrigues about ω3: p3 + its part along ω3, its part across ω3,
    /// and ω3 × (w0 − p3).
    p3_plus_w0p3_along: V3,
    w0p3_across: V3,
    om2_cross_w0p3: V3,
    /// R_M^T ω6 and R_M^T x6 (R_M: rotation of link 6 at zero), link-6 frame.
    m_inv_omega6: V3,
    m_inv_x6: V3,
    /// Unit vector ⊥ ω6, for joint 6.
    x6: V3,
    /// Direction from axis 1 to the wrist centre at zero, ⊥ ω1 ("front").
    front: V3,
    /// ω4 ⊥ ω5, ω5 ⊥ ω6 and ω4 ∥ ω6 (to [`FLIP_SHORTCUT_TOL`]), as on KUKA/ABB/Fanuc
    /// wrists. Then the two wrist roots of sub-problem 2 are mirror images,
    /// cvec₋ = −cvec₊ across ω4, and the flip solution is exactly (q4 + π, −q5, q6 + π):
    /// R4(π) R5(−q5) R6(π) = R5(q5) because the half turn about ω4 (= ±ω6) reverses ω5.
    /// The solver then takes it from the no-flip root instead of three more atan2s; the
    /// result agrees with the general formula to rounding (the axes' deviation from the
    /// ideal geometry, at most the tolerance, bounds the difference in radians).
    flip_is_half_turn: bool,
}

/// Tolerance on |ω4·ω5|, |ω5·ω6| and |ω4×ω6| for the wrist-flip shortcut.
const FLIP_SHORTCUT_TOL: f64 = 1e-13;

#[inline(always)]
fn from_na(v: &Vector3<f64>) -> V3 {
    [v.x, v.y, v.z]
}
#[inline(always)]
fn to_na(v: &V3) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}
#[inline(always)]
fn dot(a: &V3, b: &V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline(always)]
fn cross(a: &V3, b: &V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline(always)]
fn add(a: &V3, b: &V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline(always)]
fn sub(a: &V3, b: &V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline(always)]
fn norm(a: &V3) -> f64 {
    dot(a, a).sqrt()
}
/// `v` without its component along the unit `axis`.
#[inline(always)]
fn perp_a(v: &V3, axis: &V3) -> V3 {
    let k = dot(axis, v);
    [v[0] - axis[0] * k, v[1] - axis[1] * k, v[2] - axis[2] * k]
}
/// Rotate `v` about the unit `axis` by the angle whose cosine and sine are `c`, `s`
/// (Rodrigues): v c + (ω × v) s + ω (ω · v)(1 − c).
#[inline(always)]
fn rotate(axis: &V3, c: f64, s: f64, v: &V3) -> V3 {
    let k = dot(axis, v) * (1.0 - c);
    let w = cross(axis, v);
    [
        v[0] * c + w[0] * s + axis[0] * k,
        v[1] * c + w[1] * s + axis[1] * k,
        v[2] * c + w[2] * s + axis[2] * k,
    ]
}
/// Signed angle that rotates `a` onto `b` about the unit `axis` (both projected ⊥ axis).
#[inline(always)]
fn signed_angle(a: &V3, b: &V3, axis: &V3) -> f64 {
    let a = perp_a(a, axis);
    let b = perp_a(b, axis);
    atan2(dot(axis, &cross(&a, &b)), dot(&a, &b))
}
/// [`signed_angle`] with its cosine and sine ([`angle_cs`]).
#[inline(always)]
fn signed_angle_cs(a: &V3, b: &V3, axis: &V3) -> (f64, f64, f64) {
    let a = perp_a(a, axis);
    let b = perp_a(b, axis);
    angle_cs(dot(axis, &cross(&a, &b)), dot(&a, &b))
}
/// atan2(y, x) with its cosine and sine, taken from the same two numbers (no sin/cos
/// call). When they are both zero (atan2 gives 0) or not finite, cos/sin come from the
/// angle itself, exactly as a sin/cos of it would.
#[inline(always)]
fn angle_cs(y: f64, x: f64) -> (f64, f64, f64) {
    let angle = atan2(y, x);
    let len = (x * x + y * y).sqrt();
    if len > 0.0 && len.is_finite() {
        let inv_len = 1.0 / len;
        (angle, x * inv_len, y * inv_len)
    } else {
        let (s, c) = angle.sin_cos();
        (angle, c, s)
    }
}

fn perp(v: Vector3<f64>, axis: &Vector3<f64>) -> Vector3<f64> {
    v - axis * axis.dot(&v)
}

/// Wrap an angle to (−π, π].
#[inline]
pub fn wrap_pi(a: f64) -> f64 {
    // the solver's angles are sums of a few atan2/acos values: one or two steps suffice,
    // cheaper than fmod; far-out inputs fall back to it
    if !a.is_finite() {
        return a;
    }
    if !(-4.0 * PI..=4.0 * PI).contains(&a) {
        let x = a % TAU;
        return wrap_pi(x);
    }
    let mut x = a;
    while x > PI {
        x -= TAU;
    }
    while x <= -PI {
        x += TAU;
    }
    x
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

/// Refuse a target pose with a non-finite element, naming it.
fn check_finite_pose(base_from_link6: &Isometry3<f64>) -> Result<(), KinematicsError> {
    let t = base_from_link6.translation.vector;
    let q = base_from_link6.rotation;
    for (name, v) in [
        ("x", t.x),
        ("y", t.y),
        ("z", t.z),
        ("qw", q.w),
        ("qx", q.i),
        ("qy", q.j),
        ("qz", q.k),
    ] {
        if !v.is_finite() {
            return Err(KinematicsError::NonFinite {
                what: format!("target pose {name}"),
                value: v,
            });
        }
    }
    Ok(())
}

/// The two roots of joint 1 with their cos and sin, from a·cos q1 + b·sin q1 = c
/// (r = |(a, b)|), or why there are none: the wrist centre is on axis 1 (`shoulder_m`,
/// its distance from it, below the tolerance) or the lateral offset exceeds r.
#[inline(always)]
fn q1_roots(
    a: f64,
    b: f64,
    c: f64,
    shoulder_m: f64,
    opts: &IkOptions,
) -> Result<[(f64, f64, f64); 2], KinematicsError> {
    // metre-scale lengths of a finite pose: no overflow for hypot to guard against
    let r = (a * a + b * b).sqrt();
    if shoulder_m < opts.shoulder_tolerance_m {
        return Err(KinematicsError::Singular {
            kind: SingularityKind::Shoulder,
            measure: shoulder_m,
            tolerance: opts.shoulder_tolerance_m,
        });
    }
    if c.abs() > r {
        return Err(KinematicsError::OutOfReach {
            distance_m: shoulder_m,
            min_m: c.abs(),
            max_m: f64::INFINITY,
        });
    }
    let alpha = atan2(b, a);
    let cos_beta = (c / r).clamp(-1.0, 1.0);
    let beta = cos_beta.acos();
    // cos/sin of q1 = α ± β from the sides of the triangle (no trig calls); sin β ≥ 0
    // because acos ∈ [0, π]. A degenerate r (only for non-finite geometry) falls back
    // to the angles themselves.
    Ok(if r > 0.0 && r.is_finite() {
        let (cos_alpha, sin_alpha) = (a / r, b / r);
        let sin_beta = (1.0 - cos_beta * cos_beta).max(0.0).sqrt();
        [
            (
                alpha + beta,
                cos_alpha * cos_beta - sin_alpha * sin_beta,
                sin_alpha * cos_beta + cos_alpha * sin_beta,
            ),
            (
                alpha - beta,
                cos_alpha * cos_beta + sin_alpha * sin_beta,
                sin_alpha * cos_beta - cos_alpha * sin_beta,
            ),
        ]
    } else {
        [alpha + beta, alpha - beta].map(|q1| {
            let (s, c) = q1.sin_cos();
            (q1, c, s)
        })
    })
}

/// Joints 1–3 of a branch with its labels, shared by its two wrist roots.
struct Arm {
    q: [f64; 3],
    shoulder: Shoulder,
    elbow: Elbow,
    shoulder_m: f64,
    elbow_measure: f64,
}

/// The solutions of one solve as they are found, and the evidence for the error when
/// there are none (the closest singularity met, the wrist centre's distance when out of
/// reach).
struct Collector {
    out: IkSolutions,
    closest_singular: Option<(SingularityKind, f64, f64)>,
    reach_evidence: Option<f64>,
}

impl Collector {
    #[inline(always)]
    fn new() -> Self {
        Collector {
            out: IkSolutions::new(),
            closest_singular: None,
            reach_evidence: None,
        }
    }

    #[inline(always)]
    fn note_singular(&mut self, kind: SingularityKind, measure: f64, tolerance: f64) {
        if self.closest_singular.is_none_or(|(_, m, _)| measure < m) {
            self.closest_singular = Some((kind, measure, tolerance));
        }
    }

    /// Add the solution of `arm` with wrist joints `wrist` (angles wrapped here); a
    /// non-finite one is dropped.
    #[inline(always)]
    fn push(&mut self, arm: &Arm, wrist: [f64; 3], wrist_m: f64) {
        let q_rad = [
            wrap_pi(arm.q[0]),
            wrap_pi(arm.q[1]),
            wrap_pi(arm.q[2]),
            wrap_pi(wrist[0]),
            wrap_pi(wrist[1]),
            wrap_pi(wrist[2]),
        ];
        if q_rad.iter().any(|x| !x.is_finite()) {
            return;
        }
        self.out.push(IkSolution {
            q_rad,
            config: Config {
                shoulder: arm.shoulder,
                elbow: arm.elbow,
                wrist: if q_rad[4] < 0.0 {
                    Wrist::Flip
                } else {
                    Wrist::NoFlip
                },
            },
            singularity: SingularityMeasures {
                shoulder_m: arm.shoulder_m,
                elbow: arm.elbow_measure,
                wrist: wrist_m,
            },
            turns: [0; N_JOINTS],
        });
    }

    /// The solutions, or the error the evidence supports: the closest singularity met,
    /// else out of reach (`reach`: the arm's reach from axis 2).
    fn finish(self, reach: (f64, f64)) -> Result<IkSolutions, KinematicsError> {
        if !self.out.is_empty() {
            return Ok(self.out);
        }
        if let Some((kind, measure, tolerance)) = self.closest_singular {
            return Err(KinematicsError::Singular {
                kind,
                measure,
                tolerance,
            });
        }
        Err(KinematicsError::OutOfReach {
            distance_m: self.reach_evidence.unwrap_or(f64::NAN),
            min_m: reach.0,
            max_m: reach.1,
        })
    }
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

    /// Joint-3 value (rad) at which the arm is stretched: KUKA's φ of Status bit 1.
    pub fn stretched_q3_rad(&self) -> f64 {
        self.stretched_q3
    }

    /// Reach of the wrist centre from axis 2 (min, max), metres.
    pub fn reach_m(&self) -> (f64, f64) {
        ((self.u_norm - self.v_norm).abs(), self.u_norm + self.v_norm)
    }

    /// All solutions (up to 8) for `frame` at `target` (pose in the root frame), joint
    /// values wrapped to (−π, π], not filtered by joint limits.
    pub fn solve(
        &self,
        robot: &Robot,
        frame: FrameId,
        target: &Isometry3<f64>,
        opts: &IkOptions,
    ) -> Result<IkSolutions, KinematicsError> {
        let link6_from_frame = robot.link6_from_frame(frame)?;
        self.solve_link6(&(target * link6_from_frame.inverse()), opts)
    }

    /// All solutions for a target pose of link 6 (the last joint's child link).
    ///
    /// Arms whose axes 1 and 2 are perpendicular and whose wrist axes are mutually
    /// perpendicular (KUKA, ABB, Fanuc, … and the shipped KR210) take the canonical path
    /// (module `canonical`): the same derivation written in a basis where axis 1 is z and axis 2
    /// is y, so that every rotation is a plane one. Other OPW arms take the general path.
    /// Both give the same solutions in the same order (to rounding; a test compares them).
    pub fn solve_link6(
        &self,
        base_from_link6: &Isometry3<f64>,
        opts: &IkOptions,
    ) -> Result<IkSolutions, KinematicsError> {
        check_finite_pose(base_from_link6)?;
        match &self.canonical {
            Some(c) => self.solve_canonical(c, base_from_link6, opts),
            None => self.solve_general(base_from_link6, opts),
        }
    }

    /// [`OpwSolver::solve_link6`] by the general path, whatever the arm (the reference the
    /// canonical path is tested against).
    #[doc(hidden)]
    pub fn solve_link6_general(
        &self,
        base_from_link6: &Isometry3<f64>,
        opts: &IkOptions,
    ) -> Result<IkSolutions, KinematicsError> {
        check_finite_pose(base_from_link6)?;
        self.solve_general(base_from_link6, opts)
    }

    /// Whether [`OpwSolver::solve_link6`] takes the canonical path for this arm.
    pub fn has_canonical_path(&self) -> bool {
        self.canonical.is_some()
    }

    /// The general path: vectors in the root frame, rotations by Rodrigues' formula.
    ///
    /// Long on purpose: the closed-form solution is one derivation (wrist centre, the
    /// shoulder's two choices, the elbow's two, the wrist's two), read top to bottom beside
    /// the OPW paper's steps; split, its intermediate terms would travel between the pieces
    /// as long argument lists. The steps both paths share are [`q1_roots`],
    /// [`OpwSolver::elbow_triangle`], [`OpwSolver::q3_roots`] and [`Collector`].
    fn solve_general(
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
    fn elbow_triangle(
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
            col.reach_evidence = Some(delta2.sqrt());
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
    fn q3_roots(&self, kappa: f64, elbow: f64) -> [(f64, f64, f64); 2] {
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
    fn elbow_config(&self, q3: f64) -> Elbow {
        if wrap_pi(q3 - self.stretched_q3) >= 0.0 {
            Elbow::Up
        } else {
            Elbow::Down
        }
    }

    /// Solutions inside the joint limits, including the whole-turn variants of joints
    /// whose range exceeds 360° (KUKA A1, A4, A6). Errors if none is inside the limits.
    pub fn solve_within_limits(
        &self,
        robot: &Robot,
        frame: FrameId,
        target: &Isometry3<f64>,
        opts: &IkOptions,
    ) -> Result<Vec<IkSolution>, KinematicsError> {
        let sols = self.solve(robot, frame, target, opts)?;
        self.within_limits_turned(robot, &sols, 0.0)
    }

    /// The solutions `sols` (of [`OpwSolver::solve`]) with joint 6 turned by
    /// `q6_turn_rad` (wrapped to (−π, π] again), those inside the joint limits with their
    /// whole-turn variants, as [`OpwSolver::solve_within_limits`] gives them. With
    /// [`Robot::z_turn_is_last_joint`] this solves a frame turned about its own z axis
    /// without solving again: the print-grade planner's free head rotation. A turn of 0
    /// leaves the solutions as they are.
    pub fn within_limits_turned(
        &self,
        robot: &Robot,
        sols: &IkSolutions,
        q6_turn_rad: f64,
    ) -> Result<Vec<IkSolution>, KinematicsError> {
        // each of the (up to 8) solutions has at most 2 × 2 × 2 turn variants on a KUKA
        let mut out = Vec::with_capacity(4 * sols.len());
        // the least limit violation of a solution without variants: (excess, solution,
        // joint); formatted only if no solution is left (a solve that succeeds formats none)
        let mut closest: Option<(f64, usize, usize)> = None;
        for (k, s) in sols.iter().enumerate() {
            let mut s = *s;
            if q6_turn_rad != 0.0 {
                s.q_rad[N_JOINTS - 1] = wrap_pi(s.q_rad[N_JOINTS - 1] + q6_turn_rad);
            }
            let s = &s;
            let before = out.len();
            self.turn_variants(s, &mut out);
            if out.len() == before {
                for (i, (&q, &(lo, hi))) in s.q_rad.iter().zip(&self.limits).enumerate() {
                    let excess = if q < lo {
                        lo - q
                    } else if q > hi {
                        q - hi
                    } else {
                        0.0
                    };
                    if excess > 0.0 && closest.is_none_or(|(e, _, _)| excess < e) {
                        closest = Some((excess, k, i));
                    }
                }
            }
        }
        if out.is_empty() {
            let closest = closest.and_then(|(_, k, i)| {
                let s = sols.iter().nth(k)?;
                let mut q = s.q_rad[i];
                if i == N_JOINTS - 1 && q6_turn_rad != 0.0 {
                    q = wrap_pi(q + q6_turn_rad);
                }
                let (lo, hi) = self.limits[i];
                Some(format!(
                    "{} {}: joint {} = {:.3}° outside [{:.3}°, {:.3}°]",
                    s.config,
                    s.config.kuka_status(),
                    robot.joints()[i].name,
                    q.to_degrees(),
                    lo.to_degrees(),
                    hi.to_degrees()
                ))
            });
            return Err(KinematicsError::NoSolutionWithinLimits {
                candidates: sols.len(),
                closest: closest.unwrap_or_default(),
            });
        }
        Ok(out)
    }

    fn turn_variants(&self, s: &IkSolution, out: &mut Vec<IkSolution>) {
        // candidate values per joint: q + 2πk inside the limits, k in −2..=2
        let mut cand: [[(f64, i8); 5]; N_JOINTS] = [[(0.0, 0); 5]; N_JOINTS];
        let mut n = [0usize; N_JOINTS];
        for i in 0..N_JOINTS {
            let (lo, hi) = self.limits[i];
            for k in -2i8..=2 {
                let v = s.q_rad[i] + TAU * f64::from(k);
                if v >= lo - 1e-12 && v <= hi + 1e-12 {
                    cand[i][n[i]] = (v.clamp(lo, hi), k);
                    n[i] += 1;
                }
            }
            if n[i] == 0 {
                return;
            }
        }
        let mut idx = [0usize; N_JOINTS];
        loop {
            let mut sol = *s;
            for i in 0..N_JOINTS {
                sol.q_rad[i] = cand[i][idx[i]].0;
                sol.turns[i] = cand[i][idx[i]].1;
            }
            out.push(sol);
            // odometer increment
            let mut i = 0;
            loop {
                if i == N_JOINTS {
                    return;
                }
                idx[i] += 1;
                if idx[i] < n[i] {
                    break;
                }
                idx[i] = 0;
                i += 1;
            }
        }
    }

    /// Characteristic length of the robot (largest joint-origin distance from the root).
    pub fn scale_m(&self) -> f64 {
        self.scale_m
    }
}
