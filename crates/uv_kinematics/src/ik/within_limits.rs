//! Solutions post-processed for the joint limits: those inside them with the whole-turn
//! variants of joints whose range exceeds 360°, and the closest violation when none is.

use nalgebra::Isometry3;

use super::{
    wrap_pi, FrameId, IkOptions, IkSolution, IkSolutions, KinematicsError, OpwSolver, Robot,
    N_JOINTS, TAU,
};

impl OpwSolver {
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
}
