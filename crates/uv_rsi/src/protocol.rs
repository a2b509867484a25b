//! The RSI wire format: parse the robot's `<Rob>` packets, build the PC's `<Sen>` replies.
//!
//! Both directions work without allocation: parsing fills a fixed [`RobotFrame`], replies are
//! written into a caller-provided byte buffer from a [`ReplyTemplate`] that is prepared once
//! from a [`ReplyConfig`] (the only step that allocates).

mod reply;
mod robot_packet;
mod robot_side;
mod walk;

pub use reply::{FixedElement, Reply, ReplyConfig, ReplyTemplate, StopElement, REPLY_CAPACITY};
pub use robot_packet::{salvage_ipoc, CartesianPose, RobotFrame};
pub use robot_side::{write_robot_packet, ReplyFrame};

/// The deepest element nesting a packet may have.
pub const MAX_DEPTH: usize = 8;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::RsiError;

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
