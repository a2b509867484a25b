//! The RSI wire format: parse the robot's `<Rob>` packets, build the PC's `<Sen>` replies.
//!
//! Both directions work without allocation: parsing fills a fixed [`RobotFrame`], replies are
//! written into a caller-provided byte buffer from a [`ReplyTemplate`] that is prepared once
//! from a [`ReplyConfig`] (the only step that allocates).

use crate::xml::{self, Attrs, Scanner, Token};
use crate::{RsiError, JOINT_NAMES};
use serde::{Deserialize, Serialize};

/// The deepest element nesting a packet may have.
pub const MAX_DEPTH: usize = 8;

/// A Cartesian pose as RSI sends it (`RIst`, `RSol`): X, Y, Z in mm, A, B, C in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct CartesianPose {
    pub x_mm: f64,
    pub y_mm: f64,
    pub z_mm: f64,
    pub a_deg: f64,
    pub b_deg: f64,
    pub c_deg: f64,
}

/// One parsed robot packet. `ai_pos_deg` and `ipoc` are required; the rest is optional.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct RobotFrame {
    /// Actual Cartesian pose (`RIst`).
    pub r_ist: Option<CartesianPose>,
    /// Commanded Cartesian pose (`RSol`).
    pub r_sol: Option<CartesianPose>,
    /// Actual axis positions A1–A6 in degrees (`AIPos`).
    pub ai_pos_deg: [f64; 6],
    /// Commanded axis positions A1–A6 in degrees (`ASPos`).
    pub as_pos_deg: Option<[f64; 6]>,
    /// The controller's late-packet counter (`Delay D=`).
    pub delay: Option<u64>,
    /// The interpolation cycle counter that the reply must echo.
    pub ipoc: u64,
}

const CART_ATTRS: [&str; 6] = ["X", "Y", "Z", "A", "B", "C"];

/// Read the six numeric attributes `names` of one element in a single pass over its
/// attributes (names matched ignoring ASCII case; the first occurrence wins; others ignored).
fn six_numbers(
    attrs: &Attrs<'_>,
    element: &'static str,
    names: &[&'static str; 6],
    offset: usize,
) -> Result<[f64; 6], RsiError> {
    let mut v = [0.0; 6];
    let mut found = [false; 6];
    for a in attrs.iter() {
        let Some(i) = names
            .iter()
            .position(|n| a.name.eq_ignore_ascii_case(n.as_bytes()))
        else {
            continue;
        };
        if found[i] {
            continue;
        }
        v[i] = xml::parse_f64(a.value).ok_or(RsiError::InvalidNumber {
            element,
            attribute: names[i],
            offset: a.value_offset,
            expected: "finite number",
        })?;
        found[i] = true;
    }
    if let Some(i) = found.iter().position(|f| !f) {
        return Err(RsiError::MissingAttribute {
            element,
            attribute: names[i],
            offset,
        });
    }
    Ok(v)
}

fn axes(attrs: &Attrs<'_>, element: &'static str, offset: usize) -> Result<[f64; 6], RsiError> {
    six_numbers(attrs, element, &JOINT_NAMES, offset)
}

fn cartesian(
    attrs: &Attrs<'_>,
    element: &'static str,
    offset: usize,
) -> Result<CartesianPose, RsiError> {
    let v = six_numbers(attrs, element, &CART_ATTRS, offset)?;
    Ok(CartesianPose {
        x_mm: v[0],
        y_mm: v[1],
        z_mm: v[2],
        a_deg: v[3],
        b_deg: v[4],
        c_deg: v[5],
    })
}

/// A fixed-capacity stack of open element names.
struct Stack<'a> {
    names: [&'a [u8]; MAX_DEPTH],
    len: usize,
}

impl<'a> Stack<'a> {
    fn new() -> Self {
        Stack {
            names: [&[]; MAX_DEPTH],
            len: 0,
        }
    }
    fn push(&mut self, name: &'a [u8], offset: usize) -> Result<(), RsiError> {
        let slot = self.names.get_mut(self.len).ok_or(RsiError::TooDeep {
            offset,
            max_depth: MAX_DEPTH,
        })?;
        *slot = name;
        self.len += 1;
        Ok(())
    }
    fn pop(&mut self, name: &[u8], offset: usize) -> Result<(), RsiError> {
        let top = self
            .len
            .checked_sub(1)
            .and_then(|i| self.names.get(i))
            .ok_or(RsiError::MismatchedEndTag { offset })?;
        if *top != name {
            return Err(RsiError::MismatchedEndTag { offset });
        }
        self.len -= 1;
        Ok(())
    }
    fn top(&self) -> Option<&'a [u8]> {
        self.len
            .checked_sub(1)
            .and_then(|i| self.names.get(i))
            .copied()
    }
}

