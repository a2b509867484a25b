//! Tool poses to print-head TCP frames (paper Eq. 5–6), standoff and resampling.
//!
//! # Eq. 5 and Eq. 6
//!
//! Eq. 5 turns `T_BC` by `Ry(π)` about its own Y axis: the columns become
//! `(−x_BC, y_BC, −z_BC)`, so the TCP Z axis is the *negated* tool axis — it points into
//! the surface, opposite the outward normal, as the paper's Fig. 2 requires. Eq. 6 then
//! keeps only that Z column (`N_i`) from `T_C'` and builds X and Y anew:
//!
//! * **X** (`I_i`) is the feed direction `p_{i+1} − p_i`, orthogonalised against Z
//!   (Gram–Schmidt) so the frame is orthonormal even where the path climbs the surface;
//! * **Y** (`J_i`) is `Z × X`, which makes `[X Y Z]` right-handed.
//!
//! So `Ry(π)` is applied exactly as in the paper, but only its Z column survives; the
//! `−x_BC` column it produces is replaced by the feed direction.
//!
//! # Choices made where the paper is silent
//!
//! The head's nozzle row must stay perpendicular to the feed while it prints; what
//! happens elsewhere is ours to choose (`print` in `params/toolpath.yaml`, [`PrintParams`]):
//!
//! * **Bidirectional printing** (`print.bidirectional`, default on): a piezo head prints
//!   both ways, so X may point along *or against* the feed. Each print run takes the sign
//!   closer to the X the previous run ended with, so a serpentine needs no half turn at
//!   its swath ends. Off: X is the feed everywhere (the paper).
//! * **Moves that define no feed print nothing.** A print move running more than 45° out
//!   of the surface's tangent plane (an approach, plunge or retract at feed rate) and one
//!   that turns the tool in place become link moves.
//! * **Raster corners** (`print.corner_deg`, default 20°): where the feed turns by more
//!   than that between two print moves, the run ends; a copy of the corner point with
//!   the ink off is inserted and the head turns there in place. A turn in place is never
//!   a print step.
//! * The last point of a print swath (and of the path) reuses the previous feed, rather
//!   than pointing at the retract move that follows.
//! * A feed that vanishes after orthogonalisation (a duplicate point) reuses the previous
//!   feed, or the next one at the start of a run.
//! * **Link (non-print) points do not face their own travel.** A return move runs against
//!   the print direction; facing it would spin the head 180° about its axis twice per link.
//!   Their X turns from the previous run's end to the next run's start in proportion to
//!   the arc length along the link (orthogonalised against their own Z, which stays the
//!   CAM's tool axis), independent of the direction they travel; retracts and plunges
//!   along the tool axis next to a run keep that run's X, so the turn happens on the
//!   travel in between. Paths without any print move use the plain travel rule everywhere.
//! * Where no feed exists at all (a single point), X is the workpiece X (or Y) axis
//!   orthogonalised against Z.
//!
//! # Standoff
//!
//! The CL point is taken as the surface point (a zero-radius "tool"); the TCP sits
//! `standoff_mm` out along the outward normal: `p_tcp = p_tip + standoff · n`.

use nalgebra::{Matrix3, Vector3};

use crate::error::{Result, ToolpathError};
use crate::params::PrintParams;
use crate::ToolPose;

/// One TCP frame in the workpiece frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TcpPoint {
    /// TCP origin, mm.
    pub position_in_workpiece_mm: Vector3<f64>,
    /// `workpiece_from_tcp` rotation: columns are the TCP X, Y, Z axes.
    pub workpiece_from_tcp: Matrix3<f64>,
    /// The move arriving at this point is a print move.
    pub print: bool,
    /// 1-based line of the source record (inserted points: the move they subdivide).
    pub source_line: u32,
    /// `false` for points inserted by resampling.
    pub original: bool,
}

impl TcpPoint {
    /// TCP Z axis (into the surface).
    pub fn z_axis(&self) -> Vector3<f64> {
        self.workpiece_from_tcp.column(2).into_owned()
    }
    /// TCP X axis (feed).
    pub fn x_axis(&self) -> Vector3<f64> {
        self.workpiece_from_tcp.column(0).into_owned()
    }
}

