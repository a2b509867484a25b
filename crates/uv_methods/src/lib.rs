//! # uv_methods
//!
//! Every planning method of the project behind one interface ([`Planner`]) and one
//! registry of them ([`Registry`]), which `uv_print plan`, `uv_print parts`, `uv_print demo`
//! and the planner node all go through (issue 22, item 2):
//!
//! * `move`, `ga`, `pso` and `optimal` from `uv_planning`;
//! * the learned policies `gail-sac`, `sac` and `bc` (`bc-sac`, the name `uv_print train`
//!   uses, is the same method) from `uv_rl`, each a policy file loaded once.
//!
//! Every method returns the same [`Plan`] (`uv_planning`'s): the timed trajectory, the per-point
//! diagnostics of the check every plan gets (forward kinematics against the reference, reach,
//! branches, held speed; `uv_planning::check_plan`) and the notes. Timing follows the
//! planner parameters' `common.timing` for every method (the print-grade planner is always
//! timed within the limits).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use uv_core::ReferencePath;
use uv_kinematics::{FrameId, Robot};
use uv_planning::{Method, Plan, PlannerConfig};
use uv_rl::policy::PrintPolicy;

/// One planning method, by its name on the command line and over ROS.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum MethodId {
    Move,
    Ga,
    Pso,
    Optimal,
    GailSac,
    Sac,
    Bc,
}

impl MethodId {
    /// Every method, in the order the tools list them.
    pub const ALL: [MethodId; 7] = [
        MethodId::Move,
        MethodId::Ga,
        MethodId::Pso,
        MethodId::Optimal,
        MethodId::GailSac,
        MethodId::Sac,
        MethodId::Bc,
    ];

    pub const fn name(self) -> &'static str {
        match self {
            MethodId::Move => "move",
            MethodId::Ga => "ga",
            MethodId::Pso => "pso",
            MethodId::Optimal => "optimal",
            MethodId::GailSac => "gail-sac",
            MethodId::Sac => "sac",
            MethodId::Bc => "bc",
        }
    }

    /// A name as users write it: [`MethodId::name`], or `bc-sac` for `bc`.
    pub fn parse(name: &str) -> Option<MethodId> {
        match name {
            "bc-sac" => Some(MethodId::Bc),
            _ => MethodId::ALL.into_iter().find(|m| m.name() == name),
        }
    }

    /// The `uv_planning` method, for the classical planners.
    pub const fn classical(self) -> Option<Method> {
        match self {
            MethodId::Move => Some(Method::Move),
            MethodId::Ga => Some(Method::Ga),
            MethodId::Pso => Some(Method::Pso),
            MethodId::Optimal => Some(Method::Optimal),
            _ => None,
        }
    }

    /// The name `uv_print train --algo` trains a learned method's policy under (`bc-sac` for
    /// `bc`).
    pub fn train_algo(self) -> &'static str {
        match self {
            MethodId::Bc => "bc-sac",
            m => m.name(),
        }
    }

    /// Whether the method is a learned policy (needs a policy file).
    pub fn is_learned(self) -> bool {
        self.classical().is_none()
    }

    /// The shipped policy of a learned method, relative to the repository's root
    /// (`policies/windshield_<method>.safetensors`).
    pub fn shipped_policy(self) -> Option<&'static str> {
        match self {
            MethodId::GailSac => Some("policies/windshield_gail_sac.safetensors"),
            MethodId::Sac => Some("policies/windshield_sac.safetensors"),
            MethodId::Bc => Some("policies/windshield_bc_sac.safetensors"),
            _ => None,
        }
    }

    /// The shipped policy of a learned method in this checkout ([`MethodId::shipped_policy`]).
    pub fn default_policy(self) -> Option<PathBuf> {
        self.shipped_policy().map(|file| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../..")
                .join(file)
        })
    }

    /// Every method name, comma-separated (for messages).
    pub fn names() -> String {
        MethodId::ALL
            .iter()
            .map(|m| m.name())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The repository's `policies/` folder.
pub fn policies_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../policies")
}

