//! Per-cycle cost: parse a robot packet, run the session, write the reply.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use uv_rsi::protocol::write_robot_packet;
use uv_rsi::{
    JointLimits, Reply, ReplyConfig, ReplyTemplate, RobotFrame, Session, SessionConfig,
    StreamPoint, Trajectory,
};

const HOME_DEG: [f64; 6] = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0];

fn limits() -> JointLimits {
    serde_json::from_str(include_str!("../config/kr210_r2700_2_limits.json"))
        .expect("sample limits")
}

/// A long smooth move so that the session streams during the whole measurement.
fn session() -> Session {
    let mut s = Session::new(SessionConfig::new(limits(), 0.004)).expect("config");
    let mut reply = Reply::default();
    let frame = RobotFrame {
        ai_pos_deg: HOME_DEG,
        ipoc: 1,
        ..RobotFrame::default()
    };
    s.update(&frame, &mut reply).expect("first frame");
    let period_s = 8.0;
    let n = 250 * 600;
    let points = (0..=n)
        .map(|k| {
            let t = k as f64 * 0.004;
            let u = (1.0 - (2.0 * std::f64::consts::PI * t / period_s).cos()) / 2.0;
            StreamPoint {
                t_s: t,
                q_rad: std::array::from_fn(|i| (HOME_DEG[i] + 20.0 * u).to_radians()),
                qd_rad_s: None,
            }
        })
        .collect();
    s.load_trajectory(&Trajectory { points })
        .expect("trajectory");
    s
}

fn packet() -> Vec<u8> {
    let mut p = Vec::new();
    write_robot_packet(&mut p, &HOME_DEG, &HOME_DEG, 0, 123_456_789).expect("packet");
    p
}

fn bench(c: &mut Criterion) {
    let p = packet();
    c.bench_function("parse <Rob> packet", |b| {
        b.iter(|| RobotFrame::parse(black_box(&p)))
    });

    let t = ReplyTemplate::new(&ReplyConfig::default()).expect("template");
    let mut out = [0u8; 1024];
    let corr = [1.2345, -0.5, 12.0, -33.3333, 0.0001, 89.9999];
    c.bench_function("write <Sen> reply", |b| {
        b.iter(|| {
            t.write(
                black_box(&mut out),
                black_box(&corr),
                black_box(123_456_789),
                false,
            )
        })
    });

    let mut s = session();
    let mut reply = Reply::default();
    let frame = RobotFrame::parse(&p).expect("frame");
    c.bench_function("session update (streaming) + reply", |b| {
        b.iter(|| s.update(black_box(&frame), &mut reply))
    });

    let mut s = session();
    c.bench_function("parse + update + build (update_packet)", |b| {
        b.iter(|| s.update_packet(black_box(&p), &mut reply))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
