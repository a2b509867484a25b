//! FK and all-solutions IK on the shipped KR210 model.
//! Targets (issue 2): FK ≤ 0.3 µs, IK (8 solutions) ≤ 2 µs per pose; issue 19: both at
//! least as fast as opw_kinematics 0.5.5 in one run (README, "Benchmarks").

use criterion::{criterion_group, criterion_main, Criterion};
// std's black_box, not criterion 0.5's: that one is a volatile read of the whole value,
// byte by byte, which for an ~800-byte IkSolutions cost ~0.4 µs per call by itself. The
// routines below return (), so criterion's own per-iteration black_box costs nothing.
use std::hint::black_box;
use uv_kinematics::{default_robot_params_path, load_robot, IkOptions, OpwSolver};

fn bench(c: &mut Criterion) {
    let robot = load_robot(default_robot_params_path()).expect("robot params");
    let tcp = robot.frame("tcp").expect("tcp frame");
    let q_rad = [10.0f64, -80.0, 100.0, 20.0, 45.0, -30.0].map(f64::to_radians);
    let target = robot.fk(&q_rad, tcp);
    let ik = OpwSolver::from_robot(&robot).expect("opw robot");
    let opts = IkOptions::default();
    assert_eq!(
        ik.solve(&robot, tcp, &target, &opts)
            .map(|s| s.len())
            .unwrap_or(0),
        8
    );

    c.bench_function("fk_tcp", |b| {
        b.iter(|| {
            black_box(robot.fk(black_box(&q_rad), tcp));
        })
    });
    c.bench_function("jacobian_tcp", |b| {
        b.iter(|| {
            black_box(robot.jacobian(black_box(&q_rad), tcp));
        })
    });
    // the result is looked at through a reference: black_box(value) would copy the
    // ~0.7 kB result once more per call, a cost of the harness (opw_kinematics' side of
    // the comparison in the README reads its result the same way)
    c.bench_function("ik_all_8_solutions", |b| {
        b.iter(|| {
            let solutions = ik.solve(&robot, tcp, black_box(&target), &opts);
            black_box(&solutions);
        })
    });
    // link 6's pose (the flange's up to a constant offset), as opw_kinematics' `inverse`
    // takes the flange's: no tool frame to take off
    let link6_target = robot.fk(&q_rad, robot.frame("link_6").expect("link_6 frame"));
    c.bench_function("ik_all_8_solutions_link6", |b| {
        b.iter(|| {
            let solutions = ik.solve_link6(black_box(&link6_target), &opts);
            black_box(&solutions);
        })
    });
    c.bench_function("ik_within_limits_with_turns", |b| {
        b.iter(|| {
            let _ = black_box(ik.solve_within_limits(&robot, tcp, black_box(&target), &opts));
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
