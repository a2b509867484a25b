#![allow(clippy::unwrap_used)]
//! Planner contracts on a small synthetic print path in front of the robot: two straight
//! swaths with lead-in/lead-out and a link move between them.

use nalgebra::{Matrix3, Vector3};
use uv_kinematics::{default_robot_params_path, load_robot, Robot};
use uv_planning::{plan, Method, PlannerConfig};
use uv_toolpath::reference::{Placement, RefFrame, ReferencePath, ReferencePoint};

/// TCP z pointing down, x along +y (the feed), 1 mm steps.
fn synthetic_reference() -> ReferencePath {
    let rot = Matrix3::from_columns(&[Vector3::y(), Vector3::x(), -Vector3::z()]);
    let mut pts: Vec<(Vector3<f64>, bool)> = Vec::new();
    for (swath, x) in [1.70, 1.75].iter().enumerate() {
        // lead-in 30 mm, print 200 mm, lead-out 30 mm
        for k in 0..=260 {
            let y = -0.13 + k as f64 * 0.001;
            pts.push((Vector3::new(*x, y, 0.9), (30..=230).contains(&k)));
        }
        if swath == 0 {
            // retract 50 mm, return, approach
            for k in 1..=50 {
                pts.push((Vector3::new(1.70, 0.13, 0.9 + k as f64 * 0.001), false));
            }
            for k in 1..=50 {
                pts.push((
                    Vector3::new(1.70 + k as f64 * 0.001, 0.13 - k as f64 * 0.0052, 0.95),
                    false,
                ));
            }
            for k in 1..50 {
                pts.push((Vector3::new(1.75, -0.13, 0.95 - k as f64 * 0.001), false));
            }
        }
    }
    let mut s = 0.0;
    let mut prev: Option<Vector3<f64>> = None;
    let points = pts
        .iter()
        .enumerate()
        .map(|(i, (p, print))| {
            if let Some(q) = prev {
                s += (p - q).norm();
            }
            prev = Some(*p);
            ReferencePoint {
                position_m: *p,
                frame_from_tcp: rot,
                s_m: s,
                print: *print,
                source_line: i as u32 + 1,
            }
        })
        .collect();
    ReferencePath {
        frame_id: RefFrame::BaseLink,
        base_from_workpiece: Placement::identity(),
        points,
    }
}

fn setup() -> (Robot, ReferencePath, PlannerConfig) {
    let robot = load_robot(default_robot_params_path()).unwrap();
    let cfg = PlannerConfig::from_yaml_file(&PlannerConfig::default_path()).unwrap();
    (robot, synthetic_reference(), cfg)
}

#[test]
fn every_method_puts_the_tcp_on_the_reference_points() {
    let (robot, reference, mut cfg) = setup();
    cfg.ga.generations = 5;
    cfg.pso.iterations = 5;
    let tcp = robot.frame("tcp").unwrap();
    let targets = reference.poses_in_base();
    for method in [Method::Move, Method::Optimal, Method::Ga, Method::Pso] {
        let p = plan(&robot, tcp, &reference, method, &cfg).unwrap();
        let traj = &p.trajectory;
        assert_eq!(traj.points.len(), reference.points.len(), "{method:?}");
        assert_eq!(traj.joint_names, robot.joint_names());
        let mut max_err_mm: f64 = 0.0;
        for (k, pt) in traj.points.iter().enumerate() {
            assert_eq!(pt.ref_index, Some(k));
            robot.check_limits(&pt.positions_rad).unwrap();
            let e = (robot.fk(&pt.positions_rad, tcp).translation.vector
                - targets[k].translation.vector)
                .norm()
                * 1e3;
            max_err_mm = max_err_mm.max(e);
        }
        for w in traj.points.windows(2) {
            assert!(w[1].t_s > w[0].t_s, "{method:?}: time must increase");
        }
        match method {
            Method::Move | Method::Optimal => {
                assert!(max_err_mm < 1e-6, "{method:?}: {max_err_mm} mm")
            }
            // the metaheuristics trade accuracy for smoothness, within their ±1° bound
            _ => assert!(max_err_mm < 60.0, "{method:?}: {max_err_mm} mm"),
        }
    }
}

