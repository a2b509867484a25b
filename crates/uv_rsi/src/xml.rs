//! A small zero-allocation pull scanner for the XML subset that RSI packets use.
//!
//! It understands start tags with quoted attributes (`"` or `'`), self-closing tags, end
//! tags, character data, and skips `<?…?>` declarations, `<!--…-->` comments and other
//! `<!…>` markup. It does not decode entities (RSI numbers never contain any) and does not
//! check element nesting: that is the caller's job (see `protocol`), which keeps a fixed
//! stack. Every index goes through `get`, so no input can make it panic.

use crate::RsiError;

/// One token of the input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Token<'a> {
    /// `<name attr="v" …>` or `<name …/>`. `offset` is the byte of `<`.
    Start {
        name: &'a [u8],
        attrs: Attrs<'a>,
        self_closing: bool,
        offset: usize,
    },
    /// `</name>`.
    End { name: &'a [u8], offset: usize },
    /// Character data between tags (may be only whitespace).
    Text { text: &'a [u8], offset: usize },
}

/// The attribute region of a start tag, already checked by the scanner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Attrs<'a> {
    bytes: &'a [u8],
    /// Byte offset of `bytes[0]` in the packet.
    base: usize,
}

/// One attribute: name, raw value (between the quotes) and the value's byte offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Attr<'a> {
    pub name: &'a [u8],
    pub value: &'a [u8],
    pub value_offset: usize,
}

const WS: u8 = 1;
const NAME: u8 = 2;

/// Byte classes: whitespace, or a byte that may appear in a name.
const CLASS: [u8; 256] = {
    let mut t = [NAME; 256];
    let ws = [b' ', b'\t', b'\r', b'\n'];
    let mut i = 0;
    while i < ws.len() {
        t[ws[i] as usize] = WS;
        i += 1;
    }
    let special = [b'<', b'>', b'/', b'=', b'"', b'\'', b'?', b'!'];
    let mut i = 0;
    while i < special.len() {
        t[special[i] as usize] = 0;
        i += 1;
    }
    t
};

#[inline]
fn is_ws(b: u8) -> bool {
    CLASS[usize::from(b)] == WS
}

#[inline]
fn is_name_byte(b: u8) -> bool {
    CLASS[usize::from(b)] == NAME
}

impl<'a> Attrs<'a> {
    /// Iterate the attributes. The region was validated by the scanner, so the iterator
    /// simply stops at anything unexpected.
    pub(crate) fn iter(&self) -> AttrIter<'a> {
        AttrIter {
            bytes: self.bytes,
            base: self.base,
            pos: 0,
        }
    }

    /// The value of the first attribute whose name equals `name` ignoring ASCII case.
    pub(crate) fn get(&self, name: &[u8]) -> Option<Attr<'a>> {
        self.iter().find(|a| a.name.eq_ignore_ascii_case(name))
    }
}

#[derive(Debug, Clone)]
pub(crate) struct AttrIter<'a> {
    bytes: &'a [u8],
    base: usize,
    pos: usize,
}

impl<'a> Iterator for AttrIter<'a> {
    type Item = Attr<'a>;

    fn next(&mut self) -> Option<Attr<'a>> {
        match parse_attr(self.bytes, self.pos) {
            Ok(Some((attr_name, v_start, v_end, next))) => {
                self.pos = next;
                Some(Attr {
                    name: attr_name,
                    value: self.bytes.get(v_start..v_end)?,
                    value_offset: self.base + v_start,
                })
            }
            _ => None,
        }
    }
}

