//! The algorithm comparison of the paper (Table 3, Figs. 7 and 9; issue 21 item 5): several
//! seeds per algorithm on one budget, summarised as mean ± standard deviation across seeds.
//!
//! Choices, written down here because the paper does not give them:
//! - "Final reward" (Table 3) is the mean training-episode reward over each run's last
//!   [`LAST_EPISODES`] episodes, then mean ± sample standard deviation (n − 1) over the seeds.
//! - "Episodes to threshold" is the first episode at which the moving average of the episode
//!   reward over [`THRESHOLD_WINDOW`] episodes reaches the environment's threshold:
//!   [`REACHER_REWARD_THRESHOLD`] (a fifth of the 50 steps inside the 0.05 m tolerance;
//!   reward 1 per step inside) and [`PRINT_REWARD_THRESHOLD`] (a 64-step window whose points
//!   average the Eq. 25 cost of 1 mm + 0 ° or 0 mm + 1 °: −64 ln 2). The paper's own threshold
//!   (−10, printing) is on its episode length and weights, which it does not give. Both were
//!   fixed before the comparison runs, not chosen on them; seeds that never reach the
//!   threshold are counted, not averaged.
//! - The curves' band: each seed's reward is smoothed by a moving average first, then mean ±
//!   standard deviation across the seeds at each episode that every seed reached.

use std::path::Path;

use crate::error::{Result, RlError};
use crate::train::{moving_average, parse_csv_rows};

/// Episodes at the end of a run whose mean is its final reward (Table 3).
pub const LAST_EPISODES: usize = 100;
/// The moving average of the threshold, episodes.
pub const THRESHOLD_WINDOW: usize = 20;
/// Reacher: episode reward (steps inside the tolerance) at which it counts as learnt.
pub const REACHER_REWARD_THRESHOLD: f64 = 10.0;
/// Printing: episode reward at which it counts as learnt (−64 ln 2).
pub const PRINT_REWARD_THRESHOLD: f64 = -44.361_419_555_836_5;

/// One row of a run's `rewards.csv` (`uv_rl::train::append_csv`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogRow {
    pub episode: usize,
    pub reward: f64,
    /// Mean length of the episodes of the row (a row can stand for several, as in a log
    /// thinned for shipping).
    pub length: f64,
    /// Their success rate, 0–1 (one episode: 0 or 1).
    pub success: f64,
    pub env_steps: u64,
    pub wall_s: f64,
}

/// One row of a printing run's `eval.csv` (whole-path evaluations during training).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalRow {
    pub episode: usize,
    pub env_steps: u64,
    pub max_error_mm: f64,
    pub print_max_error_mm: f64,
}

/// Read every column of a run's `rewards.csv`; episodes must increase from row to row (a
/// log with repeated episodes, e.g. of a resume that did not drop them, is refused).
pub fn read_log(path: &Path) -> Result<Vec<LogRow>> {
    let rows = parse_csv_rows(
        path,
        "episode,reward,length,success,env_steps,wall_s,...",
        6,
        |c| {
            Some(LogRow {
                episode: c[0].parse().ok()?,
                reward: c[1].parse().ok()?,
                length: c[2].parse().ok()?,
                success: c[3].parse().ok()?,
                env_steps: c[4].parse().ok()?,
                wall_s: c[5].parse().ok()?,
            })
        },
    )?;
    if let Some(k) = (1..rows.len()).find(|&k| rows[k].episode <= rows[k - 1].episode) {
        return Err(RlError::Params {
            file: path.display().to_string(),
            reason: format!(
                "line {}: episode {} does not follow episode {}",
                k + 2,
                rows[k].episode,
                rows[k - 1].episode
            ),
        });
    }
    Ok(rows)
}

/// Read a printing run's `eval.csv`.
pub fn read_eval(path: &Path) -> Result<Vec<EvalRow>> {
    parse_csv_rows(
        path,
        "episode,env_steps,wall_s,max_error_mm,print_max_error_mm,...",
        5,
        |c| {
            Some(EvalRow {
                episode: c[0].parse().ok()?,
                env_steps: c[1].parse().ok()?,
                max_error_mm: c[3].parse().ok()?,
                print_max_error_mm: c[4].parse().ok()?,
            })
        },
    )
}