/// Walk a whole document whose root is `root`, calling `on_child` for every start tag that is
/// a direct child of the root and `on_text` for text inside a direct child. Checks that tags
/// nest and that nothing but whitespace follows the root.
fn walk<'a>(
    buf: &'a [u8],
    root: &'static str,
    on_root: impl FnMut(&Attrs<'a>, usize) -> Result<(), RsiError>,
    on_child: impl FnMut(&'a [u8], &Attrs<'a>, bool, usize) -> Result<(), RsiError>,
    on_text: impl FnMut(&'a [u8], &'a [u8], usize) -> Result<(), RsiError>,
) -> Result<(), RsiError> {
    let mut sc = Scanner::new(buf);
    open_root(&mut sc, root, on_root)?;
    walk_root_content(&mut sc, root, on_child, on_text)?;
    check_trailing(&mut sc)
}

/// Read up to and including the root's start tag `root` (only whitespace may come
/// before it) and call `on_root` with its attributes.
fn open_root<'a>(
    sc: &mut Scanner<'a>,
    root: &'static str,
    mut on_root: impl FnMut(&Attrs<'a>, usize) -> Result<(), RsiError>,
) -> Result<(), RsiError> {
    loop {
        let offset = sc.offset();
        match sc.next_token()? {
            None => return Err(RsiError::Truncated { offset }),
            Some(Token::Text { text, offset }) => {
                if !xml::is_blank(text) {
                    return Err(RsiError::UnexpectedRoot {
                        expected: root,
                        offset,
                    });
                }
            }
            Some(Token::Start {
                name,
                attrs,
                self_closing,
                offset,
            }) => {
                if name != root.as_bytes() || self_closing {
                    return Err(RsiError::UnexpectedRoot {
                        expected: root,
                        offset,
                    });
                }
                on_root(&attrs, offset)?;
                return Ok(());
            }
            Some(Token::End { offset, .. }) => return Err(RsiError::MismatchedEndTag { offset }),
        }
    }
}

/// Read the open root `root`'s content up to and including its end tag, checking that tags
/// nest; `on_child` gets the root's direct children's start tags, `on_text` the text inside
/// them.
fn walk_root_content<'a>(
    sc: &mut Scanner<'a>,
    root: &'static str,
    mut on_child: impl FnMut(&'a [u8], &Attrs<'a>, bool, usize) -> Result<(), RsiError>,
    mut on_text: impl FnMut(&'a [u8], &'a [u8], usize) -> Result<(), RsiError>,
) -> Result<(), RsiError> {
    let mut stack = Stack::new();
    stack.push(root.as_bytes(), 0)?;
    while stack.len > 0 {
        let offset = sc.offset();
        match sc.next_token()? {
            None => return Err(RsiError::Truncated { offset }),
            Some(Token::Start {
                name,
                attrs,
                self_closing,
                offset,
            }) => {
                if stack.len == 1 {
                    on_child(name, &attrs, self_closing, offset)?;
                }
                if !self_closing {
                    stack.push(name, offset)?;
                }
            }
            Some(Token::End { name, offset }) => stack.pop(name, offset)?,
            Some(Token::Text { text, offset }) => {
                if stack.len == 2 {
                    if let Some(parent) = stack.top() {
                        on_text(parent, text, offset)?;
                    }
                }
            }
        }
    }
    Ok(())
}

/// After the root: nothing but whitespace (or NUL padding) may follow.
fn check_trailing(sc: &mut Scanner<'_>) -> Result<(), RsiError> {
    while let Some(t) = sc.next_token()? {
        match t {
            Token::Text { text, .. } if xml::is_blank(text) => {}
            Token::Text { offset, .. }
            | Token::Start { offset, .. }
            | Token::End { offset, .. } => {
                // RSI pads some packets with NUL bytes; tolerate those too.
                if let Token::Text { text, .. } = t {
                    if text.iter().all(|&b| b == 0 || b.is_ascii_whitespace()) {
                        continue;
                    }
                }
                return Err(RsiError::TrailingContent { offset });
            }
        }
    }
    Ok(())
}

fn set_once<T>(
    slot: &mut Option<T>,
    v: T,
    element: &'static str,
    offset: usize,
) -> Result<(), RsiError> {
    if slot.is_some() {
        return Err(RsiError::DuplicateElement { element, offset });
    }
    *slot = Some(v);
    Ok(())
}

/// Parse the text of an `<IPOC>` element.
fn ipoc_text(text: &[u8], offset: usize) -> Result<u64, RsiError> {
    xml::parse_u64(text).ok_or(RsiError::InvalidNumber {
        element: "IPOC",
        attribute: "text",
        offset,
        expected: "unsigned integer",
    })
}

/// The `IPOC` text is not an unsigned integer (or absent, or split), at `offset`.
fn invalid_ipoc(offset: usize) -> RsiError {
    RsiError::InvalidNumber {
        element: "IPOC",
        attribute: "text",
        offset,
        expected: "unsigned integer",
    }
}

/// The value of a `<Delay D="…"/>` element whose tag starts at `offset`.
fn delay_count(attrs: &Attrs<'_>, offset: usize) -> Result<u64, RsiError> {
    let a = attrs.get(b"D").ok_or(RsiError::MissingAttribute {
        element: "Delay",
        attribute: "D",
        offset,
    })?;
    xml::parse_u64(a.value).ok_or(RsiError::InvalidNumber {
        element: "Delay",
        attribute: "D",
        offset: a.value_offset,
        expected: "unsigned integer",
    })
}

