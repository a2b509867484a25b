//! Training recipes: one YAML file per environment (`params/rl/*.yaml`). Every key is
//! optional (the defaults below); unknown keys are errors.

use std::path::Path;

use serde::{Deserialize, Serialize};
use uv_core::OutOfRange;

use crate::error::{Result, RlError};

/// SAC hyper-parameters (paper §3.4, §5.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SacParams {
    /// Hidden layer sizes of actor, critics and discriminator.
    pub hidden: Vec<i64>,
    /// Adam learning rates (paper: 4e-4 for actor and critics).
    pub lr_actor: f64,
    pub lr_critic: f64,
    pub lr_alpha: f64,
    pub gamma: f64,
    /// Soft target update ratio τ (Eq. 18).
    pub tau: f64,
    /// Mini-batch size. The paper's "experience replay buffer was set to 256" is read as
    /// the mini-batch drawn from the buffer: a 256-transition buffer would hold about five
    /// episodes of the Reacher task and could not train an off-policy critic.
    pub batch_size: usize,
    /// Replay capacity, transitions.
    pub buffer_size: usize,
    /// Uniform-random actions for this many environment steps before learning starts.
    pub learning_starts: usize,
    /// One round of `gradient_steps` updates every `train_every` environment steps.
    pub train_every: usize,
    pub gradient_steps: usize,
    /// Initial temperature α; the target entropy is −dim(A) unless given.
    pub init_alpha: f64,
    pub target_entropy: Option<f64>,
    /// Decay of an exponential moving average of the actor's weights, updated after every
    /// actor step (0 = off). When on, the average is the *deployed* policy (policy files,
    /// whole-path evaluation); the actor itself keeps exploring and learning. Checkpoint-to-
    /// checkpoint noise of the deterministic policy was most of the spread of the GAIL-SAC
    /// figures (docs/rl.md), which an average of the weights smooths.
    pub actor_ema: f64,
    /// Gradient steps, counted from the start of this process (a fresh run, a resume or an
    /// `--init-actor` warm start), in which only the critics and the discriminator learn:
    /// the actor and the temperature stay as loaded. A warm-started actor is then steered by
    /// a discriminator that has seen it, not by a random one (docs/rl.md).
    pub actor_warmup_steps: usize,
}

impl Default for SacParams {
    fn default() -> Self {
        SacParams {
            hidden: vec![256, 256],
            lr_actor: 4e-4,
            lr_critic: 4e-4,
            lr_alpha: 4e-4,
            gamma: 0.99,
            tau: 0.005,
            batch_size: 256,
            buffer_size: 1_000_000,
            learning_starts: 1000,
            train_every: 1,
            gradient_steps: 1,
            init_alpha: 0.2,
            target_entropy: None,
            actor_ema: 0.0,
            actor_warmup_steps: 0,
        }
    }
}

/// GAIL-SAC (Table 1, Eq. 26–27).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GailParams {
    /// N_GAIL: episodes during which the imitation term is mixed into the actor loss.
    pub n_gail: usize,
    pub lr_disc: f64,
    /// Discriminator updates per gradient step.
    pub disc_steps: usize,
    /// Weight of the adversarial reward −log(1 − D(s, a)) added to the environment reward
    /// in the critic target. It is recomputed from the current D at every sampled batch,
    /// never stored, so it cannot go stale. 0 disables it (the actor term alone).
    pub reward_coef: f64,
    /// Gradient penalty-free label smoothing of the expert label (1 − smoothing).
    pub label_smoothing: f64,
    /// Where the discriminator's policy samples and the actor's L_GAIL are taken:
    /// `replay` — (s, a) pairs of the replay buffer and its states, as Table 1 reads;
    /// `expert_states` — the current policy's sampled actions ã ~ π(·|s_E) on the expert
    /// buffer's states. With `replay` the discriminator can tell expert from policy by the
    /// *state* alone (the policy's stochastic episodes wander where the expert never is), so
    /// its gradient says little about the action; on shared states it can only judge the
    /// action, which is what a sub-millimetre tracker needs (docs/rl.md).
    pub negatives: GailNegatives,
}

/// See [`GailParams::negatives`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GailNegatives {
    #[default]
    Replay,
    ExpertStates,
}

