//! The TCP X axis per point: the key points' feeds ([`key_feeds`]), each print run's sign
//! for bidirectional printing ([`align_runs`]), the fixed X of runs and their lead moves
//! ([`fixed_with_leads`]) and, for the link points between, the nearest fixed X on each
//! side ([`neighbouring_fixed`]).

use nalgebra::Vector3;

use super::{
    is_axial, orth, LEAD_MAX_STEP_TURN_DEG, LEAD_MAX_TURN_DEG, MIN_FEED_MM, MIN_FEED_RATIO,
    MIN_MOVE_MM,
};
use crate::ToolPose;

/// Which points are keys (a point that takes X from its own travel: every point before a
/// print move, or every point but the last when nothing prints) and their X: the feed
/// orthogonalised against Z, a degenerate feed taking the previous key's X, else the next.
pub(super) fn key_feeds(
    poses: &[ToolPose],
    positions: &[Vector3<f64>],
    zs: &[Vector3<f64>],
    any_print_move: bool,
) -> (Vec<bool>, Vec<Option<Vector3<f64>>>) {
    let n = poses.len();
    // A "key" point takes X from its own travel.
    let key: Vec<bool> = (0..n)
        .map(|i| i + 1 < n && (!any_print_move || poses[i + 1].print))
        .collect();
    let mut xs: Vec<Option<Vector3<f64>>> = (0..n)
        .map(|i| {
            if !key[i] {
                return None;
            }
            let d = positions[i + 1] - positions[i];
            orth(&d, &zs[i], MIN_FEED_MM.max(MIN_FEED_RATIO * d.norm()))
        })
        .collect();
    // Degenerate key feeds: previous key feed, else the next one.
    let mut last: Option<Vector3<f64>> = None;
    for i in 0..n {
        if !key[i] {
            continue;
        }
        if xs[i].is_none() {
            xs[i] = last.and_then(|v| orth(&v, &zs[i], 1e-6));
        }
        if xs[i].is_some() {
            last = xs[i];
        }
    }
    let mut next: Option<Vector3<f64>> = None;
    for i in (0..n).rev() {
        if !key[i] {
            continue;
        }
        if xs[i].is_none() {
            xs[i] = next.and_then(|v| orth(&v, &zs[i], 1e-6));
        }
        if xs[i].is_some() {
            next = xs[i];
        }
    }
    (key, xs)
}

/// Bidirectional printing: each run of key points (one print run) keeps the sign of X
/// that is closer to the X the previous run ended with.
pub(super) fn align_runs(key: &[bool], xs: &mut [Option<Vector3<f64>>], zs: &[Vector3<f64>]) {
    let n = key.len();
    let mut previous_end: Option<Vector3<f64>> = None;
    let mut i = 0;
    while i < n {
        if !key[i] {
            i += 1;
            continue;
        }
        let run_end = (i..n).find(|&k| !key[k]).unwrap_or(n);
        let flip = match (previous_end, xs[i]) {
            (Some(p), Some(x)) => orth(&p, &zs[i], 1e-6).is_some_and(|p| p.dot(&x) < 0.0),
            _ => false,
        };
        if flip {
            for x in xs[i..run_end].iter_mut().flatten() {
                *x = -*x;
            }
        }
        previous_end = xs[i..run_end]
            .iter()
            .rev()
            .find_map(|x| *x)
            .or(previous_end);
        i = run_end;
    }
}

