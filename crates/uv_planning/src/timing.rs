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
//!
//! [`Segment`]: segment::Segment

use uv_kinematics::{Joints, N_JOINTS};

mod profile;
mod sampled_limits;
mod segment;
mod swaths;

use profile::Profile;
pub use sampled_limits::{
    enforce_discrete_limits, enforce_discrete_limits_detailed, sampled_over_limits, OverLimit,
};
use swaths::SwathLowering;
pub use swaths::{interior, print_runs, swath_ranges};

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

pub use uv_core::central_velocities;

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