impl Default for GailParams {
    fn default() -> Self {
        GailParams {
            n_gail: 500,
            lr_disc: 4e-4,
            disc_steps: 1,
            reward_coef: 0.0,
            label_smoothing: 0.0,
            negatives: GailNegatives::Replay,
        }
    }
}

/// BC-SAC: a behaviour-cloning term in place of GAIL's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BcParams {
    /// Episodes with the BC term, weighted by the same ω schedule as GAIL (Eq. 27).
    pub n_bc: usize,
    /// Scale of the mean-squared action error (in [−1, 1] action units) before ω.
    pub weight: f64,
}

impl Default for BcParams {
    fn default() -> Self {
        BcParams {
            n_bc: 500,
            weight: 10.0,
        }
    }
}

/// HER-SAC, "future" strategy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HerParams {
    /// Relabelled copies per transition, goals drawn from later steps of the same episode.
    pub k_future: usize,
}

impl Default for HerParams {
    fn default() -> Self {
        HerParams { k_future: 4 }
    }
}

/// Reacher (paper §5.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReacherParams {
    /// Start, KUKA-native degrees: the paper's UR-style [0, −90, 90, −90, 90, 0] mapped
    /// to the KR210 (see `env::reacher`).
    pub start_deg: [f64; 6],
    pub episode_steps: usize,
    /// Success radius, m.
    pub tolerance_m: f64,
    /// Consecutive steps inside the radius that count as success.
    pub hold_steps: usize,
    /// Largest joint increment per step, rad (action ±1).
    pub max_step_rad: [f64; 6],
    /// Targets: FK of the start plus a uniform joint offset within ± these, degrees.
    pub target_offset_deg: [f64; 6],
}

impl Default for ReacherParams {
    fn default() -> Self {
        ReacherParams {
            start_deg: [0.0, -90.0, 90.0, 0.0, 90.0, 0.0],
            episode_steps: 50,
            tolerance_m: 0.05,
            hold_steps: 5,
            max_step_rad: [0.06, 0.06, 0.06, 0.1, 0.1, 0.1],
            target_offset_deg: [60.0, 25.0, 25.0, 0.0, 30.0, 0.0],
        }
    }
}

/// The printing MDP (paper §4.2): `print` in the RL recipes (not uv_toolpath's
/// `PrintParams`, the importer's printing rules).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PrintMdpParams {
    /// Eq. 25 weights: ∂ per mm of position error, ε per degree of orientation error,
    /// η on the remaining fraction (1 − C).
    pub w_position_per_mm: f64,
    pub w_orientation_per_deg: f64,
    pub w_completion: f64,
    /// Steps per training episode (a window of the reference path); 0 = the whole path.
    pub horizon: usize,
    /// Correction bound per joint: |Δθ_corr| ≤ corr_rad_per_m · max(σ, min_step_m), with
    /// the step measure σ = Δs + rot_length_m · Δφ (Δs the reference's arc-length step, m;
    /// Δφ its rotation, rad).
    pub corr_rad_per_m: [f64; 6],
    /// Length one radian of reference rotation counts as in the step measure σ, m (a turn
    /// on the spot needs joint motion too).
    pub rot_length_m: f64,
    pub min_step_m: f64,
    /// Termination: the episode ends when the position error exceeds this, mm. (Not the
    /// plan check's tolerance `plan.max_error_mm`: this is where a training episode gives
    /// up.) The recipes' and policy files' key is `max_error_mm`, as it always was; only
    /// the Rust name says what it is (a second key would collide when a stage overlay
    /// gives one and the base the other).
    #[serde(rename = "max_error_mm")]
    pub terminate_above_mm: f64,
    /// Termination on the orientation error (the reward's measure,
    /// [`crate::env::print::pose_errors`]), degrees; key `max_error_deg`.
    #[serde(rename = "max_error_deg")]
    pub terminate_above_deg: f64,
    /// Training start states: expert joints plus N(0, σ) per joint, rad.
    pub start_noise_rad: f64,
    /// Probability that a training episode starts at rest (nominal increment 0).
    pub p_start_at_rest: f64,
    /// Probability that a training window (and a DAgger rollout) is placed over a *turn*: a
    /// reference step that rotates the head by more than `turn_min_deg` (the link moves'
    /// subdivided B/C repositions, 12 % of the windshield's points and all of a policy's
    /// large errors). 0 = windows uniform over the path.
    pub p_start_in_turns: f64,
    pub turn_min_deg: f64,
    /// A reference step also counts as a turn (for `p_start_in_turns`) when the expert's
    /// own correction into it, max_j |a_j| of the action that reaches the expert's next
    /// joints from the expert's state, exceeds this: the corners of the link moves and the
    /// first step of each head turn, where the nominal increment (the last joint step
    /// repeated) points the wrong way and the policy has one step to make up for it. On a
    /// reference subdivided to 0.5° no step turns by more than the 0.5° of `turn_min_deg`,
    /// so this is what places windows over the hard points there. 0 = off (the default;
    /// every run before session 6).
    pub turn_min_correction: f64,
    /// What the state says about where the TCP is ([`Observation`]): `absolute` (the
    /// default, every policy before session 10) or `relative` (nothing part-specific).
    pub observation: Observation,
}

