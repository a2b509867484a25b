//! The printing MDP (paper §4.2).
//!
//! One environment step moves the robot from reference point i to i+1 (the time grid is
//! the reference path's own points, so a rollout yields one joint vector per reference
//! point and `traj.json` carries `ref_index` for every sample).
//!
//! **Action** a ∈ [−1, 1]^6 is a bounded *correction* around a model-free nominal
//! increment:
//!
//! ```text
//! Δθ_nom  = (q_t − q_{t−1}) · clamp(σ_{i+1} / σ_i, 0, 2)       (constant joint velocity
//!                                                             per unit of step; 0 at rest)
//! Δθ      = Δθ_nom + a ⊙ b,   b_j = corr_rad_per_m_j · max(σ_{i+1}, min_step_m)
//! q_{t+1} = clamp(q_t + Δθ, joint limits)
//! ```
//!
//! σ_i = Δs_i + rot_length_m · Δφ_i is the reference's step arriving at point i: its
//! arc-length step Δs (m) plus its rotation Δφ (rad) counted as a length, so that a step
//! that mostly turns the head (a link's B/C reposition, subdivided by the importer) gets
//! the correction range it needs. The nominal increment uses no kinematics, IK or
//! planner: it only repeats the previous joint step scaled to the next path step, so every
//! change of direction, curvature and orientation of the path has to come from the policy.
//! Rolling out a = 0 is therefore a meaningful "no policy" baseline, reported beside the
//! policy in docs/rl.md.
//!
//! **State** s_t = (P_t, D_t, AH_t) in 34 normalised values (all in `base_link`):
//! * P_t, the TCP pose: (p − c) / 0.5 m with c the reference's centroid (3; all 0 with
//!   `print.observation: relative`, which carries nothing part-specific), and the
//!   first two columns of the rotation matrix (6) — a continuous representation without
//!   Euler-angle wrap-around;
//! * D_t, the reference pose the step aims at (point i+1; on a path that is followed this is
//!   the nearest reference pose): p_D − p in mm / 5 (3), the rotation vector of
//!   R_D·Rᵀ in degrees / 5 (3);
//! * AH_t, the pose that the nominal increment alone would reach, as its residual to D:
//!   p_D − p_AH in mm (3) and rotvec(R_D·R_AHᵀ) in degrees / 0.1 (3);
//! * beyond the paper's triple, the joint values q / π (6), Δθ_nom / b (6) and
//!   Δs_{i+1} / 5 mm (1): the correction that reaches D depends on the arm's Jacobian,
//!   i.e. on q, which the pose alone does not fix; σ_{i+1} in mm / 5 stands where the
//!   list says Δs. Values are clipped to ±50.
//!
//! **Reward** (Eq. 25 over the AC terms Eq. 11–13):
//! `r = −ln(1 + ∂·E_p + ε·E_e + η·(1 − C))`, E_p the distance (mm) from the TCP to the
//! reference point of this step, E_e = sqrt((e_x² + e_y² + e_z²)/3) (degrees) with e the
//! rotation vector of R_Dᵀ·R (the three angle errors of Eq. 12, small-angle form), and C
//! the completed fraction of the episode's path length (Eq. 13). The paper adds +η·C,
//! which would *penalise* progress; we use the remaining fraction 1 − C so that finishing
//! is rewarded.
//!
//! **Episodes.** Training: a window of `horizon` steps starting at a random reference
//! index, from the expert's joint values there plus N(0, start_noise_rad) (at rest with
//! probability `p_start_at_rest`). The episode *terminates* when E_p > `terminate_above_mm`
//! or E_e > `terminate_above_deg` (the recipes' `max_error_mm` / `max_error_deg`); that step's reward also carries the per-step reward at the error
//! limits times the steps left, so ending early never pays. It is *truncated* at the
//! window's end.

use std::sync::Arc;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use uv_core::JointTrajectory;
use uv_core::ReferencePath;
use uv_kinematics::{FrameId, Joints, Robot, N_JOINTS};

use super::{Env, Step};
use crate::error::{Result, RlError};
use crate::params::{Observation, PrintMdpParams};
use crate::rng::Rng;

