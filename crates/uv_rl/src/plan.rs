//! Planning with a trained policy: roll the deterministic policy (tanh μ) out over the
//! whole reference path through the *same* MDP mechanics as training
//! ([`PrintMdp::advance`]), one joint vector per reference point.
//!
//! The optional [`refine`] is a separate, bounded Jacobian correction onto the path; its
//! result is reported separately and never mixed into the pure policy's figures.

use std::sync::Arc;

use uv_core::JointTrajectory;
use uv_kinematics::{FrameId, IkOptions, Joints, Robot, N_JOINTS};

use crate::env::print::{pose_errors, PrintMdp, PrintTask, TrackState};
use crate::error::{Result, RlError};
use crate::policy::{Policy, PolicyMeta, PrintPolicy};

/// Joint values of a rollout and their errors against the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    pub q: Vec<Joints>,
    pub position_error_mm: Vec<f64>,
    /// The geodesic angle of the error rotation, deg: what `max_orientation_error_deg`
    /// means everywhere (the evaluator's metric, the planner's reply, the training logs).
    /// The reward's orientation term is another measure ([`pose_errors`]); until session 12
    /// this field held that one (the RMS of the rotation vector's components, 1/√3 of the
    /// angle), so training logs written before then read √3 lower.
    pub orientation_error_deg: Vec<f64>,
}

/// The largest value; a non-finite one (a policy whose output went NaN) makes it infinite,
/// never skipped (`f64::max` skips NaN, and a NaN rollout then scored its first point's
/// error and could be selected as the best).
fn max_or_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m: f64, x| {
        if x.is_finite() {
            m.max(*x)
        } else {
            f64::INFINITY
        }
    })
}

impl Rollout {
    pub fn max_position_error_mm(&self) -> f64 {
        max_or_inf(&self.position_error_mm)
    }
    pub fn max_orientation_error_deg(&self) -> f64 {
        max_or_inf(&self.orientation_error_deg)
    }
    pub fn rms_position_error_mm(&self) -> f64 {
        let e = &self.position_error_mm;
        (e.iter().map(|x| x * x).sum::<f64>() / e.len().max(1) as f64).sqrt()
    }
    /// Max position error over the points flagged in `mask` (e.g. print points).
    pub fn max_position_error_where(&self, mask: &[bool]) -> f64 {
        let masked: Vec<f64> = self
            .position_error_mm
            .iter()
            .zip(mask)
            .filter(|(_, m)| **m)
            .map(|(e, _)| *e)
            .collect();
        max_or_inf(&masked)
    }
}

/// The closed-form IK solution of the first reference pose nearest to `seed_rad`
/// (MOVE's rule for the first point).
pub fn initial_joints(
    robot: &Robot,
    tcp: FrameId,
    task: &PrintTask,
    seed_rad: &Joints,
) -> Result<Joints> {
    let sols = uv_kinematics::Kinematics::new(robot)?.solve_within_limits(
        tcp,
        &task.targets[0],
        &IkOptions::default(),
    )?;
    let dist = |q: &Joints| {
        (0..N_JOINTS)
            .map(|j| (q[j] - seed_rad[j]).abs())
            .sum::<f64>()
    };
    sols.iter()
        .map(|s| s.q_rad)
        .min_by(|a, b| dist(a).total_cmp(&dist(b)))
        .ok_or_else(|| RlError::Reference {
            reason: "the first reference pose has no IK solution".into(),
        })
}

