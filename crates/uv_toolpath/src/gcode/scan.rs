//! Word scanning: the words of one G-code line (letters and values, comments, o-words,
//! multi-letter keywords, TCP words) read into a [`Block`], each refused word located with
//! its line and column; `G` and `M` codes sorted into their modal groups or refused.

use super::{Block, FeedMode, Motion, Parser, Plane, Span};
use crate::error::{Result, ToolpathError};
use crate::lex::parse_number;
use crate::machine::TcpWord;

/// Reads the words of one line into `block`; returns the index of its `\n` (or the end).
pub(super) fn scan_block(p: &Parser<'_>, block: &mut Block, mut i: usize) -> Result<usize> {
    let bytes = p.bytes;
    while let Some(&b) = bytes.get(i) {
        match b {
            b'\n' => break,
            b' ' | b'\t' | b'\r' => i += 1,
            b'(' => {
                let close = bytes[i..]
                    .iter()
                    .position(|&c| c == b')' || c == b'\n')
                    .filter(|&k| bytes[i + k] == b')');
                match close {
                    Some(k) => i += k + 1,
                    None => return Err(p.syntax(i, "a comment closed by `)` on the same line")),
                }
            }
            b';' => {
                i = skip_to_eol(bytes, i);
            }
            b'%' => {
                if block.words != 0 {
                    return Err(p.syntax(i, "a `%` tape marker alone on its line"));
                }
                i = skip_to_eol(bytes, i);
            }
            b'#' => {
                let span = Span {
                    start: i,
                    end: word_end(bytes, i),
                };
                return Err(p.unsupported(
                    span,
                    "`#` parameters are not evaluated; post the program without variables",
                ));
            }
            b'[' => {
                let span = Span {
                    start: i,
                    end: word_end(bytes, i),
                };
                return Err(p.unsupported(
                    span,
                    "`[ ]` expressions are not evaluated; post the program with plain numbers",
                ));
            }
            b'/' if block.words == 0 => {
                let span = Span {
                    start: i,
                    end: word_end(bytes, i),
                };
                return Err(p.unsupported(span, "block delete `/` depends on an operator switch; remove the marker or the block"));
            }
            b if b.is_ascii_alphabetic() => {
                i = scan_word(p, block, i)?;
            }
            _ => return Err(p.syntax(i, "a word: a letter followed by a number")),
        }
    }
    Ok(i)
}

fn skip_to_eol(bytes: &[u8], i: usize) -> usize {
    bytes[i..]
        .iter()
        .position(|&c| c == b'\n')
        .map_or(bytes.len(), |k| i + k)
}

/// End of a run of non-blank characters, for quoting the offending word.
fn word_end(bytes: &[u8], i: usize) -> usize {
    let mut j = i + 1;
    while let Some(&b) = bytes.get(j) {
        if b.is_ascii_whitespace() {
            break;
        }
        j += 1;
    }
    j
}

/// Reads one word (letter and value, or an expression or comment) of a block starting at
/// byte `start`; returns where the next word starts.
fn scan_word(p: &Parser<'_>, block: &mut Block, start: usize) -> Result<usize> {
    let bytes = p.bytes;
    let letter = bytes[start].to_ascii_uppercase();
    if bytes.get(start + 1).is_some_and(u8::is_ascii_alphabetic) {
        if let Some(end) = keyword(p, block, start)? {
            return Ok(end);
        }
    }
    let mut i = start + 1;
    while let Some(&(b' ' | b'\t')) = bytes.get(i) {
        i += 1;
    }
    if letter == b'O' {
        return scan_o_word(p, block, start, i);
    }
    let (value, span) = word_value(p, start, &mut i)?;
    block.words += 1;
    match letter {
        b'G' => g_word(p, block, span, value)?,
        b'M' => m_word(p, block, span, value)?,
        b'N' | b'T' | b'S' | b'H' | b'D' => {}
        b'F' => {
            if block.feed.is_some() {
                return Err(p.conflict(span, span));
            }
            block.feed = Some(value);
        }
        b'X' | b'Y' | b'Z' | b'A' | b'B' | b'C' => axis_word(p, block, letter, span, value)?,
        b'P' => block.p = Some(span),
        b'I' | b'J' | b'K' => {
            let k = usize::from(letter - b'I');
            if block.centre[k].is_some() {
                return Err(p.conflict(span, block.centre_spans[k]));
            }
            block.centre[k] = Some(value);
            block.centre_spans[k] = span;
        }
        b'R' => {
            if let Some((_, other)) = block.radius {
                return Err(p.conflict(span, other));
            }
            block.radius = Some((value, span));
        }
        b'U' | b'V' | b'W' => {
            return Err(p.unsupported(
                span,
                "extra linear axes U V W are not part of the machine model",
            ));
        }
        _ => return Err(p.unsupported(span, "this word letter is not understood by the importer")),
    }
    Ok(i)
}

