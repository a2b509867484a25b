//! What `uv_print train` and `uv_print train --experiment` share: the environment and
//! algorithm names of the command line and `--from`'s checkpoint (a policy file whose
//! metadata names one, or the directory itself).

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::ValueEnum as _;
use uv_rl::train::Algo;

#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnvArg {
    Print,
    Reacher,
}

/// An algorithm on the command line: uv_rl's [`Algo`], by [`Algo::name`] (`bc` is accepted
/// for `bc-sac`, as `Algo`'s own parser does).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AlgoArg(pub Algo);

/// [`Algo::ALL`] as command-line values.
const ALGOS: [AlgoArg; Algo::ALL.len()] = {
    let mut out = [AlgoArg(Algo::Sac); Algo::ALL.len()];
    let mut i = 0;
    while i < Algo::ALL.len() {
        out[i] = AlgoArg(Algo::ALL[i]);
        i += 1;
    }
    out
};

impl clap::ValueEnum for AlgoArg {
    fn value_variants<'a>() -> &'a [Self] {
        &ALGOS
    }
    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        let value = clap::builder::PossibleValue::new(self.0.name());
        Some(match self.0 {
            Algo::BcSac => value.alias("bc"),
            _ => value,
        })
    }
}

/// What `--from` resumes: the checkpoint directory and what it was trained as.
pub(crate) struct From {
    pub(crate) dir: PathBuf,
    pub(crate) env: EnvArg,
    pub(crate) algo: AlgoArg,
    pub(crate) episode: usize,
}

/// `--from POLICY`: a checkpoint directory, or a policy file whose metadata names one
/// (relative to the policy's folder).
pub(crate) fn from_checkpoint(policy: &Path) -> anyhow::Result<From> {
    let dir = if policy.is_dir() {
        policy.to_path_buf()
    } else {
        let meta = uv_rl::policy::read_meta(policy)
            .with_context(|| format!("--from {}", policy.display()))?;
        let rel = meta.checkpoint.with_context(|| {
            format!(
                "--from {}: its metadata names no checkpoint (an actor alone does not fine-tune; give a run's OUT/best/checkpoint)",
                policy.display()
            )
        })?;
        policy.parent().unwrap_or(Path::new(".")).join(rel)
    };
    let state_file = dir.join(uv_rl::train::TrainState::FILE);
    let state = uv_rl::train::TrainState::read(&dir).context("--from")?;
    let env = EnvArg::from_str(&state.env, true)
        .map_err(|e| anyhow::anyhow!("--from: {}: env: {e}", state_file.display()))?;
    let algo = AlgoArg(state.algo);
    let episode = state.episode;
    Ok(From {
        dir,
        env,
        algo,
        episode,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_finds_the_shipped_policys_checkpoint_and_refuses_an_actor_alone() {
        let repo = crate::cmd_parts::repo();
        let shipped = repo.join("policies/windshield_gail_sac.safetensors");
        let f = from_checkpoint(&shipped).unwrap();
        assert_eq!((f.env, f.algo), (EnvArg::Print, AlgoArg(Algo::GailSac)));
        assert!(
            f.dir.join("actor.safetensors").is_file(),
            "{}",
            f.dir.display()
        );
        assert!(f.episode > 0);
        // the same directory given directly
        assert_eq!(from_checkpoint(&f.dir).unwrap().episode, f.episode);
        // a policy whose metadata names no checkpoint
        let e = format!(
            "{:#}",
            from_checkpoint(&repo.join("policies/windshield_bc_sac.safetensors"))
                .err()
                .unwrap()
        );
        assert!(e.contains("names no checkpoint"), "{e}");
        // a checkpoint whose state.json lacks a field: the file and the field are named
        let dir = std::env::temp_dir().join(format!("uvp_from_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("state.json"),
            r#"{"algo": "gail-sac", "env": "print"}"#,
        )
        .unwrap();
        let e = format!("{:#}", from_checkpoint(&dir).err().unwrap());
        std::fs::remove_dir_all(&dir).ok();
        assert!(
            e.contains("state.json") && e.contains("missing field"),
            "{e}"
        );
    }
}