/// Parse one attribute of `bytes` starting at `pos` (leading whitespace allowed).
/// Returns `Ok(None)` when only whitespace is left, otherwise the name, the value range and
/// the position after the closing quote. The error is `(relative offset, reason)`.
#[allow(clippy::type_complexity)]
fn parse_attr(
    bytes: &[u8],
    mut pos: usize,
) -> Result<Option<(&[u8], usize, usize, usize)>, (usize, &'static str)> {
    while bytes.get(pos).copied().is_some_and(is_ws) {
        pos += 1;
    }
    if pos >= bytes.len() {
        return Ok(None);
    }
    let name_start = pos;
    while bytes.get(pos).copied().is_some_and(is_name_byte) {
        pos += 1;
    }
    if pos == name_start {
        return Err((pos, "expected an attribute name"));
    }
    let name = bytes.get(name_start..pos).ok_or((pos, "attribute name"))?;
    while bytes.get(pos).copied().is_some_and(is_ws) {
        pos += 1;
    }
    if bytes.get(pos) != Some(&b'=') {
        return Err((pos, "expected '=' after the attribute name"));
    }
    pos += 1;
    while bytes.get(pos).copied().is_some_and(is_ws) {
        pos += 1;
    }
    let quote = match bytes.get(pos) {
        Some(&q @ (b'"' | b'\'')) => q,
        _ => return Err((pos, "expected a quoted attribute value")),
    };
    pos += 1;
    let v_start = pos;
    let rel = bytes
        .get(v_start..)
        .and_then(|rest| rest.iter().position(|&b| b == quote || b == b'<'))
        .ok_or((v_start - 1, "unterminated attribute value"))?;
    pos = v_start + rel;
    if bytes.get(pos) == Some(&b'<') {
        return Err((pos, "'<' inside an attribute value"));
    }
    let v_end = pos;
    pos += 1;
    // Attributes must be separated by whitespace (or end the tag).
    if let Some(&b) = bytes.get(pos) {
        if !(is_ws(b) || b == b'>' || b == b'/') {
            return Err((pos, "expected whitespace between attributes"));
        }
    }
    Ok(Some((name, v_start, v_end, pos)))
}

/// The pull scanner.
#[derive(Debug, Clone)]
pub(crate) struct Scanner<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Scanner<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        Scanner { buf, pos: 0 }
    }

    /// The byte offset of the next token.
    pub(crate) fn offset(&self) -> usize {
        self.pos
    }

    fn find_from(&self, from: usize, pat: &[u8]) -> Option<usize> {
        let hay = self.buf.get(from..)?;
        if pat.is_empty() || hay.len() < pat.len() {
            return None;
        }
        hay.windows(pat.len())
            .position(|w| w == pat)
            .map(|p| p + from)
    }

    /// The next token, `Ok(None)` at the end of input.
    pub(crate) fn next_token(&mut self) -> Result<Option<Token<'a>>, RsiError> {
        loop {
            let start = self.pos;
            let Some(&first) = self.buf.get(start) else {
                return Ok(None);
            };
            if first != b'<' {
                // Character data up to the next '<' or the end.
                let end = self
                    .buf
                    .get(start..)
                    .and_then(|rest| rest.iter().position(|&b| b == b'<'))
                    .map_or(self.buf.len(), |p| p + start);
                self.pos = end;
                let text = self.buf.get(start..end).unwrap_or(&[]);
                return Ok(Some(Token::Text {
                    text,
                    offset: start,
                }));
            }
            match self.buf.get(start + 1) {
                None => {
                    return Err(RsiError::Xml {
                        offset: start,
                        reason: "packet ends after '<'",
                    })
                }
                Some(b'?') => {
                    let end = self.find_from(start + 2, b"?>").ok_or(RsiError::Xml {
                        offset: start,
                        reason: "unterminated <? ?> declaration",
                    })?;
                    self.pos = end + 2;
                    continue;
                }
                Some(b'!') => {
                    let is_comment = self.buf.get(start..start + 4) == Some(b"<!--".as_slice());
                    let end = if is_comment {
                        self.find_from(start + 4, b"-->").map(|e| e + 3)
                    } else {
                        self.find_from(start + 2, b">").map(|e| e + 1)
                    };
                    self.pos = end.ok_or(RsiError::Xml {
                        offset: start,
                        reason: "unterminated <! … > markup",
                    })?;
                    continue;
                }
                Some(b'/') => return self.end_tag(start).map(Some),
                Some(_) => return self.start_tag(start).map(Some),
            }
        }
    }

    fn name_at(&self, mut pos: usize) -> (usize, usize) {
        let s = pos;
        while self.buf.get(pos).copied().is_some_and(is_name_byte) {
            pos += 1;
        }
        (s, pos)
    }

    fn end_tag(&mut self, start: usize) -> Result<Token<'a>, RsiError> {
        let (ns, ne) = self.name_at(start + 2);
        if ns == ne {
            return Err(RsiError::Xml {
                offset: ns,
                reason: "expected an element name after '</'",
            });
        }
        let mut pos = ne;
        while self.buf.get(pos).copied().is_some_and(is_ws) {
            pos += 1;
        }
        if self.buf.get(pos) != Some(&b'>') {
            return Err(RsiError::Xml {
                offset: pos,
                reason: "expected '>' to close the end tag",
            });
        }
        self.pos = pos + 1;
        Ok(Token::End {
            name: self.buf.get(ns..ne).unwrap_or(&[]),
            offset: start,
        })
    }

    fn start_tag(&mut self, start: usize) -> Result<Token<'a>, RsiError> {
        let (ns, ne) = self.name_at(start + 1);
        if ns == ne {
            return Err(RsiError::Xml {
                offset: ns,
                reason: "expected an element name after '<'",
            });
        }
        // Parse the attributes in one pass up to '>' or '/>'.
        let attr_start = ne;
        let mut pos = ne;
        let (attr_end, self_closing, after) = loop {
            let ws_start = pos;
            while self.buf.get(pos).copied().is_some_and(is_ws) {
                pos += 1;
            }
            match self.buf.get(pos) {
                None => {
                    return Err(RsiError::Xml {
                        offset: start,
                        reason: "unterminated start tag",
                    })
                }
                Some(b'>') => break (pos, false, pos + 1),
                Some(b'/') if self.buf.get(pos + 1) == Some(&b'>') => break (pos, true, pos + 2),
                Some(_) => {
                    if pos == ws_start {
                        return Err(RsiError::Xml {
                            offset: pos,
                            reason: if pos == ne {
                                "invalid character in element name"
                            } else {
                                "expected whitespace between attributes"
                            },
                        });
                    }
                    match parse_attr(self.buf, pos) {
                        Ok(Some((_, _, _, next))) => pos = next,
                        Ok(None) => {
                            return Err(RsiError::Xml {
                                offset: start,
                                reason: "unterminated start tag",
                            })
                        }
                        Err((offset, reason)) => return Err(RsiError::Xml { offset, reason }),
                    }
                }
            }
        };
        let bytes = self.buf.get(attr_start..attr_end).unwrap_or(&[]);
        self.pos = after;
        Ok(Token::Start {
            name: self.buf.get(ns..ne).unwrap_or(&[]),
            attrs: Attrs {
                bytes,
                base: attr_start,
            },
            self_closing,
            offset: start,
        })
    }
}