#[test]
fn optimal_holds_the_print_speed_within_joint_limits() {
    let (robot, reference, cfg) = setup();
    let tcp = robot.frame("tcp").unwrap();
    let p = plan(&robot, tcp, &reference, Method::Optimal, &cfg).unwrap();
    let traj = &p.trajectory;
    // TCP speed on print points from the timing: ds/dt between print neighbours
    let mut speeds = Vec::new();
    for k in 1..traj.points.len() {
        let (a, b) = (&reference.points[k - 1], &reference.points[k]);
        if a.print && b.print {
            let v = (b.s_m - a.s_m) * 1e3 / (traj.points[k].t_s - traj.points[k - 1].t_s);
            speeds.push(v);
        }
    }
    let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
    let sd = (speeds.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / speeds.len() as f64).sqrt();
    assert!(sd / mean < 0.01, "speed CV {}", sd / mean);
    assert!(
        (mean - cfg.common.print_speed_mm_s).abs() < 2.0 || !p.notes.is_empty(),
        "mean {mean}"
    );
    // joint speeds within the limits (with the planner's factor)
    for pt in &traj.points {
        let v = pt.velocities_rad_s.unwrap();
        for (j, spec) in robot.joints().iter().enumerate() {
            assert!(
                v[j].abs() <= spec.max_velocity_rad_s * cfg.optimal.velocity_factor * 1.0001,
                "joint {j}: {}",
                v[j]
            );
        }
    }
}

#[test]
fn metaheuristics_are_deterministic_and_improve_on_their_seed() {
    let (robot, reference, mut cfg) = setup();
    cfg.ga.generations = 8;
    cfg.pso.iterations = 8;
    let tcp = robot.frame("tcp").unwrap();
    for method in [Method::Ga, Method::Pso] {
        let a = plan(&robot, tcp, &reference, method, &cfg).unwrap();
        let b = plan(&robot, tcp, &reference, method, &cfg).unwrap();
        assert_eq!(
            a.trajectory, b.trajectory,
            "{method:?} must be deterministic for one seed"
        );
        assert!(a.notes[0].contains("fitness"), "{:?}", a.notes);
    }
}

#[test]
fn unreachable_points_are_reported_not_fatal() {
    let (robot, mut reference, cfg) = setup();
    reference.points[100].position_m = Vector3::new(4.5, 0.0, 0.9); // far out of reach
    let tcp = robot.frame("tcp").unwrap();
    for method in [Method::Move, Method::Optimal] {
        let p = plan(&robot, tcp, &reference, method, &cfg).unwrap();
        let d = p
            .diagnostics
            .iter()
            .find(|d| d.ref_index == 100)
            .expect("point 100 reported");
        let text = format!("{:?}", d.issues);
        assert!(text.contains("OutOfReach"), "{method:?}: {text}");
        assert_eq!(p.trajectory.points.len(), reference.points.len());
    }
}

