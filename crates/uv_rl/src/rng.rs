//! A small seeded generator (SplitMix64) for environments and replay sampling, so that a
//! seed fixes every random draw outside libtorch; libtorch's own draws (initial weights,
//! policy noise) are fixed by `tch::manual_seed`.

use uv_core::SplitMix64;

/// [`SplitMix64`] (uv_core's, the project's one generator) with a cached Box–Muller normal.
/// Its stream starts at `seed ^ 0x9E37_79B9_7F4A_7C15` (the seeds of the shipped runs name
/// these streams).
#[derive(Debug, Clone, PartialEq)]
pub struct Rng {
    inner: SplitMix64,
    spare: Option<f64>,
}

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self::from_state(seed ^ 0x9E37_79B9_7F4A_7C15)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.inner.next_u64()
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.inner.uniform()
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        self.inner.range(lo, hi)
    }

    /// Uniform integer in [0, n); 0 when n = 0.
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next_u64() % n as u64) as usize
        }
    }

    /// Standard normal.
    pub fn normal(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }

    /// State for checkpoints.
    pub fn state(&self) -> u64 {
        self.inner.state()
    }

    /// Restore from [`Rng::state`].
    pub fn from_state(state: u64) -> Self {
        Rng {
            inner: SplitMix64::new(state),
            spare: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_normals_are_standard() {
        let (mut a, mut b) = (Rng::new(3), Rng::new(3));
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| a.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
    }
}
