//! `uv_print plan`: reference path in, timed joint trajectory (`traj.json`) out.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use uv_methods::{Classical, MethodId, Planner};
use uv_planning::{Method, PlannerConfig};
use uv_toolpath::reference::ReferencePath;

use crate::plan_rl::learned_planner;
use crate::robot_args::RobotArgs;

/// A classical planning method on the command line (`train --expert-method`): the
/// registry's [`MethodId`] of a classical planner, its name and nothing else written here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MethodArg(pub MethodId);

/// The classical methods of [`MethodId::ALL`], in its order.
const CLASSICAL: [MethodArg; 4] = {
    let mut out = [MethodArg(MethodId::Move); 4];
    let (mut i, mut n) = (0, 0);
    while i < MethodId::ALL.len() {
        if MethodId::ALL[i].classical().is_some() {
            out[n] = MethodArg(MethodId::ALL[i]);
            n += 1;
        }
        i += 1;
    }
    assert!(n == 4, "MethodId::ALL has four classical methods");
    out
};

impl clap::ValueEnum for MethodArg {
    fn value_variants<'a>() -> &'a [Self] {
        &CLASSICAL
    }
    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.0.name()))
    }
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Self {
        // CLASSICAL holds classical methods only, so classical() is always Some
        m.0.classical().unwrap_or(Method::Optimal)
    }
}

/// Every method of `uv_print plan`: the registry's [`MethodId`], every one of
/// [`MethodId::ALL`] (`bc-sac` is accepted for `bc`, as in `train` and over ROS).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlanMethodArg(pub MethodId);

/// [`MethodId::ALL`] as command-line values.
const ALL: [PlanMethodArg; MethodId::ALL.len()] = {
    let mut out = [PlanMethodArg(MethodId::Move); MethodId::ALL.len()];
    let mut i = 0;
    while i < MethodId::ALL.len() {
        out[i] = PlanMethodArg(MethodId::ALL[i]);
        i += 1;
    }
    out
};

impl clap::ValueEnum for PlanMethodArg {
    fn value_variants<'a>() -> &'a [Self] {
        &ALL
    }
    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        let value = clap::builder::PossibleValue::new(self.0.name());
        Some(match self.0 {
            MethodId::Bc => value.alias("bc-sac"),
            _ => value,
        })
    }
}

impl PlanMethodArg {
    /// The method's name on the command line (`gail-sac`, …).
    pub(crate) fn name(self) -> String {
        self.0.name().to_owned()
    }

