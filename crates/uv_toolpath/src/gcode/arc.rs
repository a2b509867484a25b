//! Arc interpolation: `G2`/`G3` in the plane of `G17`/`G18`/`G19`, centre by `I J K` or
//! radius `R`, checked and cut into chords within [`ARC_CHORD_ERROR_MM`] (the other axes
//! interpolated linearly).

use super::{
    Block, FeedMode, GcodeMove, Modal, Parser, Span, ARC_CHORD_ERROR_MM, ARC_RADIUS_TOLERANCE_MM,
    MAX_CHORDS_PER_ARC, MM_PER_INCH,
};
use crate::error::{Result, ToolpathError};
use crate::machine::MachineAxes;

/// `G2`/`G3` from `start` to the modal position, cut into chords within
/// [`ARC_CHORD_ERROR_MM`]; the axes other than the plane's two are interpolated linearly.
///
/// Long on purpose: the arc words of every plane and format (I/J/K centres, R radii, full
/// circles, helices) resolved and checked in one place, each refusal with its word.
pub(super) fn arc(
    p: &mut Parser<'_>,
    modal: &mut Modal,
    block: &Block,
    span: Span,
    clockwise: bool,
    start: &[f64; 6],
    moves: &mut Vec<GcodeMove>,
) -> Result<()> {
    use std::f64::consts::TAU;
    let Some((u, v, w)) = modal.plane.axes() else {
        return Err(p.unsupported(
            span,
            "arcs in the U V W planes (G17.1/G18.1/G19.1) are not supported",
        ));
    };
    let plane = modal.plane.name();
    let scale = if modal.inch { MM_PER_INCH } else { 1.0 };
    let end = modal.values;
    if block.centre[w].is_some() {
        return Err(p.invalid(
            block.centre_spans[w],
            format!(
                "{} is not a centre word in the {plane} plane",
                ["I", "J", "K"][w]
            ),
        ));
    }
    let (su, sv, eu, ev) = (start[u], start[v], end[u], end[v]);
    let chord_mm = (eu - su).hypot(ev - sv);
    let (cu, cv) = match (block.radius, block.centre[u], block.centre[v]) {
        (Some((_, r_span)), Some(_), _) | (Some((_, r_span)), _, Some(_)) => {
            let other = if block.centre[u].is_some() {
                block.centre_spans[u]
            } else {
                block.centre_spans[v]
            };
            return Err(p.conflict(r_span, other));
        }
        (Some((r, r_span)), None, None) => {
            let r_mm = r * scale;
            if chord_mm < 1e-9 {
                return Err(p.invalid(
                    r_span,
                    "an R arc whose start and end are the same point is undefined; program a full circle with I J K".into(),
                ));
            }
            if !(r_mm.is_finite() && r_mm.abs() > 0.0) {
                return Err(p.invalid(r_span, "the arc radius must be non-zero".into()));
            }
            let half = chord_mm / 2.0;
            if half > r_mm.abs() + ARC_RADIUS_TOLERANCE_MM {
                return Err(p.invalid(
                    r_span,
                    format!(
                        "radius {:.4} mm is shorter than half the chord ({half:.4} mm) from start to end",
                        r_mm.abs()
                    ),
                ));
            }
            let h = (r_mm * r_mm - half * half).max(0.0).sqrt();
            let (tu, tv) = ((eu - su) / chord_mm, (ev - sv) / chord_mm);
            // left of the chord for a short counter-clockwise or a long clockwise arc
            let left = (r_mm > 0.0) != clockwise;
            let side = if left { 1.0 } else { -1.0 };
            (
                (su + eu) / 2.0 - tv * h * side,
                (sv + ev) / 2.0 + tu * h * side,
            )
        }
        (None, None, None) => {
            return Err(p.invalid(
                span,
                format!(
                    "arc in the {plane} plane without centre words: give {} and/or {}, or R",
                    ["I", "J", "K"][u],
                    ["I", "J", "K"][v]
                ),
            ));
        }
        (None, iu, iv) => {
            if modal.arc_centre_absolute {
                let (Some(a), Some(b)) = (iu, iv) else {
                    return Err(p.invalid(
                        span,
                        format!(
                            "absolute arc centres (G90.1) need both {} and {}",
                            ["I", "J", "K"][u],
                            ["I", "J", "K"][v]
                        ),
                    ));
                };
                (a * scale, b * scale)
            } else {
                (
                    su + iu.unwrap_or(0.0) * scale,
                    sv + iv.unwrap_or(0.0) * scale,
                )
            }
        }
    };
    let r0_mm = (su - cu).hypot(sv - cv);
    let r1_mm = (eu - cu).hypot(ev - cv);
    if !(r0_mm.is_finite() && r1_mm.is_finite() && cu.is_finite() && cv.is_finite()) {
        return Err(p.invalid(span, "the arc centre overflows".into()));
    }
    if r0_mm < 1e-6 {
        return Err(p.invalid(span, "the arc centre is the start point (radius 0)".into()));
    }
    if (r0_mm - r1_mm).abs() > ARC_RADIUS_TOLERANCE_MM {
        return Err(ToolpathError::ArcRadiusMismatch {
            file: p.file.to_owned(),
            line: p.line,
            col: p.col(span.start),
            text: p.text(span),
            start_radius_mm: r0_mm,
            end_radius_mm: r1_mm,
            tolerance_mm: ARC_RADIUS_TOLERANCE_MM,
        });
    }
    let a0 = (sv - cv).atan2(su - cu);
    let a1 = (ev - cv).atan2(eu - cu);
    let full = chord_mm < 1e-9;
    let sweep_rad = if clockwise {
        let mut d = a1 - a0;
        if full || d >= 0.0 {
            d -= TAU;
        }
        if full {
            -TAU
        } else {
            d
        }
    } else {
        let mut d = a1 - a0;
        if full || d <= 0.0 {
            d += TAU;
        }
        if full {
            TAU
        } else {
            d
        }
    };
    let r_max_mm = r0_mm.max(r1_mm);
    let step_rad = if ARC_CHORD_ERROR_MM >= r_max_mm {
        std::f64::consts::PI
    } else {
        2.0 * (1.0 - ARC_CHORD_ERROR_MM / r_max_mm).acos()
    };
    let chords = (sweep_rad.abs() / step_rad).ceil().max(1.0);
    if !chords.is_finite() || chords > MAX_CHORDS_PER_ARC as f64 {
        return Err(ToolpathError::TooManyPoints {
            file: p.file.to_owned(),
            line: p.line,
            col: p.col(span.start),
            text: p.text(span),
            points: if chords.is_finite() {
                chords as u64
            } else {
                u64::MAX
            },
            limit: MAX_CHORDS_PER_ARC,
            what: "chord points for this arc",
        });
    }
    // Cannot truncate: 1 <= chords <= MAX_CHORDS_PER_ARC.
    let n = chords as u64;
    if modal.arc_points.saturating_add(n) > p.max_arc_points {
        return Err(ToolpathError::TooManyPoints {
            file: p.file.to_owned(),
            line: p.line,
            col: p.col(span.start),
            text: p.text(span),
            points: modal.arc_points.saturating_add(n),
            limit: p.max_arc_points,
            what: "arc chord points in the file",
        });
    }
    modal.arc_points += n;
    let feed_mm_min = match modal.feed_mode {
        FeedMode::PerRevolution => None,
        FeedMode::PerMinute => modal.feed,
        FeedMode::InverseTime => {
            let Some(f) = block.feed else {
                return Err(p.invalid(
                    span,
                    "inverse-time feed (G93) needs F on every G1/G2/G3 block".into(),
                ));
            };
            let planar_mm = sweep_rad.abs() * (r0_mm + r1_mm) / 2.0;
            let length_mm = planar_mm.hypot(end[w] - start[w]);
            (length_mm > 0.0).then_some(length_mm * f)
        }
    };
    if modal.feed_mode == FeedMode::PerMinute && modal.feed.is_none() {
        p.warn(span, "G2/G3 without any F so far; feed unknown".into());
    }
    for k in 1..=n {
        let mut values = end;
        if k < n {
            #[allow(clippy::cast_precision_loss)]
            let t = k as f64 / chords;
            let angle = a0 + sweep_rad * t;
            let r = r0_mm + (r1_mm - r0_mm) * t;
            for (j, value) in values.iter_mut().enumerate() {
                *value = start[j] + (end[j] - start[j]) * t;
            }
            values[u] = cu + r * angle.cos();
            values[v] = cv + r * angle.sin();
        }
        moves.push(GcodeMove {
            axes: MachineAxes {
                linear_mm: [values[0], values[1], values[2]],
                rotary_deg: [values[3], values[4], values[5]],
            },
            rapid: false,
            tcpm: modal.tcpm,
            feed_mm_min,
            source_line: p.line,
        });
    }
    Ok(())
}
