//! Block execution: the effect of one scanned block on the modal state (units, distance and
//! feed modes, plane, TCP mode, machine coordinates, home returns) and the move it makes.

use super::arc::arc;
use super::{Block, FeedMode, GcodeMove, Modal, Motion, Parser, Span, AXIS_NAMES, MM_PER_INCH};
use crate::error::Result;
use crate::machine::{MachineAxes, TcpWord};

/// The effect of one parsed block: modal state, units, TCP mode, the move it makes.
///
/// Long on purpose: one arm per G/M group of the dialect, in the order the controller
/// applies them within a block; each refuses what it does not execute, naming the word.
pub(super) fn finish_block(
    p: &mut Parser<'_>,
    modal: &mut Modal,
    block: &Block,
    moves: &mut Vec<GcodeMove>,
) -> Result<()> {
    if block.words == 0 {
        return Ok(());
    }
    if let Some(span) = block.p {
        if !block.allows_p {
            return Err(p.unsupported(span, "P is only accepted with G4 (dwell) or G64 (blending)"));
        }
    }
    if let Some((inch, _)) = block.inch {
        modal.inch = inch;
        modal.units_given = true;
    }
    if let Some((incremental, _)) = block.incremental {
        modal.incremental = incremental;
    }
    if let Some((mode, _)) = block.feed_mode {
        modal.feed_mode = mode;
    }
    if let Some((plane, _)) = block.plane {
        modal.plane = plane;
    }
    if let Some((absolute, _)) = block.arc_centre_absolute {
        modal.arc_centre_absolute = absolute;
    }
    if let Some(f) = block.feed {
        modal.feed = Some(if modal.inch && modal.feed_mode != FeedMode::InverseTime {
            f * MM_PER_INCH
        } else {
            f
        });
    }
    tcp_state(p, modal, block)?;
    if let Some(home) = block.home {
        return home_return(p, modal, block, home);
    }
    if let Some((motion, _)) = block.motion {
        modal.motion = Some(motion);
    }
    let first_centre = (0..3)
        .find(|&k| block.centre[k].is_some())
        .map(|k| block.centre_spans[k])
        .or(block.radius.map(|(_, s)| s));
    let is_arc = matches!(modal.motion, Some(Motion::Arc { .. }));
    if let Some(span) = first_centre {
        if !is_arc {
            return Err(p.unsupported(
                span,
                "arc words I J K R belong to G2/G3; this block is not an arc",
            ));
        }
    }
    let first_axis = (0..6).find(|&k| block.values[k].is_some());
    let first_span = match (first_axis, first_centre) {
        (Some(k), _) => block.value_spans[k],
        (None, Some(span)) => span,
        (None, None) => return Ok(()),
    };
    if let Some(g53) = block.machine_coords {
        for k in 0..6 {
            if block.values[k].is_some() {
                modal.known[k] = false;
            }
        }
        p.warn(g53, "move in machine coordinates (G53) skipped; its axes are unknown until programmed again".into());
        return Ok(());
    }
    let Some(motion) = modal.motion else {
        return Err(p.invalid(first_span, "axis words before any G0/G1 motion mode".into()));
    };
    if !modal.units_given && !modal.units_warned {
        modal.units_warned = true;
        p.warn(
            first_span,
            "no G20/G21 before the first move; millimetres (G21) assumed".into(),
        );
    }
    let scale = if modal.inch { MM_PER_INCH } else { 1.0 };
    let previous = modal.values;
    let known_before = modal.known;
    if is_arc {
        if let Some(k) = (0..3).find(|&k| !known_before[k]) {
            return Err(p.invalid(
                first_span,
                format!(
                    "arc while {} is not known yet; program the start point on an earlier G0/G1",
                    AXIS_NAMES[k]
                ),
            ));
        }
    }
    for k in 0..6 {
        let Some(v) = block.values[k] else { continue };
        let v = if k < 3 { v * scale } else { v };
        if modal.incremental {
            if !modal.known[k] && k < 3 {
                return Err(p.invalid(
                    block.value_spans[k],
                    format!(
                        "incremental (G91) move while {} is not known yet",
                        AXIS_NAMES[k]
                    ),
                ));
            }
            modal.values[k] += v;
        } else {
            modal.values[k] = v;
        }
        if !modal.values[k].is_finite() {
            return Err(p.invalid(block.value_spans[k], "the position overflows".into()));
        }
        modal.known[k] = true;
        modal.homed_line[k] = 0;
    }
    if let Some(k) = (0..3).find(|&k| !modal.known[k]) {
        if motion == Motion::Rapid {
            p.warn(
                first_span,
                format!(
                    "positioning move skipped: {} is not known yet",
                    AXIS_NAMES[k]
                ),
            );
            return Ok(());
        }
        return Err(p.invalid(
            first_span,
            format!(
                "G1 move while {} is not known yet; program it on an earlier G0",
                AXIS_NAMES[k]
            ),
        ));
    }
    for k in 3..6 {
        if p.rotary_present[k - 3] && !modal.known[k] {
            if modal.homed_line[k] != 0 {
                return Err(p.invalid(
                    first_span,
                    format!(
                        "{} was sent home by G28/G30 on line {} and not programmed since; its position is not known",
                        AXIS_NAMES[k], modal.homed_line[k]
                    ),
                ));
            }
            modal.known[k] = true;
            modal.values[k] = 0.0;
            p.warn(
                first_span,
                format!(
                    "{} not programmed before the first move; taken as 0",
                    AXIS_NAMES[k]
                ),
            );
        }
    }
    let mut start = previous;
    for k in 3..6 {
        if !known_before[k] {
            start[k] = modal.values[k];
        }
    }
    if let Motion::Arc { clockwise } = motion {
        let span = block.motion.map_or(first_span, |(_, s)| s);
        return arc(p, modal, block, span, clockwise, &start, moves);
    }
    let feed_mm_min = match (motion, modal.feed_mode) {
        (Motion::Rapid, _) | (_, FeedMode::PerRevolution) => None,
        (_, FeedMode::PerMinute) => modal.feed,
        (_, FeedMode::InverseTime) => {
            let Some(f) = block.feed else {
                return Err(p.invalid(
                    first_span,
                    "inverse-time feed (G93) needs F on every G1 block".into(),
                ));
            };
            let length_mm = ((modal.values[0] - previous[0]).powi(2)
                + (modal.values[1] - previous[1]).powi(2)
                + (modal.values[2] - previous[2]).powi(2))
            .sqrt();
            (length_mm > 0.0).then_some(length_mm * f)
        }
    };
    if motion == Motion::Linear && modal.feed_mode == FeedMode::PerMinute && modal.feed.is_none() {
        p.warn(first_span, "G1 without any F so far; feed unknown".into());
    }
    moves.push(GcodeMove {
        axes: MachineAxes {
            linear_mm: [modal.values[0], modal.values[1], modal.values[2]],
            rotary_deg: [modal.values[3], modal.values[4], modal.values[5]],
        },
        rapid: motion == Motion::Rapid,
        tcpm: modal.tcpm,
        feed_mm_min,
        source_line: p.line,
    });
    Ok(())
}

