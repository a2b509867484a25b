//! sin and cos of a few angles at once, inlined into forward kinematics.
//!
//! FK takes the sine and cosine of six half joint angles. The standard library's
//! `sin_cos` is two libm calls (~8 ns each here, with every live value spilled around
//! them); these are inlined, share one range reduction, and the six are computed in one
//! loop without a branch, so the CPU overlaps them.
//!
//! Method: x = k·π/2 + r with k the nearest integer to x·2/π and r from a two-part π/2
//! (the first part has 33 significant bits, so k·part is exact for |k| < 2^20), |r| ≤ π/4;
//! then sin r = r + r³·S(r²) and cos r = 1 − r²/2 + r⁴·C(r²), with S and C the degree-5
//! minimax polynomials published with fdlibm's kernels (their coefficients are facts of
//! the approximation, not code); the quadrant k mod 4 swaps and negates them. |x| above
//! 10⁵ (never a joint angle), infinities and NaN go to the standard library. Agreement
//! with the standard library: 2.2e-16 at most, absolute, over a million arguments in
//! |x| ≤ 10 and another million in |x| ≤ 10⁵ (a test holds it to 2.3e-16 and 4.5e-16).

use std::f64::consts::FRAC_2_PI;

/// π/2's first 33 bits, and the rest.
const PIO2_HI: f64 = 1.570_796_326_734_125_6;
const PIO2_LO: f64 = 6.077_100_506_506_192e-11;
/// Beyond this the reduction is left to the standard library.
const MAX_REDUCED: f64 = 1.0e5;
/// S's coefficients, r³'s first (fdlibm `__kernel_sin`).
const S: [f64; 6] = [
    -1.666_666_666_666_663_2e-1,
    8.333_333_333_322_49e-3,
    -1.984_126_982_985_795e-4,
    2.755_731_370_707_006_8e-6,
    -2.505_076_025_340_686_3e-8,
    1.589_690_995_211_55e-10,
];
/// C's coefficients, r⁴'s first (fdlibm `__kernel_cos`).
const C: [f64; 6] = [
    4.166_666_666_666_66e-2,
    -1.388_888_888_887_411e-3,
    2.480_158_728_947_673e-5,
    -2.755_731_435_139_066_3e-7,
    2.087_572_321_298_175e-9,
    -1.135_964_755_778_819_5e-11,
];

/// `(sin x, cos x)` for each of `x` (see the module doc for the accuracy).
#[inline(always)]
pub(crate) fn sin_cos_batch<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    let mut sin = [0.0; N];
    let mut cos = [0.0; N];
    for ((s, c), &x) in sin.iter_mut().zip(cos.iter_mut()).zip(x) {
        (*s, *c) = sin_cos_reduced(x);
    }
    for ((s, c), &x) in sin.iter_mut().zip(cos.iter_mut()).zip(x) {
        // also NaN, for which the comparison is false
        if x.abs() > MAX_REDUCED || x.is_nan() {
            (*s, *c) = x.sin_cos();
        }
    }
    (sin, cos)
}

/// The method of the module doc for |x| ≤ [`MAX_REDUCED`]; any value otherwise.
#[inline(always)]
fn sin_cos_reduced(x: f64) -> (f64, f64) {
    let k = (x * FRAC_2_PI).round();
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let z = r * r;
    let z2 = z * z;
    let s_poly = (S[0] + S[1] * z) + z2 * (S[2] + S[3] * z) + z2 * z2 * (S[4] + S[5] * z);
    let c_poly = (C[0] + C[1] * z) + z2 * (C[2] + C[3] * z) + z2 * z2 * (C[4] + C[5] * z);
    let sin_r = r + r * z * s_poly;
    let cos_r = (1.0 - 0.5 * z) + z2 * c_poly;
    // the quadrant: k mod 4 (k is a whole number of at most 16 bits here: |x| ≤ 10⁵)
    let quadrant = (k as i64) & 3;
    let (s, c) = if quadrant & 1 == 0 {
        (sin_r, cos_r)
    } else {
        (cos_r, -sin_r)
    };
    if quadrant & 2 == 0 {
        (s, c)
    } else {
        (-s, -c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use uv_core::SplitMix64;

    fn worst_error(range: f64, n: usize, seed: u64) -> (f64, f64) {
        let mut rng = SplitMix64::new(seed);
        let mut worst = (0.0f64, 0.0);
        for _ in 0..n / 4 {
            let x = [0; 4].map(|_| rng.range(-range, range));
            let (s, c) = sin_cos_batch(&x);
            for i in 0..4 {
                let e = (s[i] - x[i].sin()).abs().max((c[i] - x[i].cos()).abs());
                if e > worst.0 {
                    worst = (e, x[i]);
                }
            }
        }
        worst
    }

    #[test]
    fn agrees_with_the_standard_library() {
        for (range, tol, seed) in [(10.0, 2.3e-16, 1), (1.0e5, 4.5e-16, 2)] {
            let (e, x) = worst_error(range, 1_000_000, seed);
            assert!(e <= tol, "{e} off at {x} (|x| ≤ {range}, tolerance {tol})");
        }
    }

    #[test]
    fn quadrant_boundaries_and_special_arguments() {
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
        let x = [
            0.0,
            -0.0,
            FRAC_PI_4,
            -FRAC_PI_4,
            FRAC_PI_2,
            PI,
            -PI,
            1.5 * PI,
            99_999.9,
            1.0e6,
            -3.0e200,
        ];
        let (s, c) = sin_cos_batch(&x);
        for i in 0..x.len() {
            assert!(
                (s[i] - x[i].sin()).abs() <= 1.2e-15 && (c[i] - x[i].cos()).abs() <= 1.2e-15,
                "sin_cos({}) = ({}, {}), want ({}, {})",
                x[i],
                s[i],
                c[i],
                x[i].sin(),
                x[i].cos()
            );
        }
        let (s, c) = sin_cos_batch(&[f64::NAN, f64::NEG_INFINITY]);
        assert!(s.iter().chain(&c).all(|v| v.is_nan()));
    }
}
