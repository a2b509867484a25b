//! The algorithm comparison in `uv_print demo`'s report (paper Table 3, Figs. 7 and 9;
//! issue 21 item 5): the logs `scripts/compare_rl.sh` ships under `policies/compare/`, three
//! seeds per algorithm and environment, as a table of mean ± std across seeds and one
//! figure of reward bands per environment. The figures are computed by
//! `uv_rl::compare`, whose header states the final-reward window, the thresholds and the band.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::Serialize;
use uv_rl::compare::{
    band, read_eval, read_log, summarize_algo, summarize_seed, AlgoSummary, SeedSummary,
    LAST_EPISODES, PRINT_REWARD_THRESHOLD, REACHER_REWARD_THRESHOLD, THRESHOLD_WINDOW,
};

/// The environments compared: log prefix, title, moving-average window of the figure,
/// reward threshold, figure file.
const ENVS: [(&str, &str, usize, f64, &str); 2] = [
    (
        "reacher",
        "Reacher (paper Fig. 7)",
        20,
        REACHER_REWARD_THRESHOLD,
        "fig07_reacher_compare.png",
    ),
    (
        "print",
        "printing MDP, windshield (paper Fig. 9)",
        100,
        PRINT_REWARD_THRESHOLD,
        "fig09_print_compare.png",
    ),
];

/// The algorithms: log name and label.
const ALGOS: [(&str, &str); 4] = [
    ("sac", "SAC"),
    ("bc_sac", "BC-SAC"),
    ("gail_sac", "GAIL-SAC"),
    ("her_sac", "HER-SAC"),
];

/// The seeds `scripts/compare_rl.sh` trains.
const SEEDS: [u32; 3] = [1, 2, 3];

/// One algorithm of one environment.
#[derive(Debug, Clone, Serialize)]
pub struct CompareRow {
    pub env: String,
    pub algorithm: String,
    pub threshold: f64,
    pub seeds: Vec<(u32, SeedSummary)>,
    pub summary: AlgoSummary,
}

/// The comparison: its rows, figures, and a markdown table.
#[derive(Debug, Default)]
pub struct Comparison {
    pub rows: Vec<CompareRow>,
    pub figures: Vec<PathBuf>,
}

/// Read the comparison logs in `logs` (`policies/compare`), draw the figures into
/// `fig_dir`; logs that are missing are noted in `notes` (an algorithm with no seed is left
/// out of its table).
pub fn comparison(
    logs: &Path,
    fig_dir: &Path,
    notes: &mut Vec<String>,
) -> anyhow::Result<Comparison> {
    let mut out = Comparison::default();
    for (env, title, window, threshold, file) in ENVS {
        let mut bands = Vec::new();
        for (algo, label) in ALGOS {
            let mut seeds = Vec::new();
            let mut runs = Vec::new();
            let mut missing = Vec::new();
            for seed in SEEDS {
                let csv = logs.join(format!("{env}_{algo}_seed{seed}.csv"));
                if !csv.exists() {
                    missing.push(seed.to_string());
                    continue;
                }
                let rows = read_log(&csv)
                    .with_context(|| format!("reading comparison log {}", csv.display()))?;
                let eval_csv = logs.join(format!("{env}_{algo}_seed{seed}_eval.csv"));
                let evals = if eval_csv.exists() {
                    read_eval(&eval_csv)
                        .with_context(|| format!("reading comparison log {}", eval_csv.display()))?
                } else {
                    Vec::new()
                };
                if let Some(mut s) = summarize_seed(&rows, &evals, threshold) {
                    let final_json = logs.join(format!("{env}_{algo}_seed{seed}_final.json"));
                    if final_json.exists() {
                        s.final_policy_mm = Some(final_policy_mm(&final_json)?);
                    }
                    seeds.push((seed, s));
                    runs.push(rows);
                }
            }
            if !missing.is_empty() {
                notes.push(format!(
                    "comparison, {env} {label}: seed(s) {} not shipped under {}",
                    missing.join(", "),
                    logs.display()
                ));
            }
            let Some(summary) =
                summarize_algo(&seeds.iter().map(|s| s.1.clone()).collect::<Vec<_>>())
            else {
                continue;
            };
            bands.push(uv_rl::plot::Band {
                label: format!("{label} (n = {})", seeds.len()),
                points: band(&runs, window),
            });
            out.rows.push(CompareRow {
                env: env.to_string(),
                algorithm: label.to_string(),
                threshold,
                seeds,
                summary,
            });
        }
        if bands.is_empty() {
            continue;
        }
        std::fs::create_dir_all(fig_dir)
            .with_context(|| format!("creating {}", fig_dir.display()))?;
        let path = fig_dir.join(file);
        let title = format!("{title}: reward, {window}-episode mean, ± std over seeds");
        uv_rl::plot::reward_bands(&path, &title, &bands)
            .with_context(|| format!("drawing {}", path.display()))?;
        out.figures.push(path);
    }
    Ok(out)
}