/// The TCP-position part of the printing state (`print.observation`).
///
/// `absolute`: the TCP position relative to the reference's centroid / 0.5 m, which ties a
/// policy to the part (and placement) it was trained on. `relative`: those three values are
/// 0, so the state holds only the TCP's orientation in `base_link`, the reference ahead
/// relative to the TCP, the residual of the nominal step and the joint state: nothing that
/// names the part. The three inputs stay (at 0) so the network keeps its shape and a policy
/// trained on one part can warm-start a general one (issue 21, item 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Observation {
    #[default]
    Absolute,
    Relative,
}

impl Default for PrintMdpParams {
    fn default() -> Self {
        PrintMdpParams {
            w_position_per_mm: 1.0,
            w_orientation_per_deg: 1.0,
            w_completion: 1.0,
            horizon: 32,
            corr_rad_per_m: [1.0; 6],
            rot_length_m: 1.0,
            min_step_m: 0.001,
            terminate_above_mm: 20.0,
            terminate_above_deg: 10.0,
            start_noise_rad: 2e-4,
            p_start_at_rest: 0.1,
            p_start_in_turns: 0.0,
            turn_min_deg: 0.5,
            turn_min_correction: 0.0,
            observation: Observation::Absolute,
        }
    }
}

/// Expert demonstrations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExpertParams {
    /// Perturbed copies of each expert state, labelled with the action that returns to the
    /// expert's next joint values (a corrective expert).
    pub augment_copies: usize,
    pub augment_noise_rad: f64,
    /// Reacher: demonstrations (quintic joint-space polynomials to an IK goal).
    pub reacher_demos: usize,
}

impl Default for ExpertParams {
    fn default() -> Self {
        ExpertParams {
            augment_copies: 4,
            augment_noise_rad: 3e-4,
            reacher_demos: 100,
        }
    }
}

/// DAgger-style relabelling (printing MDP): the policy's own states, labelled by the expert.
///
/// Every `every_env_steps` environment steps (counted over all environments) the current deterministic policy (tanh μ) is rolled out
/// `rollouts` times over `horizon` reference steps (0 = to the end of the path) from a
/// random expert state; each state it visits is labelled with the action that returns to
/// the expert's next joint values ([`crate::env::print::PrintMdp::action_towards`]) and
/// added to the expert buffer D^E (GAIL-SAC's discriminator and BC-SAC's targets). This is
/// how the training covers the states a long, reset-free plan rollout reaches; without it
/// a policy trained on short windows near the expert drifts (docs/rl.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DaggerParams {
    /// 0 = off. Counted in environment steps, not episodes: early episodes end after a
    /// step or two, and rounds per episode would flood D^E with a naive policy's states.
    pub every_env_steps: usize,
    pub rollouts: usize,
    pub horizon: usize,
    /// A rollout stops once its position error exceeds this (mm): beyond it the labels
    /// saturate and teach nothing.
    pub stop_error_mm: f64,
    /// Relabelled pairs kept once the buffer is full (see `replace`); the original
    /// demonstrations are always kept.
    pub max_pairs: usize,
    /// Which relabelled pair a new one replaces once `max_pairs` are held: `random` (any
    /// of them, uniformly: a pair survives for about `max_pairs` further pairs on average,
    /// but some for far longer) or `oldest` (first in, first out: the pairs are exactly the
    /// last `max_pairs` states the recent policies visited).
    pub replace: PairReplacement,
}

