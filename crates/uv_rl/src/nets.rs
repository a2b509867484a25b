//! Network construction. One function builds each network, for trainer and planner
//! alike, so a saved checkpoint always loads into the same layout.

use tch::nn;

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

#[cfg(test)]
mod tests {
    use super::*;
    use tch::{nn::Module, Device, Kind, Tensor};

    #[test]
    fn libtorch_runs_a_tensor_op() {
        let a = Tensor::from_slice(&[1.0f32, 2.0, 3.0]);
        let b = Tensor::from_slice(&[4.0f32, 5.0, 6.0]);
        let dot = (&a * &b).sum(Kind::Float).double_value(&[]);
        assert_eq!(dot, 32.0);
    }

    #[test]
    fn mlp_has_the_requested_shape_and_is_seeded() {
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