/// Mean and sample standard deviation (n − 1; 0 for one value) of `x`; `None` when empty.
pub fn mean_std(x: &[f64]) -> Option<(f64, f64)> {
    if x.is_empty() {
        return None;
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = if x.len() > 1 {
        x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    Some((mean, var.sqrt()))
}

/// One seed's run, summarised.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SeedSummary {
    pub episodes: usize,
    pub env_steps: u64,
    pub wall_s: f64,
    /// Mean reward over the last [`LAST_EPISODES`] episodes.
    pub final_reward: f64,
    /// Success rate over the last [`LAST_EPISODES`] episodes (0–1).
    pub final_success: f64,
    /// The first episode at which the reward threshold held; `None` if it never did.
    pub episodes_to_threshold: Option<usize>,
    /// The highest [`THRESHOLD_WINDOW`]-episode mean reward of the run (over whole windows;
    /// the whole run where it is shorter) and the episode it ended at: a run can learn and
    /// lose it again, which the final reward does not show.
    pub peak_reward: (f64, usize),
    /// The last whole-path evaluation (printing runs): max error over all points and over
    /// the print points, mm.
    pub last_eval_mm: Option<(f64, f64)>,
    /// The run's final policy planned over the whole part (printing runs; filled in by the
    /// caller from `uv_print evaluate --json`): max error over all points and over the print
    /// points, mm.
    pub final_policy_mm: Option<(f64, f64)>,
}

/// Summarise one run's log (and its evaluations, if any) against a reward `threshold`;
/// `None` for an empty log.
pub fn summarize_seed(rows: &[LogRow], evals: &[EvalRow], threshold: f64) -> Option<SeedSummary> {
    let last = rows.last()?;
    let tail = &rows[rows.len().saturating_sub(LAST_EPISODES)..];
    let n = tail.len() as f64;
    let rewards: Vec<f64> = rows.iter().map(|r| r.reward).collect();
    let avg = moving_average(&rewards, THRESHOLD_WINDOW);
    let whole = || {
        avg.iter()
            .zip(rows)
            .skip((THRESHOLD_WINDOW - 1).min(rows.len() - 1))
    };
    let reached = whole()
        .find(|(avg, _)| **avg >= threshold)
        .map(|(_, r)| r.episode);
    let peak_reward = whole()
        .fold(None::<(f64, usize)>, |best, (a, r)| match best {
            Some((b, _)) if b >= *a => best,
            _ => Some((*a, r.episode)),
        })
        .unwrap_or((f64::NAN, last.episode));
    Some(SeedSummary {
        episodes: last.episode,
        env_steps: last.env_steps,
        wall_s: last.wall_s,
        final_reward: tail.iter().map(|r| r.reward).sum::<f64>() / n,
        final_success: tail.iter().map(|r| r.success).sum::<f64>() / n,
        episodes_to_threshold: reached,
        peak_reward,
        last_eval_mm: evals.last().map(|e| (e.max_error_mm, e.print_max_error_mm)),
        final_policy_mm: None,
    })
}

/// Mean ± standard deviation across seeds of each summary figure.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AlgoSummary {
    pub seeds: usize,
    pub final_reward: (f64, f64),
    pub final_success: (f64, f64),
    /// Over the seeds that reached the threshold, with their count.
    pub episodes_to_threshold: Option<(f64, f64)>,
    pub reached: usize,
    /// The seeds' peak moving-average rewards, and the episodes they ended at.
    pub peak_reward: (f64, f64),
    pub peak_episode: (f64, f64),
    pub env_steps: (f64, f64),
    pub wall_s: (f64, f64),
    pub last_eval_max_mm: Option<(f64, f64)>,
    pub last_eval_print_mm: Option<(f64, f64)>,
    /// Over the seeds whose final policy was evaluated.
    pub final_policy_max_mm: Option<(f64, f64)>,
    pub final_policy_print_mm: Option<(f64, f64)>,
}

/// Summarise the seeds of one algorithm; `None` for no seeds.
pub fn summarize_algo(seeds: &[SeedSummary]) -> Option<AlgoSummary> {
    let of = |f: &dyn Fn(&SeedSummary) -> f64| -> Option<(f64, f64)> {
        mean_std(&seeds.iter().map(f).collect::<Vec<_>>())
    };
    let reached: Vec<f64> = seeds
        .iter()
        .filter_map(|s| s.episodes_to_threshold.map(|e| e as f64))
        .collect();
    let evals: Vec<(f64, f64)> = seeds.iter().filter_map(|s| s.last_eval_mm).collect();
    let finals: Vec<(f64, f64)> = seeds.iter().filter_map(|s| s.final_policy_mm).collect();
    Some(AlgoSummary {
        seeds: seeds.len(),
        final_reward: of(&|s| s.final_reward)?,
        final_success: of(&|s| s.final_success)?,
        episodes_to_threshold: mean_std(&reached),
        reached: reached.len(),
        peak_reward: of(&|s| s.peak_reward.0)?,
        peak_episode: of(&|s| s.peak_reward.1 as f64)?,
        env_steps: of(&|s| s.env_steps as f64)?,
        wall_s: of(&|s| s.wall_s)?,
        last_eval_max_mm: mean_std(&evals.iter().map(|e| e.0).collect::<Vec<_>>()),
        last_eval_print_mm: mean_std(&evals.iter().map(|e| e.1).collect::<Vec<_>>()),
        final_policy_max_mm: mean_std(&finals.iter().map(|e| e.0).collect::<Vec<_>>()),
        final_policy_print_mm: mean_std(&finals.iter().map(|e| e.1).collect::<Vec<_>>()),
    })
}