/// The finite number of the word whose letter is at `start`, read from byte `*i` (`*i`
/// moves past it), and the word's span; `#` parameters and `[ ]` expressions in its place
/// are refused.
fn word_value(p: &Parser<'_>, start: usize, i: &mut usize) -> Result<(f64, Span)> {
    let bytes = p.bytes;
    let Some(value) = parse_number(bytes, i, false) else {
        let span = Span {
            start: *i,
            end: word_end(bytes, *i),
        };
        return Err(match bytes.get(*i) {
            Some(b'#') => p.unsupported(
                span,
                "`#` parameters are not evaluated; post the program without variables",
            ),
            Some(b'[') => p.unsupported(
                span,
                "`[ ]` expressions are not evaluated; post the program with plain numbers",
            ),
            _ => p.syntax(start, "a number after the word letter"),
        });
    };
    let span = Span { start, end: *i };
    if !value.is_finite() {
        return Err(p.invalid(span, "the number is too large".into()));
    }
    Ok((value, span))
}

/// An `M` word: the TCP switches, refused subprogram calls and `M430`; every other M-code
/// (spindle, coolant, tool change, program end) does not move the tool and is accepted.
fn m_word(p: &Parser<'_>, block: &mut Block, span: Span, value: f64) -> Result<()> {
    let m = value.round();
    if (value - m).abs() > 1e-9 {
        return Err(p.unsupported(span, "M-codes are whole numbers"));
    }
    match m as i64 {
        97..=99 | 198 => {
            return Err(p.unsupported(
                span,
                "subprogram calls and returns are not executed; post the program flat",
            ))
        }
        128 => tcp_word(p, block, TcpWord::M128, span)?,
        129 => tcp_word(p, block, TcpWord::M129, span)?,
        428 => tcp_word(p, block, TcpWord::M428, span)?,
        429 => tcp_word(p, block, TcpWord::M429, span)?,
        430 => {
            return Err(p.kinematics(
                span,
                "M430 selects LinuxCNC's user-provided kinematics (switchkins type 2), which the importer cannot model".into(),
            ))
        }
        _ => {}
    }
    Ok(())
}

/// An axis word `X Y Z A B C` (`letter` upper case): refused for a rotary axis the machine
/// lacks and when the block already names the axis.
fn axis_word(p: &Parser<'_>, block: &mut Block, letter: u8, span: Span, value: f64) -> Result<()> {
    let k = match letter {
        b'X' => 0,
        b'Y' => 1,
        b'Z' => 2,
        b'A' => 3,
        b'B' => 4,
        _ => 5,
    };
    if k >= 3 && !p.rotary_present[k - 3] {
        return Err(p.unsupported(
            span,
            "this rotary axis is not in the machine configuration (params: machine.rotary_axes)",
        ));
    }
    if block.values[k].is_some() {
        return Err(p.conflict(span, block.value_spans[k]));
    }
    block.values[k] = Some(value);
    block.value_spans[k] = span;
    Ok(())
}

/// `O1234` or `O<name>` alone on its line is a program number or name; any other o-word
/// is control flow.
fn scan_o_word(p: &Parser<'_>, block: &mut Block, start: usize, mut i: usize) -> Result<usize> {
    let bytes = p.bytes;
    let number = if bytes.get(i) == Some(&b'<') {
        // `O<name>`: a program name (LinuxCNC-style angle brackets) when alone on its line
        let close = bytes[i..]
            .iter()
            .position(|&c| c == b'>' || c == b'\n')
            .filter(|&k| bytes[i + k] == b'>');
        close.map(|k| {
            i += k + 1;
            0.0
        })
    } else {
        parse_number(bytes, &mut i, false)
    };
    let mut j = i;
    while let Some(&(b' ' | b'\t' | b'\r')) = bytes.get(j) {
        j += 1;
    }
    let rest_is_empty = matches!(bytes.get(j), None | Some(b'\n' | b'(' | b';'));
    let span = Span {
        start,
        end: word_end(bytes, start),
    };
    if number.is_none() || !rest_is_empty || block.words != 0 {
        return Err(p.unsupported(span, "o-word control flow (sub, call, if, while, ...) is not executed; post the program flat"));
    }
    Ok(i)
}

