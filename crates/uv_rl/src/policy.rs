//! The deployed policies (stable-baselines3 keeps its policies apart from its algorithms
//! likewise): [`Policy`], the actor alone as loaded from a `.safetensors` file, with a
//! pure-Rust batch-1 forward pass; [`PrintPolicy`], a policy with the metadata of the MDP
//! it was trained on ([`PolicyMeta`], the `NAME.json` beside `NAME.safetensors`). The
//! algorithms that train them live in [`crate::sac`]; rolling one out over a reference in
//! [`crate::plan`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use tch::{nn, Device, Kind, Tensor};

use crate::error::{io_err, Result, RlError};
use crate::nets::{Actor, NetSpec};
use crate::params::PrintParams;

/// What a shipped policy file carries beside its weights (`NAME.json` next to
/// `NAME.safetensors`): the network shapes and the MDP it was trained on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyMeta {
    pub spec: NetSpec,
    pub env: String,
    pub algo: String,
    pub print: PrintParams,
    /// How it was made: recipe file, seed, episodes, reference.
    pub recipe: String,
    pub seed: u64,
    pub episodes: usize,
    pub reference: String,
    /// The largest head rotation between two consecutive points of the training reference,
    /// degrees (the importer's `max_rotation_step_deg` bounds it). A step's correction range
    /// grows with its rotation, so a reference with coarser turns than this is outside what
    /// the policy was trained on: planning notes it. Absent in files written before it was
    /// recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_rotation_step_deg: Option<f64>,
    /// The largest arc-length step between two consecutive points of the training
    /// reference, mm (the importer's `resample.step_mm` bounds it when resampling is on).
    /// Planning notes a reference with longer steps. Absent in older files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_step_mm: Option<f64>,
    /// Where the whole agent at this policy is kept (a checkpoint directory, relative to
    /// the policy file's folder), so that `uv_print train --from POLICY` can fine-tune it
    /// on another part. Absent when none ships.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint: Option<String>,
}

/// A printing policy with its MDP parameters.
#[derive(Debug)]
pub struct PrintPolicy {
    pub policy: Policy,
    pub meta: PolicyMeta,
}

/// The metadata file of a policy file.
pub fn meta_path(policy: &Path) -> PathBuf {
    policy.with_extension("json")
}

/// The metadata of the policy file `policy` ([`meta_path`]), without its weights.
pub fn read_meta(policy: &Path) -> Result<PolicyMeta> {
    let mp = meta_path(policy);
    let text =
        std::fs::read_to_string(&mp).map_err(|e| io_err(&mp, "read the policy's metadata", e))?;
    serde_json::from_str(&text).map_err(|e| RlError::Checkpoint {
        file: mp.display().to_string(),
        reason: e.to_string(),
    })
}

impl PrintPolicy {
    pub fn load(path: &Path) -> Result<Self> {
        let meta = read_meta(path)?;
        let policy = Policy::load(path, meta.spec.clone())?;
        Ok(PrintPolicy { policy, meta })
    }

    pub fn save_meta(&self, path: &Path) -> Result<()> {
        write_meta(&self.meta, path)
    }
}

pub fn write_meta(meta: &PolicyMeta, policy_path: &Path) -> Result<()> {
    let mp = meta_path(policy_path);
    let text = serde_json::to_string_pretty(meta).map_err(|e| io_err(&mp, "write", e))?;
    std::fs::write(&mp, text + "\n").map_err(|e| io_err(&mp, "write", e))
}

/// A deployed policy: the actor alone, loaded from a `.safetensors` file.
#[derive(Debug)]
pub struct Policy {
    pub spec: NetSpec,
    _vs: nn::VarStore,
    actor: Actor,
    /// The same weights as plain row-major f32 matrices: batch-1 inference without
    /// libtorch's per-call overhead (≈ 4× faster for 256×256; planning rolls the policy
    /// out once per reference point).
    dense: Vec<DenseLayer>,
}

/// One linear layer `y = W·x + b`, W row-major [out × in].
#[derive(Debug)]
struct DenseLayer {
    inputs: usize,
    w: Vec<f32>,
    b: Vec<f32>,
}

