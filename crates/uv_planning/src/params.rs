//! The planners' parameters: `PlannerParams` (the `common` section), `TimingMode` (how
//! the paths of MOVE, GA, PSO and the policies are timed), and `PlannerConfig`, the whole
//! `params/planner.yaml`.

use std::path::Path;

use serde::{Deserialize, Serialize};
use uv_kinematics::N_JOINTS;

use crate::{metaheuristic, optimal, PlanCheckParams, PlanError};

/// Planner parameters (`params/planner.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    /// TCP speed on print segments, mm/s.
    pub print_speed_mm_s: f64,
    /// TCP speed on rapid / link segments, mm/s.
    pub link_speed_mm_s: f64,
    /// TCP turning rate on link segments, °/s: a link step takes at least its rotation
    /// over this rate (a B/C reposition turns the head on the spot; at the link speed alone
    /// it would be given almost no time).
    pub link_rotation_speed_deg_s: f64,
    /// Configuration the first point's IK solution is chosen closest to, degrees.
    pub seed_joints_deg: [f64; N_JOINTS],
    /// Weights of |Δq| per joint when choosing the nearest IK solution.
    pub joint_weights: [f64; N_JOINTS],
    /// How MOVE, GA, PSO and the policies' joint paths are timed ([`TimingMode`]). The
    /// print-grade planner always times its path within the limits.
    pub timing: TimingMode,
}

/// How a joint path that is not the print-grade planner's own is timed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimingMode {
    /// Each reference step at the print / link speed from the first point on
    /// ([`crate::arc_length_times`]): the paper's comparison, but it starts at speed and changes
    /// speed in one step, so its joint accelerations exceed the limits many times over and
    /// `kuka_bridge` refuses it.
    #[default]
    Nominal,
    /// The print-grade planner's time parameterization ([`optimal::time_within_limits`]):
    /// from rest to rest, every joint within its speed limit as sampled and within its
    /// acceleration limit as the RSI bridge interpolates the samples (cubic, parabola
    /// tangents), swaths slowed where the path demands it. `uv_print stream --check` accepts
    /// the windshield's trajectories timed this way (MOVE, BC-SAC, GAIL-SAC, print-grade).
    WithinLimits,
}

impl TimingMode {
    /// Every variant, for parsing and messages.
    pub const ALL: [TimingMode; 2] = [TimingMode::Nominal, TimingMode::WithinLimits];

    /// The name in params files and ROS parameters (`nominal`, `within_limits`).
    pub fn name(self) -> &'static str {
        match self {
            TimingMode::Nominal => "nominal",
            TimingMode::WithinLimits => "within_limits",
        }
    }

    /// Parse a [`TimingMode::name`].
    pub fn parse(s: &str) -> Option<TimingMode> {
        TimingMode::ALL.into_iter().find(|t| t.name() == s)
    }
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            print_speed_mm_s: 200.0,
            link_speed_mm_s: 500.0,
            link_rotation_speed_deg_s: 45.0,
            seed_joints_deg: [0.0, -90.0, 90.0, 0.0, 45.0, 0.0],
            joint_weights: [1.0; N_JOINTS],
            timing: TimingMode::Nominal,
        }
    }
}

impl PlannerParams {
    /// Read the planner section of a YAML file; unknown keys are errors.
    pub fn from_yaml_file(path: &Path) -> Result<Self, PlanError> {
        let err = |reason: String| PlanError::Params {
            path: path.display().to_string(),
            reason,
        };
        let p: PlannerParams = uv_core::yaml::read(path)?;
        p.validate().map_err(|e| err(e.to_string()))?;
        Ok(p)
    }

    /// Check ranges; the message names the field and the limit.
    pub fn validate(&self) -> Result<(), uv_core::OutOfRange> {
        for (name, v) in [
            ("print_speed_mm_s", self.print_speed_mm_s),
            ("link_speed_mm_s", self.link_speed_mm_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(uv_core::OutOfRange::new(
                    name,
                    v,
                    "a positive number of mm/s",
                ));
            }
        }
        let w = self.link_rotation_speed_deg_s;
        if !(w.is_finite() && w > 0.0) {
            return Err(uv_core::OutOfRange::new(
                "link_rotation_speed_deg_s",
                w,
                "a positive number of °/s",
            ));
        }
        if let Some((i, w)) = self
            .joint_weights
            .iter()
            .enumerate()
            .find(|(_, w)| !(w.is_finite() && **w >= 0.0))
        {
            return Err(uv_core::OutOfRange::new(
                format!("joint_weights[{i}]"),
                w,
                "a non-negative number",
            ));
        }
        Ok(())
    }
}

/// Contents of `params/planner.yaml`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    pub common: PlannerParams,
    pub optimal: optimal::OptimalParams,
    pub fitness: metaheuristic::FitnessParams,
    pub ga: metaheuristic::GaParams,
    pub pso: metaheuristic::PsoParams,
    /// Checks of every plan.
    pub plan: PlanCheckParams,
}

impl PlannerConfig {
    /// Read `params/planner.yaml` (or another file of that shape); unknown keys are errors
    /// naming the key, invalid values name the field and the limit.
    pub fn from_yaml_file(path: &Path) -> Result<Self, PlanError> {
        let err = |reason: String| PlanError::Params {
            path: path.display().to_string(),
            reason,
        };
        let c: PlannerConfig = uv_core::yaml::read(path)?;
        c.common
            .validate()
            .map_err(|r| err(format!("common.{r}")))?;
        let m = c.plan.max_error_mm;
        if !(m.is_finite() && m > 0.0) {
            return Err(err(format!(
                "plan.max_error_mm = {m} must be a positive number of mm"
            )));
        }
        let v = c.plan.min_print_speed_mm_s;
        if !(v.is_finite() && v >= 0.0) {
            return Err(err(format!(
                "plan.min_print_speed_mm_s = {v} must be a non-negative number of mm/s"
            )));
        }
        if c.ga.population < 2 || c.pso.particles < 1 {
            return Err(err(
                "ga.population must be >= 2 and pso.particles >= 1".into()
            ));
        }
        Ok(c)
    }

    /// The shipped `params/planner.yaml`.
    pub fn default_path() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../params/planner.yaml")
    }
}