/// How DAgger pairs are replaced once the cap is reached ([`DaggerParams::replace`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PairReplacement {
    #[default]
    Random,
    Oldest,
}

impl Default for DaggerParams {
    fn default() -> Self {
        DaggerParams {
            every_env_steps: 0,
            rollouts: 1,
            horizon: 256,
            stop_error_mm: 50.0,
            max_pairs: 200_000,
            replace: PairReplacement::Random,
        }
    }
}

/// Training loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainParams {
    /// Environments stepped together (vectorised rollouts).
    pub n_envs: usize,
    /// Threads stepping the environments (≤ n_envs).
    pub env_threads: usize,
    /// libtorch intra-op threads.
    pub torch_threads: i32,
    /// Checkpoint every this many episodes (and at the end / on Ctrl-C).
    pub checkpoint_every: usize,
    /// Printing MDP: every this many environment steps, roll the deployed deterministic
    /// policy out over the whole reference from the expert's first joints at rest (as
    /// `uv_print plan` does) and log its errors to `OUT/eval.csv`; the policy with the lowest
    /// maximum position error (see `select`) so far is kept as `OUT/best/policy.safetensors`
    /// (+ `.json`). 0 = off.
    pub eval_every_env_steps: usize,
    /// Which error of those evaluations picks `OUT/best`: `all_points` (the maximum over
    /// every reference point, links included), `print_points` (the maximum over the
    /// printed swaths only, ties broken by all points: the head is off on the links, so the
    /// print only sees the swaths) or `parts_geometric_mean` (corpus runs: the geometric
    /// mean over the evaluated parts of each one's maximum over all points).
    pub select: EvalSelection,
}

/// The selection rule of the whole-path evaluations ([`TrainParams::select`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum EvalSelection {
    #[default]
    AllPoints,
    PrintPoints,
    /// Corpus runs: the geometric mean over the evaluated parts of each part's maximum over
    /// all points (one part: that maximum). One part the policy cannot follow (metres off)
    /// then does not hide progress on the others, as the worst part would; a part going
    /// from 5 mm to 1 mm counts as much as one going from 500 mm to 100 mm.
    PartsGeometricMean,
}

impl Default for TrainParams {
    fn default() -> Self {
        TrainParams {
            n_envs: 1,
            env_threads: 1,
            torch_threads: 1,
            checkpoint_every: 100,
            eval_every_env_steps: 0,
            select: EvalSelection::AllPoints,
        }
    }
}

/// A whole recipe.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RlParams {
    pub sac: SacParams,
    pub gail: GailParams,
    pub bc: BcParams,
    pub her: HerParams,
    pub reacher: ReacherParams,
    pub print: PrintMdpParams,
    pub expert: ExpertParams,
    pub dagger: DaggerParams,
    pub train: TrainParams,
}

