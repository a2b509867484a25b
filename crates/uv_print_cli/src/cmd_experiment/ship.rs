//! Shipping and the report: every seed's last-stage best (and `from`) planned over every
//! part, the shipped seed chosen on the selection parts, and `policies/<name>/` written
//! (policy, whole agent, lineage, stage logs, `report.md` / `report.json`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{ensure, Context as _};
use serde::Serialize;
use uv_kinematics::{FrameId, Robot};
use uv_rl::job::PrintJob;
use uv_rl::policy::PrintPolicy;

use super::recipe::Experiment;
use super::record::{shipped_log_name, StageRecord, STAGE_LOGS};
use super::{copy_dir, write_json};

/// One row of the report.
#[derive(Debug, Clone, Serialize)]
pub struct ReportRow {
    /// `seed N` (that seed's last-stage best), or `start (from)`: the policy the experiment
    /// started from, planned the same way (the baseline).
    pub policy: String,
    pub part: String,
    pub role: &'static str,
    pub points: usize,
    pub max_error_mm: f64,
    pub print_max_error_mm: f64,
    pub rms_error_mm: f64,
    pub max_orientation_error_deg: f64,
}

/// Where the policy ships and the rule that picks its seed.
pub(super) struct Ship {
    pub(super) dir: PathBuf,
    pub(super) rule: uv_rl::params::EvalSelection,
}

/// Ship: every seed's last-stage best (and `from`) planned over every part (the report),
/// the shipped seed chosen by `ship.rule`, and `ship.dir` written beside and renamed into
/// place (policy, agent, lineage, logs, report); the report is printed on stdout.
pub(super) fn finish(
    exp: &Experiment,
    run_dir: &Path,
    ship: &Ship,
    jobs: &BTreeMap<String, PrintJob>,
    records: &[StageRecord],
    robot: Arc<Robot>,
    tcp: FrameId,
) -> anyhow::Result<()> {
    // each seed's last stage reached
    let mut last: BTreeMap<u64, &StageRecord> = BTreeMap::new();
    for r in records {
        last.insert(r.seed, r);
    }
    ensure!(
        !last.is_empty(),
        "experiment {}: no stage has run yet",
        exp.name
    );
    // every seed's policy, and the one the experiment started from (`from`) as the baseline
    let mut policies: Vec<(String, PathBuf)> = last
        .values()
        .map(|r| (format!("seed {}", r.seed), stage_policy(run_dir, r)))
        .collect();
    if let Some(f) = &exp.from {
        policies.push(("start (from)".into(), crate::cmd_parts::repo().join(f)));
    }
    let rows = report_rows(exp, &policies, jobs, &robot, tcp)?;
    let chosen = choose_seed(&last, ship.rule).context("no seed")?;
    let final_dir = ship.dir.as_path();
    ensure!(
        !final_dir.exists() || final_dir.join("lineage.json").is_file(),
        "{} exists and is not a shipped experiment (no lineage.json): not replacing it",
        final_dir.display()
    );
    // everything is written beside and renamed into place at the end, so a failure leaves
    // the previous ship as it was
    let building = PathBuf::from(format!("{}.tmp", final_dir.display()));
    if building.exists() {
        std::fs::remove_dir_all(&building)
            .with_context(|| format!("clearing {}", building.display()))?;
    }
    let ship = building.as_path();
    std::fs::create_dir_all(ship.join("logs"))?;
    ship_policy(exp, run_dir, chosen, ship)?;
    ship_lineage_and_logs(run_dir, records, ship)?;
    write_json(&ship.join("report.json"), &rows)?;
    let md = report_markdown(exp, records, &rows, chosen);
    std::fs::write(ship.join("report.md"), &md)?;
    if final_dir.exists() {
        std::fs::remove_dir_all(final_dir)
            .with_context(|| format!("replacing {}", final_dir.display()))?;
    }
    std::fs::rename(ship, final_dir)
        .with_context(|| format!("moving {} into place", ship.display()))?;
    println!("{md}");
    eprintln!("experiment {}: wrote {}", exp.name, final_dir.display());
    Ok(())
}

/// The policy of the stage `r` records: its best, else its last.
fn stage_policy(run_dir: &Path, r: &StageRecord) -> PathBuf {
    let sd = run_dir.join(format!("seed{}", r.seed)).join(&r.stage);
    let best = sd.join("best").join("policy.safetensors");
    if best.is_file() {
        best
    } else {
        sd.join("policy.safetensors")
    }
}

/// The report's rows: each `(label, policy file)` planned (pure, from the expert's first
/// joints) over every part with a job, in role order.
fn report_rows(
    exp: &Experiment,
    policies: &[(String, PathBuf)],
    jobs: &BTreeMap<String, PrintJob>,
    robot: &Arc<Robot>,
    tcp: FrameId,
) -> anyhow::Result<Vec<ReportRow>> {
    let mut rows = Vec::new();
    for (label, pf) in policies {
        let policy = PrintPolicy::load(pf).with_context(|| format!("loading {}", pf.display()))?;
        for (name, role) in exp.roles() {
            let Some(job) = jobs.get(&name) else { continue };
            let q0 = job
                .expert
                .points
                .first()
                .map(|p| p.positions_rad)
                .unwrap_or_default();
            let (mdp, roll) =
                uv_rl::plan::plan_with_policy(robot.clone(), tcp, &job.reference, &policy, &q0)
                    .with_context(|| format!("planning {name} with {}", pf.display()))?;
            rows.push(ReportRow {
                policy: label.clone(),
                part: name.clone(),
                role,
                points: mdp.task.len(),
                max_error_mm: roll.max_position_error_mm(),
                print_max_error_mm: roll.max_position_error_where(&mdp.task.print),
                rms_error_mm: roll.rms_position_error_mm(),
                max_orientation_error_deg: roll.max_orientation_error_deg(),
            });
        }
    }
    Ok(rows)
}