/// Feeds shorter than this (mm) after orthogonalisation count as degenerate.
const MIN_FEED_MM: f64 = 1e-9;
/// ... as do feeds within ~0.06° of the tool axis.
const MIN_FEED_RATIO: f64 = 1e-3;

/// `v` orthogonalised against unit `z` and normalised, or `None` if (nearly) parallel.
fn orth(v: &Vector3<f64>, z: &Vector3<f64>, min_norm: f64) -> Option<Vector3<f64>> {
    let perp = v - z * z.dot(v);
    let n = perp.norm();
    (n > min_norm && n.is_finite()).then(|| perp / n)
}

/// Any unit vector orthogonal to `z`: workpiece X or Y orthogonalised.
fn default_x(z: &Vector3<f64>) -> Vector3<f64> {
    orth(&Vector3::x(), z, 1e-3)
        .or_else(|| orth(&Vector3::y(), z, 1e-3))
        .unwrap_or_else(Vector3::x)
}

/// Orthonormal frame with the given Z and X close to `x_ref`.
fn frame(z: &Vector3<f64>, x_ref: Option<&Vector3<f64>>) -> Matrix3<f64> {
    let x = x_ref
        .and_then(|v| orth(v, z, 1e-6))
        .unwrap_or_else(|| default_x(z));
    let y = z.cross(&x);
    Matrix3::from_columns(&[x, y, *z])
}

/// A move whose component along the tool axis exceeds its component in the tangent plane
/// (more than 45° out of the surface) is an approach, plunge or retract: it defines no feed.
fn is_axial(d: &Vector3<f64>, z: &Vector3<f64>) -> bool {
    let along = z.dot(d).abs();
    let across = (d - z * z.dot(d)).norm();
    along > across
}

/// A lead-in or lead-out move continues its print run straight or along the surface's
/// curvature: its feed turns by at most this much per move (degrees)...
const LEAD_MAX_STEP_TURN_DEG: f64 = 5.0;
/// ... and by at most this much from the run's feed at that end.
const LEAD_MAX_TURN_DEG: f64 = 30.0;

/// Moves shorter than this (mm) define no direction.
const MIN_MOVE_MM: f64 = 1e-6;
/// A move this short that turns the tool axis by more than this (rad) is a turn in place.
const MIN_TURN_RAD: f64 = 1e-9;

/// The print flags the head-frame rules act on, with the raster corners split: a copy of
/// each point where the feed turns by more than `corner_deg` is inserted, with the ink
/// off, so the head turns in place between the two runs. Print moves that run along the
/// tool axis (an approach or plunge at feed rate) or turn the tool in place print nothing
/// and become link moves. Returns the poses (with the inserted copies) and each one's
/// TCP position.
fn print_moves(
    poses: &[ToolPose],
    standoff_mm: f64,
    rules: &PrintParams,
) -> (Vec<ToolPose>, Vec<Vector3<f64>>) {
    let position = |p: &ToolPose| p.tip_in_workpiece_mm + p.axis_in_workpiece * standoff_mm;
    let corner_cos = rules.corner_deg.to_radians().cos();
    let mut out: Vec<ToolPose> = Vec::with_capacity(poses.len() + 16);
    let mut feed_in: Option<Vector3<f64>> = None;
    for (i, pose) in poses.iter().enumerate() {
        let mut pose = *pose;
        if i > 0 && pose.print {
            let a = &poses[i - 1];
            let d = position(&pose) - position(a);
            let z = -pose.axis_in_workpiece;
            let turns = a.axis_in_workpiece.angle(&pose.axis_in_workpiece) > MIN_TURN_RAD;
            if (d.norm() < MIN_MOVE_MM && turns) || (d.norm() >= MIN_MOVE_MM && is_axial(&d, &z)) {
                pose.print = false;
            }
        }
        // feed of the move arriving here, if it is a print move with a direction
        let this_feed = (i > 0 && pose.print)
            .then(|| {
                let d = position(&pose) - position(&poses[i - 1]);
                orth(&d, &-pose.axis_in_workpiece, MIN_MOVE_MM)
            })
            .flatten();
        if let (Some(f_in), Some(f_out)) = (feed_in, this_feed) {
            // the previous point ends one print move and this one ends the next
            let z = -out[out.len() - 1].axis_in_workpiece;
            let (a, b) = (orth(&f_in, &z, 1e-6), orth(&f_out, &z, 1e-6));
            if let (Some(a), Some(b)) = (a, b) {
                if a.dot(&b) < corner_cos {
                    let mut turn = out[out.len() - 1];
                    turn.print = false;
                    out.push(turn);
                }
            }
        }
        feed_in = if pose.print {
            this_feed.or(feed_in)
        } else {
            None
        };
        out.push(pose);
    }
    let out = if rules.lead_mm > 0.0 {
        add_leads(&out, standoff_mm, rules)
    } else {
        out
    };
    let positions = out.iter().map(position).collect();
    (out, positions)
}