/// Roll out `policy` (or, with `None`, the zero correction = the nominal increment alone)
/// from `q0` at rest over every reference point.
pub fn rollout(mdp: &PrintMdp, policy: Option<&Policy>, q0: Joints) -> Rollout {
    let n = mdp.task.len();
    let mut st = TrackState {
        i: 0,
        q: q0,
        dq_last: [0.0; N_JOINTS],
        ds_last: 0.0,
    };
    let mut out = Rollout {
        q: Vec::with_capacity(n),
        position_error_mm: Vec::with_capacity(n),
        orientation_error_deg: Vec::with_capacity(n),
    };
    let zero = [0.0f32; N_JOINTS];
    let record = |q: &Joints, i: usize, out: &mut Rollout| {
        let pose = mdp.task.robot.fk(q, mdp.task.tcp);
        let target = &mdp.task.targets[i];
        let (ep, _) = pose_errors(&pose, target);
        out.q.push(*q);
        out.position_error_mm.push(ep);
        out.orientation_error_deg.push(
            (target.rotation.inverse() * pose.rotation)
                .angle()
                .to_degrees(),
        );
    };
    record(&st.q, 0, &mut out);
    for _ in 1..n {
        st = match policy {
            Some(p) => {
                let a = p.act(&mdp.observe(&st));
                mdp.advance(&st, &a)
            }
            None => mdp.advance(&st, &zero),
        };
        record(&st.q, st.i, &mut out);
    }
    out
}

/// The optional refinement (`--refine`): at every point, up to `iterations` damped
/// Jacobian steps towards the reference pose, each joint moving at most `max_rad` in total.
/// Reported separately from the pure policy.
pub fn refine(
    robot: &Robot,
    tcp: FrameId,
    task: &PrintTask,
    q: &[Joints],
    max_rad: f64,
    iterations: usize,
) -> Vec<Joints> {
    q.iter()
        .enumerate()
        .map(|(i, q0)| {
            let mut qi = *q0;
            for _ in 0..iterations {
                let pose = robot.fk(&qi, tcp);
                let t = &task.targets[i];
                let dp = t.translation.vector - pose.translation.vector;
                let dw = (t.rotation * pose.rotation.inverse()).scaled_axis();
                let e = nalgebra::Vector6::new(dp.x, dp.y, dp.z, dw.x, dw.y, dw.z);
                let j = robot.jacobian(&qi, tcp);
                let jt = j.transpose();
                let damp = nalgebra::Matrix6::identity() * 1e-8;
                let Some(inv) = (j * jt + damp).try_inverse() else {
                    break;
                };
                let dq = jt * inv * e;
                for k in 0..N_JOINTS {
                    let lo = q0[k] - max_rad;
                    let hi = q0[k] + max_rad;
                    let spec = &robot.joints()[k];
                    qi[k] = (qi[k] + dq[k])
                        .clamp(lo, hi)
                        .clamp(spec.lower_rad, spec.upper_rad);
                }
            }
            qi
        })
        .collect()
}

/// Plan with a policy file over a reference: the task, the pure rollout.
pub fn plan_with_policy(
    robot: Arc<Robot>,
    tcp: FrameId,
    reference: &uv_core::ReferencePath,
    policy: &PrintPolicy,
    seed_rad: &Joints,
) -> Result<(PrintMdp, Rollout)> {
    let task = Arc::new(PrintTask::new(robot.clone(), tcp, reference, None)?);
    let q0 = initial_joints(&robot, tcp, &task, seed_rad)?;
    let mdp = PrintMdp {
        task,
        params: policy.meta.print.clone(),
    };
    let r = rollout(&mdp, Some(&policy.policy), q0);
    Ok((mdp, r))
}