/// Trim ASCII whitespace from both ends.
pub(crate) fn trim(mut s: &[u8]) -> &[u8] {
    while let [first, rest @ ..] = s {
        if is_ws(*first) {
            s = rest;
        } else {
            break;
        }
    }
    while let [rest @ .., last] = s {
        if is_ws(*last) {
            s = rest;
        } else {
            break;
        }
    }
    s
}

/// True when `s` is only whitespace (or empty).
pub(crate) fn is_blank(s: &[u8]) -> bool {
    s.iter().all(|&b| is_ws(b))
}

/// Powers of ten that are exact in `f64`.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The common RSI case `[-+]digits[.digits]` with at most 15 significant digits: the
/// mantissa and the power of ten are both exact in `f64`, so one division is correctly
/// rounded (Clinger's fast path) and equals what `str::parse` returns.
fn parse_f64_fast(s: &[u8]) -> Option<f64> {
    let (neg, digits) = match s {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        _ => (false, s),
    };
    let mut mantissa: u64 = 0;
    let mut n_digits = 0usize;
    let mut frac_digits = 0usize;
    let mut seen_dot = false;
    let mut any = false;
    for &b in digits {
        match b {
            b'0'..=b'9' => {
                any = true;
                if mantissa == 0 && b == b'0' {
                    // Leading zeros do not count as significant digits.
                } else {
                    n_digits += 1;
                }
                mantissa = mantissa * 10 + u64::from(b - b'0');
                if seen_dot {
                    frac_digits += 1;
                }
                if n_digits > 15 || frac_digits > 22 {
                    return None;
                }
            }
            b'.' if !seen_dot => seen_dot = true,
            _ => return None,
        }
    }
    if !any {
        return None;
    }
    let v = mantissa as f64 / *POW10.get(frac_digits)?;
    Some(if neg { -v } else { v })
}

/// Parse a finite `f64` from ASCII bytes (surrounding whitespace allowed).
pub(crate) fn parse_f64(s: &[u8]) -> Option<f64> {
    let s = trim(s);
    if let Some(v) = parse_f64_fast(s) {
        return Some(v);
    }
    // Only characters a decimal float can contain: this also refuses "inf" and "NaN".
    if s.is_empty()
        || !s
            .iter()
            .all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'e' | b'E'))
    {
        return None;
    }
    let text = core::str::from_utf8(s).ok()?;
    let v: f64 = text.parse().ok()?;
    v.is_finite().then_some(v)
}

