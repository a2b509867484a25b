//! atan2 inlined into the IK's solve path.
//!
//! The IK's canonical path takes 17 atan2 per solve, 16 of them at the end in one batch
//! ([`atan2_batch`]); the general path calls [`atan2`] one at a time. glibc's is a call
//! that makes the compiler spill every live value around it; this one is inlined, has no
//! data-dependent branch, and agrees with the standard library's to within 4.5e-16 rad (a
//! test checks it over 2 million arguments, by far the IK's tolerance). In the batch the lanes' chains overlap: the canonical solve
//! went from 666 to 541 ns with the batch alone (session 19).
//!
//! Method: |y|/|x| or its inverse, whichever is ≤ 1, is t ∈ [0, 1]; above tan(π/12),
//! atan t = π/6 + atan((√3 t − 1)/(t + √3)), which brings it into |t| ≤ tan(π/12) (the
//! choice is made before the one division, on num > tan(π/12)·den). There
//! atan t = t + t·z·P(z), z = t², with P the degree-8 Chebyshev fit of
//! (atan √z / √z − 1)/z on [0, tan²(π/12)] (`scripts/fit_atan.py`; relative error of the
//! fit 1e-18, below f64's rounding), evaluated by Estrin's scheme. The quadrant is
//! restored last. Zeros, infinities and NaN go to the standard library's atan2.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI};

const TAN_PI_12: f64 = 0.267_949_192_431_122_7;
const SQRT_3: f64 = 1.732_050_807_568_877_2;
/// P's coefficients, constant term first (`scripts/fit_atan.py`).
const P: [f64; 9] = [
    -0.333_333_333_333_333_3,
    0.199_999_999_999_968_8,
    -0.142_857_142_845_538_13,
    0.111_111_109_445_169_39,
    -0.090_908_970_815_922_11,
    0.076_918_196_381_987_08,
    -0.066_549_450_536_776_58,
    0.057_163_298_944_428_52,
    -0.039_578_935_915_461_96,
];

/// The angle of (x, y) in (−π, π], as `y.atan2(x)` (see the module doc for its accuracy).
#[inline(always)]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    // zeros, infinities and NaN go to the standard library
    if is_special(y, x) {
        return y.atan2(x);
    }
    atan2_regular(y, x)
}

/// [`atan2`] of `N` pairs, bit for bit the same angles. The lanes are computed one after
/// the other without a branch between them (the special arguments are put right in a
/// second pass), so that the CPU overlaps their division and polynomial chains: one
/// atan2 is ~50 cycles of latency, and the IK's 16 deferred ones cost that each when
/// they are interleaved with the code that needs their arguments.
#[inline(always)]
pub(crate) fn atan2_batch<const N: usize>(y: &[f64; N], x: &[f64; N]) -> [f64; N] {
    let mut angle = [0.0; N];
    for ((a, &y), &x) in angle.iter_mut().zip(y).zip(x) {
        *a = atan2_regular(y, x);
    }
    for ((a, &y), &x) in angle.iter_mut().zip(y).zip(x) {
        if is_special(y, x) {
            *a = y.atan2(x);
        }
    }
    angle
}

/// True for the arguments [`atan2_regular`] does not handle: both zero, an infinity or a
/// NaN in the larger magnitude (for which the comparisons are false; a NaN in the smaller
/// one gives NaN either way).
#[inline(always)]
fn is_special(y: f64, x: f64) -> bool {
    let (ax, ay) = (x.abs(), y.abs());
    let den = if ay > ax { ay } else { ax };
    !(den > 0.0 && den <= f64::MAX)
}

