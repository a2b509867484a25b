//! The planners' parameters: `PlannerParams` (the `common` section), `TimingMode` (how
//! the paths of MOVE, GA, PSO and the policies are timed), the sections of the print-grade
//! planner (`OptimalParams`), of GA and PSO (`FitnessParams`, `GaParams`, `PsoParams`) and
//! of the check every plan gets (`PlanCheckParams`), and `PlannerConfig`, the whole
//! `params/planner.yaml`.
//!
//! The planners' modules re-export their sections (`optimal::OptimalParams`,
//! `metaheuristic::GaParams`, …) and read this module; it reads none of them.

use std::path::Path;

use serde::{Deserialize, Serialize};
use uv_kinematics::N_JOINTS;

use crate::error::PlanError;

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
    /// The print-grade planner's time parameterization ([`optimal::time_within_limits`](crate::optimal::time_within_limits)):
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

/// Parameters of the print-grade planner (`optimal:` in params/planner.yaml).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OptimalParams {
    /// Allowed rotation of the head about its own axis, degrees.
    pub rotation_tolerance_deg: f64,
    /// Number of δ samples in [−tol, +tol] (odd, includes 0).
    pub rotation_samples: usize,
    /// Cost per radian of |δ| (prefers the nominal orientation).
    pub rotation_weight: f64,
    /// Cost per radian of δ change between consecutive points.
    pub rotation_change_weight: f64,
    /// Cost added per unit of (0.1 − wrist measure) near the wrist singularity.
    pub singularity_weight: f64,
    /// Fraction of the joint speed limits the time parameterization may use.
    pub velocity_factor: f64,
    /// Fraction of the joint acceleration limits the time parameterization may use.
    pub acceleration_factor: f64,
    /// Relative TCP-speed shortfall that still counts as holding the swath speed.
    pub speed_hold_tolerance: f64,
    /// Cartesian tolerance of the smoothing step, mm (half a 600 dpi dot).
    pub position_tolerance_mm: f64,
    /// Orientation tolerance of the smoothing step, degrees (beyond the free rotation δ).
    pub orientation_tolerance_deg: f64,
    /// Print every swath at one speed: the lowest any swath can hold. `false` (default):
    /// each swath is printed at the requested speed, or the most its joints allow, and
    /// the limit is named; one steep corner of the job no longer slows every swath. A
    /// head fired from the robot's position (a print-encoder signal, as field heads are)
    /// keeps the dot pitch at any constant swath speed; a head fired at a fixed frequency
    /// needs `true` for a uniform density.
    pub uniform_print_speed: bool,
    /// Half-width of the window, mm along the path, over which the head orientation of the
    /// link moves (retract / return / approach: the points outside the print runs and
    /// outside a margin of 3 points around each) is smoothed before the timing; 0 = off.
    /// The importer slerps the orientation uniformly within each G-code block, so the
    /// head's rate of turn per mm steps at every block boundary, the joints (A6 most) kink
    /// there, and at link speeds the bridge's cubic through the samples sees accelerations
    /// that slowed the links to 25–140 mm/s. Each link point is re-solved on its branch with
    /// the Hann-weighted mean of its neighbours' orientations (raised-cosine blend from
    /// the reference at the margin over one half-width); the TCP positions stay exact, the
    /// print swaths and the move into each first drop are untouched, and the orientation
    /// of a link point leaves the reference by up to a few degrees (the plan's notes say
    /// how far). Length on a turn without travel: degrees · `link_speed_mm_s` /
    /// `link_rotation_speed_deg_s`. Off by default. On the windshield 30 mm (0.52° at most
    /// from the reference) cut the job from 226 s to 215 s under the old stretching of the
    /// timing, and from 100.0 s to 92.8 s under the re-profiled timing of session 11 (the
    /// corpus: 0–10 % shorter jobs, the saddle 3 % longer); the links' orientation is the
    /// CAM program's to choose, so the planner keeps it unless asked.
    pub link_orientation_smoothing_mm: f64,
    /// Share of the allowed joint acceleration that the profile's path acceleration (speeding
    /// up and slowing down along the path, not the bends at a held speed) plans with; the
    /// rest is headroom for the bridge's cubic through the samples, whose accelerations
    /// overshoot where the profile switches from speeding up to slowing down. Too much
    /// share, and the sampled check lowers the speed caps around every switch; too little,
    /// and the moves are slow throughout. Session 11 chose 0.4 on the windshield alone
    /// (parabola tangents, q′u + q″x bounded at the samples). Since session 13 the bridge
    /// follows the plan's velocities and the profile bounds the accelerations of the very
    /// cubic it streams (`timing::Segment`), so no headroom is needed: 1.0, chosen on four
    /// default placements (flat plate, windshield, saddle, half pipe: 17.9 / 82.7 / 28.7 /
    /// 53.8 s at 1.0 against 18.2 / 87.1 / 28.9 / 54.3 s at 0.7); the parameter stays for a
    /// cell that wants a margin on the path acceleration alone.
    pub tangential_acceleration_share: f64,
}

