//! `uv_print plan`: reference path in, timed joint trajectory (`traj.json`) out.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use uv_planning::{plan, Method, PlannerConfig};
use uv_toolpath::reference::ReferencePath;

use crate::robot_args::RobotArgs;

/// Planning methods of `uv_print plan`.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum MethodArg {
    Move,
    Ga,
    Pso,
    Optimal,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Move => Method::Move,
            MethodArg::Ga => Method::Ga,
            MethodArg::Pso => Method::Pso,
            MethodArg::Optimal => Method::Optimal,
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// Reference path (`ref.json` from `uv_print import`).
    #[arg(long, value_name = "FILE")]
    pub reference: PathBuf,
    /// Planning method.
    #[arg(long, value_enum)]
    pub method: MethodArg,
    /// Planner parameters (default: the repository's params/planner.yaml).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Output trajectory (`traj.json`).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also write the per-point diagnostics (what stands in the way) as JSON.
    #[arg(long, value_name = "FILE")]
    pub diagnostics: Option<PathBuf>,
    #[command(flatten)]
    pub robot: RobotArgs,
}

pub fn run(a: &PlanArgs) -> anyhow::Result<()> {
    let robot = a.robot.load()?;
    let tcp = robot.frame("tcp")?;
    let cfg_path = a.params.clone().unwrap_or_else(PlannerConfig::default_path);
    let cfg = PlannerConfig::from_yaml_file(&cfg_path)?;
    let reference = ReferencePath::load(&a.reference)?;
    let t0 = Instant::now();
    let plan = plan(&robot, tcp, &reference, a.method.into(), &cfg)
        .with_context(|| format!("planning {} with {:?}", a.reference.display(), a.method))?;
    let took = t0.elapsed();
    plan.trajectory
        .save(&a.out)
        .with_context(|| format!("writing {}", a.out.display()))?;
    if let Some(d) = &a.diagnostics {
        let text = serde_json::to_string_pretty(&plan.diagnostics)?;
        std::fs::write(d, text).with_context(|| format!("writing {}", d.display()))?;
    }
    for n in &plan.notes {
        eprintln!("note: {n}");
    }
    let duration = plan.trajectory.points.last().map(|p| p.t_s).unwrap_or(0.0);
    eprintln!(
        "plan: method {}, {} points, duration {:.2} s, {} points with issues, planned in {:.1} ms",
        Method::from(a.method).name(),
        plan.trajectory.points.len(),
        duration,
        plan.diagnostics.len(),
        took.as_secs_f64() * 1e3
    );
    Ok(())
}
