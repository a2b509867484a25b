//! The experiment's recipe: `DIR/experiment.yaml` ([`Experiment`]: algorithm, seeds, base
//! recipe, parts by role, stages) with its checks, each stage's recipe (the base with the
//! stage's overlay merged on top) and each part's job (reference and expert, made once).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, ensure, Context as _};
use serde::Deserialize;
use uv_core::JointTrajectory;
use uv_kinematics::{FrameId, Robot};
use uv_planning::{Method, PlannerConfig};
use uv_rl::job::PrintJob;
use uv_rl::train::Algo;
use uv_rl::RlParams;
use uv_toolpath::{RefFrame, ReferencePath};

/// `DIR/experiment.yaml`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// The policy ships as `policies/<name>/`.
    pub name: String,
    /// `sac`, `gail-sac` or `bc-sac` (the printing MDP).
    pub algo: String,
    pub seeds: Vec<u64>,
    /// Base recipe, relative to the experiment directory.
    pub recipe: PathBuf,
    /// Start the first stage from this policy's checkpoint (relative to the repository).
    #[serde(default)]
    pub from: Option<PathBuf>,
    pub parts: PartSets,
    pub stages: Vec<Stage>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartSets {
    pub train: Vec<String>,
    pub select: Vec<String>,
    #[serde(default)]
    pub test: Vec<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stage {
    pub name: String,
    /// Overlay on the base recipe (relative to the experiment directory): only the keys it
    /// changes.
    #[serde(default)]
    pub overlay: Option<PathBuf>,
    pub episodes: usize,
}

/// A part name without its placement (`flat_plate@other` → `flat_plate`).
fn part_of(name: &str) -> &str {
    name.split_once('@').map_or(name, |(p, _)| p)
}

impl Experiment {
    pub fn load(dir: &Path) -> anyhow::Result<Self> {
        let file = dir.join("experiment.yaml");
        let e: Experiment = uv_core::yaml::read(&file)?;
        e.validate()
            .with_context(|| format!("{}", file.display()))?;
        Ok(e)
    }

    fn validate(&self) -> anyhow::Result<()> {
        ensure!(
            !self.name.is_empty()
                && self
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-'),
            "name: `{}` must be letters, digits, _ or - (it names policies/<name>/)",
            self.name
        );
        ensure!(!self.seeds.is_empty(), "seeds: at least one");
        ensure!(!self.stages.is_empty(), "stages: at least one");
        ensure!(
            !self.parts.train.is_empty(),
            "parts.train: at least one part"
        );
        ensure!(
            !self.parts.select.is_empty(),
            "parts.select: at least one part (the best policy is chosen on them, never on the test parts)"
        );
        let mut seen: BTreeMap<&str, &str> = BTreeMap::new();
        for (role, names) in [
            ("train", &self.parts.train),
            ("select", &self.parts.select),
            ("test", &self.parts.test),
        ] {
            for n in names {
                if let Some(other) = seen.insert(part_of(n), role) {
                    ensure!(
                        other == role,
                        "parts: `{}` is in both {other} and {role}; a part (at any placement) belongs to one set",
                        part_of(n)
                    );
                }
            }
        }
        let mut seeds = std::collections::BTreeSet::new();
        for s in &self.seeds {
            ensure!(seeds.insert(*s), "seeds: {s} twice");
        }
        ensure!(
            self.name != "training",
            "name: `training` is policies/training/ (the shipped training logs); choose another"
        );
        let mut stages = std::collections::BTreeSet::new();
        for s in &self.stages {
            ensure!(
                !s.name.is_empty()
                    && s.name
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-'),
                "stages: name `{}` must be letters, digits, _ or - (it names a directory)",
                s.name
            );
            ensure!(stages.insert(s.name.as_str()), "stages: `{}` twice", s.name);
            ensure!(s.episodes > 0, "stages.{}: episodes must be > 0", s.name);
        }
        algo(&self.algo)?;
        Ok(())
    }

    /// Every part with its role, training parts first.
    pub(super) fn roles(&self) -> Vec<(String, &'static str)> {
        let mut v = Vec::new();
        for (role, names) in [
            ("train", &self.parts.train),
            ("select", &self.parts.select),
            ("test", &self.parts.test),
        ] {
            v.extend(names.iter().map(|n| (n.clone(), role)));
        }
        v
    }
}

/// The experiment's `algo` (uv_rl's names): any method that trains on the printing MDP,
/// i.e. all but HER-SAC (its relabelling needs a goal-conditioned environment).
pub(super) fn algo(name: &str) -> anyhow::Result<Algo> {
    match name.parse::<Algo>() {
        Ok(Algo::HerSac) | Err(_) => {
            bail!("algo: `{name}` is not one of sac, gail-sac, bc-sac")
        }
        Ok(algo) => Ok(algo),
    }
}

/// Overlay `top` on `base`: mappings merge key by key, anything else is replaced.
pub fn merge_yaml(base: &mut serde_yaml::Value, top: serde_yaml::Value) {
    match (base, top) {
        (serde_yaml::Value::Mapping(b), serde_yaml::Value::Mapping(t)) => {
            for (k, v) in t {
                match b.get_mut(&k) {
                    Some(slot) => merge_yaml(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

/// The recipe of a stage: the base with the stage's overlay on top.
pub(super) fn stage_params(
    dir: &Path,
    exp: &Experiment,
    stage: &Stage,
) -> anyhow::Result<RlParams> {
    let read = |rel: &Path| -> anyhow::Result<serde_yaml::Value> {
        Ok(uv_core::yaml::read(&dir.join(rel))?)
    };
    let mut v = read(&exp.recipe)?;
    let mut name = exp.recipe.display().to_string();
    if let Some(o) = &stage.overlay {
        merge_yaml(&mut v, read(o)?);
        name = format!("{name} + {}", o.display());
    }
    // from the merged value: a line number of its re-serialised text would point nowhere
    Ok(RlParams::from_yaml_value(
        &format!("{} ({name})", dir.display()),
        v,
    )?)
}

/// A part's reference and expert, imported and planned once into `RUN/experts/<part>/`.
pub(super) fn part_job(
    robot: &Robot,
    tcp: FrameId,
    run: &Path,
    name: &str,
    cfg: &PlannerConfig,
) -> anyhow::Result<PrintJob> {
    let (part, placement) = match name.split_once('@') {
        None => (name, "default"),
        Some((p, "other")) => (p, "other"),
        Some((_, pl)) => bail!("part `{name}`: placement `{pl}` is not `other`"),
    };
    let dir = run.join("experts").join(name);
    let (ref_file, expert_file) = (dir.join("ref.json"), dir.join("expert.json"));
    if !(ref_file.is_file() && expert_file.is_file()) {
        let cases =
            crate::cmd_parts::cases(&crate::cmd_parts::repo().join("parts"), &[part.to_owned()])?;
        let case = cases
            .iter()
            .find(|c| c.placement == placement)
            .with_context(|| format!("part `{name}`: no such corpus part (see parts/README.md)"))?;
        ensure!(
            case.expect == uv_toolpath::corpus::Expect::Printable,
            "part `{name}`: its {placement} placement is out of reach"
        );
        let reference =
            uv_toolpath::import_file(&case.program, None, &case.params, RefFrame::BaseLink)
                .with_context(|| format!("part `{name}`: importing {}", case.program.display()))?
                .reference;
        eprintln!("experiment: planning the expert of {name} with optimal");
        let planned = uv_planning::plan(robot, tcp, &reference, Method::Optimal, cfg)
            .with_context(|| format!("part `{name}`: planning its expert"))?;
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        // written beside and renamed into place: a stop mid-write leaves no half file that
        // a later run would take for the expert
        let (ref_tmp, expert_tmp) = (dir.join("ref.json.tmp"), dir.join("expert.json.tmp"));
        reference.save(&ref_tmp)?;
        planned.trajectory.save(&expert_tmp)?;
        std::fs::rename(&ref_tmp, &ref_file)
            .with_context(|| format!("writing {}", ref_file.display()))?;
        std::fs::rename(&expert_tmp, &expert_file)
            .with_context(|| format!("writing {}", expert_file.display()))?;
    }
    Ok(PrintJob {
        reference: ReferencePath::load(&ref_file)?,
        reference_name: name.to_owned(),
        expert: JointTrajectory::load(&expert_file)?,
        window: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlays_merge_key_by_key() {
        let mut base: serde_yaml::Value =
            serde_yaml::from_str("sac: {lr_actor: 0.1, batch_size: 8}\ntrain: {n_envs: 2}\n")
                .unwrap();
        let top: serde_yaml::Value =
            serde_yaml::from_str("sac: {lr_actor: 0.2}\nprint: {horizon: 9}\n").unwrap();
        merge_yaml(&mut base, top);
        let want: serde_yaml::Value = serde_yaml::from_str(
            "sac: {lr_actor: 0.2, batch_size: 8}\ntrain: {n_envs: 2}\nprint: {horizon: 9}\n",
        )
        .unwrap();
        assert_eq!(base, want);
    }

    fn exp(yaml: &str) -> anyhow::Result<Experiment> {
        let e: Experiment = serde_yaml::from_str(yaml)?;
        e.validate()?;
        Ok(e)
    }

    #[test]
    fn a_part_belongs_to_one_set_at_any_placement() {
        let ok = "name: x\nalgo: gail-sac\nseeds: [1]\nrecipe: base.yaml\nparts: {train: [a, a@other], select: [b], test: [c]}\nstages: [{name: s, episodes: 1}]\n";
        assert!(exp(ok).is_ok());
        let leak = ok.replace("test: [c]", "test: [a@other]");
        let e = format!("{:#}", exp(&leak).unwrap_err());
        assert!(e.contains("`a` is in both train and test"), "{e}");
        let no_select = ok.replace("select: [b]", "select: []");
        let e = format!("{:#}", exp(&no_select).unwrap_err());
        assert!(e.contains("parts.select"), "{e}");
        let bad_algo = ok.replace("gail-sac", "her-sac");
        assert!(format!("{:#}", exp(&bad_algo).unwrap_err()).contains("her-sac"));
        let twice = ok.replace(
            "[{name: s, episodes: 1}]",
            "[{name: s, episodes: 1}, {name: s, episodes: 2}]",
        );
        assert!(format!("{:#}", exp(&twice).unwrap_err()).contains("`s` twice"));
        let seeds = ok.replace("seeds: [1]", "seeds: [1, 1]");
        assert!(format!("{:#}", exp(&seeds).unwrap_err()).contains("seeds: 1 twice"));
        let escape = ok.replace("{name: s,", "{name: ../s,");
        assert!(format!("{:#}", exp(&escape).unwrap_err()).contains("names a directory"));
        let training = ok.replace("name: x", "name: training");
        assert!(format!("{:#}", exp(&training).unwrap_err()).contains("policies/training/"));
    }

    #[test]
    fn the_shipped_experiment_file_is_valid() {
        let dir = crate::cmd_parts::repo().join("experiments/general_gail_sac");
        let e = Experiment::load(&dir).unwrap();
        for s in &e.stages {
            stage_params(&dir, &e, s).unwrap();
        }
        assert_eq!(
            stage_params(&dir, &e, &e.stages[0])
                .unwrap()
                .print
                .observation,
            uv_rl::params::Observation::Relative
        );
    }
}