/// The shipped seed's last stage: the best last-stage evaluation on the selection parts by
/// the recipe's own `rule` (the test parts play no part); a seed without one ranks last, the
/// first of equals wins. None only when `last` is empty.
fn choose_seed<'r>(
    last: &BTreeMap<u64, &'r StageRecord>,
    rule: uv_rl::params::EvalSelection,
) -> Option<&'r StageRecord> {
    let mut chosen: Option<&StageRecord> = None;
    for r in last.values().copied() {
        let better = match (chosen.and_then(|c| c.best), r.best) {
            (_, None) => chosen.is_none(),
            (None, Some(_)) => true,
            (Some(c), Some(b)) => b.better_than(&c, rule),
        };
        if better {
            chosen = Some(r);
        }
    }
    chosen
}

/// Into the ship being built (`ship`): the chosen stage's policy, its whole agent
/// (`checkpoint/`, when it has one) and its metadata naming both and the experiment.
fn ship_policy(
    exp: &Experiment,
    run_dir: &Path,
    chosen: &StageRecord,
    ship: &Path,
) -> anyhow::Result<()> {
    let pf = stage_policy(run_dir, chosen);
    let dest = ship.join("policy.safetensors");
    std::fs::copy(&pf, &dest).with_context(|| format!("copying {}", pf.display()))?;
    let mut meta = PrintPolicy::load(&pf)?.meta;
    let ck = pf.with_file_name("checkpoint");
    if ck.join("state.json").is_file() {
        copy_dir(&ck, &ship.join("checkpoint"))?;
        meta.checkpoint = Some("checkpoint".into());
    } else {
        meta.checkpoint = None;
    }
    meta.recipe = format!(
        "experiments/{} (seed {}, stage {}{}; lineage.json)",
        exp.name,
        chosen.seed,
        chosen.stage,
        if chosen.complete {
            ""
        } else {
            ", stopped early"
        }
    );
    uv_rl::policy::write_meta(&meta, &dest)?;
    Ok(())
}

/// Into the ship being built (`ship`): `lineage.json` (sources inside the repository
/// relative to it) and every stage's logs under `logs/`.
fn ship_lineage_and_logs(
    run_dir: &Path,
    records: &[StageRecord],
    ship: &Path,
) -> anyhow::Result<()> {
    // sources inside the repository are written relative to it (the file ships)
    let repo = crate::cmd_parts::repo();
    let shipped_records: Vec<StageRecord> = records
        .iter()
        .map(|r| StageRecord {
            source: r.source.as_ref().map(|s| {
                s.strip_prefix(&repo)
                    .map_or_else(|_| s.clone(), Path::to_path_buf)
            }),
            ..r.clone()
        })
        .collect();
    write_json(&ship.join("lineage.json"), &shipped_records)?;
    for r in records {
        let sd = run_dir.join(format!("seed{}", r.seed)).join(&r.stage);
        for f in STAGE_LOGS {
            if sd.join(f).is_file() {
                std::fs::copy(sd.join(f), ship.join("logs").join(shipped_log_name(r, f)))?;
            }
        }
    }
    Ok(())
}

fn report_markdown(
    exp: &Experiment,
    records: &[StageRecord],
    rows: &[ReportRow],
    chosen: &StageRecord,
) -> String {
    let mut s = format!(
        "# {}\n\nShipped: seed {} (its best is the best on the selection parts by the recipe's `train.select`; test parts take no part in any choice). \
         Pure policy, planned as `uv_print plan` does (closed-form IK nearest the expert's first joints, then the policy alone).\n\n\
         ## Stages\n\nBest on the selection parts: the geometric mean over them of each one's maximum error (what `parts_geometric_mean` selects on), and the worst part's maximum.\n\n| seed | stage | episodes | env steps | wall s (lineage) | steps/s | best: geometric mean mm | best: worst part mm | complete |\n|---:|---|---|---:|---:|---:|---:|---:|---|\n",
        exp.name, chosen.seed
    );
    for r in records {
        s.push_str(&format!(
            "| {} | {} | {} → {} | {} | {:.0} | {:.0} | {} | {} | {} |\n",
            r.seed,
            r.stage,
            r.start_episode,
            r.end_episode,
            r.env_steps,
            r.wall_s,
            r.steps_per_s,
            r.best
                .and_then(|b| b.parts_geomean_max_error_mm)
                .map_or_else(|| "—".into(), |g| format!("{g:.3}")),
            r.best
                .map_or_else(|| "—".into(), |b| format!("{:.3}", b.max_error_mm)),
            if r.complete {
                "yes"
            } else {
                "no (stopped early)"
            }
        ));
    }
    s.push_str(
        "\n## Per part\n\nOrientation error: the geodesic angle of the error rotation, as the evaluator, the planner's reply and the training logs give it.\n\n| policy | part | role | points | max error mm | max error, print points mm | RMS mm | max orientation error ° |\n|---|---|---|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} |\n",
            r.policy,
            r.part,
            r.role,
            r.points,
            r.max_error_mm,
            r.print_max_error_mm,
            r.rms_error_mm,
            r.max_orientation_error_deg
        ));
    }
    s
}
