//! The solve paths' 3-vectors as plain f64 arrays ([`V3`]): conversions from and to
//! nalgebra, products, Rodrigues' rotation and the signed angles of the sub-problems.

use nalgebra::Vector3;

use super::{atan2, V3};

#[inline(always)]
pub(super) fn from_na(v: &Vector3<f64>) -> V3 {
    [v.x, v.y, v.z]
}
#[inline(always)]
pub(super) fn to_na(v: &V3) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}
#[inline(always)]
pub(super) fn dot(a: &V3, b: &V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline(always)]
pub(super) fn cross(a: &V3, b: &V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline(always)]
pub(super) fn add(a: &V3, b: &V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline(always)]
pub(super) fn sub(a: &V3, b: &V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline(always)]
pub(super) fn norm(a: &V3) -> f64 {
    dot(a, a).sqrt()
}
/// `v` without its component along the unit `axis`.
#[inline(always)]
pub(super) fn perp_a(v: &V3, axis: &V3) -> V3 {
    let k = dot(axis, v);
    [v[0] - axis[0] * k, v[1] - axis[1] * k, v[2] - axis[2] * k]
}
/// Rotate `v` about the unit `axis` by the angle whose cosine and sine are `c`, `s`
/// (Rodrigues): v c + (ω × v) s + ω (ω · v)(1 − c).
#[inline(always)]
pub(super) fn rotate(axis: &V3, c: f64, s: f64, v: &V3) -> V3 {
    let k = dot(axis, v) * (1.0 - c);
    let w = cross(axis, v);
    [
        v[0] * c + w[0] * s + axis[0] * k,
        v[1] * c + w[1] * s + axis[1] * k,
        v[2] * c + w[2] * s + axis[2] * k,
    ]
}
/// Signed angle that rotates `a` onto `b` about the unit `axis` (both projected ⊥ axis).
#[inline(always)]
pub(super) fn signed_angle(a: &V3, b: &V3, axis: &V3) -> f64 {
    let a = perp_a(a, axis);
    let b = perp_a(b, axis);
    atan2(dot(axis, &cross(&a, &b)), dot(&a, &b))
}
/// [`signed_angle`] with its cosine and sine ([`angle_cs`]).
#[inline(always)]
pub(super) fn signed_angle_cs(a: &V3, b: &V3, axis: &V3) -> (f64, f64, f64) {
    let a = perp_a(a, axis);
    let b = perp_a(b, axis);
    angle_cs(dot(axis, &cross(&a, &b)), dot(&a, &b))
}
/// atan2(y, x) with its cosine and sine, taken from the same two numbers (no sin/cos
/// call). When they are both zero (atan2 gives 0) or not finite, cos/sin come from the
/// angle itself, exactly as a sin/cos of it would.
#[inline(always)]
pub(super) fn angle_cs(y: f64, x: f64) -> (f64, f64, f64) {
    let angle = atan2(y, x);
    let len = (x * x + y * y).sqrt();
    if len > 0.0 && len.is_finite() {
        let inv_len = 1.0 / len;
        (angle, x * inv_len, y * inv_len)
    } else {
        let (s, c) = angle.sin_cos();
        (angle, c, s)
    }
}
