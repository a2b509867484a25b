//! Reacher (paper §5.3): the KR210 moves its TCP from a fixed start to a random target.
//!
//! **Start pose.** The paper starts from [0, −90, 90, −90, 90, 0]°, a UR-style home (UR:
//! shoulder −90 lifts the upper arm vertical, elbow 90 brings the forearm horizontal,
//! wrist-1 −90 and wrist-2 90 turn the tool to point down). On the KR210's KUKA-native
//! joints the same posture is A1..A6 = [0, −90, 90, 0, 90, 0]: A2 = −90 (upper arm
//! vertical) and A3 = +90 (forearm horizontal) carry over unchanged; the inline wrist has
//! no "wrist-1 = −90" offset, so A4 = 0, and A5 = 90 points the flange (and the print
//! head's z) straight down, as the UR wrist-2 = 90 does (checked in the tests:
//! tcp z ≈ −base z). The default robot home of this project uses A5 = 45 instead.
//!
//! **Targets.** FK of the start plus a uniform offset per joint within ±`target_offset_deg`
//! (so every target is reachable inside the limits).
//!
//! **Observation** (15 values): q/π (6), TCP position / 2 m (3), target / 2 m (3),
//! (target − TCP) / 0.5 m (3). **Action**: Δq = a ⊙ `max_step_rad`, then clipped to the
//! joint limits. **Reward** (sparse, as the paper's HER discussion implies): 1 when the TCP
//! is within `tolerance_m` of the target after the step, else 0. **Success**: inside for
//! `hold_steps` consecutive steps. Episodes last `episode_steps` (50) steps and are
//! truncated, never terminated.

use std::sync::Arc;

use nalgebra::Vector3;
use uv_kinematics::{FrameId, Joints, Robot, N_JOINTS};

use super::{Env, Step};
use crate::params::ReacherParams;
use crate::rng::Rng;

pub const OBS_DIM: usize = 15;

/// The Reacher environment.
#[derive(Debug, Clone)]
pub struct ReacherEnv {
    robot: Arc<Robot>,
    tcp: FrameId,
    pub(crate) params: ReacherParams,
    rng: Rng,
    pub(crate) q: Joints,
    pub(crate) q_goal: Joints,
    pub(crate) goal: Vector3<f64>,
    t: usize,
    inside_run: usize,
    success: bool,
}

impl ReacherEnv {
    pub fn new(robot: Arc<Robot>, tcp: FrameId, params: ReacherParams, seed: u64) -> Self {
        let q0 = params.start_deg.map(f64::to_radians);
        let goal = robot.fk(&q0, tcp).translation.vector;
        ReacherEnv {
            robot,
            tcp,
            params,
            rng: Rng::new(seed),
            q: q0,
            q_goal: q0,
            goal,
            t: 0,
            inside_run: 0,
            success: false,
        }
    }

    pub fn start_rad(&self) -> Joints {
        self.params.start_deg.map(f64::to_radians)
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    pub fn tcp_position(&self, q: &Joints) -> Vector3<f64> {
        self.robot.fk(q, self.tcp).translation.vector
    }

    pub(crate) fn observe(&self, q: &Joints, goal: &Vector3<f64>) -> Vec<f32> {
        let p = self.tcp_position(q);
        let mut o = Vec::with_capacity(OBS_DIM);
        o.extend(q.iter().map(|v| (v / std::f64::consts::PI) as f32));
        o.extend(p.iter().map(|v| (v / 2.0) as f32));
        o.extend(goal.iter().map(|v| (v / 2.0) as f32));
        o.extend((goal - p).iter().map(|v| (v / 0.5) as f32));
        o
    }

    /// Joint increment of an action (clipped to ±1), rad.
    pub fn action_to_dq(&self, a: &[f32]) -> Joints {
        std::array::from_fn(|j| {
            a.get(j).copied().unwrap_or(0.0).clamp(-1.0, 1.0) as f64 * self.params.max_step_rad[j]
        })
    }

    pub(crate) fn clip_to_limits(&self, q: &mut Joints) {
        for (j, spec) in self.robot.joints().iter().enumerate() {
            q[j] = q[j].clamp(spec.lower_rad, spec.upper_rad);
        }
    }
}

impl Env for ReacherEnv {
    fn obs_dim(&self) -> usize {
        OBS_DIM
    }
    fn act_dim(&self) -> usize {
        N_JOINTS
    }
    fn name(&self) -> &str {
        "reacher"
    }