impl RlParams {
    /// Read a recipe; errors name the file and the offending key.
    pub fn from_yaml_file(path: &Path) -> Result<Self> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| uv_core::YamlError::Read {
            file: file.clone(),
            os_error: e.to_string(),
        })?;
        Self::from_yaml_str(&file, &text)
    }

    /// From a YAML value (e.g. a recipe merged from a base and an overlay); `file` says
    /// where it came from.
    pub fn from_yaml_value(file: &str, value: serde_yaml::Value) -> Result<Self> {
        let p: RlParams = uv_core::yaml::from_value(file, value)?;
        p.validate().map_err(|e| RlError::Params {
            file: file.into(),
            reason: e.to_string(),
        })?;
        Ok(p)
    }

    pub fn from_yaml_str(file: &str, text: &str) -> Result<Self> {
        let p: RlParams = uv_core::yaml::from_str(file, text)?;
        p.validate().map_err(|e| RlError::Params {
            file: file.into(),
            reason: e.to_string(),
        })?;
        Ok(p)
    }

    /// Range checks; the message names the key and the limit. The first failing check is
    /// reported, in the order: learners (`sac`, `gail`, `train`), `reacher` scalars, `print`,
    /// `dagger`, `reacher.max_step_rad`.
    pub fn validate(&self) -> std::result::Result<(), OutOfRange> {
        self.validate_learners()?;
        at_least_1("reacher.episode_steps", self.reacher.episode_steps)?;
        positive("reacher.tolerance_m", self.reacher.tolerance_m)?;
        self.validate_print()?;
        if self.dagger.every_env_steps > 0 {
            if self.dagger.rollouts == 0 {
                return Err(OutOfRange::new(
                    "dagger.rollouts",
                    0,
                    "≥ 1 when dagger.every_env_steps > 0",
                ));
            }
            positive("dagger.stop_error_mm", self.dagger.stop_error_mm)?;
        }
        for (j, v) in self.reacher.max_step_rad.iter().enumerate() {
            positive(&format!("reacher.max_step_rad[{j}]"), *v)?;
        }
        Ok(())
    }

    /// [`Self::validate`]'s checks of the learners: `sac` (rates, discount, target rate,
    /// batch, EMA, network), `gail.lr_disc` and `train.n_envs`.
    fn validate_learners(&self) -> std::result::Result<(), OutOfRange> {
        let s = &self.sac;
        positive("sac.lr_actor", s.lr_actor)?;
        positive("sac.lr_critic", s.lr_critic)?;
        positive("sac.lr_alpha", s.lr_alpha)?;
        positive("sac.init_alpha", s.init_alpha)?;
        positive("gail.lr_disc", self.gail.lr_disc)?;
        if !(0.0..1.0).contains(&s.gamma) {
            return Err(OutOfRange::new("sac.gamma", s.gamma, "in [0, 1)"));
        }
        if !(s.tau > 0.0 && s.tau <= 1.0) {
            return Err(OutOfRange::new("sac.tau", s.tau, "in (0, 1]"));
        }
        if s.batch_size == 0 || s.buffer_size < s.batch_size {
            return Err(OutOfRange::new(
                "sac.batch_size",
                s.batch_size,
                format!("≥ 1 and ≤ sac.buffer_size = {}", s.buffer_size),
            ));
        }
        if !(0.0..1.0).contains(&s.actor_ema) {
            return Err(OutOfRange::new("sac.actor_ema", s.actor_ema, "in [0, 1)"));
        }
        at_least_1("sac.train_every", s.train_every)?;
        if s.hidden.is_empty() || s.hidden.iter().any(|&h| h <= 0) {
            return Err(OutOfRange::new(
                "sac.hidden",
                format!("{:?}", s.hidden),
                "positive layer sizes",
            ));
        }
        at_least_1("train.n_envs", self.train.n_envs)
    }

    /// [`Self::validate`]'s checks of the printing MDP's `print` section.
    fn validate_print(&self) -> std::result::Result<(), OutOfRange> {
        let p = &self.print;
        positive("print.max_error_mm", p.terminate_above_mm)?;
        positive("print.max_error_deg", p.terminate_above_deg)?;
        positive("print.min_step_m", p.min_step_m)?;
        if !(0.0..=1.0).contains(&p.p_start_in_turns) {
            return Err(OutOfRange::new(
                "print.p_start_in_turns",
                p.p_start_in_turns,
                "in [0, 1]",
            ));
        }
        if !(0.0..=1.0).contains(&p.turn_min_correction) {
            return Err(OutOfRange::new(
                "print.turn_min_correction",
                p.turn_min_correction,
                "in [0, 1] (a fraction of the correction range)",
            ));
        }
        if !(p.rot_length_m.is_finite() && p.rot_length_m >= 0.0) {
            return Err(OutOfRange::new("print.rot_length_m", p.rot_length_m, "≥ 0"));
        }
        for (j, v) in p.corr_rad_per_m.iter().enumerate() {
            positive(&format!("print.corr_rad_per_m[{j}]"), *v)?;
        }
        Ok(())
    }
}

/// `Ok` when `v` is finite and > 0, else `key` out of range ("a positive number").
fn positive(key: &str, v: f64) -> std::result::Result<(), OutOfRange> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(OutOfRange::new(key, v, "a positive number"))
    }
}