/// TCP words of the block against the modal state.
fn tcp_state(p: &Parser<'_>, modal: &mut Modal, block: &Block) -> Result<()> {
    let fanuc_on = matches!(modal.tcp_word, Some(TcpWord::G43_4 | TcpWord::G43_5));
    if let Some(span) = block.tool_length_on {
        if let Some(((_, TcpWord::G43_4 | TcpWord::G43_5), other)) = block.tcpm {
            return Err(p.conflict(span, other));
        }
        if modal.tcpm && fanuc_on && block.tcpm.is_none() {
            return Err(p.kinematics(
                span,
                "G43/G44 share the modal group of G43.4/G43.5 and cancel TCP on Fanuc controls; post G49 before switching to plain tool length compensation".into(),
            ));
        }
    }
    if let Some(span) = block.tool_length_off {
        if modal.tcpm && block.tcpm.is_none() {
            return Err(p.kinematics(
                span,
                "G49 is not a TCP-off word of this machine file, and TCP is on: what it does to the kinematics is not known".into(),
            ));
        }
    }
    if let Some(((on, word), _)) = block.tcpm {
        modal.tcpm = on;
        modal.tcp_word = on.then_some(word);
    }
    Ok(())
}

/// `G28`/`G30`: the home return is not part of the path. The axes it names (all axes
/// when it names none) go to a machine position the importer does not know: they become
/// unknown until programmed again.
fn home_return(p: &mut Parser<'_>, modal: &mut Modal, block: &Block, home: Span) -> Result<()> {
    if let Some((_, other)) = block.motion {
        return Err(p.conflict(home, other));
    }
    if let Some(other) = block.machine_coords {
        return Err(p.conflict(home, other));
    }
    if let Some(span) = (0..3)
        .find(|&k| block.centre[k].is_some())
        .map(|k| block.centre_spans[k])
        .or(block.radius.map(|(_, s)| s))
    {
        return Err(p.unsupported(span, "arc words I J K R belong to G2/G3"));
    }
    let named = block.values.iter().any(Option::is_some);
    let mut letters = Vec::new();
    for k in 0..6 {
        let present = k < 3 || p.rotary_present[k - 3];
        if present && (!named || block.values[k].is_some()) {
            modal.known[k] = false;
            modal.homed_line[k] = p.line;
            letters.push(AXIS_NAMES[k]);
        }
    }
    p.warn(
        home,
        format!(
            "home return skipped: it is not part of the path; {} unknown until programmed again",
            letters.join(" ")
        ),
    );
    Ok(())
}
