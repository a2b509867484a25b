//! Randomised (seeded by proptest) session properties.

mod common;

use common::{cosine, kr210, HOME_DEG};
use proptest::prelude::*;
use uv_rsi::{Reply, RobotFrame, Session, SessionConfig};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// For any raised-cosine move the session accepts, every commanded step stays within the
    /// speed limit × factor, every command within the joint limits and the correction range,
    /// and the session ends exactly on the last point.
    #[test]
    fn accepted_trajectories_respect_every_limit(
        fraction in proptest::array::uniform6(-1.0f64..1.0),
        slack in -0.3f64..2.0,
        dt_s in 0.002f64..0.05,
        speed_factor in 0.2f64..1.0,
        cycle_12ms in any::<bool>(),
    ) {
        let cycle_s = if cycle_12ms { 0.012 } else { 0.004 };
        let mut cfg = SessionConfig::new(kr210(), cycle_s);
        cfg.speed_factor = speed_factor;
        cfg.check_accel = false;
        let mut s = Session::new(cfg).unwrap();
        let mut reply = Reply::default();
        let frame = |q: [f64; 6], ipoc: u64| RobotFrame { ai_pos_deg: q, ipoc, ..RobotFrame::default() };
        s.update(&frame(HOME_DEG, 0), &mut reply).unwrap();
        // Scale each axis into what the limits allow from HOME, and pick the duration from the
        // speed the move needs (peak πΔ/(2T)), with a random slack that is sometimes negative
        // so that refusals are exercised too.
        let (lo, hi) = ([-80.0, -45.0, -80.0, -80.0, -80.0, -80.0], [80.0, 80.0, 75.0, 80.0, 75.0, 80.0]);
        let delta: [f64; 6] = std::array::from_fn(|i| if fraction[i] < 0.0 { -fraction[i] * lo[i] } else { fraction[i] * hi[i] });
        let l = kr210();
        let t_min = (0..6).map(|i| std::f64::consts::PI * delta[i].abs() / (2.0 * l.speed_deg_s[i] * speed_factor)).fold(0.05, f64::max);
        let t = cosine(HOME_DEG, delta, t_min * (1.0 + slack), dt_s);
        let loaded = s.load_trajectory(&t);
        if slack > 0.05 {
            prop_assert!(loaded.is_ok(), "{:?}", loaded);
        }
        let Ok(report) = loaded else { return Ok(()); };
        let step_max = s.step_max_deg();
        let mut prev = s.commanded_deg();
        for k in 0..(report.approach_cycles + report.trajectory_cycles + 3) {
            s.update(&frame(prev, k as u64), &mut reply).unwrap();
            let q = s.commanded_deg();
            let c = s.correction_deg();
            for i in 0..6 {
                prop_assert!((q[i] - prev[i]).abs() <= step_max[i] * (1.0 + 1e-9));
                prop_assert!(q[i] >= l.min_deg[i] && q[i] <= l.max_deg[i]);
                prop_assert!(c[i].abs() <= 90.0 + 1e-9);
            }
            prev = q;
        }
        let last = t.points.last().unwrap().q_rad.map(f64::to_degrees);
        prop_assert_eq!(s.commanded_deg(), last);
    }
}
