//! Time parameterization of a joint path sampled at reference points.
//!
//! The path is q(s), s the TCP arc length. With x = ṡ² and u = s̈ (constant on each
//! segment between samples), the joint rates at the samples are q̇ = q′ṡ, q′ from central
//! differences along s; these are the velocities the trajectory carries, and the RSI bridge
//! interpolates the samples with them (`uv_rsi::interp`). Constraints, per joint j:
//! * |q′_j|·√x ≤ v_max,j · `velocity_factor`,
//! * the accelerations of the bridge's cubic at both ends of every segment within
//!   a_max,j · `acceleration_factor` ([`Segment`]: exact functions of the speeds at the
//!   segment's two samples), and |q′_j·u| within `tangential_acceleration_share` of it,
//! * on print segments √x ≤ the swath's print speed, elsewhere √x ≤ the link speed.
//!
//! The profile comes from the classic forward/backward pass over the discretised path
//! (x_{k+1} = x_k + 2·u_k·Δs_k; each step the largest next speed the segment's
//! constraints allow, found exactly from their quadratic boundaries), starting and ending
//! at rest. A print swath should run at
//! one constant speed — every move that prints, the one arriving at its first print point
//! included ([`print_runs`]); when the constraints keep any of its interior points below the
//! swath speed, the swath speed is lowered (bisection) until the whole swath can be held,
//! and the reduction is reported. Swath ends are reached at full speed only if the path
//! has lead-in/lead-out moves; otherwise the speed is held from the first to the last
//! point that the limits allow, and the points where it is not are reported.

use uv_kinematics::{Joints, N_JOINTS};

/// Limits for the time parameterization.
#[derive(Debug, Clone)]
pub struct TimingLimits {
    pub max_velocity_rad_s: [f64; N_JOINTS],
    pub max_acceleration_rad_s2: [f64; N_JOINTS],
}

impl TimingLimits {
    /// The speed and acceleration limits with `p`'s safety factors applied: what the
    /// profile and the sampled check both time against.
    pub fn scaled(&self, p: &TimingParams) -> (Joints, Joints) {
        (
            std::array::from_fn(|j| self.max_velocity_rad_s[j] * p.velocity_factor),
            std::array::from_fn(|j| self.max_acceleration_rad_s2[j] * p.acceleration_factor),
        )
    }
}

/// Speeds and safety factors.
#[derive(Debug, Clone, Copy)]
pub struct TimingParams {
    pub print_speed_mm_s: f64,
    pub link_speed_mm_s: f64,
    pub velocity_factor: f64,
    pub acceleration_factor: f64,
    /// Relative speed shortfall on a print point that still counts as "held".
    pub hold_tolerance: f64,
    /// Share of each joint's allowed acceleration that the path acceleration (the q′·s̈
    /// term) may use in the profile; the rest is headroom for the bridge's cubic through
    /// the samples, whose accelerations overshoot a bang-bang profile's where s̈ switches.
    /// The centripetal term (q″·ṡ², what bounds a swath's speed) keeps the whole limit.
    /// 1 = no headroom.
    pub tangential_acceleration_share: f64,
}

/// A swath whose print speed had to be lowered.
#[derive(Debug, Clone, PartialEq)]
pub struct SwathSpeed {
    /// First and last point index of the swath.
    pub first: usize,
    pub last: usize,
    pub speed_mm_s: f64,
    pub requested_mm_s: f64,
    /// What holds the swath below the requested speed: the interior point and joint whose
    /// limit allows the least speed there, or `None` when only the acceleration from and to
    /// the swath's ends does (no lead-in / lead-out room).
    pub binding: Option<Binding>,
}

/// A joint limit that binds a swath's speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Binding {
    /// Point index.
    pub point: usize,
    /// Joint index (0-based).
    pub joint: usize,
    /// `"speed"`, `"acceleration"` (the path's curvature in joint space at the print
    /// speed), or `"acceleration as sampled"` (the bridge's cubic through the samples).
    pub limit: &'static str,
    /// The most speed this limit allows there, mm/s.
    pub allows_mm_s: f64,
}

/// Result of the time parameterization.
#[derive(Debug, Clone)]
pub struct Timing {
    pub t_s: Vec<f64>,
    pub velocities_rad_s: Vec<Joints>,
    /// TCP path speed at each point, mm/s.
    pub speed_mm_s: Vec<f64>,
    pub lowered_swaths: Vec<SwathSpeed>,
    /// Points of a print run ([`print_runs`]: the print points and the point each swath's
    /// first print move leaves from) whose speed is below the swath speed (beyond
    /// `hold_tolerance`).
    pub not_held: Vec<usize>,
}