/// The band of one algorithm: at each episode every seed reached, the mean and standard
/// deviation across seeds of their `window`-episode moving averages.
pub fn band(runs: &[Vec<LogRow>], window: usize) -> Vec<(usize, f64, f64)> {
    let smoothed: Vec<Vec<f64>> = runs
        .iter()
        .map(|r| moving_average(&r.iter().map(|x| x.reward).collect::<Vec<_>>(), window))
        .collect();
    let len = smoothed.iter().map(Vec::len).min().unwrap_or(0);
    (0..len)
        .filter_map(|i| {
            let at: Vec<f64> = smoothed.iter().map(|s| s[i]).collect();
            let (m, s) = mean_std(&at)?;
            Some((runs[0][i].episode, m, s))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(reward: &[f64]) -> Vec<LogRow> {
        reward
            .iter()
            .enumerate()
            .map(|(i, r)| LogRow {
                episode: i + 1,
                reward: *r,
                length: 50.0,
                success: if *r > 0.0 { 1.0 } else { 0.0 },
                env_steps: 50 * (i as u64 + 1),
                wall_s: i as f64,
            })
            .collect()
    }

    #[test]
    fn mean_std_is_the_sample_deviation() {
        let (m, s) = mean_std(&[1.0, 2.0, 3.0]).unwrap();
        assert!((m - 2.0).abs() < 1e-12 && (s - 1.0).abs() < 1e-12);
        assert_eq!(mean_std(&[4.0]), Some((4.0, 0.0)));
        assert_eq!(mean_std(&[]), None);
    }

    #[test]
    fn the_threshold_is_the_first_full_window_whose_mean_reaches_it() {
        // 19 episodes at 20 then zeros: the first 20-episode mean, at episode 20, is 19
        let mut r = vec![20.0; 19];
        r.extend([0.0; 30]);
        let s = summarize_seed(&rows(&r), &[], 19.0).unwrap();
        assert_eq!(s.episodes_to_threshold, Some(20));
        assert_eq!(s.peak_reward, (19.0, 20));
        // a short early burst does not count before a whole window exists
        let mut burst = vec![200.0; 5];
        burst.extend([0.0; 30]);
        let s = summarize_seed(&rows(&burst), &[], 60.0).unwrap();
        assert_eq!(s.episodes_to_threshold, None);
        assert_eq!(
            summarize_seed(&rows(&burst), &[], 50.0)
                .unwrap()
                .episodes_to_threshold,
            Some(20)
        );
    }

    #[test]
    fn the_final_figures_use_the_last_episodes_only() {
        let mut r = vec![-1.0; 300];
        for v in r.iter_mut().skip(250) {
            *v = 1.0;
        }
        let evals = [EvalRow {
            episode: 300,
            env_steps: 15_000,
            max_error_mm: 3.0,
            print_max_error_mm: 0.5,
        }];
        let sum = summarize_seed(&rows(&r), &evals, 100.0).unwrap();
        assert_eq!(sum.episodes, 300);
        assert!((sum.final_success - 0.5).abs() < 1e-12);
        assert!(sum.final_reward.abs() < 1e-12);
        assert_eq!(sum.episodes_to_threshold, None);
        assert_eq!(sum.last_eval_mm, Some((3.0, 0.5)));
        let algo = summarize_algo(&[sum.clone(), sum]).unwrap();
        assert_eq!(algo.seeds, 2);
        assert_eq!(algo.final_success, (0.5, 0.0));
        assert_eq!(algo.reached, 0);
        assert_eq!(algo.episodes_to_threshold, None);
        assert_eq!(algo.last_eval_print_mm, Some((0.5, 0.0)));
    }

    #[test]
    fn the_band_spans_the_episodes_every_seed_reached() {
        let a = rows(&[1.0; 10]);
        let b = rows(&[-1.0; 8]);
        let band = band(&[a, b], 1);
        assert_eq!(band.len(), 8);
        let (e, m, s) = band[0];
        assert_eq!(e, 1);
        assert!(m.abs() < 1e-12 && (s - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn a_malformed_log_names_its_line() {
        let dir = std::env::temp_dir().join(format!("uv_rl_compare_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("rewards.csv");
        std::fs::write(
            &p,
            "episode,reward,length,success,env_steps,wall_s\n1,0.5,50,1,50,0.1\n2,x,50,0,100,0.2\n",
        )
        .unwrap();
        let e = read_log(&p).unwrap_err().to_string();
        assert!(e.contains("line 3"), "{e}");
        std::fs::write(
            &p,
            "episode,reward,length,success,env_steps,wall_s\n1,0.5,50,1,50,0.1\n2,0.5,50,1,100,0.2\n2,0.5,50,1,100,0.2\n",
        )
        .unwrap();
        let e = read_log(&p).unwrap_err().to_string();
        assert!(
            e.contains("line 4: episode 2 does not follow episode 2"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
