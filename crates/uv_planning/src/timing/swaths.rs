//! The swaths of a path: the runs of print points and the moves that print with them
//! ([`swath_ranges`], [`print_runs`], [`interior`]), and the lowering of a swath's speed by
//! bisection until its interior can be held ([`SwathLowering`]).

use super::profile::Profile;
use super::{clamp_at_zero, SwathSpeed};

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

/// The swath-by-swath lowering of [`parameterize_with`]: the profile, the speed asked of
/// each swath so far, and the passes at those speeds.
///
/// [`parameterize_with`]: super::parameterize_with
pub(super) struct SwathLowering<'p, 'a> {
    pub(super) prof: &'p Profile<'a>,
    /// See [`ProfileAsk::full_profile_in_bisection`].
    ///
    /// [`ProfileAsk::full_profile_in_bisection`]: super::ProfileAsk::full_profile_in_bisection
    pub(super) full_profile_in_bisection: bool,
    /// Per swath ([`print_runs`] order), mm/s.
    pub(super) swath_speed: Vec<f64>,
    /// The forward pass and the whole profile of ṡ² (not clamped) at `swath_speed`
    /// ([`Profile::passes`]).
    pub(super) f: Vec<f64>,
    pub(super) x_raw: Vec<f64>,
}

impl SwathLowering<'_, '_> {
    /// Swath `w` (its print run `a..=b`, its print points `print_points`) lowered by
    /// bisection until its interior is held at its speed, and the passes redone at the
    /// lowered speed; `None` (nothing changed) where the swath is held already.
    pub(super) fn lower(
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