/// Time-parameterize `q` (one joint vector per point) at arc lengths `s_mm` with print flags.
pub fn parameterize(
    q: &[Joints],
    s_mm: &[f64],
    print: &[bool],
    lim: &TimingLimits,
    p: &TimingParams,
) -> Timing {
    parameterize_with(q, s_mm, print, lim, p, ProfileAsk::default())
}

/// Maximal runs of print points: (first, last) index of each swath, in order.
pub fn swath_ranges(print: &[bool]) -> Vec<(usize, usize)> {
    let n = print.len();
    let mut swaths = Vec::new();
    let mut k = 0;
    while k < n {
        if print[k] {
            let start = k;
            while k + 1 < n && print[k + 1] {
                k += 1;
            }
            swaths.push((start, k));
        }
        k += 1;
    }
    swaths
}

/// The point ranges whose moves print, one per swath in [`swath_ranges`] order: from the
/// point before the swath's first print point to its last print point. The move arriving
/// at a print point prints (ref.json: `print` is "the move arriving here prints", and the
/// evaluator's speed CV counts it), so the swath's speed holds from the point before its
/// first drop. A swath starting at the path's first or second point is not extended: the
/// path starts at rest at point 0, so the move from there cannot be at any swath speed.
pub fn print_runs(print: &[bool]) -> Vec<(usize, usize)> {
    swath_ranges(print)
        .into_iter()
        .map(|(a, b)| (if a >= 2 { a - 1 } else { a }, b))
        .collect()
}

/// The interior points of the swath `first..=last`: without its two ends, or all of it for
/// a swath of up to three points (its speed is what the interior holds).
pub fn interior(first: usize, last: usize) -> (usize, usize) {
    if last > first + 2 {
        (first + 1, last - 1)
    } else {
        (first, last)
    }
}

/// [`parameterize`] with a speed asked of each swath ([`swath_ranges`] order) instead of
/// `p.print_speed_mm_s` for all; each is still lowered where the limits require it.
pub fn parameterize_swaths(
    q: &[Joints],
    s_mm: &[f64],
    print: &[bool],
    lim: &TimingLimits,
    p: &TimingParams,
    swath_speed_mm_s: &[f64],
) -> Timing {
    parameterize_with(
        q,
        s_mm,
        print,
        lim,
        p,
        ProfileAsk {
            swath_speed_mm_s: Some(swath_speed_mm_s),
            ..ProfileAsk::default()
        },
    )
}

/// [`parameterize_swaths`] with each point's cap on ṡ² scaled by `x_scale` (≤ 1).
pub fn parameterize_scaled(
    q: &[Joints],
    s_mm: &[f64],
    print: &[bool],
    lim: &TimingLimits,
    p: &TimingParams,
    swath_speed_mm_s: Option<&[f64]>,
    x_scale: &[f64],
) -> Timing {
    parameterize_with(
        q,
        s_mm,
        print,
        lim,
        p,
        ProfileAsk {
            swath_speed_mm_s,
            x_scale: Some(x_scale),
            full_profile_in_bisection: false,
        },
    )
}

/// What a profile is asked beyond the limits and speeds.
#[derive(Debug, Clone, Copy, Default)]
struct ProfileAsk<'a> {
    /// Speed asked of each swath ([`swath_ranges`] order); else the print speed.
    swath_speed_mm_s: Option<&'a [f64]>,
    /// Per point, the share of its cap on ṡ² it may use.
    x_scale: Option<&'a [f64]>,
    /// Recompute the whole profile at every bisection step, as before the swath-local
    /// recomputation (tests: the same result).
    full_profile_in_bisection: bool,
}

/// [`parameterize`] with what `ask` says: the forward/backward profile of ṡ² ([`Profile`]),
/// then each swath whose interior is not held at its speed lowered by bisection (with the
/// swath-local recomputation, [`Profile::local`]), then the times.
fn parameterize_with(
    q: &[Joints],
    s_mm: &[f64],
    print: &[bool],
    lim: &TimingLimits,
    p: &TimingParams,
    ask: ProfileAsk<'_>,
) -> Timing {
    let n = q.len();
    if n == 0 {
        return Timing {
            t_s: vec![],
            velocities_rad_s: vec![],
            speed_mm_s: vec![],
            lowered_swaths: vec![],
            not_held: vec![],
        };
    }
    // swaths: the moves of each maximal run of print points (from the point before its
    // first print point: the move arriving there prints); reported by their print points
    let swaths = print_runs(print);
    let print_points = swath_ranges(print);
    let prof = Profile::new(q, s_mm, &swaths, lim, p, ask.x_scale);
    let swath_speed: Vec<f64> = match ask.swath_speed_mm_s {
        Some(v) if v.len() == swaths.len() => v.to_vec(),
        _ => vec![p.print_speed_mm_s; swaths.len()],
    };

    let (f, x_raw) = prof.passes(&swath_speed);
    let mut lowering = SwathLowering {
        prof: &prof,
        full_profile_in_bisection: ask.full_profile_in_bisection,
        swath_speed,
        f,
        x_raw,
    };
    let mut lowered = Vec::new();
    // lower each swath until its interior is held (ends may be limited by the lead moves)
    for (w, &run) in swaths.iter().enumerate() {
        if let Some(sw) = lowering.lower(w, run, print_points[w]) {
            lowered.push(sw);
        }
    }
    finish_timing(&prof, &lowering.x_raw, &lowering.swath_speed, lowered, p)
}