/// Roll `policy` out over `reference` and time the joint path as the planner's
/// `common.timing` says (`uv_planning::time_joint_path`: the nominal arc-length timing at the
/// print / link speeds, or within the joint limits, from rest to rest). `refine_max_rad`: also
/// apply the bounded [`refine`] correction, kept apart. The plan's diagnostics are those of
/// the check every plan gets (`uv_planning::check_plan`), of the pure policy's trajectory.
pub fn plan_timed(
    robot: &Arc<Robot>,
    tcp: FrameId,
    reference: &uv_core::ReferencePath,
    policy: &PrintPolicy,
    policy_name: &str,
    refine_max_rad: Option<f64>,
    cfg: &uv_planning::PlannerConfig,
) -> Result<uv_planning::Plan> {
    let seed = cfg.common.seed_joints_deg.map(f64::to_radians);
    let (mdp, roll) = plan_with_policy(robot.clone(), tcp, reference, policy, &seed)?;
    let time = |q: &[Joints]| -> Result<(JointTrajectory, Vec<String>)> {
        uv_planning::time_joint_path(robot, reference, q, cfg).map_err(RlError::Plan)
    };
    let mut notes = vec![format!("policy {policy_name} ({})", describe(&policy.meta))];
    notes.extend(reference_step_notes(&mdp.task, &policy.meta));
    notes.extend([format!(
        "pure policy: max position error {:.3} mm, max orientation error {:.4}°",
        roll.max_position_error_mm(),
        roll.max_orientation_error_deg()
    )]);
    let (trajectory, timing_notes) = time(&roll.q)?;
    notes.extend(timing_notes);
    let refined = match refine_max_rad {
        Some(max) => {
            let q = refine(robot, tcp, &mdp.task, &roll.q, max, 3);
            notes.push(format!(
                "--refine: bounded correction (≤ {:.3}° per joint) applied after the policy; its figures are separate",
                max.to_degrees()
            ));
            Some(time(&q)?.0)
        }
        None => None,
    };
    // the check every plan gets: forward kinematics against the reference
    let (diagnostics, _) = uv_planning::check_plan(robot, tcp, reference, &trajectory, &cfg.plan);
    Ok(uv_planning::Plan {
        trajectory,
        diagnostics,
        notes,
        policy_figures: Some(uv_planning::PolicyFigures {
            max_position_error_mm: roll.max_position_error_mm(),
            max_orientation_error_deg: roll.max_orientation_error_deg(),
            refined,
        }),
    })
}

/// Notes when `task` steps further between points than the policy's training reference
/// did, in rotation or in arc length (each with a 10 % margin plus 0.01° / 0.01 mm), naming
/// the point and both figures: the policy then has to make larger corrections per step
/// than it learned, most of all in the link moves. Files without the training figures get
/// no notes.
pub fn reference_step_notes(task: &PrintTask, meta: &PolicyMeta) -> Vec<String> {
    let largest = |v: &mut dyn Iterator<Item = f64>| {
        v.enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0))
    };
    let mut notes = Vec::new();
    if let Some(trained_deg) = meta.max_rotation_step_deg {
        let (i, step_deg) = largest(&mut task.rot_step_rad.iter().map(|r| r.to_degrees()));
        let limit_deg = trained_deg * 1.1 + 0.01;
        if step_deg > limit_deg {
            notes.push(format!(
                "warning: the reference turns the head by {step_deg:.2}° into point {i}; the policy was trained on turns of at most {trained_deg:.2}° per point, so expect larger errors there (import with max_rotation_step_deg ≤ {limit_deg:.2})"
            ));
        }
    }
    if let Some(trained_mm) = meta.max_step_mm {
        let (i, step_mm) = largest(&mut (0..task.len()).map(|i| task.step_m(i) * 1000.0));
        let limit_mm = trained_mm * 1.1 + 0.01;
        if step_mm > limit_mm {
            notes.push(format!(
                "warning: the reference steps {step_mm:.2} mm into point {i}; the policy was trained on steps of at most {trained_mm:.2} mm, so expect larger errors there (import with resample enabled, include_rapid and step_mm ≤ {limit_mm:.2})"
            ));
        }
    }
    notes
}

/// Policy parameters that do not affect the network (kept for reports).
pub fn describe(meta: &PolicyMeta) -> String {
    format!(
        "{} on {} ({}; seed {}, {} episodes, reference {})",
        meta.algo, meta.env, meta.recipe, meta.seed, meta.episodes, meta.reference
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_nan_error_is_infinitely_far_not_skipped() {
        let r = super::Rollout {
            q: Vec::new(),
            position_error_mm: vec![0.1, f64::NAN, 0.2],
            orientation_error_deg: vec![0.0, 0.0, 0.0],
        };
        assert_eq!(r.max_position_error_mm(), f64::INFINITY);
        assert_eq!(r.max_position_error_where(&[true, false, true]), 0.2);
        assert_eq!(
            r.max_position_error_where(&[false, true, false]),
            f64::INFINITY
        );
        assert_eq!(r.max_orientation_error_deg(), 0.0);
    }
}