/// The robot packet's known elements as [`RobotFrame::parse`] meets them (each at most
/// once), but the `IPOC` text, which arrives separately.
#[derive(Default)]
struct RobotElements {
    r_ist: Option<CartesianPose>,
    r_sol: Option<CartesianPose>,
    ai_pos: Option<[f64; 6]>,
    as_pos: Option<[f64; 6]>,
    delay: Option<u64>,
    /// Where the `<IPOC>` start tag was.
    ipoc_open: Option<usize>,
}

impl RobotElements {
    /// Read the root's child element `name` (start tag at `offset`) if it is one we know.
    fn child(
        &mut self,
        name: &[u8],
        attrs: &Attrs<'_>,
        self_closing: bool,
        offset: usize,
    ) -> Result<(), RsiError> {
        match name {
            b"RIst" => set_once(
                &mut self.r_ist,
                cartesian(attrs, "RIst", offset)?,
                "RIst",
                offset,
            )?,
            b"RSol" => set_once(
                &mut self.r_sol,
                cartesian(attrs, "RSol", offset)?,
                "RSol",
                offset,
            )?,
            b"AIPos" => set_once(
                &mut self.ai_pos,
                axes(attrs, "AIPos", offset)?,
                "AIPos",
                offset,
            )?,
            b"ASPos" => set_once(
                &mut self.as_pos,
                axes(attrs, "ASPos", offset)?,
                "ASPos",
                offset,
            )?,
            b"Delay" => set_once(
                &mut self.delay,
                delay_count(attrs, offset)?,
                "Delay",
                offset,
            )?,
            b"IPOC" => {
                if self.ipoc_open.is_some() {
                    return Err(RsiError::DuplicateElement {
                        element: "IPOC",
                        offset,
                    });
                }
                if self_closing {
                    return Err(invalid_ipoc(offset));
                }
                self.ipoc_open = Some(offset);
            }
            _ => {}
        }
        Ok(())
    }

    /// The frame, with `ipoc` the `IPOC` text read; refused without `AIPos` or `IPOC`.
    fn into_frame(self, ipoc: Option<u64>) -> Result<RobotFrame, RsiError> {
        let ai_pos_deg = self
            .ai_pos
            .ok_or(RsiError::MissingElement { element: "AIPos" })?;
        let ipoc = match (ipoc, self.ipoc_open) {
            (Some(v), _) => v,
            (None, Some(offset)) => return Err(invalid_ipoc(offset)),
            (None, None) => return Err(RsiError::MissingElement { element: "IPOC" }),
        };
        Ok(RobotFrame {
            r_ist: self.r_ist,
            r_sol: self.r_sol,
            ai_pos_deg,
            as_pos_deg: self.as_pos,
            delay: self.delay,
            ipoc,
        })
    }
}

/// Read text inside the root's child `parent` into `ipoc` when it is the `IPOC`'s.
fn robot_text(
    ipoc: &mut Option<u64>,
    parent: &[u8],
    text: &[u8],
    offset: usize,
) -> Result<(), RsiError> {
    if parent == b"IPOC" {
        if ipoc.is_some() {
            // Text split by a comment: refuse rather than guess.
            return Err(invalid_ipoc(offset));
        }
        *ipoc = Some(ipoc_text(text, offset)?);
    }
    Ok(())
}

impl RobotFrame {
    /// Parse one robot packet `<Rob Type="KUKA">…</Rob>`.
    ///
    /// Tolerates an XML declaration, comments, whitespace, unknown elements and attributes
    /// (the `Type` attribute is matched case-insensitively and its value is not checked).
    /// Rejects malformed XML, missing `AIPos`/`IPOC`, duplicated known elements, and
    /// non-numeric or non-finite values, naming the element, attribute and byte offset.
    ///
    /// A single pass over the packet that does not allocate (it runs every 4 ms).
    pub fn parse(buf: &[u8]) -> Result<RobotFrame, RsiError> {
        let mut elements = RobotElements::default();
        let mut ipoc: Option<u64> = None;
        walk(
            buf,
            "Rob",
            |_, _| Ok(()),
            |name, attrs, self_closing, offset| elements.child(name, attrs, self_closing, offset),
            |parent, text, offset| robot_text(&mut ipoc, parent, text, offset),
        )?;
        elements.into_frame(ipoc)
    }
}

/// Find the IPOC of a packet that failed to parse, so that it can still be answered (by
/// holding). Looks for the first `<IPOC>digits</IPOC>`; `None` when there is none.
pub fn salvage_ipoc(buf: &[u8]) -> Option<u64> {
    const OPEN: &[u8] = b"<IPOC>";
    const CLOSE: &[u8] = b"</IPOC>";
    let start = buf.windows(OPEN.len()).position(|w| w == OPEN)? + OPEN.len();
    let rest = buf.get(start..)?;
    let len = rest.windows(CLOSE.len()).position(|w| w == CLOSE)?;
    xml::parse_u64(rest.get(..len)?)
}

