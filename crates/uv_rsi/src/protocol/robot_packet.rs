//! The robot's `<Rob>` packet: the [`RobotFrame`] it is parsed into ([`RobotFrame::parse`],
//! without allocation) and [`salvage_ipoc`] for a packet that failed to parse.

use super::walk::{axes, ipoc_text, set_once, six_numbers, walk};
use crate::xml::{self, Attrs};
use crate::RsiError;
use serde::Serialize;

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