/// A multi-letter word starting at `start` (Siemens `TRAORI`, `TRAFOOF`, ...). Returns
/// the end of the word when it is one the importer knows, `None` to read it as ordinary
/// letter-number words (which then fails with a syntax error as before).
fn keyword(p: &Parser<'_>, block: &mut Block, start: usize) -> Result<Option<usize>> {
    let bytes = p.bytes;
    let mut end = start;
    while bytes
        .get(end)
        .is_some_and(|b| b.is_ascii_alphanumeric() || *b == b'_')
    {
        end += 1;
    }
    let name = &bytes[start..end];
    // optional `( ... )` arguments on the same line
    let mut after = end;
    if bytes.get(end) == Some(&b'(') {
        if let Some(k) = bytes[end..]
            .iter()
            .position(|&c| c == b')' || c == b'\n')
            .filter(|&k| bytes[end + k] == b')')
        {
            after = end + k + 1;
        }
    }
    let span = Span { start, end: after };
    let is = |w: &[u8]| name.eq_ignore_ascii_case(w);
    if is(b"TRAORI") {
        // TRAORI or TRAORI(n): the n-th 5-axis transformation of the machine data
        let args = &bytes[end..after];
        let plain = args.is_empty()
            || (args.len() >= 3 && args[1..args.len() - 1].iter().all(u8::is_ascii_digit));
        if !plain {
            return Err(p.kinematics(
                span,
                "TRAORI with a base-tool or offset vector changes the kinematics; the importer models only TRAORI or TRAORI(n)".into(),
            ));
        }
        block.words += 1;
        tcp_word(p, block, TcpWord::Traori, span)?;
        return Ok(Some(after));
    }
    if is(b"TRAFOOF") {
        block.words += 1;
        tcp_word(p, block, TcpWord::Trafoof, span)?;
        return Ok(Some(end));
    }
    for other in [
        &b"TRACYL"[..],
        b"TRANSMIT",
        b"TRAANG",
        b"TRACON",
        b"CYCLE800",
    ] {
        if is(other) {
            return Err(p.kinematics(
                span,
                "this Siemens transformation or swivel cycle changes the kinematics in a way the importer cannot model; post the program with TRAORI or plain axes".into(),
            ));
        }
    }
    Ok(None)
}

/// A TCP word: honoured when the machine file declares it, refused otherwise (except
/// `G49`, which on its own only cancels the tool length offset).
fn tcp_word(p: &Parser<'_>, block: &mut Block, word: TcpWord, span: Span) -> Result<()> {
    match p.tcp.role(word) {
        Some(on) => set_once(p, &mut block.tcpm, (on, word), span),
        None if word == TcpWord::G49 => {
            block.tool_length_off = Some(span);
            Ok(())
        }
        None => Err(p.kinematics(
            span,
            format!(
                "this word switches tool centre point management {} on some controls, but the machine file does not declare it; importing it with the wrong kinematics would misplace the path",
                if word.switches_on() { "on" } else { "off" }
            ),
        )),
    }
}

fn set_once<T: Copy>(
    p: &Parser<'_>,
    slot: &mut Option<(T, Span)>,
    value: T,
    span: Span,
) -> Result<()> {
    if let Some((_, other)) = *slot {
        return Err(p.conflict(span, other));
    }
    *slot = Some((value, span));
    Ok(())
}