// ------------------------------------------------------------------------------------------
// Replies
// ------------------------------------------------------------------------------------------

/// A fixed element written into every reply, e.g. `<DiO>0</DiO>` or `<Tech T21="1"/>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedElement {
    /// Element name.
    pub name: String,
    /// Attributes in order, written as `name="value"`.
    #[serde(default)]
    pub attributes: Vec<(String, String)>,
    /// Text content; `None` writes a self-closing element.
    #[serde(default)]
    pub text: Option<String>,
}

/// An optional stop element written first, e.g. `<Stop>0</Stop>`; it carries `1` only when the
/// session has stopped and `signal_when_stopped` is set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopElement {
    pub name: String,
    /// Write `1` once the session has come to rest after a stop request (lets the RSI
    /// context end the program); otherwise always `0`.
    #[serde(default)]
    pub signal_when_stopped: bool,
}

/// How replies look; must match the `ETHERNET` object of the controller's RSI config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReplyConfig {
    /// The root's `Type` attribute (`ImFree` in KUKA's examples).
    pub sen_type: String,
    /// The correction element's name (`AK` for axis corrections, `AKorr` in some configs).
    pub correction_element: String,
    /// Decimal places written for each correction (default 6: the controller reads them as
    /// 32-bit REALs, about 8e-6° at ±90°; with 4 the rounding alone changed a cycle's step
    /// by up to 2e-4°, 17 % of A2's acceleration limit per 4 ms cycle).
    pub decimals: u8,
    /// Optional stop element, written first.
    pub stop_element: Option<StopElement>,
    /// Fixed elements written after the stop element and before the corrections.
    pub leading: Vec<FixedElement>,
    /// Fixed elements written after the corrections and before `IPOC`.
    pub trailing: Vec<FixedElement>,
}

impl Default for ReplyConfig {
    fn default() -> Self {
        ReplyConfig {
            sen_type: "ImFree".to_owned(),
            correction_element: "AK".to_owned(),
            decimals: 6,
            stop_element: None,
            leading: Vec::new(),
            trailing: Vec::new(),
        }
    }
}

/// The most bytes one reply may take; [`Reply`] has this capacity.
pub const REPLY_CAPACITY: usize = 2048;

/// Largest magnitude a written correction can have; larger values are clamped (the session
/// never produces them; this only bounds the number of digits).
const MAX_WRITTEN_DEG: f64 = 1.0e6;

fn check_name(field: &'static str, s: &str) -> Result<(), RsiError> {
    let ok_first = s
        .bytes()
        .next()
        .is_some_and(|b| b.is_ascii_alphabetic() || b == b'_');
    if !ok_first {
        return Err(RsiError::InvalidName {
            field,
            reason: "must start with an ASCII letter or '_'",
        });
    }
    if !s
        .bytes()
        .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'))
    {
        return Err(RsiError::InvalidName {
            field,
            reason: "may only contain ASCII letters, digits, '_', '-', '.'",
        });
    }
    Ok(())
}

fn push_escaped(out: &mut Vec<u8>, s: &str) {
    for b in s.bytes() {
        match b {
            b'&' => out.extend_from_slice(b"&amp;"),
            b'<' => out.extend_from_slice(b"&lt;"),
            b'>' => out.extend_from_slice(b"&gt;"),
            b'"' => out.extend_from_slice(b"&quot;"),
            _ => out.push(b),
        }
    }
}

fn push_fixed(out: &mut Vec<u8>, e: &FixedElement) -> Result<(), RsiError> {
    check_name("fixed element name", &e.name)?;
    out.push(b'<');
    out.extend_from_slice(e.name.as_bytes());
    for (k, v) in &e.attributes {
        check_name("fixed element attribute", k)?;
        out.push(b' ');
        out.extend_from_slice(k.as_bytes());
        out.extend_from_slice(b"=\"");
        push_escaped(out, v);
        out.push(b'"');
    }
    match &e.text {
        None => out.extend_from_slice(b"/>"),
        Some(t) => {
            out.push(b'>');
            push_escaped(out, t);
            out.extend_from_slice(b"</");
            out.extend_from_slice(e.name.as_bytes());
            out.push(b'>');
        }
    }
    Ok(())
}

/// A reply layout prepared from a [`ReplyConfig`]: constant byte runs around the values, so
/// writing a reply is a few copies plus number formatting.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplyTemplate {
    /// `<Sen Type="…">` (without the stop element).
    head: Vec<u8>,
    /// `<Stop>` opening and closing, when configured.
    stop: Option<(Vec<u8>, Vec<u8>, bool)>,
    /// Leading fixed elements, then `<AK`.
    before_corrections: Vec<u8>,
    /// `/>`, trailing fixed elements, `<IPOC>`.
    after_corrections: Vec<u8>,
    decimals: u8,
    /// Upper bound on the bytes one reply takes.
    max_len: usize,
    correction_element: String,
}