/// Why a method could not plan.
#[derive(Debug, thiserror::Error)]
pub enum MethodError {
    #[error("unknown method `{name}`; expected one of {expected}")]
    Unknown { name: String, expected: String },
    #[error("{method}: {reason}")]
    NoPolicy {
        method: &'static str,
        reason: String,
    },
    // the inner error's text is part of the message (not a `source`, which anyhow's `{:#}`
    // would print a second time)
    #[error("{method}: {error}")]
    Plan {
        method: &'static str,
        error: uv_planning::PlanError,
    },
    #[error("{method}: {error}")]
    Policy {
        method: &'static str,
        error: uv_rl::RlError,
    },
}

/// One planning method.
pub trait Planner {
    fn id(&self) -> MethodId;
    /// Plan `reference` on `robot` (tool frame `tcp`) with the planner parameters `cfg`.
    fn plan(
        &self,
        robot: &Robot,
        tcp: FrameId,
        reference: &ReferencePath,
        cfg: &PlannerConfig,
    ) -> Result<Plan, MethodError>;
}

/// MOVE, GA, PSO or the print-grade planner.
#[derive(Debug, Clone, Copy)]
pub struct Classical(pub Method);

impl Planner for Classical {
    fn id(&self) -> MethodId {
        // exhaustive: a new `Method` fails to compile here until it has its `MethodId`
        match self.0 {
            Method::Move => MethodId::Move,
            Method::Ga => MethodId::Ga,
            Method::Pso => MethodId::Pso,
            Method::Optimal => MethodId::Optimal,
        }
    }

    fn plan(
        &self,
        robot: &Robot,
        tcp: FrameId,
        reference: &ReferencePath,
        cfg: &PlannerConfig,
    ) -> Result<Plan, MethodError> {
        let method = self.id();
        uv_planning::plan(robot, tcp, reference, self.0, cfg).map_err(|error| MethodError::Plan {
            method: method.name(),
            error,
        })
    }
}

/// Why a learned method has no policy (kept by [`Learned`], answered to every request).
#[derive(Debug, thiserror::Error)]
pub enum PolicyUnavailable {
    /// No file at the configured path.
    #[error("no policy file at {file} (train one: uv_print train --env print --algo {algo} --reference ref.json --out DIR)")]
    Missing {
        /// The policy file.
        file: String,
        /// The `uv_print train --algo` that makes one.
        algo: &'static str,
    },
    /// No file where a node parameter points (the planner node's wording: the other
    /// methods and the parameter to set).
    #[error("the {method} policy file {file} is missing; use move, ga, pso or optimal, or set {parameter}")]
    MissingParameterFile {
        /// The method's name.
        method: &'static str,
        /// The policy file.
        file: String,
        /// The node parameter that names it.
        parameter: String,
    },
    /// The file is there but does not load.
    #[error("loading {file}: {error}")]
    Unreadable {
        /// The policy file.
        file: String,
        /// What uv_rl found.
        error: uv_rl::RlError,
    },
}

/// A learned policy, loaded once from its file.
#[derive(Debug)]
pub struct Learned {
    pub method: MethodId,
    pub file: PathBuf,
    /// The policy, or why it could not be loaded (answered to every request for it).
    pub policy: Result<PrintPolicy, PolicyUnavailable>,
    /// Also write the bounded `--refine` correction (at most this much per joint, rad).
    pub refine_max_rad: Option<f64>,
}

impl Learned {
    /// Load the policy of `method` from `file`; a missing or unreadable file is kept as
    /// the reason, so that the other methods still work.
    pub fn load(method: MethodId, file: &Path) -> Self {
        let policy = Self::read(file).unwrap_or_else(|| {
            Err(PolicyUnavailable::Missing {
                file: file.display().to_string(),
                algo: method.train_algo(),
            })
        });
        Self::with(method, file, policy)
    }