/// Whether the move `a → b` (TCP positions, Z at `b`) continues a run along `feed`: not
/// along the tool axis, within [`LEAD_MAX_TURN_DEG`] of ± the feed.
fn continues_run(d: &Vector3<f64>, z: &Vector3<f64>, feed: &Vector3<f64>) -> bool {
    if d.norm() < MIN_MOVE_MM || is_axial(d, z) {
        return false;
    }
    match (orth(d, z, MIN_MOVE_MM), orth(feed, z, 1e-6)) {
        (Some(f), Some(r)) => f.dot(&r).abs() >= LEAD_MAX_TURN_DEG.to_radians().cos(),
        _ => false,
    }
}

/// Lead moves where the program has none (`print.lead_mm`): a print run whose first move
/// is entered from a move that does not continue it along the surface (an approach along
/// the tool axis, a raster corner's turn in place, a rapid from elsewhere) gets a lead-in:
/// from its start the head backs off along the run's first move by the lead length, ink
/// off, and comes back to the first drop at speed; a run that ends so gets the lead-out
/// the other way round (on along its last move and back). Both are straight, on the
/// tangent: the length is cut so that the tangent stays within half the standoff of a
/// surface curved as the run's first (last) move shows (sag κ·L²/2, κ from the turn of
/// the tool axis over that move). Inserted points copy the tool axis and source line of
/// the run's end point.
fn add_leads(poses: &[ToolPose], standoff_mm: f64, rules: &PrintParams) -> Vec<ToolPose> {
    let n = poses.len();
    let position = |p: &ToolPose| p.tip_in_workpiece_mm + p.axis_in_workpiece * standoff_mm;
    // room for the lead along `dir` from `at`, given the move `a → b` it extends
    let lead = |a: &ToolPose, b: &ToolPose| -> Option<(Vector3<f64>, f64)> {
        let d = b.tip_in_workpiece_mm - a.tip_in_workpiece_mm;
        let len = d.norm();
        if len < MIN_MOVE_MM {
            return None;
        }
        let kappa = a.axis_in_workpiece.angle(&b.axis_in_workpiece) / len;
        let mut l = rules.lead_mm;
        if kappa > 1e-12 {
            l = l.min((standoff_mm.max(0.1) / kappa).sqrt());
        }
        Some((d / len, l))
    };
    let mut out: Vec<ToolPose> = Vec::with_capacity(n + 16);
    for i in 0..n {
        let p = poses[i];
        // a run starts with the move i → i + 1
        let starts = i + 1 < n && poses[i + 1].print && !p.print;
        let entered = || {
            i > 0
                && continues_run(
                    &(position(&p) - position(&poses[i - 1])),
                    &-p.axis_in_workpiece,
                    &(position(&poses[i + 1]) - position(&p)),
                )
        };
        if starts && !entered() {
            if let Some((dir, l)) = lead(&p, &poses[i + 1]) {
                let mut back = p;
                back.tip_in_workpiece_mm -= dir * l;
                back.print = false;
                out.push(p);
                out.push(back);
                let mut again = p;
                again.print = false;
                out.push(again);
                continue;
            }
        }
        out.push(p);
        // a run ends with the move i − 1 → i
        let ends = p.print && (i + 1 == n || !poses[i + 1].print) && i > 0;
        if ends {
            let leaves = i + 1 < n
                && continues_run(
                    &(position(&poses[i + 1]) - position(&p)),
                    &-poses[i + 1].axis_in_workpiece,
                    &(position(&p) - position(&poses[i - 1])),
                );
            if !leaves {
                if let Some((dir, l)) = lead(&poses[i - 1], &p) {
                    let mut on = p;
                    on.tip_in_workpiece_mm += dir * l;
                    on.print = false;
                    out.push(on);
                    let mut again = p;
                    again.print = false;
                    out.push(again);
                }
            }
        }
    }
    out
}