impl ReplyTemplate {
    /// Validate the config (XML names, decimals ≤ 9, size ≤ [`REPLY_CAPACITY`]) and prepare
    /// the constant parts. Allocates; call it outside the cycle.
    pub fn new(config: &ReplyConfig) -> Result<ReplyTemplate, RsiError> {
        if config.decimals > 9 {
            return Err(RsiError::InvalidConfig {
                field: "reply.decimals",
                value: f64::from(config.decimals),
                reason: "at most 9 decimal places",
            });
        }
        check_name("reply.correction_element", &config.correction_element)?;
        let mut head = Vec::new();
        head.extend_from_slice(b"<Sen Type=\"");
        push_escaped(&mut head, &config.sen_type);
        head.extend_from_slice(b"\">");
        let stop = match &config.stop_element {
            None => None,
            Some(s) => {
                check_name("reply.stop_element.name", &s.name)?;
                let open = format!("<{}>", s.name).into_bytes();
                let close = format!("</{}>", s.name).into_bytes();
                Some((open, close, s.signal_when_stopped))
            }
        };
        let mut before = Vec::new();
        for e in &config.leading {
            push_fixed(&mut before, e)?;
        }
        before.push(b'<');
        before.extend_from_slice(config.correction_element.as_bytes());
        let mut after = b"/>".to_vec();
        for e in &config.trailing {
            push_fixed(&mut after, e)?;
        }
        after.extend_from_slice(b"<IPOC>");
        // " A1=\"" + sign + 7 integer digits + '.' + decimals + '"'
        let per_value = 5 + 1 + 7 + 1 + usize::from(config.decimals) + 1;
        let max_len = head.len()
            + stop.as_ref().map_or(0, |(o, c, _)| o.len() + c.len() + 1)
            + before.len()
            + 6 * per_value
            + after.len()
            + 20
            + b"</IPOC></Sen>".len();
        if max_len > REPLY_CAPACITY {
            return Err(RsiError::InvalidConfig {
                field: "reply (total size in bytes)",
                value: max_len as f64,
                reason: "the reply would not fit the 2048-byte reply buffer",
            });
        }
        Ok(ReplyTemplate {
            head,
            stop,
            before_corrections: before,
            after_corrections: after,
            decimals: config.decimals,
            max_len,
            correction_element: config.correction_element.clone(),
        })
    }

    /// Upper bound on the length of one reply in bytes.
    pub fn max_len(&self) -> usize {
        self.max_len
    }

    /// The configured correction element name (for parsing replies in the simulator).
    pub fn correction_element(&self) -> &str {
        &self.correction_element
    }

    /// Write one reply into `out`; returns the number of bytes written. No allocation.
    pub fn write(
        &self,
        out: &mut [u8],
        correction_deg: &[f64; 6],
        ipoc: u64,
        stopped: bool,
    ) -> Result<usize, RsiError> {
        let mut w = Writer { out, len: 0 };
        w.put(&self.head)?;
        if let Some((open, close, signal)) = &self.stop {
            w.put(open)?;
            w.put(if stopped && *signal { b"1" } else { b"0" })?;
            w.put(close)?;
        }
        w.put(&self.before_corrections)?;
        for (name, v) in JOINT_NAMES.iter().zip(correction_deg) {
            w.put(b" ")?;
            w.put(name.as_bytes())?;
            w.put(b"=\"")?;
            w.fixed(*v, self.decimals)?;
            w.put(b"\"")?;
        }
        w.put(&self.after_corrections)?;
        w.uint(ipoc)?;
        w.put(b"</IPOC></Sen>")?;
        Ok(w.len)
    }
}

struct Writer<'a> {
    out: &'a mut [u8],
    len: usize,
}

impl Writer<'_> {
    fn put(&mut self, bytes: &[u8]) -> Result<(), RsiError> {
        let end = self.len + bytes.len();
        let capacity_bytes = self.out.len();
        let dst = self
            .out
            .get_mut(self.len..end)
            .ok_or(RsiError::ReplyBufferTooSmall { capacity_bytes })?;
        dst.copy_from_slice(bytes);
        self.len = end;
        Ok(())
    }

    fn uint(&mut self, mut v: u64) -> Result<(), RsiError> {
        let mut digits = [0u8; 20];
        let mut i = digits.len();
        loop {
            i -= 1;
            // `v % 10` < 10, so the cast is exact.
            digits[i] = b'0' + (v % 10) as u8;
            v /= 10;
            if v == 0 || i == 0 {
                break;
            }
        }
        self.put(digits.get(i..).unwrap_or(&[]))
    }

    /// Fixed-point decimal with `decimals` places, rounded half away from zero. Non-finite
    /// values are written as 0 (the session never produces them).
    fn fixed(&mut self, v: f64, decimals: u8) -> Result<(), RsiError> {
        let v = if v.is_finite() {
            v.clamp(-MAX_WRITTEN_DEG, MAX_WRITTEN_DEG)
        } else {
            0.0
        };
        let scale = 10u64.pow(u32::from(decimals.min(9)));
        // |v| ≤ 1e6 and scale ≤ 1e9, so the product fits u64 exactly enough.
        let scaled = (v.abs() * scale as f64).round() as u64;
        if v < 0.0 && scaled != 0 {
            self.put(b"-")?;
        }
        self.uint(scaled / scale)?;
        if decimals > 0 {
            self.put(b".")?;
            let mut frac = scaled % scale;
            let mut digits = [b'0'; 9];
            let n = usize::from(decimals.min(9));
            for d in digits.iter_mut().take(n).rev() {
                *d = b'0' + (frac % 10) as u8;
                frac /= 10;
            }
            self.put(digits.get(..n).unwrap_or(&[]))?;
        }
        Ok(())
    }
}