/// A `G` word: the modal groups it sets in `block` (motion, plane, units, distance and
/// feed modes, arc centres, TCP, tool length, machine coordinates, home returns) or, via
/// [`refused_g_code`], why the importer refuses it.
fn g_word(p: &Parser<'_>, block: &mut Block, span: Span, value: f64) -> Result<()> {
    let tenths = (value * 10.0).round();
    if (value * 10.0 - tenths).abs() > 1e-6 || !(0.0..=10_000.0).contains(&tenths) {
        return Err(p.unsupported(span, "unknown G-code"));
    }
    let code = tenths as u32;
    if let Some(refusal) = refused_g_code(p, span, code) {
        return Err(refusal);
    }
    match code {
        0 => set_once(p, &mut block.motion, Motion::Rapid, span)?,
        10 => set_once(p, &mut block.motion, Motion::Linear, span)?,
        20 => set_once(p, &mut block.motion, Motion::Arc { clockwise: true }, span)?,
        30 => set_once(p, &mut block.motion, Motion::Arc { clockwise: false }, span)?,
        40 => block.allows_p = true,
        150 => {}
        170 => set_once(p, &mut block.plane, Plane::Xy, span)?,
        180 => set_once(p, &mut block.plane, Plane::Zx, span)?,
        190 => set_once(p, &mut block.plane, Plane::Yz, span)?,
        171 | 181 | 191 => set_once(p, &mut block.plane, Plane::Uvw, span)?,
        200 => set_once(p, &mut block.inch, true, span)?,
        210 => set_once(p, &mut block.inch, false, span)?,
        280 | 300 => {
            if let Some(other) = block.home {
                return Err(p.conflict(span, other));
            }
            block.home = Some(span);
        }
        434 => tcp_word(p, block, TcpWord::G43_4, span)?,
        435 => tcp_word(p, block, TcpWord::G43_5, span)?,
        490 => tcp_word(p, block, TcpWord::G49, span)?,
        2340 => tcp_word(p, block, TcpWord::G234, span)?,
        430 | 440 => {
            if let Some(other) = block.tool_length_on {
                return Err(p.conflict(span, other));
            }
            block.tool_length_on = Some(span);
        }
        901 => set_once(p, &mut block.arc_centre_absolute, true, span)?,
        911 => set_once(p, &mut block.arc_centre_absolute, false, span)?,
        400 | 431 | 432 | 500 | 690 | 800 | 960 | 970 | 980 | 990 => {}
        530 => block.machine_coords = Some(span),
        540 | 550 | 560 | 570 | 580 | 590 | 541 | 591 | 592 | 593 => {}
        610 | 611 => {}
        640 => block.allows_p = true,
        900 => set_once(p, &mut block.incremental, false, span)?,
        910 => set_once(p, &mut block.incremental, true, span)?,
        930 => set_once(p, &mut block.feed_mode, FeedMode::InverseTime, span)?,
        940 => set_once(p, &mut block.feed_mode, FeedMode::PerMinute, span)?,
        950 => set_once(p, &mut block.feed_mode, FeedMode::PerRevolution, span)?,
        _ => return Err(p.unsupported(span, "unknown or unsupported G-code")),
    }
    Ok(())
}

/// Why the importer refuses G-code `code` (in tenths: `G12.1` is 121), or `None` when it
/// is not one of the refused codes: kinematics it cannot model, stored positions, cutter
/// compensation, transformations of the motion and canned cycles.
fn refused_g_code(p: &Parser<'_>, span: Span, code: u32) -> Option<ToolpathError> {
    Some(match code {
        121 | 131 => p.kinematics(
                span,
                "G12.1/G13.1 select a LinuxCNC kinematics type by number (or Fanuc polar interpolation); which kinematics that is depends on the control's configuration, so the importer cannot model it".into(),
            ),
        281 | 301 => p.unsupported(
                span,
                "G28.1/G30.1 store or return to positions the importer does not know",
            ),
        2540 | 2550 => p.kinematics(
                span,
                "HAAS dynamic work offset (G254/G255) moves the work coordinates with the rotary axes; the importer cannot model it, post with TCPC (G234) instead".into(),
            ),
        410 | 411 | 420 | 421 => p.unsupported(
                span,
                "cutter radius compensation changes the path; post compensated output",
            ),
        510 | 511 | 520 | 680 | 681 | 682 | 683 | 684 | 920 | 921 | 922 | 923 => p.unsupported(
                span,
                "scaling, coordinate rotation and offsets change the motion; post without them",
            ),
        730 | 740 | 760 | 810..=890 => p.unsupported(
                span,
                "canned cycles are not executed; post them as G0/G1 moves",
            ),
        _ => return None,
    })
}
