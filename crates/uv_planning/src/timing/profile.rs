//! The profile of x = ṡ² along the path: the joint path's tangents, the caps on x per
//! point, and the forward/backward passes, whole and swath-local, made of the bridge's cubic
//! on each segment ([`Segment`]); the limit that binds a swath and the sample times.

use uv_kinematics::{Joints, N_JOINTS};

use super::segment::{held_curvature, Segment};
use super::{clamp_at_zero, interior, Binding, TimingLimits, TimingParams};

/// The joint path's tangent q′ along s (per mm) at each sample, by central differences
/// (one-sided at the ends). The curvature the profile bounds is the bridge's cubic's
/// ([`Segment`]), not a second difference.
///
/// Tried in session 13 and dropped: the natural cubic spline's derivatives in s (what
/// TOPP-RA's `SplineInterpolator` uses) as the tangents. Against the central differences
/// (both with the q′u + q″x model of the time) the flat plate took 1.15× TOPP-RA's time
/// instead of 1.39×, but the windshield 1.41× instead of 1.29×: the spline's curvature at
/// the many small kinks of its links is ~1.7× the differences'.
fn path_tangents(q: &[Joints], s_mm: &[f64]) -> Vec<Joints> {
    let n = q.len();
    let mut d1 = vec![[0.0; N_JOINTS]; n];
    for k in 0..n {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        let ds = s_mm[b] - s_mm[a];
        if ds > 1e-9 {
            for j in 0..N_JOINTS {
                d1[k][j] = (q[b][j] - q[a][j]) / ds;
            }
        }
    }
    d1
}

/// The joint path's geometry and limits that the profile of x = ṡ² (mm²/s²) is made of:
/// the caps on x per point, the admissible path accelerations u = s̈, and one step of the
/// forward and backward passes. The whole profile ([`Profile::passes`]) and the
/// swath-local one ([`Profile::local`]) are made of the same steps, so they give the same
/// bits.
pub(super) struct Profile<'a> {
    s_mm: &'a [f64],
    p: &'a TimingParams,
    /// q′ along s per point (the tangent direction the trajectory's velocities are
    /// written in), and per point the path curvature of the bridge's cubic at a held speed
    /// (the larger in magnitude of the two segment ends that meet there, [`Segment`]).
    pub(super) d1: Vec<Joints>,
    d2: Vec<Joints>,
    /// Per segment k → k + 1: its cubic's end accelerations as functions of the speeds.
    segments: Vec<Segment>,
    /// Joint limits with the parameters' factors applied.
    vmax: Joints,
    amax: Joints,
    /// The swath each point belongs to ([`print_runs`] order).
    ///
    /// [`print_runs`]: super::print_runs
    pub(super) swath_of: Vec<Option<usize>>,
    /// Per point, the share of its cap on x it may use.
    x_scale: Option<&'a [f64]>,
}

impl<'a> Profile<'a> {
    pub(super) fn new(
        q: &[Joints],
        s_mm: &'a [f64],
        swaths: &[(usize, usize)],
        lim: &TimingLimits,
        p: &'a TimingParams,
        x_scale: Option<&'a [f64]>,
    ) -> Self {
        let d1 = path_tangents(q, s_mm);
        let segments: Vec<Segment> = (1..q.len())
            .map(|k| Segment::new(q, s_mm, &d1, k - 1))
            .collect();
        let d2 = held_curvature(&segments, q.len());
        let (vmax, amax) = lim.scaled(p);
        let mut swath_of = vec![None; q.len()];
        for (w, &(a, b)) in swaths.iter().enumerate() {
            for s in swath_of.iter_mut().take(b + 1).skip(a) {
                *s = Some(w);
            }
        }
        Profile {
            s_mm,
            p,
            d1,
            d2,
            segments,
            vmax,
            amax,
            swath_of,
            x_scale,
        }
    }

    pub(super) fn len(&self) -> usize {
        self.d1.len()
    }

    /// The cap on x at point k: the swath's (or link) speed squared, each joint's speed
    /// limit, and the centripetal term alone (|q″| x ≤ amax).
    fn x_cap(&self, k: usize, swath_speed: &[f64]) -> f64 {
        let v = match self.swath_of[k] {
            Some(w) => swath_speed[w],
            None => self.p.link_speed_mm_s,
        };
        let mut cap = v * v;
        for j in 0..N_JOINTS {
            let d = self.d1[k][j].abs();
            if d > 1e-12 {
                cap = cap.min((self.vmax[j] / d).powi(2));
            }
            // centripetal term alone must fit: |q''| x <= amax
            let c = self.d2[k][j].abs();
            if c > 1e-12 {
                cap = cap.min(self.amax[j] / c);
            }
        }
        cap
    }

