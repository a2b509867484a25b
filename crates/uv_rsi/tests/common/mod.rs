//! Helpers shared by the integration tests.
#![allow(dead_code)]

use uv_rsi::{JointLimits, StreamPoint, Trajectory};

pub const HOME_DEG: [f64; 6] = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0];

pub fn kr210() -> JointLimits {
    serde_json::from_str(include_str!("../../config/kr210_r2700_2_limits.json"))
        .expect("the sample limits parse")
}

/// Raised-cosine move from `from_deg` by `delta_deg` over `duration_s`, sampled every `dt_s`.
pub fn cosine(from_deg: [f64; 6], delta_deg: [f64; 6], duration_s: f64, dt_s: f64) -> Trajectory {
    let n = (duration_s / dt_s).ceil() as usize;
    let points = (0..=n)
        .map(|k| {
            let t = (k as f64 * dt_s).min(duration_s);
            let s = (1.0 - (std::f64::consts::PI * t / duration_s).cos()) / 2.0;
            StreamPoint {
                t_s: t,
                q_rad: std::array::from_fn(|i| (from_deg[i] + delta_deg[i] * s).to_radians()),
                qd_rad_s: None,
            }
        })
        .collect();
    Trajectory { points }
}

/// Real-time runs share 2 cores with whatever else the host does. A run is *clean* when it
/// had no late replies. When it was not clean but the host visibly starved the simulator (its
/// clock thread woke ≥ 1 ms after a send time, which no session bug can cause), the late
/// count says little about the session; such a run is *starved*. Anything else (late replies
/// while the simulator kept time) is a failure of the session.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    Clean,
    Starved,
    Failed,
}

pub fn judge(late: u64, sim_lag_us: u64) -> Verdict {
    if late == 0 {
        Verdict::Clean
    } else if sim_lag_us >= 1_000 {
        Verdict::Starved
    } else {
        Verdict::Failed
    }
}

/// Run `attempt` up to three times until it is clean; panics on a failed run, and accepts a
/// starved last run with a warning.
pub fn retry_real_time(mut attempt: impl FnMut() -> (Verdict, String)) {
    for i in 1..=3 {
        let (verdict, evidence) = attempt();
        match verdict {
            Verdict::Clean => return,
            Verdict::Failed => panic!("late replies without host starvation: {evidence}"),
            Verdict::Starved if i < 3 => {
                eprintln!("attempt {i} starved by the host, retrying: {evidence}")
            }
            Verdict::Starved => {
                eprintln!("warning: every attempt was starved by the host; last: {evidence}")
            }
        }
    }
}
