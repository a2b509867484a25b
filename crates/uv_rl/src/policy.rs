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
use crate::params::PrintMdpParams;

/// What a shipped policy file carries beside its weights (`NAME.json` next to
/// `NAME.safetensors`): the network shapes and the MDP it was trained on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyMeta {
    pub spec: NetSpec,
    pub env: String,
    pub algo: String,
    pub print: PrintMdpParams,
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
    /// out once per reference point). With AVX, eight rows at a time (session 14): the
    /// windshield's gail-sac plan went from ≈ 345 to ≈ 135 ms, the same plan bit for bit.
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
    /// `y = W·x + b`, each output exactly [`row_dot`] (the order of every float operation
    /// is fixed, so the plans a policy makes do not depend on the CPU). On a CPU with AVX,
    /// [`matvec_avx`] does the same operations lane for lane, eight rows at a time.
    fn forward(&self, x: &[f32], y: &mut Vec<f32>) {
        // the layers are chained by construction (dense_layers checks each shape), and
        // both paths below take the input tail from `x[inputs - inputs % 8..]`
        debug_assert_eq!(x.len(), self.inputs, "layer input width");
        y.clear();
        y.resize(self.b.len(), 0.0);
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx") {
            #[allow(unsafe_code)]
            // SAFETY: the check above has confirmed that this CPU executes AVX, the one
            // requirement of `matvec_avx`.
            unsafe {
                matvec_avx(&self.w, self.inputs, &self.b, x, y)
            };
            return;
        }
        matvec(&self.w, self.inputs, &self.b, x, y);
    }
}

/// Row `row` · `x` + `b`: eight partial sums over the first multiple of eight inputs
/// (lane l takes inputs l, l + 8, …), then [`finish_dot`].
#[inline(always)]
fn row_dot(row: &[f32], x: &[f32], b: f32) -> f32 {
    let mut acc = [0.0f32; 8];
    let mut rc = row.chunks_exact(8);
    let mut xc = x.chunks_exact(8);
    for (r, v) in (&mut rc).zip(&mut xc) {
        for l in 0..8 {
            acc[l] += r[l] * v[l];
        }
    }
    finish_dot(&acc, rc.remainder(), xc.remainder(), b)
}

/// The end of [`row_dot`]: the lanes summed in order, the inputs past the last multiple
/// of eight, the bias.
#[inline(always)]
fn finish_dot(acc: &[f32; 8], row_tail: &[f32], x_tail: &[f32], b: f32) -> f32 {
    let tail: f32 = row_tail.iter().zip(x_tail).map(|(a, b)| a * b).sum();
    acc.iter().sum::<f32>() + tail + b
}

/// `y = W·x + b` for W row-major [y.len() × inputs], one [`row_dot`] per output.
fn matvec(w: &[f32], inputs: usize, b: &[f32], x: &[f32], y: &mut [f32]) {
    for ((row, b), y) in w.chunks_exact(inputs).zip(b).zip(y) {
        *y = row_dot(row, x, *b);
    }
}

/// Rows that [`matvec_avx`] takes at once: eight independent sums in flight hide the
/// latency of the additions.
#[cfg(target_arch = "x86_64")]
const AVX_ROWS: usize = 8;