impl Default for OptimalParams {
    fn default() -> Self {
        OptimalParams {
            rotation_tolerance_deg: 2.0,
            rotation_samples: 5,
            rotation_weight: 0.5,
            rotation_change_weight: 5.0,
            singularity_weight: 2.0,
            velocity_factor: 0.9,
            acceleration_factor: 0.9,
            speed_hold_tolerance: 0.005,
            position_tolerance_mm: 0.02,
            orientation_tolerance_deg: 0.05,
            uniform_print_speed: false,
            link_orientation_smoothing_mm: 0.0,
            tangential_acceleration_share: 1.0,
        }
    }
}

/// Weights of Eq. 28 and the decision-vector layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FitnessParams {
    pub w_cartesian: f64,
    pub w_joint_smooth: f64,
    pub w_cartesian_smooth: f64,
    /// λ of Eq. 29 (weight of the orientation term, mm²/rad²).
    pub lambda: f64,
    pub control_points: usize,
    pub max_correction_deg: f64,
}

impl Default for FitnessParams {
    fn default() -> Self {
        FitnessParams {
            w_cartesian: 1.0,
            w_joint_smooth: 1e5,
            w_cartesian_smooth: 1.0,
            lambda: 100.0,
            control_points: 12,
            max_correction_deg: 1.0,
        }
    }
}

/// GA budget and operators.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaParams {
    pub seed: u64,
    pub population: usize,
    pub generations: usize,
    pub tournament: usize,
    pub crossover_rate: f64,
    pub mutation_rate: f64,
    /// Mutation step as a fraction of the bound.
    pub mutation_sigma: f64,
    pub elites: usize,
}

impl Default for GaParams {
    fn default() -> Self {
        GaParams {
            seed: 1,
            population: 32,
            generations: 60,
            tournament: 3,
            crossover_rate: 0.9,
            mutation_rate: 0.05,
            mutation_sigma: 0.1,
            elites: 2,
        }
    }
}

/// PSO budget and coefficients.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PsoParams {
    pub seed: u64,
    pub particles: usize,
    pub iterations: usize,
    pub inertia: f64,
    pub cognitive: f64,
    pub social: f64,
}

impl Default for PsoParams {
    fn default() -> Self {
        PsoParams {
            seed: 1,
            particles: 32,
            iterations: 60,
            inertia: 0.72,
            cognitive: 1.49,
            social: 1.49,
        }
    }
}

/// Checks of every plan (`plan:` in `params/planner.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanCheckParams {
    /// A planned point whose TCP (forward kinematics) is farther than this from its
    /// reference point is an issue ([`PointIssue::OffPath`](crate::PointIssue::OffPath)), mm.
    pub max_error_mm: f64,
    /// A swath that can only be printed slower than this is an issue
    /// ([`PointIssue::TooSlow`](crate::PointIssue::TooSlow)), mm/s: at 20 mm/s a 300 mm swath takes 15 s; a part
    /// that needs less is better placed otherwise (the plan names what limits it).
    pub min_print_speed_mm_s: f64,
}

impl Default for PlanCheckParams {
    fn default() -> Self {
        Self {
            max_error_mm: 1.0,
            min_print_speed_mm_s: 20.0,
        }
    }
}

/// Contents of `params/planner.yaml`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    pub common: PlannerParams,
    pub optimal: OptimalParams,
    pub fitness: FitnessParams,
    pub ga: GaParams,
    pub pso: PsoParams,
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
