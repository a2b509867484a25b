//! `uv_print plan --method sac|gail-sac|bc`: roll a trained policy out over the reference
//! (uv_rl::plan) and time it like the other planners (arc length at the print / link
//! speeds). `--refine` writes a separately reported, bounded Jacobian correction.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use uv_kinematics::{FrameId, Robot};
use uv_metrics::JointTrajectory;
use uv_planning::PlannerConfig;
use uv_rl::plan::{plan_timed, PrintPolicy};
use uv_toolpath::reference::ReferencePath;

/// The learned methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RlMethod {
    Sac,
    GailSac,
    Bc,
}

impl RlMethod {
    pub fn name(self) -> &'static str {
        match self {
            RlMethod::Sac => "sac",
            RlMethod::GailSac => "gail-sac",
            RlMethod::Bc => "bc",
        }
    }

    /// The shipped policy of the method (policies/windshield_<method>.safetensors).
    pub fn default_policy(self) -> PathBuf {
        let file = match self {
            RlMethod::Sac => "windshield_sac.safetensors",
            RlMethod::GailSac => "windshield_gail_sac.safetensors",
            RlMethod::Bc => "windshield_bc_sac.safetensors",
        };
        Self::policies_dir().join(file)
    }

    /// The repository's `policies/` folder.
    pub fn policies_dir() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../policies")
    }
}

/// Result of planning with a policy.
#[derive(Debug)]
pub struct RlPlan {
    /// The pure policy output.
    pub trajectory: JointTrajectory,
    /// `--refine` output (reported separately), if asked for.
    pub refined: Option<JointTrajectory>,
    pub notes: Vec<String>,
}

/// Plan `reference` with a policy file (default: the shipped one for `method`).
pub fn plan_rl(
    robot: &Robot,
    tcp: FrameId,
    reference: &ReferencePath,
    method: RlMethod,
    policy: Option<&Path>,
    refine_max_deg: Option<f64>,
    cfg: &PlannerConfig,
) -> anyhow::Result<RlPlan> {
    let path = policy
        .map(Path::to_path_buf)
        .unwrap_or_else(|| method.default_policy());
    anyhow::ensure!(
        path.exists(),
        "no policy for --method {} at {} (train one: uv_print train --env print --algo {} --reference ref.json --out DIR, then --policy DIR/policy.safetensors)",
        method.name(),
        path.display(),
        if method == RlMethod::Bc { "bc-sac" } else { method.name() }
    );
    // batch-1 inference: one libtorch thread is fastest (many threads oversubscribe a busy host)
    uv_rl::set_torch_threads(1);
    let policy =
        PrintPolicy::load(&path).with_context(|| format!("loading policy {}", path.display()))?;
    let plan = plan_timed(
        &Arc::new(robot.clone()),
        tcp,
        reference,
        &policy,
        &path.display().to_string(),
        refine_max_deg.map(f64::to_radians),
        cfg,
    )?;
    Ok(RlPlan {
        trajectory: plan.trajectory,
        refined: plan.refined,
        notes: plan.notes,
    })
}
