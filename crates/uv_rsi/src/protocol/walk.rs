//! The one pass over a packet that both parsers share: the walk over a document's root and
//! its direct children (tags checked to nest, nothing but whitespace after the root), and
//! reading the values of the elements both packets carry (six numbers, `IPOC`).

use super::MAX_DEPTH;
use crate::xml::{self, Attrs, Scanner, Token};
use crate::{RsiError, JOINT_NAMES};

/// Read the six numeric attributes `names` of one element in a single pass over its
/// attributes (names matched ignoring ASCII case; the first occurrence wins; others ignored).
pub(super) fn six_numbers(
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

pub(super) fn axes(
    attrs: &Attrs<'_>,
    element: &'static str,
    offset: usize,
) -> Result<[f64; 6], RsiError> {
    six_numbers(attrs, element, &JOINT_NAMES, offset)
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
pub(super) fn walk<'a>(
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

pub(super) fn set_once<T>(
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
pub(super) fn ipoc_text(text: &[u8], offset: usize) -> Result<u64, RsiError> {
    xml::parse_u64(text).ok_or(RsiError::InvalidNumber {
        element: "IPOC",
        attribute: "text",
        offset,
        expected: "unsigned integer",
    })
}