/// Parse an unsigned decimal integer (surrounding whitespace allowed).
pub(crate) fn parse_u64(s: &[u8]) -> Option<u64> {
    let s = trim(s);
    if s.is_empty() || s.len() > 20 {
        return None;
    }
    let mut v: u64 = 0;
    for &b in s {
        if !b.is_ascii_digit() {
            return None;
        }
        v = v.checked_mul(10)?.checked_add(u64::from(b - b'0'))?;
    }
    Some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tokens(s: &str) -> Result<Vec<String>, RsiError> {
        let mut sc = Scanner::new(s.as_bytes());
        let mut out = Vec::new();
        while let Some(t) = sc.next_token()? {
            out.push(match t {
                Token::Start {
                    name,
                    attrs,
                    self_closing,
                    ..
                } => {
                    let a: Vec<String> = attrs
                        .iter()
                        .map(|a| {
                            format!(
                                "{}={}",
                                String::from_utf8_lossy(a.name),
                                String::from_utf8_lossy(a.value)
                            )
                        })
                        .collect();
                    format!(
                        "S:{}[{}]{}",
                        String::from_utf8_lossy(name),
                        a.join(","),
                        if self_closing { "/" } else { "" }
                    )
                }
                Token::End { name, .. } => format!("E:{}", String::from_utf8_lossy(name)),
                Token::Text { text, .. } => format!("T:{}", String::from_utf8_lossy(text)),
            });
        }
        Ok(out)
    }

    #[test]
    fn scans_tags_attributes_and_text() {
        let t = tokens("<?xml version=\"1.0\"?><a x='1' y = \"2\"><!-- c --><b/>hi</a>").unwrap();
        assert_eq!(t, vec!["S:a[x=1,y=2]", "S:b[]/", "T:hi", "E:a"]);
    }

    #[test]
    fn quoted_gt_does_not_end_the_tag() {
        let t = tokens("<a x=\"1>2\"/>").unwrap();
        assert_eq!(t, vec!["S:a[x=1>2]/"]);
    }

    #[test]
    fn rejects_broken_syntax_with_offsets() {
        for (s, off) in [
            ("<a x=1/>", 5),
            ("<a x=\"1\"y=\"2\"/>", 8),
            ("<a x=\"1/>", 5),
            ("<", 0),
            ("</a", 3),
            ("<a x/>", 4),
        ] {
            match tokens(s) {
                Err(RsiError::Xml { offset, .. }) => assert_eq!(offset, off, "{s}"),
                other => panic!("{s}: {other:?}"),
            }
        }
    }

    #[test]
    fn the_fast_float_path_matches_the_standard_parser() {
        for text in [
            "0",
            "-0.0",
            "12.5",
            "-90.000001",
            "123456.789012",
            "0.000001",
            "+7.",
            ".5",
            "999999999999999",
            "1.5e3",
        ] {
            let want: f64 = text.parse().unwrap();
            assert_eq!(parse_f64(text.as_bytes()), Some(want), "{text}");
        }
        let mut rng = uv_core::SplitMix64::new(12345);
        for _ in 0..20000 {
            let v = (rng.uniform() - 0.5) * 800.0;
            for text in [format!("{v:.6}"), format!("{v:.4}"), format!("{v}")] {
                let want: f64 = text.parse().unwrap();
                assert_eq!(parse_f64(text.as_bytes()), Some(want), "{text}");
            }
        }
        assert_eq!(parse_f64(b"-"), None);
        assert_eq!(parse_f64(b"."), None);
        assert_eq!(parse_f64(b"1.2.3"), None);
    }

    #[test]
    fn numbers() {
        assert_eq!(parse_f64(b" -12.5 "), Some(-12.5));
        assert_eq!(parse_f64(b"1e3"), Some(1000.0));
        assert_eq!(parse_f64(b"inf"), None);
        assert_eq!(parse_f64(b"NaN"), None);
        assert_eq!(parse_f64(b"1e999"), None);
        assert_eq!(parse_f64(b""), None);
        assert_eq!(parse_u64(b" 123 "), Some(123));
        assert_eq!(parse_u64(b"99999999999999999999"), None);
        assert_eq!(parse_u64(b"-1"), None);
    }
}