/// [`matvec`] with AVX: the eight partial sums of a row are one 256-bit register, updated
/// by a separate multiply and add (the same two roundings as `acc[l] += r[l] * v[l]`; a
/// fused multiply-add would round once and change the actions), [`AVX_ROWS`] rows at a
/// time; the rows left over go through [`row_dot`].
///
/// # Safety
/// The CPU must execute AVX.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[target_feature(enable = "avx")]
unsafe fn matvec_avx(w: &[f32], inputs: usize, b: &[f32], x: &[f32], y: &mut [f32]) {
    use std::arch::x86_64::{
        __m256, _mm256_add_ps, _mm256_loadu_ps, _mm256_mul_ps, _mm256_setzero_ps, _mm256_storeu_ps,
    };
    let body = inputs - inputs % 8;
    let x_body = &x[..body];
    let mut blocks = w.chunks_exact(AVX_ROWS * inputs);
    let mut outs = y.chunks_exact_mut(AVX_ROWS);
    let mut biases = b.chunks_exact(AVX_ROWS);
    for ((block, out), bias) in (&mut blocks).zip(&mut outs).zip(&mut biases) {
        // SAFETY: AVX is available (this function's contract); every load reads eight
        // floats of a slice of exactly eight (`chunks_exact(8)` of `x_body`, and the
        // bounds-checked `block[k * inputs + c..k * inputs + c + 8]`), every store writes
        // the eight floats of `lanes`.
        unsafe {
            let mut acc: [__m256; AVX_ROWS] = [_mm256_setzero_ps(); AVX_ROWS];
            for (c, v) in (0..body).step_by(8).zip(x_body.chunks_exact(8)) {
                let v = _mm256_loadu_ps(v.as_ptr());
                for (k, a) in acc.iter_mut().enumerate() {
                    let r = &block[k * inputs + c..k * inputs + c + 8];
                    *a = _mm256_add_ps(*a, _mm256_mul_ps(_mm256_loadu_ps(r.as_ptr()), v));
                }
            }
            for (k, a) in acc.iter().enumerate() {
                let mut lanes = [0.0f32; 8];
                _mm256_storeu_ps(lanes.as_mut_ptr(), *a);
                let row = &block[k * inputs..(k + 1) * inputs];
                out[k] = finish_dot(&lanes, &row[body..], &x[body..], bias[k]);
            }
        }
    }
    matvec(
        blocks.remainder(),
        inputs,
        biases.remainder(),
        x,
        outs.into_remainder(),
    );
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every output of the blocked kernel (both builds of it) equals [`row_dot`] bit for
    /// bit, for shapes with and without a tail of rows and inputs.
    #[test]
    fn matvec_is_row_dot_bit_for_bit() {
        let mut rng = uv_core::SplitMix64::new(7);
        let mut draw = || rng.range(-1.0, 1.0) as f32;
        for inputs in [1, 7, 8, 9, 30, 64, 256] {
            for outputs in [1, 3, 7, 8, 9, 12, 17, 256] {
                let w: Vec<f32> = (0..inputs * outputs).map(|_| draw()).collect();
                let b: Vec<f32> = (0..outputs).map(|_| draw()).collect();
                let x: Vec<f32> = (0..inputs).map(|_| draw()).collect();
                let want: Vec<u32> = w
                    .chunks_exact(inputs)
                    .zip(&b)
                    .map(|(row, b)| row_dot(row, &x, *b).to_bits())
                    .collect();
                let mut y = vec![0.0; outputs];
                matvec(&w, inputs, &b, &x, &mut y);
                let got: Vec<u32> = y.iter().map(|v| v.to_bits()).collect();
                assert_eq!(got, want, "{outputs}×{inputs}");
                #[cfg(target_arch = "x86_64")]
                if std::is_x86_feature_detected!("avx") {
                    let mut y = vec![0.0; outputs];
                    #[allow(unsafe_code)]
                    // SAFETY: AVX is available (checked above).
                    unsafe {
                        matvec_avx(&w, inputs, &b, &x, &mut y)
                    };
                    let got: Vec<u32> = y.iter().map(|v| v.to_bits()).collect();
                    assert_eq!(got, want, "{outputs}×{inputs} with AVX");
                }
                let layer = DenseLayer { inputs, w, b };
                let mut y = Vec::new();
                layer.forward(&x, &mut y);
                let got: Vec<u32> = y.iter().map(|v| v.to_bits()).collect();
                assert_eq!(got, want, "{outputs}×{inputs} through forward");
            }
        }
    }
}