    /// Load the policy of `method` as a node's parameter `parameter` names it: a file
    /// that exists but does not load is an error (a bad parameter); a missing one is kept
    /// as the reason, with the parameter that names it.
    pub fn load_parameter(
        method: MethodId,
        file: &Path,
        parameter: &str,
    ) -> Result<Self, PolicyUnavailable> {
        let policy = match Self::read(file) {
            Some(loaded) => Ok(loaded?),
            None => Err(PolicyUnavailable::MissingParameterFile {
                method: method.name(),
                file: file.display().to_string(),
                parameter: parameter.to_string(),
            }),
        };
        Ok(Self::with(method, file, policy))
    }

    /// The policy in `file`, or why it does not load; None when there is no file.
    fn read(file: &Path) -> Option<Result<PrintPolicy, PolicyUnavailable>> {
        if !file.exists() {
            return None;
        }
        // batch-1 inference: one libtorch thread is fastest
        uv_rl::set_torch_threads(1);
        Some(
            PrintPolicy::load(file).map_err(|error| PolicyUnavailable::Unreadable {
                file: file.display().to_string(),
                error,
            }),
        )
    }

    fn with(method: MethodId, file: &Path, policy: Result<PrintPolicy, PolicyUnavailable>) -> Self {
        Learned {
            method,
            file: file.to_path_buf(),
            policy,
            refine_max_rad: None,
        }
    }
}

impl Planner for Learned {
    fn id(&self) -> MethodId {
        self.method
    }

    fn plan(
        &self,
        robot: &Robot,
        tcp: FrameId,
        reference: &ReferencePath,
        cfg: &PlannerConfig,
    ) -> Result<Plan, MethodError> {
        let name = self.method.name();
        let policy = self.policy.as_ref().map_err(|why| MethodError::NoPolicy {
            method: name,
            reason: why.to_string(),
        })?;
        uv_rl::plan::plan_timed(
            &Arc::new(robot.clone()),
            tcp,
            reference,
            policy,
            &self.file.display().to_string(),
            self.refine_max_rad,
            cfg,
        )
        .map_err(|error| MethodError::Policy {
            method: name,
            error,
        })
    }
}

/// The policy file of each learned method (`None`: the shipped one).
#[derive(Debug, Clone, Default)]
pub struct PolicyFiles {
    pub gail_sac: Option<PathBuf>,
    pub sac: Option<PathBuf>,
    pub bc: Option<PathBuf>,
}

impl PolicyFiles {
    fn get(&self, m: MethodId) -> Option<PathBuf> {
        match m {
            MethodId::GailSac => self.gail_sac.clone(),
            MethodId::Sac => self.sac.clone(),
            MethodId::Bc => self.bc.clone(),
            _ => None,
        }
        .or_else(|| m.default_policy())
    }
}

/// Every method, ready to plan.
pub struct Registry {
    planners: Vec<Box<dyn Planner>>,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list()
            .entries(self.planners.iter().map(|p| p.id().name()))
            .finish()
    }
}

impl Registry {
    /// All seven methods, the learned ones with their policy files (loaded now).
    pub fn new(files: &PolicyFiles) -> Self {
        Self::with(&MethodId::ALL, files)
    }

    /// Only `methods` (a learned method's policy is loaded only when asked for).
    pub fn with(methods: &[MethodId], files: &PolicyFiles) -> Self {
        let planners = methods
            .iter()
            .map(|&m| -> Box<dyn Planner> {
                match m.classical() {
                    Some(c) => Box::new(Classical(c)),
                    // every learned method has a default policy path
                    None => Box::new(Learned::load(m, &files.get(m).unwrap_or_default())),
                }
            })
            .collect();
        Registry { planners }
    }

    /// A registry of the given planners (tests, a single policy with `--refine`).
    pub fn from_planners(planners: Vec<Box<dyn Planner>>) -> Self {
        Registry { planners }
    }

    pub fn iter(&self) -> impl Iterator<Item = &dyn Planner> {
        self.planners.iter().map(|p| p.as_ref())
    }

    /// The planner of a method name ([`MethodId::parse`]).
    pub fn get(&self, name: &str) -> Result<&dyn Planner, MethodError> {
        let unknown = || MethodError::Unknown {
            name: name.to_owned(),
            expected: MethodId::names(),
        };
        let id = MethodId::parse(name).ok_or_else(unknown)?;
        self.iter().find(|p| p.id() == id).ok_or_else(unknown)
    }