    /// Whether the speeds `a` at point k and `b` at k + 1 (mm/s) keep segment k's cubic
    /// within the acceleration limits at both of its ends, and its path acceleration within
    /// the tangential share at both ends (|q′_j|·|s̈| ≤ share · amax_j).
    fn feasible(&self, k: usize, a: f64, b: f64) -> bool {
        let sg = &self.segments[k];
        let u = (b * b - a * a) / (2.0 * sg.ds_mm);
        let share = self.p.tangential_acceleration_share;
        (0..N_JOINTS).all(|j| {
            let lim = self.amax[j] * (1.0 + 1e-12);
            let (start, end) = sg.accels(j, a, b);
            start.abs() <= lim
                && end.abs() <= lim
                && self.d1[k][j].abs() * u.abs() <= share * lim
                && self.d1[k + 1][j].abs() * u.abs() <= share * lim
        })
    }

    /// The largest speed in [0, `cap`] on the free side of segment k (`b_free`: at k + 1,
    /// else at k) that [`Profile::feasible`] allows with the other side's speed `fixed`;
    /// `None` if none does. The candidates are `cap` and the roots of every constraint's
    /// boundary (each is a quadratic in the free speed), so the answer is exact.
    fn largest_feasible(&self, k: usize, fixed: f64, cap: f64, b_free: bool) -> Option<f64> {
        let check = |free: f64| {
            if b_free {
                self.feasible(k, fixed, free)
            } else {
                self.feasible(k, free, fixed)
            }
        };
        if check(cap) {
            return Some(cap);
        }
        let sg = &self.segments[k];
        let mut roots: Vec<f64> = Vec::with_capacity(8 * N_JOINTS);
        let share = self.p.tangential_acceleration_share;
        for j in 0..N_JOINTS {
            let bound = 2.0 * sg.ds_mm * self.amax[j];
            for (alpha, beta) in [sg.start[j], sg.end[j]] {
                // (a + b)(αa + βb) = ±bound; in the free speed y with the other one f:
                // b free: βy² + (α + β)f·y + αf² ∓ bound = 0; a free: αy² + (α + β)f·y + βf²
                let (c2, c1, c0) = if b_free {
                    (beta, (alpha + beta) * fixed, alpha * fixed * fixed)
                } else {
                    (alpha, (alpha + beta) * fixed, beta * fixed * fixed)
                };
                for rhs in [bound, -bound] {
                    quadratic_roots(c2, c1, c0 - rhs, &mut roots);
                }
            }
            for d in [self.d1[k][j].abs(), self.d1[k + 1][j].abs()] {
                if d > 1e-12 {
                    // |y² − f²| = bound · share / d
                    let w = bound * share / d;
                    for y2 in [fixed * fixed + w, fixed * fixed - w] {
                        if y2 >= 0.0 {
                            roots.push(y2.sqrt());
                        }
                    }
                }
            }
        }
        roots.retain(|r| r.is_finite() && *r >= 0.0 && *r < cap);
        roots.sort_by(|x, y| y.total_cmp(x));
        // a root sits on a constraint's boundary: step inside it by a hair
        roots
            .into_iter()
            .map(|r| r * (1.0 - 1e-9))
            .find(|&r| check(r))
    }

    /// One step of the forward pass (accelerate as hard as the bridge's cubic on segment
    /// k allows) into k + 1. Where no speed at k + 1 fits (the path must slow down before
    /// k), the speed is held; the backward pass and the caps take it down.
    fn forward(&self, k: usize, xk: f64, next_init: f64) -> f64 {
        if self.segments[k].ds_mm <= 1e-9 {
            return next_init.min(xk);
        }
        let a = xk.max(0.0).sqrt();
        match self.largest_feasible(k, a, next_init.max(0.0).sqrt(), true) {
            Some(b) => next_init.min(b * b),
            None => next_init.min(xk),
        }
    }

    /// One step of the backward pass (decelerate as hard as the cubic on segment k − 1
    /// allows) into k − 1.
    fn backward(&self, k: usize, xk: f64, prev_forward: f64) -> f64 {
        if self.segments[k - 1].ds_mm <= 1e-9 {
            return prev_forward.min(xk);
        }
        let b = xk.max(0.0).sqrt();
        match self.largest_feasible(k - 1, b, prev_forward.max(0.0).sqrt(), false) {
            Some(a) => prev_forward.min(a * a),
            None => prev_forward.min(xk),
        }
    }

    /// The starting value of point k: at rest at both ends, else its cap (scaled).
    fn init(&self, k: usize, swath_speed: &[f64]) -> f64 {
        if k == 0 || k == self.len() - 1 {
            0.0
        } else {
            let c = self.x_cap(k, swath_speed);
            match self.x_scale {
                Some(f) if k < f.len() => c * f[k],
                _ => c,
            }
        }
    }

    /// The profile: (forward pass, backward pass); x = the backward pass, clamped at 0.
    pub(super) fn passes(&self, swath_speed: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = self.len();
        let mut f: Vec<f64> = (0..n).map(|k| self.init(k, swath_speed)).collect();
        for k in 0..n - 1 {
            f[k + 1] = self.forward(k, f[k], f[k + 1]);
        }
        let mut x = f.clone();
        for k in (1..n).rev() {
            x[k - 1] = self.backward(k, x[k], x[k - 1]);
        }
        (f, x)
    }