pub const OBS_DIM: usize = 34;
const RATIO_MAX: f64 = 2.0;
const CLIP: f32 = 50.0;

/// The reference path prepared for the MDP, shared by all environments and the planner.
#[derive(Debug, Clone)]
pub struct PrintTask {
    pub robot: Arc<Robot>,
    pub tcp: FrameId,
    /// Reference TCP poses in `base_link`.
    pub targets: Vec<Isometry3<f64>>,
    /// Cumulative arc length, m (from the reference's `s_m`).
    pub s_m: Vec<f64>,
    /// Rotation of the reference frame arriving at point i, rad (0 for i = 0).
    pub rot_step_rad: Vec<f64>,
    /// Expert joint values per reference point (training start states and demonstrations);
    /// empty when only planning.
    pub expert_q: Vec<Joints>,
    pub centroid_m: Vector3<f64>,
    /// Whether reference point i is printed (a swath) rather than a link move.
    pub print: Vec<bool>,
}

impl PrintTask {
    /// `expert`: a planner's trajectory whose points carry `ref_index` (all reference points
    /// covered), or `None` for planning only.
    pub fn new(
        robot: Arc<Robot>,
        tcp: FrameId,
        reference: &ReferencePath,
        expert: Option<&JointTrajectory>,
    ) -> Result<Self> {
        if reference.points.len() < 2 {
            return Err(RlError::Reference {
                reason: format!("needs at least 2 points, has {}", reference.points.len()),
            });
        }
        let targets = reference.poses_in_base();
        let s_m: Vec<f64> = reference.points.iter().map(|p| p.s_m).collect();
        let centroid_m = targets
            .iter()
            .map(|t| t.translation.vector)
            .sum::<Vector3<f64>>()
            / targets.len() as f64;
        let rot_step_rad = (0..targets.len())
            .map(|i| {
                if i == 0 {
                    0.0
                } else {
                    targets[i - 1].rotation.angle_to(&targets[i].rotation)
                }
            })
            .collect();
        let expert_q = match expert {
            None => Vec::new(),
            Some(traj) => traj.joints_at_reference_points("expert trajectory", targets.len())?,
        };
        Ok(PrintTask {
            robot,
            tcp,
            targets,
            s_m,
            rot_step_rad,
            expert_q,
            centroid_m,
            print: reference.points.iter().map(|p| p.print).collect(),
        })
    }

    pub fn len(&self) -> usize {
        self.targets.len()
    }

    pub fn is_empty(&self) -> bool {
        self.targets.is_empty()
    }

    /// The largest rotation between consecutive reference points, degrees.
    pub fn max_rotation_step_deg(&self) -> f64 {
        self.rot_step_rad
            .iter()
            .fold(0.0f64, |m, r| m.max(*r))
            .to_degrees()
    }

    /// Arc-length step arriving at point i, m (0 for i = 0).
    pub fn step_m(&self, i: usize) -> f64 {
        self.ds(i)
    }

    /// The largest arc-length step between consecutive reference points, mm.
    pub fn max_step_mm(&self) -> f64 {
        (0..self.len()).map(|i| self.ds(i)).fold(0.0, f64::max) * 1000.0
    }

    /// A task over reference points `range` only (a training window / curriculum).
    pub fn slice(&self, range: std::ops::Range<usize>) -> Self {
        let r = range.start.min(self.len())..range.end.min(self.len());
        PrintTask {
            robot: self.robot.clone(),
            tcp: self.tcp,
            targets: self.targets[r.clone()].to_vec(),
            s_m: self.s_m[r.clone()].to_vec(),
            rot_step_rad: {
                let mut v = self.rot_step_rad[r.clone()].to_vec();
                if let Some(first) = v.first_mut() {
                    *first = 0.0;
                }
                v
            },
            expert_q: if self.expert_q.is_empty() {
                Vec::new()
            } else {
                self.expert_q[r.clone()].to_vec()
            },
            centroid_m: self.centroid_m,
            print: self.print[r].to_vec(),
        }
    }

    fn ds(&self, i: usize) -> f64 {
        // arc-length step arriving at point i (0 for i = 0)
        if i == 0 || i >= self.s_m.len() {
            0.0
        } else {
            (self.s_m[i] - self.s_m[i - 1]).max(0.0)
        }
    }
}

