//! Which moves print: the raster corners split with the ink off, approaches and turns in
//! place made link moves ([`print_moves`]), and the lead moves added where the program has
//! none ([`add_leads`]).

use nalgebra::Vector3;

use super::{is_axial, orth, LEAD_MAX_TURN_DEG, MIN_MOVE_MM, MIN_TURN_RAD};
use crate::params::PrintParams;
use crate::ToolPose;

/// The print flags the head-frame rules act on, with the raster corners split: a copy of
/// each point where the feed turns by more than `corner_deg` is inserted, with the ink
/// off, so the head turns in place between the two runs. Print moves that run along the
/// tool axis (an approach or plunge at feed rate) or turn the tool in place print nothing
/// and become link moves. Returns the poses (with the inserted copies) and each one's
/// TCP position.
pub(super) fn print_moves(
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
