//! The session's unit tests: one per safety rule, through [`Session`]'s own API (loads,
//! cycles with an ideal robot, late replies, malformed frames, stops, configurations).

use super::*;
use crate::limits::JointLimits;
use crate::protocol::{Reply, RobotFrame};
use crate::{ReplyFrame, RsiError};

pub(crate) fn kr210() -> JointLimits {
    serde_json::from_str(include_str!("../../config/kr210_r2700_2_limits.json")).unwrap()
}

const HOME_DEG: [f64; 6] = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0];

fn frame(q_deg: [f64; 6], ipoc: u64) -> RobotFrame {
    RobotFrame {
        ai_pos_deg: q_deg,
        ipoc,
        ..RobotFrame::default()
    }
}

/// Raised-cosine move from `from_deg` by `delta_deg` over `duration_s`, sampled every
/// `dt_s` (deliberately not the cycle period).
fn cosine(from_deg: [f64; 6], delta_deg: [f64; 6], duration_s: f64, dt_s: f64) -> Trajectory {
    let n = (duration_s / dt_s).ceil() as usize;
    let points = (0..=n)
        .map(|k| {
            let t = (k as f64 * dt_s).min(duration_s);
            let s = (1.0 - (std::f64::consts::PI * t / duration_s).cos()) / 2.0;
            StreamPoint {
                t_s: t,
                q_rad: std::array::from_fn(|i| (from_deg[i] + delta_deg[i] * s).to_radians()),
                qd_rad_s: None,
            }
        })
        .collect();
    Trajectory { points }
}

/// Run `cycles` cycles with an ideal robot; returns the corrections sent.
fn run(s: &mut Session, cycles: usize) -> Vec<[f64; 6]> {
    let mut reply = Reply::default();
    let mut out = Vec::new();
    for k in 0..cycles {
        let q = s.commanded_deg();
        s.update(&frame(q, 1000 + 4 * k as u64), &mut reply)
            .unwrap();
        out.push(s.correction_deg());
    }
    out
}

fn started(config: SessionConfig) -> Session {
    let mut s = Session::new(config).unwrap();
    let mut reply = Reply::default();
    s.update(&frame(HOME_DEG, 1), &mut reply).unwrap();
    s
}