/// Where the tracker is: at reference point `i` with joints `q`, having moved by `dq_last`
/// over the step `ds_last` (the step measure σ of [`PrintMdp::step_len`], m; 0: at rest).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackState {
    pub i: usize,
    pub q: Joints,
    pub dq_last: Joints,
    pub ds_last: f64,
}

/// Errors of a pose against a reference pose: (position mm, orientation deg as the reward
/// weighs it: Eq. 12 read on the error rotation vector, `sqrt((e_x² + e_y² + e_z²)/3)`,
/// i.e. the geodesic angle / √3; the reports use the geodesic angle itself).
pub fn pose_errors(pose: &Isometry3<f64>, target: &Isometry3<f64>) -> (f64, f64) {
    let ep_mm = (pose.translation.vector - target.translation.vector).norm() * 1000.0;
    let e = (target.rotation.inverse() * pose.rotation).scaled_axis();
    let ee_deg = ((e.x * e.x + e.y * e.y + e.z * e.z) / 3.0)
        .sqrt()
        .to_degrees();
    (ep_mm, ee_deg)
}

/// The MDP's deterministic mechanics, shared by [`PrintEnv`] and the planner
/// ([`crate::plan`]) so that training and deployment step identically.
#[derive(Debug, Clone)]
pub struct PrintMdp {
    pub task: Arc<PrintTask>,
    pub params: PrintMdpParams,
}

impl PrintMdp {
    /// The step measure σ arriving at point i (m): arc length plus rotation × rot_length_m.
    pub fn step_len(&self, i: usize) -> f64 {
        let rot = self.task.rot_step_rad.get(i).copied().unwrap_or(0.0);
        self.task.ds(i) + self.params.rot_length_m * rot
    }

    /// Correction bound per joint for the step arriving at point i+1, rad.
    pub fn bound(&self, i: usize) -> Joints {
        let ds = self.step_len(i + 1).max(self.params.min_step_m);
        self.params.corr_rad_per_m.map(|c| c * ds)
    }

    /// Nominal increment of the step from point i to i+1.
    pub fn nominal(&self, st: &TrackState) -> Joints {
        let ds_next = self.step_len(st.i + 1);
        if st.ds_last <= 1e-9 {
            return [0.0; N_JOINTS];
        }
        let ratio = (ds_next / st.ds_last).clamp(0.0, RATIO_MAX);
        st.dq_last.map(|d| d * ratio)
    }

    fn clip_limits(&self, q: &mut Joints) {
        for (j, spec) in self.task.robot.joints().iter().enumerate() {
            q[j] = q[j].clamp(spec.lower_rad, spec.upper_rad);
        }
    }

    /// The reference pose the step from `st` aims at (point i+1; the last point at the end).
    pub fn target(&self, st: &TrackState) -> &Isometry3<f64> {
        &self.task.targets[(st.i + 1).min(self.task.len() - 1)]
    }

    /// The observation at `st` (heading for point i+1).
    pub fn observe(&self, st: &TrackState) -> Vec<f32> {
        self.observe_towards(st, self.target(st))
    }

    /// The observation at `st` with `target` as the pose the step aims at (the goal; HER's
    /// relabelling writes what this gives for another goal, see [`PrintEnv`]'s `relabel`).
    pub fn observe_towards(&self, st: &TrackState, target: &Isometry3<f64>) -> Vec<f32> {
        let robot = &self.task.robot;
        let pose = robot.fk(&st.q, self.task.tcp);
        let nominal = self.nominal(st);
        let mut q_ah = st.q;
        for j in 0..N_JOINTS {
            q_ah[j] += nominal[j];
        }
        self.clip_limits(&mut q_ah);
        let ah = robot.fk(&q_ah, self.task.tcp);
        let bound = self.bound(st.i);
        let mut o: Vec<f32> = Vec::with_capacity(OBS_DIM);
        let p = pose.translation.vector;
        match self.params.observation {
            Observation::Absolute => {
                o.extend(((p - self.task.centroid_m) / 0.5).iter().map(|v| *v as f32))
            }
            Observation::Relative => o.extend([0.0f32; 3]),
        }
        let r = pose.rotation.to_rotation_matrix();
        let m = r.matrix();
        for c in 0..2 {
            for row in 0..3 {
                o.push(m[(row, c)] as f32);
            }
        }
        for input in goal_inputs(target, &pose, &ah) {
            o.extend(input.iter().map(|v| *v as f32));
        }
        o.extend(st.q.iter().map(|v| (v / std::f64::consts::PI) as f32));
        o.extend((0..N_JOINTS).map(|j| (nominal[j] / bound[j]) as f32));
        o.push((self.step_len(st.i + 1) * 1000.0 / 5.0) as f32);
        for v in &mut o {
            *v = v.clamp(-CLIP, CLIP);
        }
        o
    }