/// Fixed X: the print runs' keys, and their lead moves: link moves that continue a run
/// along the surface (lead-in, lead-out: not along the tool axis, within [`LEAD_MAX_TURN_DEG`]
/// of the run's feed at that end) face their own travel with the run's sign, as if
/// printing — they are there for the head to reach, and leave, the print motion
/// steadily, and an orientation that starts turning at the last drop would kink the
/// wrist's motion right where the print speed is held.
pub(super) fn fixed_with_leads(
    poses: &[ToolPose],
    positions: &[Vector3<f64>],
    zs: &[Vector3<f64>],
    key: &[bool],
    xs: &[Option<Vector3<f64>>],
) -> Vec<Option<Vector3<f64>>> {
    let n = poses.len();
    let mut fixed: Vec<Option<Vector3<f64>>> =
        (0..n).map(|i| if key[i] { xs[i] } else { None }).collect();
    // a lead move turns by at most this per step and in all (relative to the run)
    let (step_cos, total_cos) = (
        LEAD_MAX_STEP_TURN_DEG.to_radians().cos(),
        LEAD_MAX_TURN_DEG.to_radians().cos(),
    );
    let lead_feed =
        |d: Vector3<f64>, z: &Vector3<f64>, run_x: &Vector3<f64>, previous_x: &Vector3<f64>| {
            if d.norm() < MIN_MOVE_MM || is_axial(&d, z) {
                return None;
            }
            let f = orth(&d, z, MIN_MOVE_MM)?;
            let r = orth(run_x, z, 1e-6)?;
            let p = orth(previous_x, z, 1e-6)?;
            let f = if f.dot(&r) < 0.0 { -f } else { f };
            (f.dot(&r) >= total_cos && f.dot(&p) >= step_cos).then_some(f)
        };
    let mut i = 0;
    while i < n {
        if !key[i] {
            i += 1;
            continue;
        }
        let first = i;
        let end = (i..n).find(|&k| !key[k]).unwrap_or(n); // the run's last print point
        if let Some(start_x) = xs[first] {
            let (mut k, mut previous) = (first, start_x);
            while k > 0 && !poses[k].print && !key[k - 1] && fixed[k - 1].is_none() {
                let d = positions[k] - positions[k - 1];
                match lead_feed(d, &zs[k - 1], &start_x, &previous) {
                    Some(f) => {
                        fixed[k - 1] = Some(f);
                        previous = f;
                    }
                    None => break,
                }
                k -= 1;
            }
        }
        if let Some(end_x) = xs[first..end].iter().rev().find_map(|x| *x) {
            // each point faces the move leaving it, as along the run (the run's
            // last point included), the lead-out's last point its last move
            let (mut k, mut previous) = (end + 1, end_x);
            let mut any = false;
            while k < n && !poses[k].print && !key[k] {
                let d = positions[k] - positions[k - 1];
                match lead_feed(d, &zs[k - 1], &end_x, &previous) {
                    Some(f) => {
                        fixed[k - 1] = Some(f);
                        previous = f;
                        any = true;
                    }
                    None => break,
                }
                k += 1;
            }
            if any {
                fixed[k - 1] = orth(&previous, &zs[k - 1], 1e-6);
            }
        }
        i = end.max(i + 1);
    }
    fixed
}

/// A fixed X and the arc length (mm) where a link's turn away from it starts or ends.
type FixedAt = Option<(Vector3<f64>, f64)>;

/// For the points without a fixed X: the nearest fixed X before and after each point, with
/// the arc length where a link's turn starts / ends, and whether anything printed before
/// it. Link moves along the tool axis (retract, plunge) next to a fixed point keep its X:
/// the turn is spread over the rest of the link.
pub(super) fn neighbouring_fixed(
    poses: &[ToolPose],
    fixed: &[Option<Vector3<f64>>],
    arc: &[f64],
    axial_move: &[bool],
) -> (Vec<FixedAt>, Vec<FixedAt>, Vec<bool>) {
    let n = poses.len();
    let mut previous_fixed: Vec<FixedAt> = vec![None; n];
    let mut after_print: Vec<bool> = vec![false; n];
    let mut run: FixedAt = None;
    let mut printed = false;
    for i in 0..n {
        if let Some((x, s)) = run {
            if fixed[i].is_none() && axial_move[i] && s == arc[i - 1] {
                run = Some((x, arc[i]));
            }
        }
        previous_fixed[i] = run;
        after_print[i] = printed;
        if let Some(x) = fixed[i] {
            run = Some((x, arc[i]));
        }
        printed |= poses[i].print;
    }
    let mut following_fixed: Vec<FixedAt> = vec![None; n];
    run = None;
    for i in (0..n).rev() {
        if let Some(x) = fixed[i] {
            // the turn ends where the axial moves leading into this point begin
            let mut k = i;
            while k > 0 && axial_move[k] && fixed[k - 1].is_none() && !poses[k].print {
                k -= 1;
            }
            run = Some((x, arc[k]));
        }
        following_fixed[i] = run;
    }
    (previous_fixed, following_fixed, after_print)
}
