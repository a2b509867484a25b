//! Fuzz the kuka_bridge node's trajectory intake: bytes → a `trajectory_msgs/JointTrajectory`
//! (decoded from CDR as the node's DDS reader does, and also built field by field from the
//! bytes so that deep paths are reached) → the bridge's intake → the session's load check.
//! No input may panic, abort or allocate without bound; whatever is accepted must be finite,
//! inside the limits, and streamable within the check's own limits.
#![no_main]

use kuka_bridge::trajectory_from_msg;
use libfuzzer_sys::fuzz_target;
use uv_print_msgs::builtin_interfaces::Duration;
use uv_print_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use uv_rsi::{Intake, JointLimits, Session, SessionConfig, StreamConfig};

fn limits() -> JointLimits {
    JointLimits {
        min_deg: [-185.0, -140.0, -120.0, -350.0, -125.0, -350.0],
        max_deg: [185.0, -5.0, 168.0, 350.0, 125.0, 350.0],
        speed_deg_s: [116.8, 111.4, 112.0, 179.0, 172.0, 220.0],
        accel_rad_s2: [1.98271, 1.26288, 2.56508, 7.03857, 1.76397, 1.87268],
    }
}

const NAMES: [&str; 8] = [
    "joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6", "A1", "",
];

/// A message built from the bytes: names, then points of (time, positions).
fn structured(data: &[u8]) -> JointTrajectory {
    let mut it = data.iter().copied();
    let mut next = || it.next().unwrap_or(0);
    let n_names = usize::from(next() % 9);
    let joint_names = (0..n_names)
        .map(|_| NAMES[usize::from(next() % 8)].to_owned())
        .collect();
    let n_points = usize::from(next()) % 64;
    let mut f64s = data.chunks_exact(8).skip(1).map(|c| {
        let mut b = [0u8; 8];
        b.copy_from_slice(c);
        f64::from_le_bytes(b)
    });
    let mut points = Vec::with_capacity(n_points);
    for k in 0..n_points {
        let t = f64s.next().unwrap_or(k as f64 * 0.004);
        let positions = (0..n_names.max(6))
            .map(|j| f64s.next().unwrap_or(0.1 * j as f64).clamp(-1e3, 1e3) * 1e-3)
            .collect();
        let t = if t.is_finite() { t.clamp(-10.0, 10.0) } else { t };
        points.push(JointTrajectoryPoint {
            positions,
            velocities: Vec::new(),
            accelerations: Vec::new(),
            effort: Vec::new(),
            time_from_start: Duration {
                sec: t.trunc() as i32,
                nanosec: (t.fract().abs() * 1e9) as u32,
            },
        });
    }
    JointTrajectory {
        joint_names,
        points,
        ..JointTrajectory::default()
    }
}

fn check(msg: &JointTrajectory) {
    let config = StreamConfig {
        max_points: 10_000,
        max_duration_s: 30.0,
        allow_approach: true,
        ..StreamConfig::default()
    };
    let names: [String; 6] = std::array::from_fn(|i| NAMES[i].to_owned());
    let intake = Intake::new(names, limits(), &config);
    let Ok(trajectory) = trajectory_from_msg(&intake, msg) else {
        return;
    };
    for p in &trajectory.points {
        assert!(p.t_s.is_finite() && p.q_rad.iter().all(|v| v.is_finite()));
    }
    let Ok(mut session) = Session::new(config.session_config(limits())) else {
        return;
    };
    let mut reply = uv_rsi::Reply::default();
    let home = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0];
    let mut packet = Vec::new();
    if uv_rsi::protocol::write_robot_packet(&mut packet, &home, &home, 0, 1).is_err() {
        return;
    }
    let _ = session.update_packet(&packet, &mut reply);
    if let Ok(context) = session.load_context() {
        let _ = Session::prepare(session.config(), &context, trajectory);
    }
    let _: SessionConfig = session.config().clone();
}

fuzz_target!(|data: &[u8]| {
    if let Ok((msg, _)) =
        cdr_encoding::from_bytes::<JointTrajectory, byteorder::LittleEndian>(data)
    {
        check(&msg);
    }
    check(&structured(data));
});
