//! `uv_print evaluate`: the paper's accuracy and smoothness metrics of one or several
//! trajectories against a reference path (definitions in `uv_metrics::metrics`).

use std::io::Write;
use std::path::PathBuf;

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
    // the first trajectory is read while the reference is (on a large program each is a
    // fair part of the run); the others one at a time after, so that no more than two
    // trajectories are held at once
    let (reference, first) = std::thread::scope(|scope| {
        let first = scope.spawn(|| JointTrajectory::load(&paths[0]));
        let reference = ReferencePath::load(&args.reference);
        (reference, first.join())
    });
    let reference = reference?;
    let first = first.map_err(|_| anyhow!("reading {} failed", paths[0].display()))??;
    let evaluator = Evaluator::new(&robot, tcp, &reference)
        .with_context(|| format!("preparing the reference {}", args.reference.display()))?;
    let mut first = Some(first);
    let mut evaluations: Vec<Evaluation> = Vec::with_capacity(paths.len());
    for path in &paths {
        let file = path.display().to_string();
        let traj = match first.take() {
            Some(traj) => traj,
            None => JointTrajectory::load(path)?,
        };
        evaluations.push(evaluator.evaluate(&traj, &file)?);
    }

    let single = args.trajectory.is_some();
    if args.json {
        let text = if single {
            serde_json::to_string_pretty(&evaluations[0].metrics)?
        } else {
            let items: Vec<serde_json::Value> = paths
                .iter()
                .zip(&names)
                .zip(&evaluations)
                .map(|((p, n), e)| {
                    serde_json::json!({"name": n, "trajectory": p.display().to_string(), "metrics": e.metrics})
                })
                .collect();
            serde_json::to_string_pretty(&serde_json::json!({
                "reference": args.reference.display().to_string(),
                "trajectories": items,
            }))?
        };
        emit(&format!("{text}\n"))?;
    } else {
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
        ))?;
    }

    if let Some(dir) = &args.plot {
        let runs: Vec<uv_metrics::plot::Run<'_>> = names
            .iter()
            .zip(&evaluations)
            .map(|(n, e)| uv_metrics::plot::Run {
                name: n,
                evaluation: e,
            })
            .collect();
        let written = uv_metrics::plot::write_figures(dir, evaluator.reference_in_base_m(), &runs)?;
        for f in written {
            // figures are reported on stderr so that --json output stays one object
            eprintln!("wrote {}", f.display());
        }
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
