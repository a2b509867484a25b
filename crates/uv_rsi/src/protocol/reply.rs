//! The PC's `<Sen>` reply: its configuration ([`ReplyConfig`]), the [`ReplyTemplate`]
//! prepared from it once, and the fixed-capacity [`Reply`] written from the template each
//! cycle without allocation.

use crate::{RsiError, JOINT_NAMES};
use serde::{Deserialize, Serialize};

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

pub(super) struct Writer<'a> {
    pub(super) out: &'a mut [u8],
    pub(super) len: usize,
}

impl Writer<'_> {
    pub(super) fn put(&mut self, bytes: &[u8]) -> Result<(), RsiError> {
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

    pub(super) fn uint(&mut self, mut v: u64) -> Result<(), RsiError> {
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
    pub(super) fn fixed(&mut self, v: f64, decimals: u8) -> Result<(), RsiError> {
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
