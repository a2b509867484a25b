// Shared by the examples: tiny argument parsing and the sample limits.
#![allow(dead_code)]

use anyhow::{anyhow, Context as _};
use uv_rsi::{JointLimits, StreamPoint, Trajectory};

pub const HOME_DEG: [f64; 6] = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0];

pub fn kr210() -> anyhow::Result<JointLimits> {
    serde_json::from_str(include_str!("../../config/kr210_r2700_2_limits.json"))
        .context("sample limits")
}

/// `--name value` from the command line, parsed, or `default`.
pub fn arg<T: std::str::FromStr>(name: &str, default: T) -> anyhow::Result<T> {
    let args: Vec<String> = std::env::args().collect();
    match args.iter().position(|a| a == name) {
        None => Ok(default),
        Some(i) => args
            .get(i + 1)
            .ok_or_else(|| anyhow!("{name} needs a value"))?
            .parse()
            .map_err(|_| anyhow!("{name}: cannot parse {:?}", args.get(i + 1))),
    }
}

pub fn flag(name: &str) -> bool {
    std::env::args().any(|a| a == name)
}

/// Six comma-separated degrees.
pub fn pose(text: &str) -> anyhow::Result<[f64; 6]> {
    let v: Vec<f64> = text
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| anyhow!("pose: {s:?} is not a number"))
        })
        .collect::<Result<_, _>>()?;
    v.try_into()
        .map_err(|_| anyhow!("pose needs six comma-separated values"))
}

/// A smooth back-and-forth on every axis: home + Δ·(1 − cos(2πt/P))/2 for whole periods P,
/// starting and ending at rest. Sampled every 4 ms.
pub fn waves(duration_s: f64, period_s: f64, delta_deg: f64) -> Trajectory {
    let periods = (duration_s / period_s).floor().max(1.0);
    let total_s = periods * period_s;
    let n = (total_s / 0.004).round() as usize;
    let points = (0..=n)
        .map(|k| {
            let t = k as f64 * 0.004;
            let s = (1.0 - (2.0 * std::f64::consts::PI * t / period_s).cos()) / 2.0;
            StreamPoint {
                t_s: t,
                q_rad: std::array::from_fn(|i| (HOME_DEG[i] + delta_deg * s).to_radians()),
                qd_rad_s: None,
            }
        })
        .collect();
    Trajectory { points }
}