impl DenseLayer {
    fn forward(&self, x: &[f32], y: &mut Vec<f32>) {
        y.clear();
        y.extend(
            self.w
                .chunks_exact(self.inputs)
                .zip(&self.b)
                .map(|(row, b)| {
                    // eight partial sums so the loop vectorises
                    let mut acc = [0.0f32; 8];
                    let mut rc = row.chunks_exact(8);
                    let mut xc = x.chunks_exact(8);
                    for (r, v) in (&mut rc).zip(&mut xc) {
                        for l in 0..8 {
                            acc[l] += r[l] * v[l];
                        }
                    }
                    let tail: f32 = rc
                        .remainder()
                        .iter()
                        .zip(xc.remainder())
                        .map(|(a, b)| a * b)
                        .sum();
                    acc.iter().sum::<f32>() + tail + b
                }),
        );
    }
}

/// The actor's linear layers in order, copied out of the variable store.
fn dense_layers(vs: &nn::VarStore, spec: &NetSpec, file: &Path) -> Result<Vec<DenseLayer>> {
    let vars = vs.variables();
    let dims = spec.dims(spec.obs_dim, 2 * spec.act_dim);
    let bad = |reason: String| RlError::Checkpoint {
        file: file.display().to_string(),
        reason,
    };
    (0..dims.len() - 1)
        .map(|i| {
            let get = |what: &str| -> Result<Vec<f32>> {
                let name = format!("actor_l{i}.{what}");
                let t = vars
                    .get(&name)
                    .ok_or_else(|| bad(format!("no tensor {name}")))?;
                Vec::<f32>::try_from(t.flatten(0, -1).to_kind(Kind::Float))
                    .map_err(|e| bad(format!("{name}: {e}")))
            };
            let (w, b) = (get("weight")?, get("bias")?);
            let (inputs, outputs) = (dims[i] as usize, dims[i + 1] as usize);
            if w.len() != inputs * outputs || b.len() != outputs {
                return Err(bad(format!("layer {i} has the wrong shape")));
            }
            Ok(DenseLayer { inputs, w, b })
        })
        .collect()
}

impl Policy {
    /// Load an actor saved by [`crate::sac::Sac::save`] (`dir/actor.safetensors`) or
    /// [`crate::sac::Sac::save_policy`], building it with the same [`Actor::new`].
    pub fn load(path: &Path, spec: NetSpec) -> Result<Self> {
        Self::build(spec, path, |vs| {
            vs.load(path).map_err(|e| RlError::Checkpoint {
                file: path.display().to_string(),
                reason: e.to_string(),
            })
        })
    }

    /// A copy of the actor weights held in `src` (a trainer's store); `name` is what errors
    /// call it.
    pub fn from_store(src: &nn::VarStore, spec: NetSpec, name: &Path) -> Result<Self> {
        Self::build(spec, name, |vs| Ok(vs.copy(src)?))
    }

    /// The actor built by [`Actor::new`], its weights set by `fill`, frozen, with its dense
    /// copy; `name` is what errors call it.
    fn build(
        spec: NetSpec,
        name: &Path,
        fill: impl FnOnce(&mut nn::VarStore) -> Result<()>,
    ) -> Result<Self> {
        let mut vs = nn::VarStore::new(Device::Cpu);
        let actor = Actor::new(&vs.root(), &spec)?;
        fill(&mut vs)?;
        vs.freeze();
        let dense = dense_layers(&vs, &spec, name)?;
        Ok(Policy {
            spec,
            _vs: vs,
            actor,
            dense,
        })
    }

    /// The deterministic action tanh μ(s) for one observation (the dense copy of the
    /// weights; agrees with [`Policy::act_torch`] to float rounding).
    pub fn act(&self, obs: &[f32]) -> Vec<f32> {
        let mut x = obs.to_vec();
        let mut y = Vec::with_capacity(256);
        let last = self.dense.len().saturating_sub(1);
        for (i, layer) in self.dense.iter().enumerate() {
            layer.forward(&x, &mut y);
            if i < last {
                for v in &mut y {
                    *v = v.max(0.0);
                }
            }
            std::mem::swap(&mut x, &mut y);
        }
        x.truncate(self.spec.act_dim as usize);
        for v in &mut x {
            *v = v.tanh();
        }
        x
    }

    /// The same action through libtorch (the network as trained).
    pub fn act_torch(&self, obs: &[f32]) -> Vec<f32> {
        let t = Tensor::from_slice(obs).view([1, self.spec.obs_dim]);
        let a = tch::no_grad(|| self.actor.act(&t));
        a.flatten(0, -1).try_into().unwrap_or_default()
    }
}