/// `Ok` when the count `n` is ≥ 1, else `key` out of range.
fn at_least_1(key: &str, n: usize) -> std::result::Result<(), OutOfRange> {
    if n >= 1 {
        Ok(())
    } else {
        Err(OutOfRange::new(key, n, "≥ 1"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_unknown_keys_are_rejected() {
        RlParams::default().validate().unwrap();
        let p = RlParams::from_yaml_str("x.yaml", "sac:\n  batch_size: 64\n").unwrap();
        assert_eq!(p.sac.batch_size, 64);
        let e = RlParams::from_yaml_str("x.yaml", "sac:\n  batchsize: 64\n").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("x.yaml:2:3: sac: unknown field `batchsize`"),
            "{e}"
        );
        let e = RlParams::from_yaml_str("x.yaml", "sac:\n  tau: 2\n").unwrap_err();
        assert_eq!(e.to_string(), "x.yaml: sac.tau = 2 must be in (0, 1]");
        let e = RlParams::from_yaml_str("x.yaml", "print:\n  p_start_in_turns: 1.5\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "x.yaml: print.p_start_in_turns = 1.5 must be in [0, 1]"
        );
        let e = RlParams::from_yaml_str("x.yaml", "print:\n  rot_length_m: -1\n").unwrap_err();
        assert_eq!(e.to_string(), "x.yaml: print.rot_length_m = -1 must be ≥ 0");
        let e =
            RlParams::from_yaml_str("x.yaml", "dagger:\n  every_env_steps: 10\n  rollouts: 0\n")
                .unwrap_err();
        assert!(
            e.to_string()
                .contains("dagger.rollouts = 0 must be ≥ 1 when dagger.every_env_steps > 0"),
            "{e}"
        );
        let e = RlParams::from_yaml_str("x.yaml", "sac:\n  actor_ema: 1.0\n").unwrap_err();
        assert_eq!(e.to_string(), "x.yaml: sac.actor_ema = 1 must be in [0, 1)");
        let e = RlParams::from_yaml_str("x.yaml", "sac:\n  actor_ema: -0.5\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "x.yaml: sac.actor_ema = -0.5 must be in [0, 1)"
        );
    }

    /// The termination limits keep their recipe keys on the way in and out (policy files
    /// keep their layout); the Rust field names are not keys.
    #[test]
    fn termination_limits_keep_their_keys() {
        let p = RlParams::from_yaml_str(
            "x.yaml",
            "print:\n  max_error_mm: 7.5\n  max_error_deg: 3.0\n",
        )
        .unwrap();
        assert_eq!(p.print.terminate_above_mm, 7.5);
        assert_eq!(p.print.terminate_above_deg, 3.0);
        let written = serde_json::to_value(&p.print).unwrap();
        assert_eq!(written["max_error_mm"], 7.5);
        assert_eq!(written["max_error_deg"], 3.0);
        assert!(written.get("terminate_above_mm").is_none());
        let e =
            RlParams::from_yaml_str("x.yaml", "print:\n  terminate_above_mm: 7.5\n").unwrap_err();
        assert!(e.to_string().contains("terminate_above_mm"), "{e}");
        let e = RlParams::from_yaml_str("x.yaml", "print:\n  max_error_mm: 0.0\n").unwrap_err();
        assert!(e.to_string().contains("print.max_error_mm"), "{e}");
    }

    #[test]
    fn every_shipped_recipe_parses_and_validates() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../params/rl");
        let mut n = 0;
        for e in std::fs::read_dir(&dir).unwrap() {
            let path = e.unwrap().path();
            if path.extension().is_some_and(|x| x == "yaml") {
                RlParams::from_yaml_file(&path).unwrap_or_else(|e| panic!("{e}"));
                n += 1;
            }
        }
        assert!(n >= 5, "only {n} recipes in {}", dir.display());
    }

    #[test]
    fn replacement_and_selection_rules_parse_by_name() {
        let p = RlParams::default();
        assert_eq!(p.dagger.replace, PairReplacement::Random);
        assert_eq!(p.train.select, EvalSelection::AllPoints);
        let p = RlParams::from_yaml_str(
            "x.yaml",
            "dagger:\n  replace: oldest\ntrain:\n  select: print_points\n",
        )
        .unwrap();
        assert_eq!(p.dagger.replace, PairReplacement::Oldest);
        assert_eq!(p.train.select, EvalSelection::PrintPoints);
        let e = RlParams::from_yaml_str("x.yaml", "dagger:\n  replace: newest\n").unwrap_err();
        assert!(e.to_string().contains("unknown variant `newest`"), "{e}");
    }
}