/// Which points are keys (a point that takes X from its own travel: every point before a
/// print move, or every point but the last when nothing prints) and their X: the feed
/// orthogonalised against Z, a degenerate feed taking the previous key's X, else the next.
fn key_feeds(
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
fn align_runs(key: &[bool], xs: &mut [Option<Vector3<f64>>], zs: &[Vector3<f64>]) {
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
fn fixed_with_leads(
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
fn neighbouring_fixed(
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

/// Eq. 5–6 with the rules of the module doc: TCP frames for `poses`, the TCP
/// `standoff_mm` off the surface.
pub fn tcp_frames(poses: &[ToolPose], standoff_mm: f64, rules: &PrintParams) -> Vec<TcpPoint> {
    let (poses, positions) = print_moves(poses, standoff_mm, rules);
    let poses = poses.as_slice();
    let n = poses.len();
    // Eq. 5: the Z column of T_BC·Ry(π) is the negated tool axis.
    let zs: Vec<Vector3<f64>> = poses.iter().map(|p| -p.axis_in_workpiece).collect();
    let any_print_move = poses.iter().skip(1).any(|p| p.print);
    let (key, mut xs) = key_feeds(poses, &positions, &zs, any_print_move);
    if rules.bidirectional && any_print_move {
        align_runs(&key, &mut xs, &zs);
    }
    let mut arc = vec![0.0; n];
    for i in 1..n {
        arc[i] = arc[i - 1] + (positions[i] - positions[i - 1]).norm();
    }
    let axial_move: Vec<bool> = (0..n)
        .map(|i| {
            i > 0 && {
                let d = positions[i] - positions[i - 1];
                d.norm() >= MIN_MOVE_MM && is_axial(&d, &zs[i])
            }
        })
        .collect();
    let fixed = if any_print_move {
        fixed_with_leads(poses, &positions, &zs, &key, &xs)
    } else {
        (0..n).map(|i| if key[i] { xs[i] } else { None }).collect()
    };
    let (previous_fixed, following_fixed, after_print) =
        neighbouring_fixed(poses, &fixed, &arc, &axial_move);
    (0..n)
        .map(|i| {
            let x_ref = if let Some(x) = fixed[i] {
                Some(x)
            } else if poses[i].print || !any_print_move {
                // the last print point of a run reuses its last feed
                previous_fixed[i].or(following_fixed[i]).map(|k| k.0)
            } else {
                // A link point between two print runs turns the nozzle row smoothly from
                // the previous run's end to the next run's start, in proportion to the arc
                // length travelled along the link, so the head neither spins round to
                // face its travel nor turns abruptly at a swath's end.
                match (
                    previous_fixed[i].filter(|_| after_print[i]),
                    following_fixed[i],
                ) {
                    (Some((xp, s0)), Some((xn, sn))) => {
                        let t = if sn > s0 {
                            ((arc[i] - s0) / (sn - s0)).clamp(0.0, 1.0)
                        } else {
                            1.0
                        };
                        let blend = xp * (1.0 - t) + xn * t;
                        if blend.norm() > 1e-6 {
                            Some(blend)
                        } else {
                            Some(xn)
                        }
                    }
                    (None, Some((xn, _))) => Some(xn),
                    (Some((xp, _)), None) => Some(xp),
                    (None, None) => None,
                }
            };
            TcpPoint {
                position_in_workpiece_mm: positions[i],
                workpiece_from_tcp: frame(&zs[i], x_ref.as_ref()),
                print: poses[i].print,
                source_line: poses[i].source_line,
                original: true,
            }
        })
        .collect()
}

/// Upper bound on resampled points, so a wild file cannot exhaust memory.
pub const MAX_POINTS: usize = 2_000_000;

/// Resampling to uniform arc length: every move between two original points that is a
/// print move (or any move with `include_rapid`) is cut into `m = ⌈L / step_mm⌉` equal
/// pieces, so spacing is uniform within a move and never above `step_mm`; the original
/// points stay, each with its source line. Inserted points interpolate the position
/// linearly and Z by normalised linear interpolation; on print moves their X is the
/// move's feed orthogonalised against the interpolated Z, with the sign the move's end
/// points print with; on links X is blended from the two ends.
pub fn resample(
    points: &[TcpPoint],
    step_mm: f64,
    include_rapid: bool,
    file: &str,
) -> Result<Vec<TcpPoint>> {
    let mut out = Vec::with_capacity(points.len());
    for (i, a) in points.iter().enumerate() {
        out.push(*a);
        let Some(b) = points.get(i + 1) else { break };
        if !(b.print || include_rapid) {
            continue;
        }
        let d = b.position_in_workpiece_mm - a.position_in_workpiece_mm;
        let Some(m) = piece_count(d.norm() / step_mm, out.len(), b, file, || {
            (
                format!("{:.3} mm move", d.norm()),
                "resampling would create more than {MAX_POINTS} points; raise resample.step_mm",
            )
        })?
        else {
            continue;
        };
        let (za, zb) = (a.z_axis(), b.z_axis());
        let (xa, xb) = (a.x_axis(), b.x_axis());
        for k in 1..m {
            let t = k as f64 / m as f64;
            let z = (za * (1.0 - t) + zb * t).try_normalize(1e-12).unwrap_or(za);
            let blend = xa * (1.0 - t) + xb * t;
            // the feed with the sign its end points print with (bidirectional printing)
            let feed = orth(&d, &z, MIN_FEED_MM.max(MIN_FEED_RATIO * d.norm())).map(|f| {
                if f.dot(&blend) < 0.0 {
                    -f
                } else {
                    f
                }
            });
            let x_ref = if b.print { feed } else { None }.or(Some(blend));
            out.push(TcpPoint {
                position_in_workpiece_mm: a.position_in_workpiece_mm + d * t,
                workpiece_from_tcp: frame(&z, x_ref.as_ref()),
                print: b.print,
                source_line: b.source_line,
                original: false,
            });
        }
    }
    Ok(out)
}

/// Into how many equal pieces a move of `ratio` (its length over the allowed step) is cut:
/// `None` when it needs no cut; an error naming the move when the points would exceed
/// [`MAX_POINTS`] (`describe` gives the move's text and the reason, `{MAX_POINTS}` filled in).
fn piece_count(
    ratio: f64,
    have: usize,
    b: &TcpPoint,
    file: &str,
    describe: impl Fn() -> (String, &'static str),
) -> Result<Option<usize>> {
    let pieces = (ratio - 1e-9).ceil();
    if pieces.is_nan() || pieces <= 1.0 {
        return Ok(None);
    }
    if pieces > (MAX_POINTS - have.min(MAX_POINTS)) as f64 {
        let (text, why) = describe();
        return Err(ToolpathError::InvalidValue {
            file: file.to_owned(),
            line: b.source_line,
            col: 1,
            text,
            why: why.replace("{MAX_POINTS}", &MAX_POINTS.to_string()),
        });
    }
    // Cannot truncate: pieces is a positive integer below MAX_POINTS.
    Ok(Some(pieces as usize))
}

/// Cuts every move whose TCP frame turns by more than `max_rad` into `⌈angle / max_rad⌉`
/// equal pieces: the orientation is interpolated by quaternion slerp (uniform angular
/// rate), the position linearly; inserted points take the print flag and source line of
/// the move's end point and are marked `original: false`. This is how a 5-axis controller
/// moves through a block that repositions its rotary axes (the sample windshield's links
/// turn the head by ≈ 57° over 12 mm); without it a single reference step would ask the
/// robot's wrist for a jump no planner can follow point by point.
pub fn subdivide_rotations(points: &[TcpPoint], max_rad: f64, file: &str) -> Result<Vec<TcpPoint>> {
    use nalgebra::{Rotation3, UnitQuaternion};
    let mut out = Vec::with_capacity(points.len());
    for (i, a) in points.iter().enumerate() {
        out.push(*a);
        let Some(b) = points.get(i + 1) else { break };
        let qa = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            a.workpiece_from_tcp,
        ));
        let qb = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            b.workpiece_from_tcp,
        ));
        let angle = qa.angle_to(&qb);
        let Some(m) = piece_count(angle / max_rad, out.len(), b, file, || {
            (
                format!("{:.1}° turn", angle.to_degrees()),
                "subdividing it would create more than {MAX_POINTS} points; raise max_rotation_step_deg",
            )
        })?
        else {
            continue;
        };
        let d = b.position_in_workpiece_mm - a.position_in_workpiece_mm;
        for k in 1..m {
            let t = k as f64 / m as f64;
            // slerp of two unit quaternions at < 180° apart is always defined; fall back
            // to the start orientation at exactly 180° (opposite quaternions)
            let q = qa.try_slerp(&qb, t, 1e-9).unwrap_or(qa);
            out.push(TcpPoint {
                position_in_workpiece_mm: a.position_in_workpiece_mm + d * t,
                workpiece_from_tcp: *q.to_rotation_matrix().matrix(),
                print: b.print,
                source_line: b.source_line,
                original: false,
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(x: f64, y: f64, z: f64, n: Vector3<f64>, print: bool) -> ToolPose {
        ToolPose {
            tip_in_workpiece_mm: Vector3::new(x, y, z),
            axis_in_workpiece: n.normalize(),
            print,
            source_line: 1,
        }
    }

    fn no_leads() -> PrintParams {
        PrintParams {
            lead_mm: 0.0,
            ..PrintParams::default()
        }
    }

    fn assert_orthonormal(r: &Matrix3<f64>) {
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn z_into_surface_x_along_feed_with_standoff() {
        let up = Vector3::z();
        let poses = [
            pose(0.0, 0.0, 0.0, up, false),
            pose(1.0, 0.0, 0.5, up, true),
            pose(2.0, 0.0, 0.5, up, true),
        ];
        let f = tcp_frames(&poses, 2.0, &no_leads());
        assert_eq!(f[0].position_in_workpiece_mm, Vector3::new(0.0, 0.0, 2.0));
        for p in &f {
            assert_orthonormal(&p.workpiece_from_tcp);
            assert_eq!(p.z_axis(), -up);
            assert!(
                (p.x_axis() - Vector3::x()).norm() < 1e-12,
                "{:?}",
                p.x_axis()
            );
        }
    }

    #[test]
    fn link_points_keep_print_direction() {
        let up = Vector3::z();
        // swath +x, retract, return −x, approach, swath +x
        let poses = [
            pose(0.0, 0.0, 0.0, up, true),
            pose(10.0, 0.0, 0.0, up, true),
            pose(10.0, 0.0, 30.0, up, false),
            pose(0.0, 50.0, 30.0, up, false),
            pose(0.0, 50.0, 0.0, up, false),
            pose(10.0, 50.0, 0.0, up, true),
        ];
        let f = tcp_frames(&poses, 0.0, &no_leads());
        for p in &f {
            assert!((p.x_axis() - Vector3::x()).norm() < 1e-12, "{:?}", p);
        }
    }

    #[test]
    fn tilted_normal_is_orthogonalised() {
        let n = Vector3::new(0.3, 0.0, 1.0);
        let poses = [pose(0.0, 0.0, 0.0, n, true), pose(1.0, 0.0, 0.0, n, true)];
        let f = tcp_frames(&poses, 2.0, &no_leads());
        for p in &f {
            assert_orthonormal(&p.workpiece_from_tcp);
            assert!(p.x_axis().dot(&p.z_axis()).abs() < 1e-12);
            assert!(p.x_axis().x > 0.9);
        }
    }

    #[test]
    fn single_and_duplicate_points_have_valid_frames() {
        let f = tcp_frames(&[pose(0.0, 0.0, 0.0, Vector3::x(), true)], 2.0, &no_leads());
        assert_orthonormal(&f[0].workpiece_from_tcp);
        let poses = [pose(0.0, 0.0, 0.0, Vector3::z(), true); 3];
        for p in tcp_frames(&poses, 2.0, &no_leads()) {
            assert_orthonormal(&p.workpiece_from_tcp);
        }
    }

    #[test]
    fn large_turns_are_subdivided_by_slerp() {
        let n = Vector3::new(0.0, 0.0, 1.0);
        let tilted = Vector3::new(0.5f64.sin(), 0.0, 0.5f64.cos());
        let poses = vec![
            pose(0.0, 0.0, 0.0, n, true),
            pose(10.0, 0.0, 0.0, n, true),
            pose(22.0, 0.0, 0.0, tilted, false),
            pose(34.0, 0.0, 0.0, tilted, true),
        ];
        let frames = tcp_frames(&poses, 0.0, &no_leads());
        let max = 2f64.to_radians();
        let out = subdivide_rotations(&frames, max, "t.nc").unwrap();
        assert!(out.len() > frames.len(), "{} points", out.len());
        assert_eq!(out.iter().filter(|p| p.original).count(), frames.len());
        for w in out.windows(2) {
            let ra = nalgebra::Rotation3::from_matrix_unchecked(w[0].workpiece_from_tcp);
            let rb = nalgebra::Rotation3::from_matrix_unchecked(w[1].workpiece_from_tcp);
            assert!(ra.angle_to(&rb) <= max + 1e-9, "{}", ra.angle_to(&rb));
            assert_orthonormal(&w[1].workpiece_from_tcp);
            assert!(w[1].position_in_workpiece_mm.x >= w[0].position_in_workpiece_mm.x);
        }
        // small turns pass through untouched
        let same = subdivide_rotations(&frames, 90f64.to_radians(), "t.nc").unwrap();
        assert_eq!(same.len(), frames.len());
    }

    #[test]
    fn resampling_keeps_originals_and_bounds_spacing() {
        let up = Vector3::z();
        let poses = [
            pose(0.0, 0.0, 0.0, up, false),
            pose(10.0, 0.0, 0.0, up, true),
            pose(10.0, 0.0, 40.0, up, false),
        ];
        let f = tcp_frames(&poses, 2.0, &no_leads());
        let r = resample(&f, 1.0, false, "t").unwrap();
        assert_eq!(r.len(), 1 + 10 + 1);
        assert_eq!(r.iter().filter(|p| p.original).count(), 3);
        for w in r.windows(2).take(10) {
            let d = (w[1].position_in_workpiece_mm - w[0].position_in_workpiece_mm).norm();
            assert!((d - 1.0).abs() < 1e-12);
        }
        let r = resample(&f, 1.0, true, "t").unwrap();
        assert_eq!(r.len(), 1 + 10 + 40);
        let huge = [
            pose(0.0, 0.0, 0.0, up, false),
            pose(1e12, 0.0, 0.0, up, true),
        ];
        assert!(resample(&tcp_frames(&huge, 0.0, &no_leads()), 1.0, false, "t").is_err());
    }

    fn rot_angle(a: &TcpPoint, b: &TcpPoint) -> f64 {
        let q = |m: &Matrix3<f64>| {
            nalgebra::UnitQuaternion::from_rotation_matrix(
                &nalgebra::Rotation3::from_matrix_unchecked(*m),
            )
        };
        q(&a.workpiece_from_tcp).angle_to(&q(&b.workpiece_from_tcp))
    }

    #[test]
    fn a_raster_corner_ends_the_run_and_turns_in_place_with_the_ink_off() {
        let up = Vector3::z();
        // +x for 30 mm, then a 90° corner, +y for 30 mm, all print
        let mut poses = vec![pose(0.0, 0.0, 0.0, up, false)];
        for k in 1..=10 {
            poses.push(pose(3.0 * f64::from(k), 0.0, 0.0, up, true));
        }
        for k in 1..=10 {
            poses.push(pose(30.0, 3.0 * f64::from(k), 0.0, up, true));
        }
        let f = tcp_frames(&poses, 0.0, &no_leads());
        assert_eq!(f.len(), poses.len() + 1, "one copy of the corner point");
        let turn: Vec<usize> = (1..f.len())
            .filter(|&k| rot_angle(&f[k - 1], &f[k]) > 1e-6)
            .collect();
        assert_eq!(turn.len(), 1, "{turn:?}");
        let k = turn[0];
        assert!(!f[k].print, "the turn is not a print step");
        assert!((f[k].position_in_workpiece_mm - f[k - 1].position_in_workpiece_mm).norm() < 1e-12);
        assert!((rot_angle(&f[k - 1], &f[k]) - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        // after subdivision, every in-place step is ink-off
        let sub = subdivide_rotations(&f, 0.5f64.to_radians(), "t").unwrap();
        for w in sub.windows(2) {
            if rot_angle(&w[0], &w[1]) > 1e-9 {
                assert!(!w[1].print);
            }
        }
        // a gentle turn (10°) does not split the run
        let mut gentle = vec![pose(0.0, 0.0, 0.0, up, false)];
        for k in 1..=10 {
            let a = (10.0f64 * f64::from(k) / 10.0).to_radians();
            gentle.push(pose(
                3.0 * f64::from(k) * a.cos(),
                3.0 * f64::from(k) * a.sin(),
                0.0,
                up,
                true,
            ));
        }
        assert_eq!(tcp_frames(&gentle, 0.0, &no_leads()).len(), gentle.len());
    }

    #[test]
    fn approaches_at_feed_rate_print_nothing_and_keep_the_run_orientation() {
        let up = Vector3::z();
        // plunge along the tool axis at feed rate, swath along -x, retract at feed rate
        let poses = [
            pose(0.0, 0.0, 30.0, up, false),
            pose(0.0, 0.0, 0.0, up, true),
            pose(-10.0, 0.0, 0.0, up, true),
            pose(-20.0, 0.0, 0.0, up, true),
            pose(-20.0, 0.0, 30.0, up, true),
        ];
        let f = tcp_frames(&poses, 0.0, &no_leads());
        assert!(!f[1].print && f[2].print && f[3].print && !f[4].print);
        for p in &f {
            // X along ±x everywhere (the plunge and retract keep the run's orientation)
            assert!(p.x_axis().x.abs() > 1.0 - 1e-12, "{p:?}");
        }
        // no turn at all
        for w in f.windows(2) {
            assert!(rot_angle(&w[0], &w[1]) < 1e-12);
        }
    }

    #[test]
    fn bidirectional_keeps_x_across_a_reversal_and_one_way_turns_half_round() {
        let up = Vector3::z();
        let poses = [
            pose(0.0, 0.0, 0.0, up, false),
            pose(10.0, 0.0, 0.0, up, true),
            pose(20.0, 0.0, 0.0, up, true),
            pose(20.0, 50.0, 0.0, up, false),
            pose(10.0, 50.0, 0.0, up, true),
            pose(0.0, 50.0, 0.0, up, true),
        ];
        let both = tcp_frames(&poses, 0.0, &no_leads());
        assert!(both
            .iter()
            .all(|p| (p.x_axis() - Vector3::x()).norm() < 1e-12));
        let one_way = PrintParams {
            bidirectional: false,
            ..no_leads()
        };
        let f = tcp_frames(&poses, 0.0, &one_way);
        assert!(
            (f[4].x_axis() + Vector3::x()).norm() < 1e-12,
            "X = feed (−x)"
        );
    }

    #[test]
    fn a_run_without_leads_gets_them_on_its_tangent() {
        let up = Vector3::z();
        let poses = [
            pose(0.0, 0.0, 30.0, up, false),
            pose(0.0, 0.0, 0.0, up, false),
            pose(10.0, 0.0, 0.0, up, true),
            pose(20.0, 0.0, 0.0, up, true),
            pose(20.0, 0.0, 30.0, up, false),
        ];
        let rules = PrintParams::default();
        let f = tcp_frames(&poses, 0.0, &rules);
        // lead-in: back to x = -25 and forward again; lead-out: on to x = 45 and back
        let xs: Vec<f64> = f.iter().map(|p| p.position_in_workpiece_mm.x).collect();
        assert_eq!(f.len(), poses.len() + 4, "{xs:?}");
        assert!(
            (xs[2] + rules.lead_mm).abs() < 1e-9 && xs[3].abs() < 1e-9,
            "{xs:?}"
        );
        assert!((xs[6] - 20.0 - rules.lead_mm).abs() < 1e-9, "{xs:?}");
        assert_eq!(f.iter().filter(|p| p.print).count(), 2);
        // a run that has its own leads keeps them
        let led = [
            pose(-30.0, 0.0, 0.0, up, false),
            pose(0.0, 0.0, 0.0, up, false),
            pose(10.0, 0.0, 0.0, up, true),
            pose(20.0, 0.0, 0.0, up, true),
            pose(50.0, 0.0, 0.0, up, false),
        ];
        assert_eq!(tcp_frames(&led, 0.0, &rules).len(), led.len());
    }
}