/// The swath-by-swath lowering of [`parameterize_with`]: the profile, the speed asked of
/// each swath so far, and the passes at those speeds.
struct SwathLowering<'p, 'a> {
    prof: &'p Profile<'a>,
    /// See [`ProfileAsk::full_profile_in_bisection`].
    full_profile_in_bisection: bool,
    /// Per swath ([`print_runs`] order), mm/s.
    swath_speed: Vec<f64>,
    /// The forward pass and the whole profile of ṡ² (not clamped) at `swath_speed`
    /// ([`Profile::passes`]).
    f: Vec<f64>,
    x_raw: Vec<f64>,
}

impl SwathLowering<'_, '_> {
    /// Swath `w` (its print run `a..=b`, its print points `print_points`) lowered by
    /// bisection until its interior is held at its speed, and the passes redone at the
    /// lowered speed; `None` (nothing changed) where the swath is held already.
    fn lower(
        &mut self,
        w: usize,
        (a, b): (usize, usize),
        print_points: (usize, usize),
    ) -> Option<SwathSpeed> {
        let prof = self.prof;
        let n = prof.len();
        // `x` holds the profile on a..=b (index k − a)
        // The swath's ends are held too where a lead move reaches them (the point before
        // or after is passed moving): a lead too short for the acceleration lowers the
        // swath rather than printing its first or last drops slower. Ends entered from
        // rest (no lead) cannot be held at any speed and are left out.
        let moving = |k: usize| self.x_raw[k] > 1e-9;
        let start_held = a > 0 && moving(a - 1);
        let end_held = b + 1 < n && moving(b + 1);
        let held = |x: &[f64], v: f64| -> bool {
            let (mut ia, mut ib) = interior(a, b);
            if start_held {
                ia = a;
            }
            if end_held {
                ib = b;
            }
            (ia..=ib).all(|k| x[k - a].sqrt() >= v * (1.0 - 1e-6))
        };
        if held(&clamp_at_zero(&self.x_raw[a..=b]), self.swath_speed[w]) {
            return None;
        }
        let requested = self.swath_speed[w];
        let (mut lo, mut hi) = (0.0, requested);
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            self.swath_speed[w] = mid;
            let xm = if self.full_profile_in_bisection {
                clamp_at_zero(&prof.passes(&self.swath_speed).1[a..=b])
            } else {
                prof.local(&self.f, &self.x_raw, (a, b), &self.swath_speed)
            };
            if held(&xm, mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        self.swath_speed[w] = lo.max(1e-3);
        (self.f, self.x_raw) = prof.passes(&self.swath_speed);
        Some(SwathSpeed {
            first: print_points.0,
            last: print_points.1,
            speed_mm_s: self.swath_speed[w],
            requested_mm_s: requested,
            binding: prof
                .binding(a, b)
                .filter(|bd| bd.allows_mm_s < requested * (1.0 - 1e-6)),
        })
    }
}

/// The [`Timing`] of the profile `x_raw` (ṡ² per point, clamped at 0 here) with the
/// `lowered` swaths: the times, the TCP speeds and joint velocities, and the points of a
/// swath below its speed `swath_speed` (beyond `p.hold_tolerance`).
fn finish_timing(
    prof: &Profile<'_>,
    x_raw: &[f64],
    swath_speed: &[f64],
    lowered: Vec<SwathSpeed>,
    p: &TimingParams,
) -> Timing {
    let n = prof.len();
    let x = clamp_at_zero(x_raw);
    let t = prof.times(&x);
    let speed: Vec<f64> = x.iter().map(|v| v.sqrt()).collect();
    let velocities: Vec<Joints> = (0..n)
        .map(|k| std::array::from_fn(|j| prof.d1[k][j] * speed[k]))
        .collect();
    let not_held = (0..n)
        .filter(|&k| match prof.swath_of[k] {
            Some(w) => speed[k] < swath_speed[w] * (1.0 - p.hold_tolerance),
            None => false,
        })
        .collect();
    Timing {
        t_s: t,
        velocities_rad_s: velocities,
        speed_mm_s: speed,
        lowered_swaths: lowered,
        not_held,
    }
}

/// Each value clamped at 0 from below (the backward pass may dip below 0 by rounding).
fn clamp_at_zero(x: &[f64]) -> Vec<f64> {
    x.iter().map(|v| v.max(0.0)).collect()
}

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
struct Profile<'a> {
    s_mm: &'a [f64],
    p: &'a TimingParams,
    /// q′ along s per point (the tangent direction the trajectory's velocities are
    /// written in), and per point the path curvature of the bridge's cubic at a held speed
    /// (the larger in magnitude of the two segment ends that meet there, [`Segment`]).
    d1: Vec<Joints>,
    d2: Vec<Joints>,
    /// Per segment k → k + 1: its cubic's end accelerations as functions of the speeds.
    segments: Vec<Segment>,
    /// Joint limits with the parameters' factors applied.
    vmax: Joints,
    amax: Joints,
    /// The swath each point belongs to ([`print_runs`] order).
    swath_of: Vec<Option<usize>>,
    /// Per point, the share of its cap on x it may use.
    x_scale: Option<&'a [f64]>,
}