    fn reset(&mut self, seed: Option<u64>) -> Vec<f32> {
        if let Some(s) = seed {
            self.rng = Rng::new(s);
        }
        let q0 = self.start_rad();
        let mut qg = q0;
        for j in 0..N_JOINTS {
            let d = self.params.target_offset_deg[j].to_radians();
            qg[j] += self.rng.range(-d, d);
        }
        self.clip_to_limits(&mut qg);
        self.q = q0;
        self.q_goal = qg;
        self.goal = self.tcp_position(&qg);
        self.t = 0;
        self.inside_run = 0;
        self.success = false;
        self.observe(&self.q, &self.goal)
    }

    fn step(&mut self, action: &[f32]) -> Step {
        let dq = self.action_to_dq(action);
        let mut q = self.q;
        for j in 0..N_JOINTS {
            q[j] += dq[j];
        }
        self.clip_to_limits(&mut q);
        self.q = q;
        self.t += 1;
        let p = self.tcp_position(&q);
        let inside = (p - self.goal).norm() < self.params.tolerance_m;
        self.inside_run = if inside { self.inside_run + 1 } else { 0 };
        if self.inside_run >= self.params.hold_steps {
            self.success = true;
        }
        Step {
            obs: self.observe(&q, &self.goal),
            reward: if inside { 1.0 } else { 0.0 },
            terminated: false,
            truncated: self.t >= self.params.episode_steps,
            success: self.success,
            achieved_goal: Some(p.iter().map(|v| *v as f32).collect()),
            desired_goals: None,
        }
    }

    fn relabel(&self, obs: &mut [f32], _desired: Option<&[f32]>, goal: &[f32]) -> bool {
        if obs.len() != OBS_DIM || goal.len() != 3 {
            return false;
        }
        for i in 0..3 {
            let p = obs[6 + i] as f64 * 2.0;
            obs[9 + i] = (goal[i] as f64 / 2.0) as f32;
            obs[12 + i] = ((goal[i] as f64 - p) / 0.5) as f32;
        }
        true
    }

    fn goal_reward(&self, achieved: &[f32], goal: &[f32]) -> Option<f32> {
        let d2: f64 = achieved
            .iter()
            .zip(goal)
            .map(|(a, g)| (*a as f64 - *g as f64).powi(2))
            .sum();
        Some(if d2.sqrt() < self.params.tolerance_m {
            1.0
        } else {
            0.0
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn start_pose_points_the_head_down_and_relabelling_matches_observe() {
        let robot = uv_kinematics::load_robot(uv_kinematics::default_robot_params_path()).unwrap();
        let tcp = robot.frame("tcp").unwrap();
        let mut env = ReacherEnv::new(Arc::new(robot), tcp, ReacherParams::default(), 1);
        let q0 = env.start_rad();
        let pose = env.robot().fk(&q0, tcp);
        let z = pose.rotation * Vector3::z();
        assert!(z.z < -0.999, "tcp z = {z:?}");
        let o = env.reset(Some(4));
        let mut o2 = env.observe(&env.q, &Vector3::new(1.0, 0.5, 0.3));
        let g = env.goal.map(|v| v as f32);
        assert!(env.relabel(&mut o2, None, g.as_slice()));
        for (a, b) in o.iter().zip(&o2) {
            assert!((a - b).abs() < 1e-5);
        }
    }
}