#[test]
fn a_late_reply_reported_by_the_controller_is_replayed_from_the_held_pose() {
    let mut s = started(SessionConfig::new(kr210(), 0.004));
    s.load_trajectory(&cosine(
        HOME_DEG,
        [90.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        2.1,
        0.01,
    ))
    .unwrap();
    let mut reply = Reply::default();
    let mut held = s.commanded_deg();
    let mut delay = 0u64;
    let mut robot_steps: Vec<f64> = Vec::new();
    for k in 0..400u64 {
        // every 7th reply is "late": the robot keeps its previous command
        let mut f = frame(held, 1000 + 4 * k);
        f.delay = Some(delay);
        s.update(&f, &mut reply).unwrap();
        if k % 7 == 3 {
            delay += 1;
        } else {
            let c = s.commanded_deg();
            robot_steps.push((c[0] - held[0]).abs());
            held = c;
        }
    }
    let max = robot_steps.iter().copied().fold(0.0, f64::max);
    assert!(
        max <= s.step_max_deg()[0] + 1e-9,
        "the robot saw a step of {max}° (limit {}°)",
        s.step_max_deg()[0]
    );
    assert_eq!(s.counters().late_reported, delay - u64::from(400 % 7 > 3));
    // no sample lost: the robot still arrives exactly
    for k in 400..1200u64 {
        let mut f = frame(held, 1000 + 4 * k);
        f.delay = Some(delay);
        s.update(&f, &mut reply).unwrap();
        held = s.commanded_deg();
    }
    assert_eq!(s.state(), SessionState::Finished);
    assert!((held[0] - (HOME_DEG[0] + 90.0)).abs() < 1e-9, "{held:?}");
}

#[test]
fn first_frame_is_the_start_pose_and_the_session_holds() {
    let mut s = Session::new(SessionConfig::new(kr210(), 0.004)).unwrap();
    assert_eq!(s.state(), SessionState::WaitingForRobot);
    let mut reply = Reply::default();
    let st = s.update(&frame(HOME_DEG, 77), &mut reply).unwrap();
    assert_eq!(
        st,
        CycleStatus::Holding {
            state: SessionState::Holding
        }
    );
    assert_eq!(s.start_deg(), Some(HOME_DEG));
    let text = std::str::from_utf8(reply.as_bytes()).unwrap();
    assert!(
        text.contains("<AK A1=\"0.000000\" A2=\"0.000000\""),
        "{text}"
    );
    assert!(text.ends_with("<IPOC>77</IPOC></Sen>"), "{text}");
    // A later frame at another pose does not move the start pose.
    s.update(&frame([1.0; 6], 81), &mut reply).unwrap();
    assert_eq!(s.start_deg(), Some(HOME_DEG));
    assert_eq!(s.correction_deg(), [0.0; 6]);
}

#[test]
fn streams_a_trajectory_and_arrives_exactly_at_the_last_point() {
    let mut s = started(SessionConfig::new(kr210(), 0.004));
    let delta = [10.0, -5.0, 8.0, 20.0, -10.0, 30.0];
    let t = cosine(HOME_DEG, delta, 2.0, 0.01);
    let report = s.load_trajectory(&t).unwrap();
    assert_eq!(report.approach_cycles, 0);
    assert_eq!(report.trajectory_cycles, 500);
    let c = run(&mut s, 520);
    assert_eq!(s.state(), SessionState::Finished);
    let last = t.points.last().unwrap().q_rad.map(f64::to_degrees);
    assert_eq!(s.commanded_deg(), last, "exactly the last point");
    // Halfway the correction is half the move (raised cosine, symmetric).
    for i in 0..6 {
        assert!((c[249][i] - delta[i] / 2.0).abs() < 1e-9 + delta[i].abs() * 0.01);
        assert_eq!(c[519][i], last[i] - HOME_DEG[i]);
    }
    assert_eq!(s.counters().speed_clamps, 0);
    assert_eq!(s.counters().position_clamps, 0);
}

#[test]
fn works_at_the_12_ms_cycle() {
    let mut s = started(SessionConfig::new(kr210(), 0.012));
    let t = cosine(HOME_DEG, [5.0; 6], 1.2, 0.004);
    let report = s.load_trajectory(&t).unwrap();
    assert_eq!(report.trajectory_cycles, 100);
    run(&mut s, 110);
    assert_eq!(s.state(), SessionState::Finished);
}

#[test]
fn a_too_fast_trajectory_is_refused_with_the_evidence() {
    let mut s = started(SessionConfig::new(kr210(), 0.004));
    // 60° in 0.5 s on A1: peak π·60/(2·0.5) ≈ 188°/s > 116.8°/s.
    let t = cosine(HOME_DEG, [60.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.5, 0.004);
    let mut cfg = s.config().clone();
    cfg.check_accel = false;
    let mut s2 = started(cfg);
    for sess in [&mut s, &mut s2] {
        match sess.load_trajectory(&t) {
            Err(RsiError::SpeedLimit {
                joint: "A1",
                speed_deg_s,
                limit_deg_s,
                ..
            }) => {
                assert!(speed_deg_s > 116.8 && (limit_deg_s - 116.8).abs() < 1e-9);
            }
            Err(RsiError::AccelLimit { joint: "A1", .. }) => {}
            other => panic!("{other:?}"),
        }
        assert_eq!(
            sess.state(),
            SessionState::Holding,
            "refused loads change nothing"
        );
    }
}

#[test]
fn the_limiter_never_steps_above_the_speed_limit_times_the_factor() {
    let mut cfg = SessionConfig::new(kr210(), 0.004);
    cfg.speed_factor = 0.5;
    let mut s = started(cfg);
    let step_max = s.step_max_deg();
    assert!((step_max[0] - 116.8 * 0.5 * 0.004).abs() < 1e-12);
    // Drive the limiter directly with a far target: every step is bounded, direction kept.
    let target = [30.0, -60.0, 100.0, -50.0, 60.0, 90.0];
    for _ in 0..2000 {
        let before = s.cmd_deg;
        s.apply(target);
        for i in 0..6 {
            assert!((s.cmd_deg[i] - before[i]).abs() <= step_max[i] * (1.0 + 1e-12));
        }
    }
    assert_eq!(s.commanded_deg(), target);
    assert!(s.counters().speed_clamps > 0);
    // A trajectory needing 0.8 of the speed limit is refused at 0.5.
    let mut s = started({
        let mut c = SessionConfig::new(kr210(), 0.004);
        c.speed_factor = 0.5;
        c.check_accel = false;
        c
    });
    // Peak speed πΔ/(2T) = 0.8 · 220°/s with T = 0.5 s.
    let delta_a6 = 0.8 * 220.0 * 2.0 * 0.5 / std::f64::consts::PI;
    let t = cosine(HOME_DEG, [0.0, 0.0, 0.0, 0.0, 0.0, delta_a6], 0.5, 0.004);
    assert!(matches!(
        s.load_trajectory(&t),
        Err(RsiError::SpeedLimit { joint: "A6", .. })
    ));
}

#[test]
fn never_outside_the_joint_limits_or_the_correction_range() {
    let mut s = started(SessionConfig::new(kr210(), 0.004));
    // A2's upper limit is −5°: from −90° a +100° target is beyond it and beyond ±90°.
    let (lo, hi) = s.allowed_range_deg();
    assert_eq!(hi[1], -5.0);
    assert_eq!(lo[1], -140.0);
    assert_eq!(hi[0], 90.0);
    assert_eq!(lo[2], -0.0_f64.max(-120.0).max(90.0 - 90.0));
    for _ in 0..5000 {
        s.apply([500.0, 100.0, -500.0, 400.0, 200.0, -400.0]);
        let q = s.commanded_deg();
        let c = s.correction_deg();
        for i in 0..6 {
            assert!(q[i] >= kr210().min_deg[i] && q[i] <= kr210().max_deg[i]);
            assert!(c[i].abs() <= 90.0 + 1e-9);
        }
    }
    assert_eq!(s.commanded_deg(), [90.0, -5.0, 0.0, 90.0, 125.0, -90.0]);

    // At load time the same limits refuse with the evidence.
    let mut s = started(SessionConfig::new(kr210(), 0.004));
    let t = cosine(HOME_DEG, [0.0, 0.0, -91.2, 0.0, 0.0, 0.0], 6.0, 0.004);
    let err = s.load_trajectory(&t).unwrap_err();
    assert!(
        matches!(err, RsiError::CorrectionRange { joint: "A3", .. }),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(
        msg.starts_with("A3 correction -90.0") && msg.ends_with("exceeds the RSI range ±90.0°"),
        "{msg}"
    );
    let t = cosine(HOME_DEG, [0.0, 88.0, 0.0, 0.0, 0.0, 0.0], 6.0, 0.004);
    let err = s.load_trajectory(&t).unwrap_err();
    assert!(
        matches!(err, RsiError::JointLimit { joint: "A2", max_deg, .. } if max_deg == -5.0),
        "{err:?}"
    );
    assert!(err.to_string().starts_with("joint A2 = -4."), "{err}");
}

#[test]
fn a_far_first_point_is_refused_without_approach() {
    let mut s = started(SessionConfig::new(kr210(), 0.004));
    let mut from = HOME_DEG;
    from[3] += 5.0;
    let t = cosine(from, [1.0; 6], 1.0, 0.004);
    let err = s.load_trajectory(&t).unwrap_err();
    assert_eq!(
        err,
        RsiError::StartTooFar {
            joint: "A4",
            first_deg: 5.0,
            actual_deg: 0.0,
            tolerance_deg: 0.5
        }
    );
    assert_eq!(s.state(), SessionState::Holding);
}

#[test]
fn a_far_first_point_is_approached_slowly_when_allowed() {
    let mut cfg = SessionConfig::new(kr210(), 0.004);
    cfg.approach = Some(ApproachConfig {
        speed_factor: 0.1,
        accel_factor: 0.25,
    });
    let mut s = started(cfg);
    let mut from = HOME_DEG;
    from[0] += 20.0;
    let t = cosine(from, [1.0; 6], 1.0, 0.004);
    let report = s.load_trajectory(&t).unwrap();
    // 20° at 11.68°/s peak: T ≥ π·20/(2·11.68) ≈ 2.69 s.
    assert!(report.approach_cycles as f64 * 0.004 >= 2.68, "{report:?}");
    let c = run(
        &mut s,
        report.approach_cycles + report.trajectory_cycles + 5,
    );
    let accel = kr210().accel_deg_s2();
    let mut prev_step = [0.0; 6];
    for k in 1..report.approach_cycles {
        for i in 0..6 {
            let step = c[k][i] - c[k - 1][i];
            assert!(step.abs() <= 116.8 * 0.1 * 0.004 * (1.0 + 1e-9) || i != 0);
            assert!(
                (step - prev_step[i]).abs()
                    <= accel[i] * 0.25 * 0.004 * 0.004 * (1.0 + 1e-6) + 1e-12
            );
            prev_step[i] = step;
        }
    }
    assert_eq!(
        c[report.approach_cycles - 1][0],
        20.0,
        "approach ends exactly on the first point"
    );
    assert_eq!(s.state(), SessionState::Finished);
}

#[test]
fn a_small_start_gap_within_tolerance_is_closed_gently() {
    let mut s = started(SessionConfig::new(kr210(), 0.004));
    let mut from = HOME_DEG;
    from[5] += 0.3;
    let report = s
        .load_trajectory(&cosine(from, [2.0; 6], 1.0, 0.004))
        .unwrap();
    assert!(report.approach_cycles > 1);
}

#[test]
fn a_malformed_frame_is_counted_and_answered_without_a_velocity_step() {
    let mut s = started(SessionConfig::new(kr210(), 0.004));
    s.load_trajectory(&cosine(HOME_DEG, [10.0; 6], 1.0, 0.004))
        .unwrap();
    let mut c = run(&mut s, 100);
    let mut reply = Reply::default();
    let bad = b"<Rob Type=\"KUKA\"><AIPos A1=\"#\" A2=\"0\" A3=\"0\" A4=\"0\" A5=\"0\" A6=\"0\"/><IPOC>5555</IPOC></Rob>";
    let st = s.update_packet(bad, &mut reply).unwrap();
    assert!(
        matches!(
            st,
            CycleStatus::HeldMalformed {
                error: RsiError::InvalidNumber {
                    element: "AIPos",
                    attribute: "A1",
                    ..
                }
            }
        ),
        "{st:?}"
    );
    assert_eq!(s.counters().malformed_frames, 1);
    c.push(s.correction_deg());
    let back = ReplyFrame::parse(reply.as_bytes(), "AK", None).unwrap();
    assert_eq!(back.ipoc, 5555);
    for i in 0..6 {
        assert!((back.correction_deg[i] - c[100][i]).abs() < 1e-4);
    }
    // No IPOC at all: counted, not answered, error returned.
    assert!(s.update_packet(b"garbage", &mut reply).is_err());
    assert!(reply.is_empty());
    assert_eq!(s.counters().malformed_frames, 2);
    assert_eq!(s.counters().unanswered_frames, 1);
    c.extend(run(&mut s, 1));
    // Too many in a row while moving: a ramp down, then stopped.
    for _ in 0..5 {
        s.update_packet(bad, &mut reply).unwrap();
        c.push(s.correction_deg());
    }
    assert_eq!(s.state(), SessionState::Stopping);
    for _ in 0..200 {
        s.update_packet(bad, &mut reply).unwrap();
        c.push(s.correction_deg());
    }
    assert_eq!(s.state(), SessionState::Stopped);
    // Nowhere a step beyond the speed limit or a change of step beyond the acceleration
    // limit (the stream's own second differences), malformed frames included.
    let (step, dstep) = (s.step_max_deg(), s.dstep_max_deg());
    for k in 2..c.len() {
        for i in 0..6 {
            let v = c[k][i] - c[k - 1][i];
            let a = v - (c[k - 1][i] - c[k - 2][i]);
            assert!(v.abs() <= step[i] * (1.0 + 1e-9), "cycle {k} axis {i}");
            assert!(
                a.abs() <= dstep[i] * (1.0 + 1e-6) + 1e-12,
                "cycle {k} axis {i}: {a}"
            );
        }
    }
}

#[test]
fn a_stop_request_ramps_down_within_the_acceleration_limits() {
    let mut cfg = SessionConfig::new(kr210(), 0.004);
    cfg.accel_factor = 0.8;
    let mut s = started(cfg);
    s.load_trajectory(&cosine(
        HOME_DEG,
        [40.0, -30.0, 35.0, 60.0, 40.0, 80.0],
        4.0,
        0.004,
    ))
    .unwrap();
    let handle = s.stop_handle();
    let mut c = run(&mut s, 400);
    let moving = (0..6).any(|i| (c[399][i] - c[398][i]).abs() > 0.05);
    assert!(moving, "stop requested at speed");
    handle.request_stop();
    c.extend(run(&mut s, 600));
    assert_eq!(s.state(), SessionState::Stopped);
    let dstep = s.dstep_max_deg();
    let mut rest_at = None;
    for k in 400..c.len() {
        for i in 0..6 {
            let step = c[k][i] - c[k - 1][i];
            let prev = c[k - 1][i] - c[k - 2][i];
            assert!(
                (step - prev).abs() <= dstep[i] * (1.0 + 1e-9) + 1e-12,
                "cycle {k} axis {i}"
            );
        }
        if rest_at.is_none() && c[k] == c[k - 1] {
            rest_at = Some(k);
        }
    }
    let rest_at = rest_at.unwrap();
    // Must stop in about v/a: A1 ≈ 30°/s at 0.8·113.6°/s² ≈ 0.33 s ≈ 80 cycles.
    assert!(rest_at - 400 < 200, "{rest_at}");
    let reply_stop = {
        let mut r = Reply::default();
        s.update(&frame(s.commanded_deg(), 1), &mut r).unwrap();
        r
    };
    assert!(ReplyFrame::parse(reply_stop.as_bytes(), "AK", None).is_ok());
}

#[test]
fn loading_needs_a_start_pose_and_a_resting_session() {
    let mut s = Session::new(SessionConfig::new(kr210(), 0.004)).unwrap();
    let t = cosine(HOME_DEG, [1.0; 6], 1.0, 0.004);
    assert_eq!(s.load_trajectory(&t), Err(RsiError::NoStartPose));
    let mut s = started(SessionConfig::new(kr210(), 0.004));
    s.load_trajectory(&t).unwrap();
    run(&mut s, 3);
    assert_eq!(
        s.load_trajectory(&t),
        Err(RsiError::Busy { state: "streaming" })
    );
    assert_eq!(
        s.load_trajectory(&Trajectory::default()).map(|_| ()),
        Err(RsiError::Busy { state: "streaming" })
    );
    let mut s = started(SessionConfig::new(kr210(), 0.004));
    assert_eq!(
        s.load_trajectory(&Trajectory::default()),
        Err(RsiError::EmptyTrajectory)
    );
    let mut bad = t.clone();
    bad.points[3].t_s = bad.points[2].t_s;
    assert!(matches!(
        s.load_trajectory(&bad),
        Err(RsiError::NonIncreasingTime { index: 3, .. })
    ));
    let mut bad = t.clone();
    bad.points[3].q_rad[4] = f64::NAN;
    assert_eq!(
        s.load_trajectory(&bad),
        Err(RsiError::NonFinite {
            index: 3,
            joint: "A5"
        })
    );
}

#[test]
fn invalid_configs_name_the_field() {
    let mut c = SessionConfig::new(kr210(), 0.0);
    assert!(matches!(
        Session::new(c.clone()),
        Err(RsiError::InvalidConfig {
            field: "cycle_s",
            ..
        })
    ));
    c.cycle_s = 0.004;
    c.speed_factor = 1.5;
    assert!(matches!(
        Session::new(c),
        Err(RsiError::InvalidConfig {
            field: "speed_factor",
            ..
        })
    ));
    let json = r#"{"cycle_s":0.004,"limits":{"min_deg":[-185,-140,-120,-350,-125,-350],"max_deg":[185,-5,168,350,125,350],"speed_deg_s":[116.8,111.4,112,179,172,220],"accel_rad_s2":[1.98271,1.26288,2.56508,7.03857,1.76397,1.87268]},"approach":{}}"#;
    let c: SessionConfig = serde_json::from_str(json).unwrap();
    assert_eq!(c.correction_range_deg, [90.0; 6]);
    assert_eq!(c.approach, Some(ApproachConfig::default()));
    assert!(
        serde_json::from_str::<SessionConfig>(&json.replace("\"approach\"", "\"bogus\"")).is_err()
    );
}

#[test]
fn the_cycle_does_not_allocate_its_reply() {
    // The reply buffer lives on the caller's side and is reused; the session holds its
    // samples in one Vec allocated at load time.
    let mut s = started(SessionConfig::new(kr210(), 0.004));
    s.load_trajectory(&cosine(HOME_DEG, [3.0; 6], 0.5, 0.004))
        .unwrap();
    let cap = s.motion.as_ref().map(|m| m.points.capacity());
    run(&mut s, 200);
    assert_eq!(s.motion.as_ref().map(|m| m.points.capacity()), cap);
}