    /// Apply an action at `st`; returns the next state.
    pub fn advance(&self, st: &TrackState, action: &[f32]) -> TrackState {
        let nominal = self.nominal(st);
        let bound = self.bound(st.i);
        let mut q = st.q;
        for j in 0..N_JOINTS {
            let a = action.get(j).copied().unwrap_or(0.0).clamp(-1.0, 1.0) as f64;
            q[j] += nominal[j] + a * bound[j];
        }
        self.clip_limits(&mut q);
        let dq_last = std::array::from_fn(|j| q[j] - st.q[j]);
        TrackState {
            i: st.i + 1,
            q,
            dq_last,
            ds_last: self.step_len(st.i + 1),
        }
    }

    /// The action that takes `st` exactly to joints `q_next` (clipped to ±1): the expert's
    /// label.
    pub fn action_towards(&self, st: &TrackState, q_next: &Joints) -> Vec<f32> {
        let nominal = self.nominal(st);
        let bound = self.bound(st.i);
        (0..N_JOINTS)
            .map(|j| ((q_next[j] - st.q[j] - nominal[j]) / bound[j]).clamp(-1.0, 1.0) as f32)
            .collect()
    }

    /// Eq. 25 reward of being at `q` on point `i`, with the episode's path from `i0` to `i_end`.
    pub fn reward(&self, q: &Joints, i: usize, i0: usize, i_end: usize) -> (f32, f64, f64) {
        self.reward_at(&self.task.robot.fk(q, self.task.tcp), i, i0, i_end)
    }

    /// [`PrintMdp::reward`] with the TCP pose of the joints already at hand.
    pub fn reward_at(
        &self,
        pose: &Isometry3<f64>,
        i: usize,
        i0: usize,
        i_end: usize,
    ) -> (f32, f64, f64) {
        let (ep, ee) = pose_errors(pose, &self.task.targets[i]);
        let total = self.task.s_m[i_end] - self.task.s_m[i0];
        let c = if total > 0.0 {
            ((self.task.s_m[i] - self.task.s_m[i0]) / total).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let p = &self.params;
        let r = -(1.0
            + p.w_position_per_mm * ep
            + p.w_orientation_per_deg * ee
            + p.w_completion * (1.0 - c))
            .ln();
        (r as f32, ep, ee)
    }

    fn limit_reward(&self) -> f32 {
        let p = &self.params;
        -((1.0
            + p.w_position_per_mm * p.terminate_above_mm
            + p.w_orientation_per_deg * p.terminate_above_deg
            + p.w_completion)
            .ln() as f32)
    }
}

/// The printing environment (training windows over the reference path, or over several
/// parts: each episode then draws its part uniformly).
#[derive(Debug, Clone)]
pub struct PrintEnv {
    pub mdp: PrintMdp,
    /// The parts episodes are drawn from (`mdp.task` is the current one).
    tasks: Vec<Arc<PrintTask>>,
    rng: Rng,
    st: TrackState,
    i0: usize,
    i_end: usize,
    /// Errors of the last step (mm, deg), for logs.
    pub last_errors: (f64, f64),
}

impl PrintMdp {
    /// The expert's state at point `i` of `expert_q`: its joints, moving with its last step
    /// (when `moving` and i > 0), else at rest. Training starts, demonstrations and DAgger
    /// rollouts all begin from it.
    pub fn expert_state(&self, expert_q: &[Joints], i: usize, moving: bool) -> TrackState {
        let moving = moving && i > 0;
        TrackState {
            i,
            q: expert_q[i],
            dq_last: if moving {
                std::array::from_fn(|j| expert_q[i][j] - expert_q[i - 1][j])
            } else {
                [0.0; N_JOINTS]
            },
            ds_last: if moving { self.step_len(i) } else { 0.0 },
        }
    }

