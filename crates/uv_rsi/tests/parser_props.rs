//! Property tests for the packet parser and the reply writer.

use proptest::prelude::*;
use uv_rsi::protocol::write_robot_packet;
use uv_rsi::{Reply, ReplyConfig, ReplyFrame, ReplyTemplate, RobotFrame};

const SAMPLE: &[u8] = b"<Rob Type=\"KUKA\"><RIst X=\"1\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><RSol X=\"1\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><AIPos A1=\"0.0\" A2=\"-90.0\" A3=\"90.0\" A4=\"0.0\" A5=\"45.0\" A6=\"0.0\"/><ASPos A1=\"0.0\" A2=\"-90.0\" A3=\"90.0\" A4=\"0.0\" A5=\"45.0\" A6=\"0.0\"/><Delay D=\"0\"/><IPOC>123456</IPOC></Rob>";

/// Apply byte edits (overwrite, insert, delete) to a valid packet.
fn mutate(edits: &[(usize, u8, u8)]) -> Vec<u8> {
    let mut v = SAMPLE.to_vec();
    for &(pos, byte, op) in edits {
        if v.is_empty() {
            v.push(byte);
            continue;
        }
        let p = pos % v.len();
        match op % 3 {
            0 => v[p] = byte,
            1 => v.insert(p, byte),
            _ => {
                v.remove(p);
            }
        }
    }
    v
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// The parser never panics on arbitrary bytes (it returns Ok or a typed error).
    #[test]
    fn parser_never_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = RobotFrame::parse(&bytes);
        let _ = ReplyFrame::parse(&bytes, "AK", Some("Stop"));
        let _ = uv_rsi::protocol::salvage_ipoc(&bytes);
    }

    /// The parser never panics on near-valid packets, and whatever it accepts has finite axes.
    #[test]
    fn parser_never_panics_on_mutated_packets(edits in proptest::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..8)) {
        let v = mutate(&edits);
        if let Ok(f) = RobotFrame::parse(&v) {
            prop_assert!(f.ai_pos_deg.iter().all(|x| x.is_finite()));
        }
    }

    /// Errors point inside the packet: every reported byte offset is ≤ its length.
    #[test]
    fn error_offsets_are_inside_the_packet(edits in proptest::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..4)) {
        let v = mutate(&edits);
        let offset = match RobotFrame::parse(&v) {
            Err(uv_rsi::RsiError::Xml { offset, .. })
            | Err(uv_rsi::RsiError::InvalidNumber { offset, .. })
            | Err(uv_rsi::RsiError::MissingAttribute { offset, .. })
            | Err(uv_rsi::RsiError::DuplicateElement { offset, .. })
            | Err(uv_rsi::RsiError::MismatchedEndTag { offset })
            | Err(uv_rsi::RsiError::TrailingContent { offset })
            | Err(uv_rsi::RsiError::Truncated { offset })
            | Err(uv_rsi::RsiError::UnexpectedRoot { offset, .. }) => offset,
            _ => 0,
        };
        prop_assert!(offset <= v.len());
    }

    /// Robot packets round-trip through writer and parser (6 decimals).
    #[test]
    fn robot_packets_round_trip(q in proptest::array::uniform6(-400.0f64..400.0), ipoc in any::<u64>()) {
        let mut buf = Vec::new();
        write_robot_packet(&mut buf, &q, &q, 0, ipoc).unwrap();
        let f = RobotFrame::parse(&buf).unwrap();
        prop_assert_eq!(f.ipoc, ipoc);
        for i in 0..6 {
            prop_assert!((f.ai_pos_deg[i] - q[i]).abs() <= 0.5e-6 + 1e-9);
        }
    }

    /// Replies round-trip: the robot reads back the correction to within half the last
    /// written decimal, and the IPOC exactly.
    #[test]
    fn replies_round_trip(c in proptest::array::uniform6(-90.0f64..90.0), ipoc in any::<u64>()) {
        let t = ReplyTemplate::new(&ReplyConfig::default()).unwrap();
        let mut r = Reply::default();
        r.write(&t, &c, ipoc, false).unwrap();
        prop_assert!(r.as_bytes().len() <= t.max_len());
        let back = ReplyFrame::parse(r.as_bytes(), "AK", None).unwrap();
        prop_assert_eq!(back.ipoc, ipoc);
        for i in 0..6 {
            prop_assert!((back.correction_deg[i] - c[i]).abs() <= 0.5e-4 + 1e-9);
        }
    }
}

/// Long stress run: millions of random and mutated inputs. `cargo test -p uv_rsi --release
/// --test parser_props -- --ignored`.
#[test]
#[ignore]
fn stress_random_bytes() {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let n: u64 = std::env::var("UV_RSI_STRESS_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5_000_000);
    let mut accepted = 0u64;
    let mut buf = Vec::with_capacity(1024);
    for _ in 0..n {
        buf.clear();
        if next() % 2 == 0 {
            let len = (next() % 400) as usize;
            buf.extend((0..len).map(|_| next() as u8));
        } else {
            buf.extend_from_slice(SAMPLE);
            for _ in 0..(1 + next() % 6) {
                if buf.is_empty() {
                    break;
                }
                let p = (next() as usize) % buf.len();
                // Bias towards the bytes that matter to the grammar.
                let b = b"<>/=\"' \tA1IPOC0.-e"[(next() % 18) as usize];
                match next() % 3 {
                    0 => buf[p] = b,
                    1 => buf.insert(p, b),
                    _ => {
                        buf.remove(p);
                    }
                }
            }
        }
        if RobotFrame::parse(&buf).is_ok() {
            accepted += 1;
        }
    }
    eprintln!("{n} inputs, {accepted} accepted");
}