/// The method of the module doc for finite (x, y) not both zero; any value otherwise.
#[inline(always)]
fn atan2_regular(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (num, den) = if swap { (ax, ay) } else { (ay, ax) };
    // the reduction is chosen before the one division: t1 > tan(π/12) ⇔ num > tan(π/12)·den
    let reduce = num > TAN_PI_12 * den;
    let (n, d) = if reduce {
        (num * SQRT_3 - den, num + den * SQRT_3)
    } else {
        (num, den)
    };
    let t = n / d;
    let base = if reduce { FRAC_PI_6 } else { 0.0 };
    let z = t * t;
    let z2 = z * z;
    let z4 = z2 * z2;
    let p = (P[0] + P[1] * z)
        + z2 * (P[2] + P[3] * z)
        + z4 * ((P[4] + P[5] * z) + z2 * (P[6] + P[7] * z))
        + z4 * z4 * P[8];
    let first_octant = base + (t + t * (z * p));
    let first_quadrant = if swap {
        FRAC_PI_2 - first_octant
    } else {
        first_octant
    };
    let half_plane = if x.is_sign_negative() {
        PI - first_quadrant
    } else {
        first_quadrant
    };
    half_plane.copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use uv_core::SplitMix64;

    #[test]
    fn agrees_with_the_standard_library() {
        let mut rng = SplitMix64::new(7);
        let mut u = || rng.range(-1.0, 1.0);
        let mut worst = (0.0f64, 0.0, 0.0);
        for i in 0..2_000_000 {
            // general arguments, then near each axis, then across magnitudes
            let (y, x) = match i % 4 {
                0 => (u(), u()),
                1 => (u() * 1e-9, u()),
                2 => (u(), u() * 1e-9),
                _ => (u() * 1e3, u() * 1e-3),
            };
            let e = (atan2(y, x) - y.atan2(x)).abs();
            if e > worst.0 {
                worst = (e, y, x);
            }
        }
        assert!(
            worst.0 <= 4.5e-16,
            "{} rad off at atan2({}, {})",
            worst.0,
            worst.1,
            worst.2
        );
    }

    #[test]
    fn the_batch_gives_the_same_angles_bit_for_bit() {
        let mut rng = SplitMix64::new(11);
        let specials = [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1e-300,
            1e300,
        ];
        for round in 0..20_000 {
            let mut pick = |i: usize| {
                if round % 5 == 0 && i % 3 == 0 {
                    specials[(rng.next_u64() % specials.len() as u64) as usize]
                } else {
                    rng.range(-2.0, 2.0)
                }
            };
            let y: [f64; 16] = std::array::from_fn(&mut pick);
            let x: [f64; 16] = std::array::from_fn(&mut pick);
            let batch = atan2_batch(&y, &x);
            for i in 0..16 {
                let one = atan2(y[i], x[i]);
                assert!(
                    batch[i].to_bits() == one.to_bits() || (batch[i].is_nan() && one.is_nan()),
                    "atan2({}, {}): batch {} vs {}",
                    y[i],
                    x[i],
                    batch[i],
                    one
                );
            }
        }
    }

    #[test]
    fn special_arguments_are_the_standard_library_s() {
        let cases = [
            (0.0, -1.0),
            (-0.0, -1.0),
            (0.0, 1.0),
            (-0.0, 1.0),
            (1.0, -0.0),
            (-1.0, 0.0),
            (0.0, 0.0),
            (-0.0, -0.0),
            (1.0, f64::INFINITY),
            (f64::INFINITY, -f64::INFINITY),
            (1.0, 1.0),
            (-1.0, -1.0),
            (f64::MIN_POSITIVE, -1.0),
            (1e300, 1e-300),
            (1e-160, -1e-170),
            (3e149, -2e149),
        ];
        for (y, x) in cases {
            let (got, want) = (atan2(y, x), y.atan2(x));
            assert!(
                (got - want).abs() <= 4.5e-16 && got.is_sign_negative() == want.is_sign_negative(),
                "atan2({y}, {x}) = {got}, want {want}"
            );
        }
        assert!(atan2(f64::NAN, 1.0).is_nan() && atan2(1.0, f64::NAN).is_nan());
    }
}