/// A fixed-capacity reply buffer ([`REPLY_CAPACITY`] bytes) that `Session::update` fills.
#[derive(Clone)]
pub struct Reply {
    buf: [u8; REPLY_CAPACITY],
    len: usize,
}

impl std::fmt::Debug for Reply {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Reply")
            .field("text", &String::from_utf8_lossy(self.as_bytes()))
            .finish()
    }
}

impl Default for Reply {
    fn default() -> Self {
        Reply {
            buf: [0; REPLY_CAPACITY],
            len: 0,
        }
    }
}

impl Reply {
    /// The reply's bytes; empty when there is nothing to send.
    pub fn as_bytes(&self) -> &[u8] {
        self.buf.get(..self.len).unwrap_or(&[])
    }

    /// True when there is nothing to send.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Forget the content.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Write a reply with `template` into this buffer.
    pub fn write(
        &mut self,
        template: &ReplyTemplate,
        correction_deg: &[f64; 6],
        ipoc: u64,
        stopped: bool,
    ) -> Result<(), RsiError> {
        self.len = 0;
        self.len = template.write(&mut self.buf, correction_deg, ipoc, stopped)?;
        Ok(())
    }
}

/// A parsed PC reply, as the robot side (the simulator) sees it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReplyFrame {
    /// The correction A1–A6 in degrees.
    pub correction_deg: [f64; 6],
    /// The echoed IPOC.
    pub ipoc: u64,
    /// The stop element's value, when present.
    pub stop: Option<bool>,
}

impl ReplyFrame {
    /// Parse a `<Sen>` reply whose correction element is `correction_element` and whose
    /// optional stop element is `stop_element`.
    pub fn parse(
        buf: &[u8],
        correction_element: &str,
        stop_element: Option<&str>,
    ) -> Result<ReplyFrame, RsiError> {
        let mut corr = None;
        let mut ipoc = None;
        let mut stop = None;
        let stop_name = stop_element.map(str::as_bytes);
        walk(
            buf,
            "Sen",
            |_, _| Ok(()),
            |name, attrs, _, offset| {
                if name == correction_element.as_bytes() {
                    set_once(
                        &mut corr,
                        axes(attrs, "correction", offset)?,
                        "correction",
                        offset,
                    )?;
                }
                Ok(())
            },
            |parent, text, offset| {
                if parent == b"IPOC" {
                    set_once(&mut ipoc, ipoc_text(text, offset)?, "IPOC", offset)?;
                } else if Some(parent) == stop_name {
                    let v = xml::parse_u64(text).ok_or(RsiError::InvalidNumber {
                        element: "stop",
                        attribute: "text",
                        offset,
                        expected: "0 or 1",
                    })?;
                    stop = Some(v != 0);
                }
                Ok(())
            },
        )?;
        Ok(ReplyFrame {
            correction_deg: corr.ok_or(RsiError::MissingElement {
                element: "correction",
            })?,
            ipoc: ipoc.ok_or(RsiError::MissingElement { element: "IPOC" })?,
            stop,
        })
    }
}

