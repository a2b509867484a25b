//! `uv_print evaluate`: the paper's accuracy and smoothness metrics of one or several
//! trajectories against a reference path (definitions in `uv_metrics::metrics`).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context};
use uv_metrics::{report, Evaluation, Evaluator, JointTrajectory};
use uv_toolpath::ReferencePath;

use crate::robot_args::RobotArgs;

#[derive(clap::Args, Debug)]
pub struct EvaluateArgs {
    /// Reference path (ref.json, as written by `uv_print import`).
    #[arg(long, value_name = "FILE")]
    pub reference: PathBuf,
    /// Joint trajectory to evaluate (traj.json).
    #[arg(
        long,
        value_name = "FILE",
        conflicts_with = "compare",
        required_unless_present = "compare"
    )]
    pub trajectory: Option<PathBuf>,
    /// Several trajectories of the same reference, printed side by side.
    #[arg(long, value_name = "FILE", num_args = 1..)]
    pub compare: Vec<PathBuf>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write PNG figures (Fig. 10, 11, 12, 16 of the paper) into this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub robot: RobotArgs,
}

/// Column name of a trajectory file: its stem, or the path when stems repeat.
fn names(paths: &[PathBuf]) -> Vec<String> {
    let stems: Vec<String> = paths
        .iter()
        .map(|p| {
            p.file_stem().map_or_else(
                || p.display().to_string(),
                |s| s.to_string_lossy().into_owned(),
            )
        })
        .collect();
    let unique = stems
        .iter()
        .collect::<std::collections::BTreeSet<_>>()
        .len()
        == stems.len();
    if unique {
        stems
    } else {
        paths.iter().map(|p| p.display().to_string()).collect()
    }
}

/// Writes to stdout; a closed pipe (`| head`) ends quietly instead of panicking.
fn emit(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => other.context("writing to stdout"),
    }
}

pub fn run(args: &EvaluateArgs) -> anyhow::Result<()> {
    let robot = args.robot.load()?;
    let tcp = robot.frame("tcp")?;
    let paths: Vec<PathBuf> = match &args.trajectory {
        Some(p) => vec![p.clone()],
        None => args.compare.clone(),
    };
    if paths.is_empty() {
        bail!("give --trajectory FILE or --compare FILE…");
    }
    let names = names(&paths);
    let (reference, first) = read_reference_and_first(&args.reference, &paths[0])?;
    let evaluator = Evaluator::new(&robot, tcp, &reference)
        .with_context(|| format!("preparing the reference {}", args.reference.display()))?;
    let mut evaluations: Vec<Evaluation> = Vec::with_capacity(paths.len());
    evaluations.push(evaluator.evaluate(&first, &paths[0].display().to_string())?);
    drop(first);
    for path in &paths[1..] {
        let traj = JointTrajectory::load(path)?;
        evaluations.push(evaluator.evaluate(&traj, &path.display().to_string())?);
    }
    print_results(args, &reference, &paths, &names, &evaluations)?;
    if let Some(dir) = &args.plot {
        write_plots(dir, &evaluator, &names, &evaluations)?;
    }
    Ok(())
}

/// The reference and the first trajectory, the trajectory read on a thread of its own while
/// the reference is read (on a large program each is a fair part of the run); the others
/// are read one at a time after, so that no more than two trajectories are held at once.
fn read_reference_and_first(
    reference: &Path,
    first: &Path,
) -> anyhow::Result<(ReferencePath, JointTrajectory)> {
    let (reference, first_traj) = std::thread::scope(|scope| {
        let first_traj = scope.spawn(|| JointTrajectory::load(first));
        (ReferencePath::load(reference), first_traj.join())
    });
    let first_traj = first_traj.map_err(|_| anyhow!("reading {} failed", first.display()))??;
    Ok((reference?, first_traj))
}

/// The metrics on stdout: one JSON object (`--json`) or the side-by-side table.
fn print_results(
    args: &EvaluateArgs,
    reference: &ReferencePath,
    paths: &[PathBuf],
    names: &[String],
    evaluations: &[Evaluation],
) -> anyhow::Result<()> {
    if args.json {
        let text = if args.trajectory.is_some() {
            serde_json::to_string_pretty(&evaluations[0].metrics)?
        } else {
            let items: Vec<serde_json::Value> = paths
                .iter()
                .zip(names)
                .zip(evaluations)
                .map(|((p, n), e)| {
                    serde_json::json!({"name": n, "trajectory": p.display().to_string(), "metrics": e.metrics})
                })
                .collect();
            serde_json::to_string_pretty(&serde_json::json!({
                "reference": args.reference.display().to_string(),
                "trajectories": items,
            }))?
        };
        return emit(&format!("{text}\n"));
    }
    let columns: Vec<(&str, &uv_metrics::Metrics)> = names
        .iter()
        .map(String::as_str)
        .zip(evaluations.iter().map(|e| &e.metrics))
        .collect();
    emit(&format!(
        "reference: {} ({} points)\n{}",
        args.reference.display(),
        reference.points.len(),
        report::comparison_table(&columns)
    ))
}

/// The figures of `--plot DIR`, each named on stderr (so that `--json` stays one object).
fn write_plots(
    dir: &Path,
    evaluator: &Evaluator<'_>,
    names: &[String],
    evaluations: &[Evaluation],
) -> anyhow::Result<()> {
    let runs: Vec<uv_metrics::plot::Run<'_>> = names
        .iter()
        .zip(evaluations)
        .map(|(n, e)| uv_metrics::plot::Run {
            name: n,
            evaluation: e,
        })
        .collect();
    for f in uv_metrics::plot::write_figures(dir, evaluator.reference_in_base_m(), &runs)? {
        eprintln!("wrote {}", f.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use clap::Parser;

    use super::*;

    #[derive(Parser, Debug)]
    struct Wrap {
        #[command(flatten)]
        args: EvaluateArgs,
    }

    #[test]
    fn parses_single_and_compare() {
        let w = Wrap::try_parse_from([
            "x",
            "--reference",
            "ref.json",
            "--trajectory",
            "t.json",
            "--json",
            "--plot",
            "figs",
        ])
        .unwrap();
        assert_eq!(
            w.args.trajectory.as_deref(),
            Some(std::path::Path::new("t.json"))
        );
        assert!(w.args.json);
        let w = Wrap::try_parse_from([
            "x",
            "--reference",
            "ref.json",
            "--compare",
            "a.json",
            "b.json",
        ])
        .unwrap();
        assert_eq!(w.args.compare.len(), 2);
        assert!(Wrap::try_parse_from(["x", "--reference", "ref.json"]).is_err());
        assert!(Wrap::try_parse_from([
            "x",
            "--reference",
            "r",
            "--trajectory",
            "t",
            "--compare",
            "a"
        ])
        .is_err());
    }

    #[test]
    fn column_names_are_stems_unless_they_repeat() {
        assert_eq!(
            names(&["a/ga.json".into(), "b/pso.json".into()]),
            vec!["ga", "pso"]
        );
        assert_eq!(
            names(&["a/t.json".into(), "b/t.json".into()]),
            vec!["a/t.json", "b/t.json"]
        );
    }
}
