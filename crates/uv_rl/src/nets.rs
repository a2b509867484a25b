//! Network construction. One function builds each network, for trainer and planner
//! alike, so a saved checkpoint always loads into the same layout.

use tch::nn::{self, Module};
use tch::{Kind, Tensor};

/// Errors building networks.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NetError {
    #[error("network '{name}' needs at least an input and an output size, got {dims:?}")]
    TooFewLayers { name: String, dims: Vec<i64> },
    #[error("network '{name}': layer size {size} at position {index} must be positive")]
    BadSize {
        name: String,
        index: usize,
        size: i64,
    },
}

/// A multilayer perceptron `dims[0] → … → dims[n]` with ReLU between layers and a linear
/// output. Layers are named `{name}.l{i}` under `vs`.
pub fn mlp(vs: &nn::Path, name: &str, dims: &[i64]) -> Result<nn::Sequential, NetError> {
    if dims.len() < 2 {
        return Err(NetError::TooFewLayers {
            name: name.into(),
            dims: dims.to_vec(),
        });
    }
    if let Some((index, &size)) = dims.iter().enumerate().find(|(_, &d)| d <= 0) {
        return Err(NetError::BadSize {
            name: name.into(),
            index,
            size,
        });
    }
    let mut seq = nn::seq();
    for (i, w) in dims.windows(2).enumerate() {
        seq = seq.add(nn::linear(
            vs / format!("{name}_l{i}"),
            w[0],
            w[1],
            Default::default(),
        ));
        if i + 2 < dims.len() {
            seq = seq.add_fn(|x| x.relu());
        }
    }
    Ok(seq)
}

/// Shapes that fix every network of an agent; saved beside each checkpoint and policy.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetSpec {
    pub obs_dim: i64,
    pub act_dim: i64,
    pub hidden: Vec<i64>,
}

impl NetSpec {
    pub(crate) fn dims(&self, input: i64, output: i64) -> Vec<i64> {
        let mut d = vec![input];
        d.extend(&self.hidden);
        d.push(output);
        d
    }
}

const LOG_STD_MIN: f64 = -20.0;
const LOG_STD_MAX: f64 = 2.0;

/// The tanh-squashed Gaussian policy: `obs → hidden → (mean, log σ)`, variables under
/// `actor_l{i}`. Built by this one function for trainer and planner.
#[derive(Debug)]
pub struct Actor {
    net: nn::Sequential,
    act_dim: i64,
}

impl Actor {
    pub fn new(vs: &nn::Path, spec: &NetSpec) -> Result<Self, NetError> {
        Ok(Actor {
            net: mlp(vs, "actor", &spec.dims(spec.obs_dim, 2 * spec.act_dim))?,
            act_dim: spec.act_dim,
        })
    }

    /// Mean and clamped log σ of the pre-squash Gaussian.
    pub fn dist(&self, obs: &Tensor) -> (Tensor, Tensor) {
        let out = self.net.forward(obs);
        let parts = out.split(self.act_dim, -1);
        (
            parts[0].shallow_clone(),
            parts[1].clamp(LOG_STD_MIN, LOG_STD_MAX),
        )
    }

    /// A reparameterised sample a = tanh(μ + σ·ξ) and its log-probability [B, 1].
    pub fn sample(&self, obs: &Tensor) -> (Tensor, Tensor) {
        let (mean, log_std) = self.dist(obs);
        let std = log_std.exp();
        let xi = mean.randn_like();
        let u = &mean + &std * &xi;
        let a = u.tanh();
        let log_normal = (xi.square() * -0.5) - &log_std - 0.5 * (2.0 * std::f64::consts::PI).ln();
        let log_det = (a.square().neg() + 1.0 + 1e-6).log();
        let logp = (log_normal - log_det).sum_dim_intlist([-1i64].as_slice(), true, Kind::Float);
        (a, logp)
    }

    /// The deterministic action tanh(μ) (deployment).
    pub fn act(&self, obs: &Tensor) -> Tensor {
        self.dist(obs).0.tanh()
    }
}

/// A Q network `(obs, act) → hidden → 1`, variables under `{name}_l{i}`.
#[derive(Debug)]
pub struct Critic {
    net: nn::Sequential,
}

impl Critic {
    pub fn new(vs: &nn::Path, name: &str, spec: &NetSpec) -> Result<Self, NetError> {
        Ok(Critic {
            net: mlp(vs, name, &spec.dims(spec.obs_dim + spec.act_dim, 1))?,
        })
    }

    pub fn q(&self, obs: &Tensor, act: &Tensor) -> Tensor {
        self.net.forward(&Tensor::cat(&[obs, act], -1))
    }
}

/// The GAIL discriminator `D(s, a)`: logit of "expert" (D = σ(logit)), under `disc_l{i}`.
#[derive(Debug)]
pub struct Discriminator {
    net: nn::Sequential,
}

impl Discriminator {
    pub fn new(vs: &nn::Path, spec: &NetSpec) -> Result<Self, NetError> {
        Ok(Discriminator {
            net: mlp(vs, "disc", &spec.dims(spec.obs_dim + spec.act_dim, 1))?,
        })
    }

    pub fn logit(&self, obs: &Tensor, act: &Tensor) -> Tensor {
        self.net.forward(&Tensor::cat(&[obs, act], -1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::Device;

    #[test]
    fn libtorch_runs_a_tensor_op() {
        let a = Tensor::from_slice(&[1.0f32, 2.0, 3.0]);
        let b = Tensor::from_slice(&[4.0f32, 5.0, 6.0]);
        let dot = (&a * &b).sum(Kind::Float).double_value(&[]);
        assert_eq!(dot, 32.0);
    }

    #[test]
    fn mlp_has_the_requested_shape_and_is_seeded() {
        let _rng = crate::TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
        tch::manual_seed(7);
        let vs = nn::VarStore::new(Device::Cpu);
        let net = mlp(&vs.root(), "actor", &[12, 32, 32, 6]).unwrap();
        let x = Tensor::ones([5, 12], (Kind::Float, Device::Cpu));
        let y = net.forward(&x);
        assert_eq!(y.size(), vec![5, 6]);
        assert_eq!(vs.variables().len(), 6); // 3 layers × (weight, bias)
        tch::manual_seed(7);
        let vs2 = nn::VarStore::new(Device::Cpu);
        let net2 = mlp(&vs2.root(), "actor", &[12, 32, 32, 6]).unwrap();
        let diff = (net2.forward(&x) - y).abs().max().double_value(&[]);
        assert_eq!(diff, 0.0);
    }

    #[test]
    fn bad_layer_sizes_are_rejected() {
        let vs = nn::VarStore::new(Device::Cpu);
        let e = mlp(&vs.root(), "critic", &[4, 0, 1])
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "network 'critic': layer size 0 at position 1 must be positive"
        );
        assert!(mlp(&vs.root(), "critic", &[4]).is_err());
    }
}