#[test]
fn bad_planner_params_name_the_field_and_the_limit() {
    let dir = std::env::temp_dir().join(format!("uv_planning_params_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("planner.yaml");
    std::fs::write(&file, "link_rotation_speed_deg_s: 0\n").unwrap();
    let e = uv_planning::PlannerParams::from_yaml_file(&file)
        .unwrap_err()
        .to_string();
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        e.contains("planner.yaml")
            && e.contains("link_rotation_speed_deg_s = 0 must be a positive number of °/s"),
        "{e}"
    );
}

#[test]
fn a_robot_without_acceleration_limits_is_refused_by_the_print_grade_planner() {
    // the bare URDF: position and speed limits, but no acceleration limits
    let urdf =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../urdf/kr210_r2700_2_uv.urdf");
    let robot = Robot::from_urdf_file(urdf).unwrap();
    let cfg = PlannerConfig::from_yaml_file(&PlannerConfig::default_path()).unwrap();
    let tcp = robot.frame("tcp").unwrap();
    let err = plan(&robot, tcp, &synthetic_reference(), Method::Optimal, &cfg).unwrap_err();
    assert!(
        matches!(&err, uv_planning::PlanError::MissingAccelLimit { joint } if joint == "joint_1"),
        "{err}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("joint_1") && msg.contains("acceleration limit"),
        "{msg}"
    );
}

/// `common.timing: within_limits` gives MOVE / GA / PSO paths the print-grade planner's
/// timing: from rest to rest (the step from rest into the first sample and out of the last one
/// within the acceleration limits), every sampled joint speed within the limits, and the RSI
/// session accepts it; the nominal timing starts at speed and does not.
#[test]
fn within_limits_timing_starts_and_ends_at_rest_inside_the_limits() {
    let (robot, reference, mut cfg) = setup();
    let tcp = robot.frame("tcp").unwrap();
    let nominal = plan(&robot, tcp, &reference, Method::Move, &cfg).unwrap();
    // the first move already at speed (its written velocity is 0: a trajectory is streamed
    // from rest, see uv_rsi::interp)
    let (p0, p1) = (&nominal.trajectory.points[0], &nominal.trajectory.points[1]);
    assert_eq!(p0.velocities_rad_s, Some([0.0; 6]));
    let chord: Vec<f64> = (0..6)
        .map(|j| (p1.positions_rad[j] - p0.positions_rad[j]) / (p1.t_s - p0.t_s))
        .collect();
    assert!(
        chord.iter().any(|v| v.abs() > 1e-3),
        "nominal starts at speed"
    );
    cfg.common.timing = uv_planning::TimingMode::WithinLimits;
    cfg.ga.generations = 3;
    for method in [Method::Move, Method::Ga] {
        let p = plan(&robot, tcp, &reference, method, &cfg).unwrap();
        let pts = &p.trajectory.points;
        assert_eq!(pts.len(), reference.points.len());
        // from rest into the first sample and from the last one to rest within the limits
        let n = pts.len();
        let ends = [
            (pts[0].velocities_rad_s.unwrap(), pts[1].t_s - pts[0].t_s),
            (
                pts[n - 1].velocities_rad_s.unwrap(),
                pts[n - 1].t_s - pts[n - 2].t_s,
            ),
        ];
        for (v, dt) in ends {
            for (j, spec) in robot.joints().iter().enumerate() {
                let amax = spec.max_acceleration_rad_s2.unwrap() * cfg.optimal.acceleration_factor;
                assert!(
                    v[j].abs() / dt <= amax * 1.01,
                    "{method:?} joint {j} from/to rest: {} rad/s²",
                    v[j].abs() / dt
                );
            }
        }
        assert!(p
            .notes
            .iter()
            .any(|n| n.starts_with("timing: within_limits")));
        // every sample within the speed limits; and the RSI bridge (uv_rsi's session, the
        // limits of the same robot model) streams it: its resampled motion is within the
        // speed and acceleration limits, from rest to rest
        for w in pts.windows(2) {
            assert!(w[1].t_s > w[0].t_s);
            let vb = w[1].velocities_rad_s.unwrap();
            for (j, spec) in robot.joints().iter().enumerate() {
                let vmax = spec.max_velocity_rad_s * cfg.optimal.velocity_factor;
                assert!(vb[j].abs() <= vmax * 1.0001, "{method:?} joint {j} speed");
            }
        }
        assert!(
            !p.notes.iter().any(|n| n.contains("exceed a joint limit")),
            "{method:?}: {:?}",
            p.notes
        );
        let limits = uv_rsi::JointLimits::from_robot(&robot).unwrap();
        let mut session = uv_rsi::Session::new(uv_rsi::SessionConfig::new(limits, 0.004)).unwrap();
        let first_deg = pts[0].positions_rad.map(f64::to_degrees);
        let mut packet = Vec::new();
        uv_rsi::protocol::write_robot_packet(&mut packet, &first_deg, &first_deg, 0, 1).unwrap();
        let mut reply = uv_rsi::Reply::default();
        session.update_packet(&packet, &mut reply).unwrap();
        // the bridge's own intake: joints by name, bounds, static checks
        let names: [String; 6] = robot.joint_names().try_into().unwrap();
        let intake = uv_rsi::Intake::new(names, limits, &uv_rsi::StreamConfig::default());
        let rsi = intake
            .check_joint_trajectory(&p.trajectory)
            .unwrap_or_else(|e| panic!("{method:?}: the bridge's intake refuses it: {e}"));
        if let Err(e) = session.load_trajectory(&rsi) {
            panic!("{method:?}: the RSI session refuses it: {e}");
        }
        // the joint path itself is the method's: only the times changed
        let same = plan(
            &robot,
            tcp,
            &reference,
            method,
            &PlannerConfig {
                common: uv_planning::PlannerParams {
                    timing: uv_planning::TimingMode::Nominal,
                    ..cfg.common.clone()
                },
                ..cfg.clone()
            },
        )
        .unwrap();
        for (a, b) in pts.iter().zip(&same.trajectory.points) {
            assert_eq!(a.positions_rad, b.positions_rad);
        }
    }
}

#[test]
fn the_timing_key_parses_and_rejects_unknown_values() {
    let dir = std::env::temp_dir().join(format!("uv_planning_timing_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shipped = std::fs::read_to_string(PlannerConfig::default_path()).unwrap();
    let file = dir.join("planner.yaml");
    let with =
        |value: &str| shipped.replacen("common:\n", &format!("common:\n  timing: {value}\n"), 1);
    std::fs::write(&file, with("within_limits")).unwrap();
    let cfg = PlannerConfig::from_yaml_file(&file).unwrap();
    assert_eq!(cfg.common.timing, uv_planning::TimingMode::WithinLimits);
    std::fs::write(&file, with("fast")).unwrap();
    let err = PlannerConfig::from_yaml_file(&file)
        .unwrap_err()
        .to_string();
    assert!(err.contains("timing") || err.contains("fast"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_plan_is_checked_against_its_reference_by_forward_kinematics() {
    let (robot, reference, cfg) = setup();
    let tcp = robot.frame("tcp").unwrap();
    let mut p = plan(&robot, tcp, &reference, Method::Move, &cfg).unwrap();
    let (off, worst) = uv_planning::off_path(&robot, tcp, &reference, &p.trajectory, 1.0);
    assert!(off.is_empty() && worst.unwrap().1 < 1e-6, "{off:?}");
    // a joint off by 0.1° at one point puts the TCP ~2 mm off there, and only there
    p.trajectory.points[321].positions_rad[1] += 0.1f64.to_radians();
    let (off, worst) = uv_planning::off_path(&robot, tcp, &reference, &p.trajectory, 1.0);
    assert_eq!(off.len(), 1);
    assert_eq!(off[0].ref_index, 321);
    let (k, mm) = worst.unwrap();
    assert!(k == 321 && (1.0..5.0).contains(&mm), "{k} {mm}");
    assert!(off[0].issues[0].is_defect());
    let text = off[0].issues[0].to_string();
    assert!(
        text.contains("off the reference, above plan.max_error_mm = 1 mm"),
        "{text}"
    );
    // an out-of-reach point (held at the previous joints) is off the path too
    let mut far = reference.clone();
    far.points[100].position_m = Vector3::new(4.5, 0.0, 0.9);
    let p = plan(&robot, tcp, &far, Method::Optimal, &cfg).unwrap();
    let d = p.diagnostics.iter().find(|d| d.ref_index == 100).unwrap();
    assert!(d
        .issues
        .iter()
        .any(|i| matches!(i, uv_planning::PointIssue::OffPath { .. })));
    // the limit is a validated parameter
    let dir = std::env::temp_dir().join(format!("uv_planning_check_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("planner.yaml");
    std::fs::write(&file, "plan:\n  max_error_mm: -1\n").unwrap();
    let e = PlannerConfig::from_yaml_file(&file)
        .unwrap_err()
        .to_string();
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        e.contains("plan.max_error_mm = -1 must be a positive number of mm"),
        "{e}"
    );
    let dir = std::env::temp_dir().join(format!("uv_planning_floor_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("planner.yaml");
    std::fs::write(&file, "plan:\n  min_print_speed_mm_s: -5\n").unwrap();
    let e = PlannerConfig::from_yaml_file(&file)
        .unwrap_err()
        .to_string();
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        e.contains("planner.yaml")
            && e.contains("plan.min_print_speed_mm_s = -5 must be a non-negative number of mm/s"),
        "{e}"
    );
}

#[test]
fn a_swath_that_crawls_below_the_floor_is_a_defect() {
    let (robot, reference, mut cfg) = setup();
    let tcp = robot.frame("tcp").unwrap();
    let slow = |cfg: &PlannerConfig| -> Vec<String> {
        plan(&robot, tcp, &reference, Method::Optimal, cfg)
            .unwrap()
            .diagnostics
            .iter()
            .flat_map(|d| d.issues.iter())
            .filter(|i| matches!(i, uv_planning::PointIssue::TooSlow { .. }))
            .map(|i| {
                assert!(i.is_defect());
                i.to_string()
            })
            .collect()
    };
    assert!(
        slow(&cfg).is_empty(),
        "the shipped floor (20 mm/s) passes 200 mm/s swaths"
    );
    // a floor above the requested speed: both swaths are below it
    cfg.plan.min_print_speed_mm_s = 250.0;
    let s = slow(&cfg);
    assert_eq!(s.len(), 2, "{s:?}");
    assert!(
        s[0].contains("below plan.min_print_speed_mm_s = 250 mm/s"),
        "{s:?}"
    );
}

/// The print-grade timing fits the samples by redoing the profile with lowered speed caps
/// around each link segment the bridge's cubic would take over a limit, not by stretching
/// segments one by one (which cascaded along the links): the plan is within every sampled
/// limit, and no slower than the stretched profile of the same joint path.
#[test]
fn the_print_grade_timing_fits_the_samples_by_reprofiling_not_stretching() {
    use uv_planning::timing::{
        enforce_discrete_limits_detailed, parameterize, sampled_over_limits, TimingLimits,
        TimingParams,
    };
    let (robot, reference, cfg) = setup();
    let tcp = robot.frame("tcp").unwrap();
    let p = plan(&robot, tcp, &reference, Method::Optimal, &cfg).unwrap();
    let q: Vec<[f64; 6]> = p
        .trajectory
        .points
        .iter()
        .map(|pt| pt.positions_rad)
        .collect();
    let t: Vec<f64> = p.trajectory.points.iter().map(|pt| pt.t_s).collect();
    let v: Vec<[f64; 6]> = p
        .trajectory
        .points
        .iter()
        .map(|pt| pt.velocities_rad_s.unwrap())
        .collect();
    let lim = TimingLimits {
        max_velocity_rad_s: std::array::from_fn(|j| robot.joints()[j].max_velocity_rad_s),
        max_acceleration_rad_s2: std::array::from_fn(|j| {
            robot.joints()[j].max_acceleration_rad_s2.unwrap()
        }),
    };
    let tp = TimingParams {
        print_speed_mm_s: cfg.common.print_speed_mm_s,
        link_speed_mm_s: cfg.common.link_speed_mm_s,
        velocity_factor: cfg.optimal.velocity_factor,
        acceleration_factor: cfg.optimal.acceleration_factor,
        hold_tolerance: cfg.optimal.speed_hold_tolerance,
        tangential_acceleration_share: 1.0,
    };
    // as the bridge streams it: with the plan's velocities as the cubic's tangents
    let over = sampled_over_limits(&q, &t, Some(&v), &lim, &tp);
    assert!(over.is_empty(), "{over:?}");
    // the velocities matter: the same samples through the parabola tangents the bridge
    // used before session 13 exceed the acceleration limits
    let parabola = sampled_over_limits(&q, &t, None, &lim, &tp);
    assert!(
        parabola.iter().any(|o| o.acceleration && o.ratio > 1.2),
        "{} segments over, worst {:?}",
        parabola.len(),
        parabola.iter().map(|o| o.ratio).fold(0.0, f64::max)
    );
    // the same joint path, profiled with the whole acceleration and then stretched
    let s_mm: Vec<f64> = reference.points.iter().map(|r| r.s_m * 1e3).collect();
    let print: Vec<bool> = reference.points.iter().map(|r| r.print).collect();
    let profiled = parameterize(&q, &s_mm, &print, &lim, &tp);
    let (mut stretched, mut sv) = (profiled.t_s, profiled.velocities_rad_s);
    enforce_discrete_limits_detailed(&q, &mut stretched, &mut sv, &print, &lim, &tp, 400);
    let (new_s, old_s) = (t[t.len() - 1], stretched[stretched.len() - 1]);
    assert!(
        new_s <= old_s,
        "re-profiled {new_s:.2} s, stretched {old_s:.2} s"
    );
}
