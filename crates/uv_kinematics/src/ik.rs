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
//! shipped KR210; 0.42 µs per 8-solution solve, with the angles of joints 2, 4, 5 and 6 taken
//! in one batch of atan2 at the end). The general one is the
//! reference: a property test compares both, solution by solution.

use nalgebra::{Isometry3, Vector3};

use crate::atan2::{atan2, atan2_batch};
use crate::error::{KinematicsError, SingularityKind};
use crate::robot::{FrameId, Joints, Robot, N_JOINTS};

use std::f64::consts::{PI, TAU};

mod branches;
mod canonical;
mod general;
mod geometry;
mod vec3;
mod within_limits;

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
impl OpwSolver {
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
        let frame_from_link6 = robot.frame_from_link6(frame)?;
        self.solve_link6(&(target * frame_from_link6), opts)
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

    /// Characteristic length of the robot (largest joint-origin distance from the root).
    pub fn scale_m(&self) -> f64 {
        self.scale_m
    }
}
