//! Fuzz the RSI packet parser and the whole per-cycle path: no input may panic, and whatever
//! the parser accepts must be finite and answerable.
#![no_main]

use libfuzzer_sys::fuzz_target;
use uv_rsi::{JointLimits, Reply, ReplyFrame, Session, SessionConfig};

fn limits() -> JointLimits {
    JointLimits {
        min_deg: [-185.0, -140.0, -120.0, -350.0, -125.0, -350.0],
        max_deg: [185.0, -5.0, 168.0, 350.0, 125.0, 350.0],
        speed_deg_s: [116.8, 111.4, 112.0, 179.0, 172.0, 220.0],
        accel_rad_s2: [1.98271, 1.26288, 2.56508, 7.03857, 1.76397, 1.87268],
    }
}

fuzz_target!(|data: &[u8]| {
    if let Ok(frame) = uv_rsi::parse_robot_frame(data) {
        assert!(frame.ai_pos_deg.iter().all(|v| v.is_finite()));
    }
    let _ = ReplyFrame::parse(data, "AK", Some("Stop"));
    let _ = uv_rsi::protocol::salvage_ipoc(data);
    if let Ok(mut session) = Session::new(SessionConfig::new(limits(), 0.004)) {
        let mut reply = Reply::default();
        if session.update_packet(data, &mut reply).is_ok() {
            assert!(ReplyFrame::parse(reply.as_bytes(), "AK", None).is_ok());
        }
    }
});
