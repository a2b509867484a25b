//! What the two solve paths share: the roots of joint 1, one branch of joints 1–3 ([`Arm`])
//! and the [`Collector`] of a solve's solutions with the evidence for its error.

use super::{
    atan2, Config, Elbow, IkOptions, IkSolution, IkSolutions, KinematicsError, Shoulder,
    SingularityKind, SingularityMeasures, Wrist, N_JOINTS, PI, TAU,
};

/// The two roots of joint 1 with their cos and sin, from a·cos q1 + b·sin q1 = c
/// (r = |(a, b)|), or why there are none: the wrist centre is on axis 1 (`shoulder_m`,
/// its distance from it, below the tolerance) or the lateral offset exceeds r.
#[inline(always)]
pub(super) fn q1_roots(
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
#[derive(Clone, Copy)]
pub(super) struct Arm {
    pub(super) q: [f64; 3],
    pub(super) shoulder: Shoulder,
    pub(super) elbow: Elbow,
    pub(super) shoulder_m: f64,
    pub(super) elbow_measure: f64,
}

/// [`super::wrap_pi`] for an angle within (−3π, 3π] (one whole turn at most; the same value
/// bit for bit), any other value as it is, so that a non-finite one stays non-finite.
#[inline(always)]
fn wrap_once(a: f64) -> f64 {
    if a > PI {
        a - TAU
    } else if a <= -PI {
        a + TAU
    } else {
        a
    }
}

impl Arm {
    /// Filler of a solve's unused branch slots; never pushed.
    pub(super) const UNUSED: Arm = Arm {
        q: [0.0; 3],
        shoulder: Shoulder::Front,
        elbow: Elbow::Up,
        shoulder_m: 0.0,
        elbow_measure: 0.0,
    };
}

/// The solutions of one solve as they are found, and the evidence for the error when
/// there are none (the closest singularity met, the wrist centre's distance when out of
/// reach).
pub(super) struct Collector {
    pub(super) out: IkSolutions,
    pub(super) closest_singular: Option<(SingularityKind, f64, f64)>,
    pub(super) wrist_distance_m: Option<f64>,
}

impl Collector {
    #[inline(always)]
    pub(super) fn new() -> Self {
        Collector {
            out: IkSolutions::new(),
            closest_singular: None,
            wrist_distance_m: None,
        }
    }

    #[inline(always)]
    pub(super) fn note_singular(&mut self, kind: SingularityKind, measure: f64, tolerance: f64) {
        if self.closest_singular.is_none_or(|(_, m, _)| measure < m) {
            self.closest_singular = Some((kind, measure, tolerance));
        }
    }

    /// Add the solution of `arm` with wrist joints `wrist`, its angles wrapped (each
    /// within (−3π, 3π]: the solve paths' angles are atan2s, half turns added to them and
    /// sums of two angles in [−π, π]); a non-finite one is dropped.
    #[inline(always)]
    pub(super) fn push(&mut self, arm: &Arm, wrist: [f64; 3], wrist_m: f64) {
        let q_rad = [arm.q[0], arm.q[1], arm.q[2], wrist[0], wrist[1], wrist[2]].map(wrap_once);
        // a sum of six angles within (−π, π] is finite exactly when each is
        if !q_rad.iter().sum::<f64>().is_finite() {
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
    /// else out of reach (`reach_m`: the arm's reach from axis 2, least and most).
    pub(super) fn finish(self, reach_m: (f64, f64)) -> Result<IkSolutions, KinematicsError> {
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
            distance_m: self.wrist_distance_m.unwrap_or(f64::NAN),
            min_m: reach_m.0,
            max_m: reach_m.1,
        })
    }
}