    /// Its planner: a classical one, or the learned one with `policy` (default: shipped)
    /// and the optional `--refine` correction.
    pub(crate) fn planner(
        self,
        policy: Option<&std::path::Path>,
        refine_max_deg: Option<f64>,
    ) -> anyhow::Result<Box<dyn Planner>> {
        let id = self.0;
        Ok(match id.classical() {
            Some(m) => Box::new(Classical(m)),
            None => Box::new(learned_planner(id, policy, refine_max_deg)?),
        })
    }
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimingArg {
    Nominal,
    WithinLimits,
}

impl From<TimingArg> for uv_planning::TimingMode {
    fn from(t: TimingArg) -> Self {
        match t {
            TimingArg::Nominal => uv_planning::TimingMode::Nominal,
            TimingArg::WithinLimits => uv_planning::TimingMode::WithinLimits,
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
    pub method: PlanMethodArg,
    /// Policy file for sac / gail-sac / bc (default: the shipped policy of the method).
    #[arg(long, value_name = "FILE")]
    pub policy: Option<PathBuf>,
    /// Also write a bounded correction of the policy's output onto the path (at most DEG
    /// per joint) to `--refined-out`; the pure policy output stays in `--out`.
    #[arg(long, value_name = "DEG")]
    pub refine: Option<f64>,
    /// Where `--refine` writes its trajectory (default: OUT with `.refined.json`).
    #[arg(long, value_name = "FILE")]
    pub refined_out: Option<PathBuf>,
    /// Planner parameters (default: the repository's params/planner.yaml).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Output trajectory (`traj.json`).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also write the per-point diagnostics (what stands in the way) as JSON.
    #[arg(long, value_name = "FILE")]
    pub diagnostics: Option<PathBuf>,
    /// Timing of MOVE / GA / PSO / policy paths (overrides `common.timing` of the params):
    /// `nominal` = at the print / link speeds from the first point on (the paper's
    /// comparison; it starts at speed, far over the joint acceleration limits),
    /// `within-limits` = the print-grade planner's parameterization, from rest to rest within
    /// the joint limits as the RSI bridge interpolates the samples. The print-grade planner is
    /// always timed that way. Check a trajectory against the bridge: `uv_print stream --check`.
    #[arg(long, value_enum)]
    pub timing: Option<TimingArg>,
    /// Write the plan even when points have issues (out of reach, no continuous IK branch,
    /// speed not held, off the reference by more than `plan.max_error_mm`); without it such
    /// a plan is not written and the exit status is 1.
    #[arg(long)]
    pub allow_issues: bool,
    #[command(flatten)]
    pub robot: RobotArgs,
}

pub fn run(a: &PlanArgs) -> anyhow::Result<()> {
    let robot = a.robot.load()?;
    let tcp = robot.frame("tcp")?;
    let cfg_path = a.params.clone().unwrap_or_else(PlannerConfig::default_path);
    let mut cfg = PlannerConfig::from_yaml_file(&cfg_path)?;
    if let Some(t) = a.timing {
        cfg.common.timing = t.into();
    }
    let reference = ReferencePath::load(&a.reference)?;
    let t0 = Instant::now();
    let name = a.method.name();
    let planner = a.method.planner(a.policy.as_deref(), a.refine)?;
    let p = planner
        .plan(&robot, tcp, &reference, &cfg)
        .with_context(|| format!("planning {}", a.reference.display()))?;
    if let Some(r) = p.policy_figures.as_ref().and_then(|f| f.refined.as_ref()) {
        let path = a
            .refined_out
            .clone()
            .unwrap_or_else(|| a.out.with_extension("refined.json"));
        r.save(&path)
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!(
            "plan: --refine output (not the pure policy) in {}",
            path.display()
        );
    }
    let (trajectory, diagnostics, notes) = (p.trajectory, Some(p.diagnostics), p.notes);
    let took = t0.elapsed();
    // points with a defect (diagnostics also list facts such as a lowered swath speed)
    let defects = diagnostics.as_deref().and_then(|d| {
        uv_planning::summarize_defects(&reference, d, uv_planning::PointIssue::is_defect)
    });
    let issues = defects.as_ref().map_or(0, |d| d.count);
    if issues == 0 || a.allow_issues {
        trajectory
            .save(&a.out)
            .with_context(|| format!("writing {}", a.out.display()))?;
    }
    if let (Some(d), Some(diag)) = (&a.diagnostics, &diagnostics) {
        let text = serde_json::to_string_pretty(diag)?;
        std::fs::write(d, text).with_context(|| format!("writing {}", d.display()))?;
    }
    for n in &notes {
        eprintln!("note: {n}");
    }
    let duration = trajectory.points.last().map(|p| p.t_s).unwrap_or(0.0);
    eprintln!(
        "plan: method {name}, {} points, duration {:.2} s, {issues} points with issues, planned in {:.1} ms",
        trajectory.points.len(),
        duration,
        took.as_secs_f64() * 1e3
    );
    if let Some(d) = defects {
        let worst = d
            .worst_off_path
            .map(|(k, e)| format!("; worst: point {k}, {e:.3} mm off the reference"))
            .unwrap_or_default();
        let msg = format!(
            "{}: {issues} points with issues, the first at point {} (source line {}): {}{worst}",
            a.reference.display(),
            d.first,
            d.source_line,
            d.what
        );
        anyhow::ensure!(
            a.allow_issues,
            "{msg}; {} not written (--allow-issues writes it)",
            a.out.display()
        );
        eprintln!("warning: {msg}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use clap::ValueEnum;

    #[test]
    fn bc_sac_is_the_bc_method_as_in_train_and_over_ros() {
        let arg = PlanMethodArg::from_str("bc-sac", false).unwrap();
        assert_eq!(arg, PlanMethodArg(MethodId::Bc));
        assert_eq!(Some(arg.0), MethodId::parse("bc-sac"));
        assert_eq!(PlanMethodArg::from_str("bc", false).unwrap(), arg);
        assert!(PlanMethodArg::from_str("bcsac", false).is_err());
    }

    #[test]
    fn the_command_line_offers_every_method_of_the_registry_by_its_name() {
        let names: Vec<String> = PlanMethodArg::value_variants()
            .iter()
            .map(|m| m.name())
            .collect();
        let registry: Vec<&str> = MethodId::ALL.iter().map(|m| m.name()).collect();
        assert_eq!(names, registry);
        let classical: Vec<&str> = MethodArg::value_variants()
            .iter()
            .map(|m| m.0.name())
            .collect();
        assert_eq!(classical, ["move", "ga", "pso", "optimal"]);
        for m in MethodArg::value_variants() {
            assert_eq!(Some(Method::from(*m)), m.0.classical());
        }
    }
}