impl<'a> Profile<'a> {
    fn new(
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

    fn len(&self) -> usize {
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
    fn passes(&self, swath_speed: &[f64]) -> (Vec<f64>, Vec<f64>) {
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
    fn local(&self, f: &[f64], x: &[f64], (a, b): (usize, usize), swath_speed: &[f64]) -> Vec<f64> {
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
    fn binding(&self, a: usize, b: usize) -> Option<Binding> {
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
    fn times(&self, x: &[f64]) -> Vec<f64> {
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

/// Segment k → k + 1 as the bridge interpolates it (`uv_rsi::interp`: a cubic in time
/// through q_k, q_{k+1} with the tangents q′_k·ṡ_k, q′_{k+1}·ṡ_{k+1}, and Δt = 2Δs/(ṡ_k +
/// ṡ_{k+1}), a constant path acceleration). Its accelerations at the two ends, per joint,
/// with a = ṡ_k, b = ṡ_{k+1}, c the chord Δq/Δs:
///   start = (a + b)(α_s a + β_s b) / (2Δs), α_s = 3c − 4q′_k, β_s = 3c − 2q′_{k+1};
///   end   = (a + b)(α_e a + β_e b) / (2Δs), α_e = 2q′_k − 3c, β_e = 4q′_{k+1} − 3c.
/// (From the cubic's second derivative, 6Δq/h² − (4v_k + 2v_{k+1})/h at the start, with
/// 1/h = (a + b)/(2Δs).) The profile is made of exactly these: what it allows is what the
/// bridge streams, at the samples; the cubic's acceleration is linear in time between them,
/// so these two ends bound it. (Before session 13 the profile bounded q′u + q″x at the
/// samples with central differences and kept 60 % of the acceleration as headroom for the
/// cubic; where the joint path bends sharply the cubic still reached twice the limit, and
/// the re-profiling that fixed that cost 20–30 % of the job time.)
#[derive(Debug, Clone)]
struct Segment {
    ds_mm: f64,
    start: [(f64, f64); N_JOINTS],
    end: [(f64, f64); N_JOINTS],
}

impl Segment {
    fn new(q: &[Joints], s_mm: &[f64], d1: &[Joints], k: usize) -> Segment {
        let ds_mm = (s_mm[k + 1] - s_mm[k]).max(0.0);
        let chord = |j: usize| {
            if ds_mm > 1e-9 {
                (q[k + 1][j] - q[k][j]) / ds_mm
            } else {
                0.0
            }
        };
        Segment {
            ds_mm,
            start: std::array::from_fn(|j| {
                (
                    3.0 * chord(j) - 4.0 * d1[k][j],
                    3.0 * chord(j) - 2.0 * d1[k + 1][j],
                )
            }),
            end: std::array::from_fn(|j| {
                (
                    2.0 * d1[k][j] - 3.0 * chord(j),
                    4.0 * d1[k + 1][j] - 3.0 * chord(j),
                )
            }),
        }
    }

    /// The cubic's accelerations (rad/s²) at the start and the end of the segment for
    /// joint j, at speeds `a` (start) and `b` (end), mm/s.
    fn accels(&self, j: usize, a: f64, b: f64) -> (f64, f64) {
        let f = (a + b) / (2.0 * self.ds_mm);
        let (sa, sb) = self.start[j];
        let (ea, eb) = self.end[j];
        (f * (sa * a + sb * b), f * (ea * a + eb * b))
    }

    /// The path curvature (rad/mm²) of the cubic at a held speed, at its start and end:
    /// the accelerations at a = b = v are these times v².
    fn held(&self, j: usize) -> (f64, f64) {
        if self.ds_mm <= 1e-9 {
            return (0.0, 0.0);
        }
        let (sa, sb) = self.start[j];
        let (ea, eb) = self.end[j];
        ((sa + sb) / self.ds_mm, (ea + eb) / self.ds_mm)
    }
}

/// Per point, the curvature at a held speed of the two segment ends that meet there, the
/// larger in magnitude (0 at a path end without a segment).
fn held_curvature(segments: &[Segment], n: usize) -> Vec<Joints> {
    let mut d2: Vec<Joints> = vec![[0.0; N_JOINTS]; n];
    for (k, sg) in segments.iter().enumerate() {
        for j in 0..N_JOINTS {
            let (start, end) = sg.held(j);
            if start.abs() > d2[k][j].abs() {
                d2[k][j] = start;
            }
            if end.abs() > d2[k + 1][j].abs() {
                d2[k + 1][j] = end;
            }
        }
    }
    d2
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

pub use uv_core::central_velocities;

/// Largest acceleration and speed per joint on segment k → k+1 of the cubic that the RSI
/// bridge interpolates through the samples (`uv_rsi::interp`, the same functions its
/// session resamples with), with the velocities `v` as tangents where given (else parabola
/// tangents). A cubic's acceleration is linear on the segment, so its largest magnitude is
/// at one of the two ends; its speed is a parabola (`SegmentCubic::max_speed`).
fn segment_accel_speed(
    q: &[Joints],
    t_s: &[f64],
    v: Option<&[Joints]>,
    k: usize,
) -> (Joints, Joints) {
    let s = uv_rsi::interp::Split {
        q_rad: q,
        t_s,
        v_rad_s: v,
    };
    match uv_rsi::interp::segment_cubic(&s, k) {
        Some(c) => (
            std::array::from_fn(|j| c.a_start[j].abs().max(c.a_end[j].abs())),
            c.max_speed(),
        ),
        None => ([0.0; N_JOINTS], [0.0; N_JOINTS]),
    }
}

/// Make the discrete trajectory (samples at `t_s` with velocities `v`, the tangents the
/// bridge interpolates with) respect the joint speed and acceleration limits by stretching
/// every segment that is not a print segment (one arriving at a print point,
/// [`print_runs`]) where they are exceeded (print segments keep their timing: the swath
/// speed was already chosen for them). Returns the number of segments still over a limit
/// (on print segments) after `max_iter` passes, and the largest ratio of speed or
/// acceleration to its limit among those (1 when there are none).
pub fn enforce_discrete_limits(
    q: &[Joints],
    t_s: &mut [f64],
    v: &mut [Joints],
    print: &[bool],
    lim: &TimingLimits,
    p: &TimingParams,
    max_iter: usize,
) -> (usize, f64) {
    let over = enforce_discrete_limits_detailed(q, t_s, v, print, lim, p, max_iter);
    let worst = over.iter().map(|o| o.ratio).fold(1.0, f64::max);
    (over.len(), worst)
}

/// Every segment of the samples (times `t_s`, velocities `v` where given) over a joint
/// limit as a bridge interpolates them: the cubic's accelerations and speeds
/// ([`segment_accel_speed`]) against `velocity_factor` / `acceleration_factor` of the
/// limits; the worst joint of each segment. (Before issue 19's shared tangents the speed
/// was the central difference at the segment's end, not the cubic's largest.)
pub fn sampled_over_limits(
    q: &[Joints],
    t_s: &[f64],
    v: Option<&[Joints]>,
    lim: &TimingLimits,
    p: &TimingParams,
) -> Vec<OverLimit> {
    let n = q.len().min(t_s.len());
    let (vmax, amax) = lim.scaled(p);
    let mut over = Vec::new();
    for k in 1..n {
        let (acc, speed) = segment_accel_speed(&q[..n], &t_s[..n], v, k - 1);
        let mut worst = OverLimit {
            segment: k - 1,
            joint: 0,
            ratio: 0.0,
            acceleration: true,
        };
        for j in 0..N_JOINTS {
            for (ratio, acceleration) in [(acc[j] / amax[j], true), (speed[j] / vmax[j], false)] {
                if ratio > worst.ratio {
                    worst = OverLimit {
                        segment: k - 1,
                        joint: j,
                        ratio,
                        acceleration,
                    };
                }
            }
        }
        if worst.ratio > 1.0 + 1e-9 {
            over.push(worst);
        }
    }
    over
}

/// A print segment still over a joint limit as sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverLimit {
    /// Segment k → k + 1.
    pub segment: usize,
    /// Joint index.
    pub joint: usize,
    /// Speed or acceleration over its limit (> 1).
    pub ratio: f64,
    /// `true`: the acceleration (else the speed).
    pub acceleration: bool,
}

/// [`enforce_discrete_limits`], returning each print segment still over a limit.
///
/// A stretched segment's end velocities are divided by its stretch (the larger of its two
/// neighbours' at a shared point), so that the cubic through it is the same motion slowed
/// down rather than one bent by tangents that no longer fit its duration; a point of a
/// print run keeps its velocity with its timing.
pub fn enforce_discrete_limits_detailed(
    q: &[Joints],
    t_s: &mut [f64],
    v: &mut [Joints],
    print: &[bool],
    lim: &TimingLimits,
    p: &TimingParams,
    max_iter: usize,
) -> Vec<OverLimit> {
    let n = q.len().min(t_s.len()).min(v.len());
    let mut dt: Vec<f64> = (1..n).map(|k| t_s[k] - t_s[k - 1]).collect();
    let rebuild = |dt: &[f64], t_s: &mut [f64]| {
        for k in 1..n {
            t_s[k] = t_s[k - 1] + dt[k - 1];
        }
    };
    // only segments that do not print are stretched: a print segment's time is the
    // swath's constant speed. Segment m → m + 1 prints when it arrives at a print point
    // ([`print_runs`]; before session 10 it took both ends printing, and the move into
    // each swath's first drop was stretched to ~0.5 s: the windshield's 6.3 % speed CV)
    let segments = n.saturating_sub(1);
    let stretchable = |m: usize| m < segments && !print[m + 1];
    // a point's velocity may change when no print segment touches it
    let free_point = |k: usize| (k == 0 || stretchable(k - 1)) && (k + 1 >= n || stretchable(k));
    let mut remaining: Vec<OverLimit> = Vec::new();
    for _ in 0..max_iter {
        let mut stretch = vec![1.0f64; dt.len()];
        let mut any = false;
        remaining.clear();
        for o in sampled_over_limits(&q[..n], &t_s[..n], Some(&v[..n]), lim, p) {
            let k = o.segment + 1;
            if !stretchable(o.segment) {
                remaining.push(o);
                continue;
            }
            any = true;
            let f = o.ratio.sqrt().clamp(1.01, 1.5);
            stretch[o.segment] = stretch[o.segment].max(f);
            // the tangents at k − 1 and k also shape the neighbouring segments
            for m in [k.wrapping_sub(2), k] {
                if stretchable(m) {
                    stretch[m] = stretch[m].max(f.sqrt());
                }
            }
        }
        if !any {
            break;
        }
        for k in 0..n {
            if !free_point(k) {
                continue;
            }
            let before = if k > 0 { stretch[k - 1] } else { 1.0 };
            let after = stretch.get(k).copied().unwrap_or(1.0);
            let f = before.max(after);
            for vj in v[k].iter_mut() {
                *vj /= f;
            }
        }
        for (d, s) in dt.iter_mut().zip(&stretch) {
            *d *= s;
        }
        rebuild(&dt, t_s);
    }
    remaining
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lim() -> TimingLimits {
        TimingLimits {
            max_velocity_rad_s: [1.0; 6],
            max_acceleration_rad_s2: [2.0; 6],
        }
    }
    fn params(v: f64) -> TimingParams {
        TimingParams {
            print_speed_mm_s: v,
            link_speed_mm_s: 500.0,
            velocity_factor: 1.0,
            acceleration_factor: 1.0,
            hold_tolerance: 0.005,
            tangential_acceleration_share: 1.0,
        }
    }

    /// A straight joint-space line (q1 = 0.001 rad per mm) with lead-in and lead-out:
    /// the print part runs exactly at the print speed, nothing exceeds the limits.
    #[test]
    fn constant_speed_on_a_straight_swath() {
        let n = 401;
        let s: Vec<f64> = (0..n).map(|k| k as f64).collect();
        let q: Vec<Joints> = s
            .iter()
            .map(|&x| [0.001 * x, 0.0, 0.0, 0.0, 0.0, 0.0])
            .collect();
        let print: Vec<bool> = (0..n).map(|k| (100..=300).contains(&k)).collect();
        let t = parameterize(&q, &s, &print, &lim(), &params(200.0));
        assert!(t.lowered_swaths.is_empty(), "{:?}", t.lowered_swaths);
        assert!(t.not_held.is_empty(), "{:?}", t.not_held);
        for k in 100..=300 {
            assert!(
                (t.speed_mm_s[k] - 200.0).abs() < 1e-9,
                "speed at {k}: {}",
                t.speed_mm_s[k]
            );
        }
        // joint velocity 0.2 rad/s on the swath; accelerations within 2 rad/s²
        for k in 1..n {
            let dt = t.t_s[k] - t.t_s[k - 1];
            assert!(dt > 0.0);
            let a = (t.velocities_rad_s[k][0] - t.velocities_rad_s[k - 1][0]) / dt;
            assert!(a.abs() <= 2.0 * 1.05 + 1e-9, "accel {a} at {k}");
            assert!(t.velocities_rad_s[k][0].abs() <= 1.0 + 1e-9);
        }
        assert_eq!(t.speed_mm_s[0], 0.0);
        assert_eq!(t.speed_mm_s[n - 1], 0.0);
        // the move arriving at the first drop prints too: it starts at the swath speed
        assert!(
            (t.speed_mm_s[99] - 200.0).abs() < 1e-9,
            "{}",
            t.speed_mm_s[99]
        );
    }

    /// The move into a swath's first print point is a print move (ref.json, and what the
    /// evaluator's speed CV counts): the check as sampled never stretches it, so every
    /// print interval takes Δs / v. Before session 10 that one interval per swath was
    /// stretched to ~0.5 s on the windshield (speed CV 6.3 %).
    #[test]
    fn the_move_into_the_first_drop_runs_at_the_swath_speed_as_sampled() {
        let n = 301;
        let s: Vec<f64> = (0..n).map(|k| 2.5 * k as f64).collect();
        // a lead-in that bends into the swath: curvature in joint space just before it
        let q: Vec<Joints> = s
            .iter()
            .map(|&x| {
                let bend = if x < 250.0 {
                    0.02 * ((250.0 - x) / 25.0).powi(2)
                } else {
                    0.0
                };
                [0.001 * x, bend, 0.0, 0.0, 0.0, 0.0]
            })
            .collect();
        let print: Vec<bool> = (0..n).map(|k| (100..=200).contains(&k)).collect();
        assert_eq!(print_runs(&print), [(99, 200)]);
        // from the rest point 0 no move can be at speed: a swath from point 0 or 1 stays
        assert_eq!(
            print_runs(&[false, true, true, false, false, true]),
            [(1, 2), (4, 5)]
        );
        assert_eq!(print_runs(&[true, true, false]), [(0, 1)]);
        let p = params(200.0);
        let mut t = parameterize(&q, &s, &print, &lim(), &p);
        enforce_discrete_limits(
            &q,
            &mut t.t_s,
            &mut t.velocities_rad_s,
            &print,
            &lim(),
            &p,
            400,
        );
        let speeds: Vec<f64> = (100..=200)
            .map(|k| (s[k] - s[k - 1]) / (t.t_s[k] - t.t_s[k - 1]))
            .collect();
        let v0 = speeds[0];
        assert!(v0 > 1.0, "{v0}");
        for (i, v) in speeds.iter().enumerate() {
            assert!(
                (v - v0).abs() < 1e-6 * v0,
                "interval into {}: {v} vs {v0}",
                100 + i
            );
        }
    }

    /// Property: the profile is made of the bridge's own cubic, so its samples, streamed
    /// with its velocities, are within the acceleration limits as sampled — on paths with
    /// sharp corners in joint space too (a serpentine's U-turns), where the former model
    /// (q′u + q″x at the samples) let the cubic reach twice the limit.
    #[test]
    fn the_profile_is_within_the_limits_as_the_bridge_interpolates_it() {
        let mut rng = uv_core::SplitMix64::new(11);
        let mut rnd = move || rng.uniform();
        for case in 0..20 {
            let n = 150 + (rnd() * 300.0) as usize;
            let mut s = vec![0.0];
            for k in 1..n {
                let last = s[k - 1];
                s.push(last + 0.5 + 4.0 * rnd());
            }
            // straight runs joined by kinks: piecewise linear in each joint
            let kinks: Vec<usize> = (0..6).map(|_| (rnd() * n as f64) as usize).collect();
            let slopes: Vec<Joints> = (0..7)
                .map(|_| std::array::from_fn(|_| 0.004 * (rnd() - 0.5)))
                .collect();
            let mut q: Vec<Joints> = vec![[0.0; N_JOINTS]];
            for k in 1..n {
                let piece = kinks.iter().filter(|&&c| c < k).count();
                let prev = q[k - 1];
                q.push(std::array::from_fn(|j| {
                    prev[j] + slopes[piece][j] * (s[k] - s[k - 1])
                }));
            }
            let print: Vec<bool> = (0..n).map(|k| (k / 40) % 2 == 1).collect();
            let p = params([50.0, 200.0, 800.0][case % 3]);
            let t = parameterize(&q, &s, &print, &lim(), &p);
            let over = sampled_over_limits(&q, &t.t_s, Some(&t.velocities_rad_s), &lim(), &p);
            let accel: Vec<&OverLimit> = over.iter().filter(|o| o.acceleration).collect();
            assert!(
                accel.is_empty(),
                "case {case}: {:?}",
                &accel[..accel.len().min(3)]
            );
        }
    }

    /// Property: on random joint paths with several swaths (some lowered by the velocity
    /// limit, some by the acceleration limit, some held), the swath-local bisection gives
    /// the whole-profile one's result bit for bit.
    #[test]
    fn local_bisection_equals_whole_profile_on_random_paths() {
        let mut rng = uv_core::SplitMix64::new(5);
        let mut rnd = move || rng.uniform();
        let mut lowered_total = 0;
        for case in 0..40 {
            let n = 200 + (rnd() * 800.0) as usize;
            let mut s = vec![0.0];
            for k in 1..n {
                // some zero-length steps too
                let step = if k % 97 == 0 { 0.0 } else { 0.2 + 3.0 * rnd() };
                s.push(s[k - 1] + step);
            }
            let amp: Vec<f64> = (0..N_JOINTS).map(|_| 0.5 * rnd()).collect();
            let freq: Vec<f64> = (0..N_JOINTS).map(|_| 0.002 + 0.05 * rnd()).collect();
            let phase: Vec<f64> = (0..N_JOINTS).map(|_| 6.0 * rnd()).collect();
            let q: Vec<Joints> = s
                .iter()
                .map(|&x| std::array::from_fn(|j| amp[j] * (freq[j] * x + phase[j]).sin()))
                .collect();
            let swath = 20 + (rnd() * 100.0) as usize;
            let gap = 5 + (rnd() * 40.0) as usize;
            let print: Vec<bool> = (0..n).map(|k| k % (swath + gap) >= gap).collect();
            let v = [50.0, 200.0, 800.0][case % 3];
            let a = parameterize_with(&q, &s, &print, &lim(), &params(v), ProfileAsk::default());
            let b = parameterize_with(
                &q,
                &s,
                &print,
                &lim(),
                &params(v),
                ProfileAsk {
                    full_profile_in_bisection: true,
                    ..ProfileAsk::default()
                },
            );
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a.t_s), bits(&b.t_s), "case {case}");
            assert_eq!(bits(&a.speed_mm_s), bits(&b.speed_mm_s), "case {case}");
            assert_eq!(a.lowered_swaths, b.lowered_swaths, "case {case}");
            assert_eq!(a.not_held, b.not_held, "case {case}");
            for (va, vb) in a.velocities_rad_s.iter().zip(&b.velocities_rad_s) {
                assert_eq!(bits(va), bits(vb), "case {case}");
            }
            lowered_total += a.lowered_swaths.len();
        }
        assert!(
            lowered_total > 20,
            "the cases lower swaths: {lowered_total}"
        );
    }

    /// When the joints cannot follow at the requested speed, the swath speed is lowered
    /// to what the velocity limit allows (here 1 rad/s over 0.01 rad/mm = 100 mm/s).
    #[test]
    fn swath_speed_is_lowered_to_the_joint_speed_limit() {
        let n = 401;
        let s: Vec<f64> = (0..n).map(|k| k as f64).collect();
        let q: Vec<Joints> = s
            .iter()
            .map(|&x| [0.01 * x, 0.0, 0.0, 0.0, 0.0, 0.0])
            .collect();
        let print: Vec<bool> = (0..n).map(|k| (150..=250).contains(&k)).collect();
        let t = parameterize(&q, &s, &print, &lim(), &params(200.0));
        assert_eq!(t.lowered_swaths.len(), 1);
        let v = t.lowered_swaths[0].speed_mm_s;
        assert!((v - 100.0).abs() < 0.1, "{v}");
        for k in 151..250 {
            assert!((t.speed_mm_s[k] - v).abs() < 0.5 * 0.01 * v + 1e-6);
        }
        // the binding limit is named: joint 0's speed, 100 mm/s
        let b = t.lowered_swaths[0].binding.clone().unwrap();
        assert_eq!((b.joint, b.limit), (0, "speed"));
        assert!((b.allows_mm_s - 100.0).abs() < 1e-9 && (150..=250).contains(&b.point));
        // each swath is asked its own speed: the second one of two is held at 50 mm/s
        let print: Vec<bool> = (0..n)
            .map(|k| (50..=150).contains(&k) || (250..=350).contains(&k))
            .collect();
        let t = parameterize_swaths(&q, &s, &print, &lim(), &params(200.0), &[80.0, 50.0]);
        assert!((t.speed_mm_s[100] - 80.0).abs() < 1e-6 && (t.speed_mm_s[300] - 50.0).abs() < 1e-6);
        assert!(t.lowered_swaths.is_empty());
        assert_eq!(swath_ranges(&print), vec![(50, 150), (250, 350)]);
    }
}
