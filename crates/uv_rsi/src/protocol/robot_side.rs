//! The robot's side of the protocol, as the simulator plays it: parsing the PC's replies
//! ([`ReplyFrame`]) and writing robot packets ([`write_robot_packet`]).

use super::reply::{Writer, REPLY_CAPACITY};
use super::walk::{axes, ipoc_text, set_once, walk};
use crate::xml;
use crate::{RsiError, JOINT_NAMES};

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