    /// The backward pass on a..=b after swath (a, b)'s speed changed, from the passes
    /// (f, x) before: only the caps on a..=b change, so the forward pass is the same before
    /// a, is redone from a, and is the same again from the first point after b where it
    /// meets the old one bit for bit (each step is a function of the previous value and an
    /// unchanged cap); the backward pass is the same from there on and is redone down to a.
    /// O(swath + the stretch where the change carries on) instead of O(n): the bisection
    /// was O(swaths × n) with the whole profile (quadratic in the points, issue 19:
    /// `plan --method optimal` of a 100k-point raster 40.5 s before, 9.0 s after; 387k
    /// points 43 s, same trajectories to the bit).
    pub(super) fn local(
        &self,
        f: &[f64],
        x: &[f64],
        (a, b): (usize, usize),
        swath_speed: &[f64],
    ) -> Vec<f64> {
        let n = self.len();
        let mut fl = vec![if a == 0 {
            self.init(0, swath_speed)
        } else {
            self.forward(a - 1, f[a - 1], self.init(a, swath_speed))
        }];
        let mut k = a;
        while k + 1 < n {
            let next = self.forward(k, fl[k - a], self.init(k + 1, swath_speed));
            if k + 1 > b && next.to_bits() == f[k + 1].to_bits() {
                break;
            }
            fl.push(next);
            k += 1;
        }
        let end = a + fl.len(); // fl: the forward pass on a..end (end > b)
        let mut xl = fl.clone();
        if end < n {
            xl[end - 1 - a] = self.backward(end, x[end], fl[end - 1 - a]);
        }
        for k in (a + 1..end).rev() {
            xl[k - 1 - a] = self.backward(k, xl[k - a], fl[k - 1 - a]);
        }
        xl.truncate(b + 1 - a);
        clamp_at_zero(&xl)
    }

    /// The interior point of swath (a, b) and the joint whose static limit (speed, or
    /// the centripetal acceleration) allows the least speed.
    pub(super) fn binding(&self, a: usize, b: usize) -> Option<Binding> {
        let (ia, ib) = interior(a, b);
        let mut binding: Option<Binding> = None;
        for k in ia..=ib {
            for j in 0..N_JOINTS {
                let (d, c) = (self.d1[k][j].abs(), self.d2[k][j].abs());
                for (limit, allows) in [
                    (
                        "speed",
                        if d > 1e-12 {
                            self.vmax[j] / d
                        } else {
                            f64::INFINITY
                        },
                    ),
                    (
                        "acceleration",
                        if c > 1e-12 {
                            (self.amax[j] / c).sqrt()
                        } else {
                            f64::INFINITY
                        },
                    ),
                ] {
                    if binding.as_ref().is_none_or(|bd| allows < bd.allows_mm_s) {
                        binding = Some(Binding {
                            point: k,
                            joint: j,
                            limit,
                            allows_mm_s: allows,
                        });
                    }
                }
            }
        }
        binding
    }

    /// The times of the samples: Δt = 2Δs / (√x_k + √x_{k+1}).
    pub(super) fn times(&self, x: &[f64]) -> Vec<f64> {
        let n = self.len();
        let mut t = vec![0.0; n];
        for k in 1..n {
            let ds = (self.s_mm[k] - self.s_mm[k - 1]).max(0.0);
            let vsum = x[k - 1].sqrt() + x[k].sqrt();
            let dt = if vsum > 1e-9 { 2.0 * ds / vsum } else { 0.0 };
            // zero-length steps (or both ends at rest) still take a little time, so that
            // time strictly increases; a rest-to-rest step over ds takes 2√(ds/a)
            let dt = if dt > 0.0 {
                dt
            } else {
                1e-3_f64.max(2.0 * (ds / amax_speed(&self.amax, &self.d1[k])).sqrt())
            };
            t[k] = t[k - 1] + dt;
        }
        t
    }
}

/// The real roots of c2·y² + c1·y + c0 = 0, pushed onto `out` (a linear equation when c2
/// vanishes).
fn quadratic_roots(c2: f64, c1: f64, c0: f64, out: &mut Vec<f64>) {
    let scale = c2.abs().max(c1.abs()).max(c0.abs());
    if scale == 0.0 {
        return;
    }
    if c2.abs() <= 1e-14 * scale {
        if c1.abs() > 1e-14 * scale {
            out.push(-c0 / c1);
        }
        return;
    }
    let disc = c1 * c1 - 4.0 * c2 * c0;
    if disc < 0.0 {
        return;
    }
    let sq = disc.sqrt();
    // the numerically stable pair
    let qv = -0.5 * (c1 + c1.signum() * sq);
    if qv != 0.0 {
        out.push(qv / c2);
        out.push(c0 / qv);
    } else {
        out.push(0.0);
    }
}

/// Path acceleration (mm/s²) the joints allow along direction q′.
fn amax_speed(amax: &Joints, d1: &Joints) -> f64 {
    let mut a = f64::INFINITY;
    for j in 0..N_JOINTS {
        if d1[j].abs() > 1e-12 {
            a = a.min(amax[j] / d1[j].abs());
        }
    }
    if a.is_finite() && a > 0.0 {
        a
    } else {
        1e3
    }
}