    /// Steps of a window for a `horizon` parameter (0 = the whole path) on this task.
    pub fn window_len(&self, horizon: usize) -> usize {
        let n = self.task.len();
        if horizon == 0 {
            n - 1
        } else {
            horizon.min(n - 1)
        }
    }

    /// The reference points that count as turns for `p_start_in_turns`: a step into them
    /// rotates the head by more than `turn_min_deg`, or (with `turn_min_correction` > 0 and
    /// expert joints in the task) the expert's correction into them exceeds
    /// `turn_min_correction` in some joint.
    pub fn turn_points(&self) -> Vec<usize> {
        let min_rad = self.params.turn_min_deg.to_radians();
        let min_corr = self.params.turn_min_correction;
        let expert = &self.task.expert_q;
        let by_correction = min_corr > 0.0 && expert.len() == self.task.len();
        (1..self.task.len())
            .filter(|&i| {
                self.task.rot_step_rad[i] > min_rad
                    || (by_correction
                        && self
                            .action_towards(&self.expert_state(expert, i - 1, true), &expert[i])
                            .iter()
                            .any(|a| f64::from(a.abs()) > min_corr))
            })
            .collect()
    }

    /// First index of a `h`-step window: uniform over the path, or — with probability
    /// `p_start_in_turns` — one that contains a turn (see [`PrintMdpParams::p_start_in_turns`]).
    /// Draws nothing extra from `rng` when that probability is 0.
    pub fn window_start(&self, h: usize, rng: &mut Rng) -> usize {
        let n = self.task.len();
        let p = self.params.p_start_in_turns;
        if p > 0.0 && rng.uniform() < p {
            let turns = self.turn_points();
            if !turns.is_empty() {
                let k = turns[rng.below(turns.len())];
                let back = rng.below(h);
                return k.saturating_sub(back).min(n - 1 - h);
            }
        }
        rng.below(n - h)
    }
}

impl PrintEnv {
    /// The task must hold expert joints (start states).
    pub fn new(task: Arc<PrintTask>, params: PrintMdpParams, seed: u64) -> Result<Self> {
        Self::with_tasks(vec![task], params, seed)
    }

    /// Episodes over several parts: each reset draws one uniformly (a part, not a point,
    /// is the unit, so a short part is trained as often as a long one). With one task
    /// nothing extra is drawn, so single-part runs keep their random streams.
    pub fn with_tasks(
        tasks: Vec<Arc<PrintTask>>,
        params: PrintMdpParams,
        seed: u64,
    ) -> Result<Self> {
        let Some(task) = tasks.first().cloned() else {
            return Err(RlError::Reference {
                reason: "the printing environment needs at least one part".into(),
            });
        };
        for t in &tasks {
            if t.expert_q.len() != t.len() {
                return Err(RlError::Expert { reason: "the printing environment needs expert joints for every reference point (start states)".into() });
            }
        }
        let st = TrackState {
            i: 0,
            q: task.expert_q[0],
            dq_last: [0.0; N_JOINTS],
            ds_last: 0.0,
        };
        Ok(PrintEnv {
            mdp: PrintMdp { task, params },
            tasks,
            rng: Rng::new(seed),
            st,
            i0: 0,
            i_end: 1,
            last_errors: (0.0, 0.0),
        })
    }

    pub fn state(&self) -> &TrackState {
        &self.st
    }

    /// Episode window [i0, i_end].
    pub fn window(&self) -> (usize, usize) {
        (self.i0, self.i_end)
    }
}

impl Env for PrintEnv {
    fn obs_dim(&self) -> usize {
        OBS_DIM
    }
    fn act_dim(&self) -> usize {
        N_JOINTS
    }
    fn name(&self) -> &str {
        "print"
    }