/// Max position error over all points and over the print points (mm) of an `uv_print
/// evaluate --json` report.
fn final_policy_mm(path: &Path) -> anyhow::Result<(f64, f64)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let field = |k: &str| {
        v[k].as_f64()
            .with_context(|| format!("{}: no number `{k}`", path.display()))
    };
    Ok((
        field("max_position_error_mm")?,
        field("max_print_position_error_mm")?,
    ))
}

/// The table's header.
pub const HEADERS: [&str; 11] = [
    "env",
    "algorithm",
    "seeds",
    "final reward",
    "success",
    "episodes to threshold",
    "peak reward (episode)",
    "env steps",
    "wall s",
    "last eval max / print mm",
    "final policy max / print mm",
];

fn pm(v: (f64, f64), prec: usize) -> String {
    format!("{:.p$} ± {:.p$}", v.0, v.1, p = prec)
}

/// One row's cells.
pub fn cells(r: &CompareRow) -> [String; 11] {
    let s = &r.summary;
    let reached = match s.episodes_to_threshold {
        Some(e) if s.reached == s.seeds => pm(e, 0),
        Some(e) => format!(
            "{} ({} of {} seeds; others never)",
            pm(e, 0),
            s.reached,
            s.seeds
        ),
        None => format!("never (0 of {})", s.seeds),
    };
    let mm = |a: Option<(f64, f64)>, p: Option<(f64, f64)>| match (a, p) {
        (Some(a), Some(p)) => format!("{} / {}", pm(a, 2), pm(p, 3)),
        _ => "—".to_string(),
    };
    let eval = mm(s.last_eval_max_mm, s.last_eval_print_mm);
    let final_policy = mm(s.final_policy_max_mm, s.final_policy_print_mm);
    [
        r.env.clone(),
        r.algorithm.clone(),
        s.seeds.to_string(),
        pm(s.final_reward, 1),
        format!(
            "{:.0} ± {:.0} %",
            100.0 * s.final_success.0,
            100.0 * s.final_success.1
        ),
        reached,
        format!("{} ({})", pm(s.peak_reward, 1), pm(s.peak_episode, 0)),
        pm(s.env_steps, 0),
        pm(s.wall_s, 0),
        eval,
        final_policy,
    ]
}

/// What the columns mean, one paragraph.
pub fn legend() -> String {
    format!(
        "Mean ± sample std over seeds. Final reward and success: the last {LAST_EPISODES} \
         training episodes (stochastic policy). Episodes to threshold: the first episode whose \
         {THRESHOLD_WINDOW}-episode mean reward reaches {REACHER_REWARD_THRESHOLD} (Reacher) \
         or {PRINT_REWARD_THRESHOLD:.1} (printing, −64 ln 2), fixed before the runs. Peak \
         reward: each run's highest {THRESHOLD_WINDOW}-episode mean and the episode it ended \
         at (a run can learn and lose it again). Last \
         eval: the deterministic policy over the whole part at the run's last whole-path \
         evaluation, no selection. Final policy: the policy each run ended with, planned over \
         the whole part as `uv_print plan` does. The printing recipe (params/rl/compare_print.yaml) was \
         tuned for GAIL-SAC."
    )
}