    /// Plan with the method called `name`.
    pub fn plan(
        &self,
        name: &str,
        robot: &Robot,
        tcp: FrameId,
        reference: &ReferencePath,
        cfg: &PlannerConfig,
    ) -> Result<Plan, MethodError> {
        self.get(name)?.plan(robot, tcp, reference, cfg)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn names_round_trip_and_bc_sac_is_bc() {
        for m in MethodId::ALL {
            assert_eq!(MethodId::parse(m.name()), Some(m));
        }
        assert_eq!(MethodId::parse("bc-sac"), Some(MethodId::Bc));
        assert_eq!(MethodId::Bc.train_algo(), "bc-sac");
        assert_eq!(MethodId::GailSac.train_algo(), "gail-sac");
        assert_eq!(MethodId::parse("her-sac"), None);
        assert_eq!(
            MethodId::names(),
            "move, ga, pso, optimal, gail-sac, sac, bc"
        );
        for m in MethodId::ALL {
            assert_eq!(m.is_learned(), m.default_policy().is_some(), "{m:?}");
        }
    }

    /// As the planner node loads its policy parameters: a file that does not load is an
    /// error naming it, a missing one a reason naming the parameter.
    #[test]
    fn a_policy_parameter_that_does_not_load_is_refused_a_missing_one_kept() {
        let dir = std::env::temp_dir().join(format!("uv_methods_policy_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let garbage = dir.join("garbage.safetensors");
        std::fs::write(&garbage, b"not a policy").unwrap();
        match Learned::load_parameter(MethodId::Sac, &garbage, "sac_policy_file") {
            Err(e @ PolicyUnavailable::Unreadable { .. }) => {
                assert!(e.to_string().contains("garbage.safetensors"), "{e}")
            }
            other => panic!("{:?}", other.map(|l| l.file)),
        }
        let missing = dir.join("missing.safetensors");
        let l = Learned::load_parameter(MethodId::Sac, &missing, "sac_policy_file").unwrap();
        let reason = l.policy.err().unwrap().to_string();
        assert!(
            reason.contains("sac_policy_file") && reason.contains("missing.safetensors"),
            "{reason}"
        );
        // the CLI's loader keeps either as the reason
        assert!(Learned::load(MethodId::Sac, &garbage).policy.is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_registry_plans_with_every_method_or_says_why_not() {
        let robot = uv_kinematics::load_robot(uv_kinematics::default_robot_params_path()).unwrap();
        let tcp = robot.frame("tcp").unwrap();
        let (reference, _) = uv_rl::testing::synthetic_path(&robot, tcp, 60);
        let mut cfg = PlannerConfig::default();
        cfg.ga.generations = 2;
        cfg.pso.iterations = 2;
        let missing = PolicyFiles {
            sac: Some(PathBuf::from("/nonexistent/sac.safetensors")),
            ..PolicyFiles::default()
        };
        let reg = Registry::new(&missing);
        assert_eq!(reg.iter().count(), 7);
        for m in MethodId::ALL {
            let r = reg.plan(m.name(), &robot, tcp, &reference, &cfg);
            match m {
                MethodId::Sac => {
                    let e = r.unwrap_err().to_string();
                    assert!(e.starts_with("sac: no policy file at /nonexistent"), "{e}");
                }
                _ => {
                    let p = r.unwrap();
                    assert_eq!(reg.get(m.name()).unwrap().id(), m);
                    assert_eq!(p.trajectory.points.len(), reference.points.len());
                    assert_eq!(p.policy_figures.is_some(), m.is_learned());
                }
            }
        }
        let e = reg
            .plan("dance", &robot, tcp, &reference, &cfg)
            .unwrap_err();
        assert!(e.to_string().contains("expected one of move, ga"), "{e}");
        // a registry of some methods only answers for those
        let one = Registry::with(&[MethodId::Move], &PolicyFiles::default());
        assert!(one.get("optimal").is_err());
        assert!(one.get("move").is_ok());
    }
}