    fn reset(&mut self, seed: Option<u64>) -> Vec<f32> {
        if let Some(s) = seed {
            self.rng = Rng::new(s);
        }
        if self.tasks.len() > 1 {
            self.mdp.task = self.tasks[self.rng.below(self.tasks.len())].clone();
        }
        let h = self.mdp.window_len(self.mdp.params.horizon);
        let i0 = self.mdp.window_start(h, &mut self.rng);
        self.i0 = i0;
        self.i_end = i0 + h;
        let noise: Joints =
            std::array::from_fn(|_| self.mdp.params.start_noise_rad * self.rng.normal());
        let at_rest = i0 == 0 || self.rng.uniform() < self.mdp.params.p_start_at_rest;
        let mut st = self.mdp.expert_state(&self.mdp.task.expert_q, i0, !at_rest);
        for (v, e) in st.q.iter_mut().zip(noise) {
            *v += e;
        }
        self.st = st;
        self.mdp.observe(&self.st)
    }

    fn step(&mut self, action: &[f32]) -> Step {
        let desired_before = goal_vector(self.mdp.target(&self.st));
        let next = self.mdp.advance(&self.st, action);
        let tcp_in_base = self.mdp.task.robot.fk(&next.q, self.mdp.task.tcp);
        let (mut r, ep, ee) = self
            .mdp
            .reward_at(&tcp_in_base, next.i, self.i0, self.i_end);
        self.last_errors = (ep, ee);
        self.st = next;
        let terminated =
            ep > self.mdp.params.terminate_above_mm || ee > self.mdp.params.terminate_above_deg;
        if terminated {
            r += self.mdp.limit_reward() * (self.i_end - next.i) as f32;
        }
        let truncated = !terminated && next.i >= self.i_end;
        Step {
            obs: self.mdp.observe(&self.st),
            reward: r,
            terminated,
            truncated,
            success: truncated,
            achieved_goal: Some(goal_vector(&tcp_in_base)),
            desired_goals: Some([desired_before, goal_vector(self.mdp.target(&next))]),
        }
    }

    /// HER: the goal is the pose the step aims at, as [`goal_vector`] writes it; the four
    /// goal inputs of the observation (D_t and AH_t: the goal relative to the TCP pose and
    /// to the nominal pose) are written anew for `goal` from what they say about `desired`,
    /// the goal they hold now, exactly as [`PrintMdp::observe_towards`] computes them (to
    /// f32 rounding). Refused where one of them was clipped (it then no longer tells where
    /// the TCP or the nominal pose is) or a goal is not a pose.
    fn relabel(&self, obs: &mut [f32], desired: Option<&[f32]>, goal: &[f32]) -> bool {
        let (Some(desired), Some(goal)) = (desired.and_then(goal_pose), goal_pose(goal)) else {
            return false;
        };
        if obs.len() != OBS_DIM
            || obs[GOAL_INPUTS]
                .iter()
                .any(|v| !v.is_finite() || v.abs() >= CLIP)
        {
            return false;
        }
        let v = |k: usize| Vector3::new(obs[k] as f64, obs[k + 1] as f64, obs[k + 2] as f64);
        // the pose the inputs at `k` (position, then rotation) are relative to, inverting
        // `goal_inputs` with its scales
        let origin = |k: usize, mm: f64, deg: f64| {
            let p = desired.translation.vector - v(k) * mm / 1000.0;
            let r = UnitQuaternion::from_scaled_axis(v(k + 3) * deg.to_radians()).inverse()
                * desired.rotation;
            Isometry3::from_parts(p.into(), r)
        };
        let tcp = origin(GOAL_INPUTS.start, D_MM, D_DEG);
        let ah = origin(GOAL_INPUTS.start + 6, AH_MM, AH_DEG);
        for (k, input) in goal_inputs(&goal, &tcp, &ah).iter().enumerate() {
            for (c, value) in input.iter().enumerate() {
                obs[GOAL_INPUTS.start + 3 * k + c] = (*value as f32).clamp(-CLIP, CLIP);
            }
        }
        true
    }