/// The comparison as a markdown section (empty when there is nothing to show).
pub fn markdown(c: &Comparison) -> String {
    if c.rows.is_empty() {
        return String::new();
    }
    let mut s = String::from("\n## Algorithm comparison (paper Table 3)\n\n");
    let _ = writeln!(s, "{}\n", legend());
    s.push_str(&crate::cmd_demo::markdown_table(
        &HEADERS,
        c.rows.iter().map(cells),
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_log(dir: &Path, name: &str, rewards: &[f64]) {
        let mut s = String::from("episode,reward,length,success,env_steps,wall_s,omega,alpha\n");
        for (i, r) in rewards.iter().enumerate() {
            let _ = writeln!(
                s,
                "{},{r},50,{},{},{},1.0,0.1",
                i + 1,
                u8::from(*r > 10.0),
                50 * (i + 1),
                i
            );
        }
        std::fs::write(dir.join(name), s).unwrap();
    }

    #[test]
    fn shipped_logs_become_rows_bands_and_notes() {
        let dir = std::env::temp_dir().join(format!("uv_print_compare_{}", std::process::id()));
        let logs = dir.join("logs");
        std::fs::create_dir_all(&logs).unwrap();
        // HER-SAC learns at episode 40 on every seed; SAC ships one seed that never does
        for seed in 1..=3 {
            let r: Vec<f64> = (0..200).map(|i| if i >= 40 { 30.0 } else { 0.0 }).collect();
            write_log(&logs, &format!("reacher_her_sac_seed{seed}.csv"), &r);
        }
        write_log(&logs, "reacher_sac_seed1.csv", &[0.0; 200]);
        std::fs::write(
            logs.join("reacher_sac_seed1_final.json"),
            r#"{"max_position_error_mm": 12.5, "max_print_position_error_mm": 0.25}"#,
        )
        .unwrap();
        let mut notes = Vec::new();
        let c = comparison(&logs, &dir.join("fig"), &mut notes).unwrap();
        assert_eq!(c.rows.len(), 2);
        let her = c.rows.iter().find(|r| r.algorithm == "HER-SAC").unwrap();
        assert_eq!(her.summary.seeds, 3);
        // 20-episode mean reaches 10 when 7 of the 20 are at 30: episode 47
        assert_eq!(her.summary.episodes_to_threshold, Some((47.0, 0.0)));
        let sac = cells(c.rows.iter().find(|r| r.algorithm == "SAC").unwrap());
        assert_eq!(sac[5], "never (0 of 1)");
        assert_eq!(sac[10], "12.50 ± 0.00 / 0.250 ± 0.000");
        assert_eq!(cells(her)[10], "—");
        assert!(
            notes
                .iter()
                .any(|n| n.contains("reacher SAC: seed(s) 2, 3")),
            "{notes:?}"
        );
        assert!(notes
            .iter()
            .any(|n| n.contains("print GAIL-SAC: seed(s) 1, 2, 3")));
        assert_eq!(c.figures.len(), 1);
        assert!(c.figures[0].exists());
        assert!(markdown(&c).contains("| reacher | HER-SAC | 3 | 30.0 ± 0.0 |"));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_broken_log_is_an_error_naming_it() {
        let dir = std::env::temp_dir().join(format!("uv_print_compare_bad_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("print_sac_seed2.csv"), "episode,reward\n1,oops\n").unwrap();
        let e = comparison(&dir, &dir.join("fig"), &mut Vec::new()).unwrap_err();
        assert!(format!("{e:#}").contains("print_sac_seed2.csv"), "{e:#}");
        // a final-policy report without its figure names the file and the field
        std::fs::write(
            dir.join("print_sac_seed2.csv"),
            "episode,reward,length,success,env_steps,wall_s\n1,-1.0,5,0,5,0.1\n",
        )
        .unwrap();
        std::fs::write(
            dir.join("print_sac_seed2_final.json"),
            r#"{"max_position_error_mm": 3.0}"#,
        )
        .unwrap();
        let e = format!(
            "{:#}",
            comparison(&dir, &dir.join("fig"), &mut Vec::new()).unwrap_err()
        );
        assert!(
            e.contains("print_sac_seed2_final.json") && e.contains("max_print_position_error_mm"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