/// Write a robot packet (the simulator's side). Allocation-free into `out`.
pub fn write_robot_packet(
    out: &mut Vec<u8>,
    ai_pos_deg: &[f64; 6],
    as_pos_deg: &[f64; 6],
    delay: u64,
    ipoc: u64,
) -> Result<(), RsiError> {
    out.clear();
    out.resize(REPLY_CAPACITY, 0);
    let mut w = Writer {
        out: out.as_mut_slice(),
        len: 0,
    };
    w.put(b"<Rob Type=\"KUKA\">")?;
    w.put(b"<RIst X=\"0.0\" Y=\"0.0\" Z=\"0.0\" A=\"0.0\" B=\"0.0\" C=\"0.0\"/>")?;
    w.put(b"<RSol X=\"0.0\" Y=\"0.0\" Z=\"0.0\" A=\"0.0\" B=\"0.0\" C=\"0.0\"/>")?;
    for (tag, q) in [
        (b"<AIPos".as_slice(), ai_pos_deg),
        (b"<ASPos".as_slice(), as_pos_deg),
    ] {
        w.put(tag)?;
        for (name, v) in JOINT_NAMES.iter().zip(q) {
            w.put(b" ")?;
            w.put(name.as_bytes())?;
            w.put(b"=\"")?;
            w.fixed(*v, 6)?;
            w.put(b"\"")?;
        }
        w.put(b"/>")?;
    }
    w.put(b"<Delay D=\"")?;
    w.uint(delay)?;
    w.put(b"\"/><IPOC>")?;
    w.uint(ipoc)?;
    w.put(b"</IPOC></Rob>")?;
    let n = w.len;
    out.truncate(n);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) const SAMPLE: &str =
        "<Rob Type=\"KUKA\">\r\n<RIst X=\"1.5\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/>\
        <RSol X=\"1\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/>\
        <AIPos A1=\"0.0\" A2=\"-90.0\" A3=\"90.0\" A4=\"0.0\" A5=\"45.0\" A6=\"-0.5\"/>\
        <ASPos A1=\"0.1\" A2=\"-90.0\" A3=\"90.0\" A4=\"0.0\" A5=\"45.0\" A6=\"-0.5\"/>\
        <Delay D=\"0\"/><IPOC>123456</IPOC></Rob>";

    #[test]
    fn parses_the_sample_packet() {
        let f = RobotFrame::parse(SAMPLE.as_bytes()).unwrap();
        assert_eq!(f.ai_pos_deg, [0.0, -90.0, 90.0, 0.0, 45.0, -0.5]);
        assert_eq!(f.as_pos_deg.unwrap()[0], 0.1);
        assert_eq!(f.r_ist.unwrap().x_mm, 1.5);
        assert_eq!(f.delay, Some(0));
        assert_eq!(f.ipoc, 123456);
    }

    #[test]
    fn tolerates_uppercase_type_extra_elements_attributes_and_whitespace() {
        let s = "<?xml version=\"1.0\"?>\n<Rob TYPE=\"KUKA\" Extra='x'>\n  <!-- hi -->\n  \
                 <Tech C11=\"0\"><Deep>1</Deep></Tech>\n  <AIPos A1 = \"1\" A2=\"2\" A3=\"3\" A4=\"4\" A5=\"5\" A6=\"6\" A7=\"7\"/>\n  \
                 <IPOC> 42 </IPOC>\n</Rob>\n\0\0";
        let f = RobotFrame::parse(s.as_bytes()).unwrap();
        assert_eq!(f.ai_pos_deg, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(f.ipoc, 42);
        assert_eq!(f.r_ist, None);
        assert_eq!(f.delay, None);
    }

    #[test]
    fn rejects_malformed_packets_naming_the_culprit() {
        let cases: &[(&str, RsiError)] = &[
            (
                "<Rob Type=\"KUKA\"><AIPos A1=\"1\" A2=\"2\" A3=\"x\" A4=\"4\" A5=\"5\" A6=\"6\"/><IPOC>1</IPOC></Rob>",
                RsiError::InvalidNumber {
                    element: "AIPos",
                    attribute: "A3",
                    offset: 42,
                    expected: "finite number",
                },
            ),
            (
                "<Rob><AIPos A1=\"1\" A2=\"2\" A3=\"3\" A4=\"4\" A5=\"5\"/><IPOC>1</IPOC></Rob>",
                RsiError::MissingAttribute {
                    element: "AIPos",
                    attribute: "A6",
                    offset: 5,
                },
            ),
            (
                "<Rob><IPOC>1</IPOC></Rob>",
                RsiError::MissingElement { element: "AIPos" },
            ),
            (
                "<Rob><AIPos A1=\"1\" A2=\"2\" A3=\"3\" A4=\"4\" A5=\"5\" A6=\"6\"/></Rob>",
                RsiError::MissingElement { element: "IPOC" },
            ),
            (
                "<Rob><AIPos A1=\"1\" A2=\"2\" A3=\"3\" A4=\"4\" A5=\"5\" A6=\"6\"/><IPOC>-1</IPOC></Rob>",
                RsiError::InvalidNumber {
                    element: "IPOC",
                    attribute: "text",
                    offset: 61,
                    expected: "unsigned integer",
                },
            ),
            ("<Sen></Sen>", RsiError::UnexpectedRoot { expected: "Rob", offset: 0 }),
            ("<Rob><A></B></Rob>", RsiError::MismatchedEndTag { offset: 8 }),
            ("<Rob><IPOC>1</IPOC>", RsiError::Truncated { offset: 19 }),
            ("<Rob></Rob>junk", RsiError::TrailingContent { offset: 11 }),
        ];
        for (s, want) in cases {
            assert_eq!(RobotFrame::parse(s.as_bytes()).unwrap_err(), *want, "{s}");
        }
    }

    #[test]
    fn rejects_duplicates_and_non_finite() {
        let dup = "<Rob><IPOC>1</IPOC><IPOC>2</IPOC></Rob>";
        assert!(matches!(
            RobotFrame::parse(dup.as_bytes()),
            Err(RsiError::DuplicateElement {
                element: "IPOC",
                ..
            })
        ));
        let nan = "<Rob><AIPos A1=\"NaN\" A2=\"2\" A3=\"3\" A4=\"4\" A5=\"5\" A6=\"6\"/><IPOC>1</IPOC></Rob>";
        assert!(matches!(
            RobotFrame::parse(nan.as_bytes()),
            Err(RsiError::InvalidNumber {
                attribute: "A1",
                ..
            })
        ));
    }

    #[test]
    fn error_message_names_element_attribute_and_offset() {
        let s = "<Rob><AIPos A1=\"1\" A2=\"2\" A3=\"3\" A4=\"4\" A5=\"5\" A6=\"?\"/><IPOC>1</IPOC></Rob>";
        let msg = RobotFrame::parse(s.as_bytes()).unwrap_err().to_string();
        assert_eq!(
            msg,
            "RSI packet: <AIPos> A6 at byte 51 is not a valid finite number"
        );
    }

    #[test]
    fn salvages_ipoc_from_broken_packets() {
        assert_eq!(
            salvage_ipoc(b"<Rob><AIPos A1=\"x/><IPOC>77</IPOC></Rob>"),
            Some(77)
        );
        assert_eq!(salvage_ipoc(b"<Rob><IPOC>7x</IPOC>"), None);
        assert_eq!(salvage_ipoc(b""), None);
    }

    #[test]
    fn builds_the_default_reply() {
        let t = ReplyTemplate::new(&ReplyConfig {
            decimals: 4,
            ..ReplyConfig::default()
        })
        .unwrap();
        let mut r = Reply::default();
        r.write(
            &t,
            &[0.0, -1.5, 0.00005, 12.34567, -0.00004, 90.0],
            123456,
            false,
        )
        .unwrap();
        assert_eq!(
            std::str::from_utf8(r.as_bytes()).unwrap(),
            "<Sen Type=\"ImFree\"><AK A1=\"0.0000\" A2=\"-1.5000\" A3=\"0.0001\" A4=\"12.3457\" A5=\"0.0000\" A6=\"90.0000\"/><IPOC>123456</IPOC></Sen>"
        );
    }

    #[test]
    fn builds_a_configured_reply_and_parses_it_back() {
        let cfg = ReplyConfig {
            sen_type: "ImFree".into(),
            correction_element: "AKorr".into(),
            decimals: 3,
            stop_element: Some(StopElement {
                name: "Stop".into(),
                signal_when_stopped: true,
            }),
            leading: vec![FixedElement {
                name: "Tech".into(),
                attributes: vec![("T21".into(), "1".into())],
                text: None,
            }],
            trailing: vec![FixedElement {
                name: "DiO".into(),
                attributes: vec![],
                text: Some("0".into()),
            }],
        };
        let t = ReplyTemplate::new(&cfg).unwrap();
        let mut r = Reply::default();
        r.write(&t, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 9, true)
            .unwrap();
        assert_eq!(
            std::str::from_utf8(r.as_bytes()).unwrap(),
            "<Sen Type=\"ImFree\"><Stop>1</Stop><Tech T21=\"1\"/><AKorr A1=\"1.000\" A2=\"2.000\" A3=\"3.000\" A4=\"4.000\" A5=\"5.000\" A6=\"6.000\"/><DiO>0</DiO><IPOC>9</IPOC></Sen>"
        );
        let back = ReplyFrame::parse(r.as_bytes(), "AKorr", Some("Stop")).unwrap();
        assert_eq!(back.correction_deg, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(back.ipoc, 9);
        assert_eq!(back.stop, Some(true));
        assert!(r.as_bytes().len() <= t.max_len());
    }

    #[test]
    fn rejects_bad_reply_configs() {
        let mut cfg = ReplyConfig {
            correction_element: "A K".into(),
            ..ReplyConfig::default()
        };
        assert!(matches!(
            ReplyTemplate::new(&cfg),
            Err(RsiError::InvalidName { .. })
        ));
        cfg.correction_element = "AK".into();
        cfg.decimals = 12;
        assert!(matches!(
            ReplyTemplate::new(&cfg),
            Err(RsiError::InvalidConfig { .. })
        ));
    }

    #[test]
    fn reply_into_a_too_small_buffer_is_an_error() {
        let t = ReplyTemplate::new(&ReplyConfig::default()).unwrap();
        let mut small = [0u8; 40];
        assert_eq!(
            t.write(&mut small, &[0.0; 6], 1, false),
            Err(RsiError::ReplyBufferTooSmall { capacity_bytes: 40 })
        );
    }

    #[test]
    fn robot_packet_round_trips() {
        let mut buf = Vec::new();
        let q = [1.25, -90.0, 90.5, 0.0, -45.123456, 300.0];
        write_robot_packet(&mut buf, &q, &q, 3, 777).unwrap();
        let f = RobotFrame::parse(&buf).unwrap();
        assert_eq!(f.ai_pos_deg, q);
        assert_eq!(f.ipoc, 777);
        assert_eq!(f.delay, Some(3));
    }
}