    /// Eq. 25 at `achieved` with `goal` as the step's reference pose, without the completion
    /// term: a relabelled goal is no point of the path, so it has no completed fraction.
    fn goal_reward(&self, achieved: &[f32], goal: &[f32]) -> Option<f32> {
        let (achieved, goal) = (goal_pose(achieved)?, goal_pose(goal)?);
        let (ep, ee) = pose_errors(&achieved, &goal);
        let p = &self.mdp.params;
        Some(-((1.0 + p.w_position_per_mm * ep + p.w_orientation_per_deg * ee).ln() as f32))
    }
}

/// Where the goal sits in the observation: D_t (position, rotation) then AH_t (position,
/// rotation), three values each.
const GOAL_INPUTS: std::ops::Range<usize> = 9..21;

/// The scales of the goal inputs: D_t per 5 mm and 5°, AH_t per 1 mm and 0.1°.
const D_MM: f64 = 5.0;
const D_DEG: f64 = 5.0;
const AH_MM: f64 = 1.0;
const AH_DEG: f64 = 0.1;

/// The goal inputs of the observation, unclipped: the `target` pose relative to the TCP
/// pose `tcp` (D_t, position and rotation vector) and to the nominal pose `ah` (AH_t), in
/// the units of [`D_MM`], [`D_DEG`], [`AH_MM`], [`AH_DEG`].
fn goal_inputs(
    target: &Isometry3<f64>,
    tcp: &Isometry3<f64>,
    ah: &Isometry3<f64>,
) -> [Vector3<f64>; 4] {
    let pd = target.translation.vector;
    let rot = |from: &Isometry3<f64>, deg: f64| {
        (target.rotation * from.rotation.inverse())
            .scaled_axis()
            .map(|v| v.to_degrees() / deg)
    };
    [
        (pd - tcp.translation.vector) * 1000.0 / D_MM,
        rot(tcp, D_DEG),
        (pd - ah.translation.vector) * 1000.0 / AH_MM,
        rot(ah, AH_DEG),
    ]
}

/// A pose in `base_link` as a goal vector (HER): position (m) then the unit quaternion
/// (i, j, k, w).
pub fn goal_vector(pose: &Isometry3<f64>) -> Vec<f32> {
    let t = pose.translation.vector;
    let q = pose.rotation.coords;
    vec![
        t.x as f32, t.y as f32, t.z as f32, q.x as f32, q.y as f32, q.z as f32, q.w as f32,
    ]
}

/// The pose of a goal vector ([`goal_vector`]): `None` unless it has 7 finite values and a
/// quaternion of unit length (to f32 rounding).
fn goal_pose(g: &[f32]) -> Option<Isometry3<f64>> {
    let [x, y, z, i, j, k, w] = *g else {
        return None;
    };
    let q = nalgebra::Quaternion::new(w as f64, i as f64, j as f64, k as f64);
    if !g.iter().all(|v| v.is_finite()) || (q.norm() - 1.0).abs() > 1e-5 {
        return None;
    }
    Some(Isometry3::from_parts(
        nalgebra::Translation3::new(x as f64, y as f64, z as f64),
        UnitQuaternion::new_normalize(q),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn task(n: usize) -> PrintTask {
        let (robot, tcp) = crate::testing::robot();
        let (reference, traj) = crate::testing::synthetic_path(&robot, tcp, n);
        PrintTask::new(robot, tcp, &reference, Some(&traj)).unwrap()
    }

    #[test]
    fn the_relative_observation_does_not_name_the_part() {
        let a = task(50);
        // the same points seen as part of a part elsewhere: only the centroid differs
        let mut b = a.clone();
        b.centroid_m += Vector3::new(0.7, -0.4, 0.2);
        let obs = |t: &PrintTask, observation| {
            let mdp = PrintMdp {
                task: Arc::new(t.clone()),
                params: PrintMdpParams {
                    observation,
                    ..PrintMdpParams::default()
                },
            };
            mdp.observe(&mdp.expert_state(&t.expert_q, 10, true))
        };
        let (ra, rb) = (
            obs(&a, Observation::Relative),
            obs(&b, Observation::Relative),
        );
        assert_eq!(ra, rb);
        assert_eq!(&ra[..3], &[0.0; 3]);
        let (aa, ab) = (
            obs(&a, Observation::Absolute),
            obs(&b, Observation::Absolute),
        );
        assert_ne!(aa[..3], ab[..3]);
        // everything else is the same in both forms
        assert_eq!(aa[3..], ra[3..]);
    }

    #[test]
    fn a_corpus_environment_draws_every_part() {
        let parts = vec![Arc::new(task(40)), Arc::new(task(90))];
        let mut env = PrintEnv::with_tasks(parts, PrintMdpParams::default(), 3).unwrap();
        let mut seen = std::collections::BTreeSet::new();
        for _ in 0..40 {
            env.reset(None);
            seen.insert(env.mdp.task.len());
            let (i0, i_end) = env.window();
            assert!(i_end < env.mdp.task.len() && i0 < i_end);
        }
        assert_eq!(seen.into_iter().collect::<Vec<_>>(), [40, 90]);
        let e = PrintEnv::with_tasks(Vec::new(), PrintMdpParams::default(), 3).unwrap_err();
        assert!(e.to_string().contains("at least one part"), "{e}");
    }

    #[test]
    fn one_part_draws_what_it_always_drew() {
        let t = Arc::new(task(60));
        let mut one = PrintEnv::new(t.clone(), PrintMdpParams::default(), 5).unwrap();
        let mut list = PrintEnv::with_tasks(vec![t], PrintMdpParams::default(), 5).unwrap();
        for _ in 0..10 {
            assert_eq!(one.reset(None), list.reset(None));
            assert_eq!(one.window(), list.window());
        }
    }

    /// HER's relabelling writes the observation that [`PrintMdp::observe_towards`] gives
    /// for the new goal, from the observation alone and the goal it held.
    #[test]
    fn relabelling_a_step_towards_another_goal_matches_observing_it() {
        let mut env = PrintEnv::new(Arc::new(task(60)), PrintMdpParams::default(), 7).unwrap();
        let obs0 = env.reset(None);
        let st0 = *env.state();
        // a step with some correction: the nominal and the TCP pose both off the path
        let step = env.step(&[0.3, -0.2, 0.1, 0.4, -0.5, 0.2]);
        let st1 = *env.state();
        let [before, after] = step
            .desired_goals
            .clone()
            .expect("the printing MDP reports its goals");
        let achieved = step.achieved_goal.clone().expect("and what it reached");
        let mdp = &env.mdp;
        assert_eq!(before, goal_vector(mdp.target(&st0)));
        let close = |a: &[f32], b: &[f32], what: &str| {
            for (k, (x, y)) in a.iter().zip(b).enumerate() {
                assert!((x - y).abs() < 2e-3, "{what}: input {k}: {x} vs {y}");
            }
        };
        // relabelled with the goal it holds: unchanged
        let mut same = obs0.clone();
        assert!(env.relabel(&mut same, Some(&before), &before));
        close(&same, &obs0, "own goal");
        // with a pose further along the path, and with the pose the step reached
        for g in [goal_vector(&mdp.task.targets[9]), achieved.clone()] {
            let pose = goal_pose(&g).unwrap();
            let (mut o, mut no) = (obs0.clone(), step.obs.clone());
            assert!(env.relabel(&mut o, Some(&before), &g));
            assert!(env.relabel(&mut no, Some(&after), &g));
            close(&o, &mdp.observe_towards(&st0, &pose), "obs");
            close(&no, &mdp.observe_towards(&st1, &pose), "next obs");
        }
        // the goal reached is worth Eq. 25's best, a goal away from it less
        let r_own = env.goal_reward(&achieved, &achieved).unwrap();
        assert!(r_own.abs() < 1e-5, "{r_own}");
        let r_far = env
            .goal_reward(&achieved, &goal_vector(&mdp.task.targets[30]))
            .unwrap();
        assert!(r_far < -1.0, "{r_far}");
        // refused: not a pose, no goal to read from, a clipped goal input
        assert!(!env.relabel(&mut obs0.clone(), Some(&before), &[0.0; 7]));
        assert!(!env.relabel(&mut obs0.clone(), None, &before));
        let mut clipped = obs0.clone();
        clipped[16] = CLIP;
        assert!(!env.relabel(&mut clipped, Some(&before), &before));
    }
}
