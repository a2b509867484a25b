//! Planning the shipped windshield part (6,953 reference points) with the print-grade
//! planner and MOVE, and every part of the corpus (`parts/`, default placement) with the
//! print-grade planner. GA/PSO are timed by `uv_print demo` with their budgets from
//! params/planner.yaml.

use criterion::{criterion_group, criterion_main, Criterion};
use std::path::Path;
use uv_kinematics::{default_robot_params_path, load_robot};
use uv_planning::{plan, Method, PlannerConfig};
use uv_toolpath::{import_file, ImportParams, RefFrame};

fn bench(c: &mut Criterion) {
    let robot = load_robot(default_robot_params_path()).expect("robot params");
    let tcp = robot.frame("tcp").expect("tcp frame");
    let cnc = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../uv_toolpath/tests/fixtures/windshield/windshield.nc");
    let reference = import_file(&cnc, None, &ImportParams::default(), RefFrame::BaseLink)
        .expect("shipped windshield imports")
        .reference;
    let cfg =
        PlannerConfig::from_yaml_file(&PlannerConfig::default_path()).expect("planner params");
    let mut group = c.benchmark_group("windshield");
    group.sample_size(10);
    group.bench_function("optimal", |b| {
        b.iter(|| plan(&robot, tcp, &reference, Method::Optimal, &cfg))
    });
    group.bench_function("move", |b| {
        b.iter(|| plan(&robot, tcp, &reference, Method::Move, &cfg))
    });
    group.finish();
    let mut group = c.benchmark_group("parts_optimal");
    group.sample_size(10);
    let parts = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../parts");
    for part in uv_toolpath::corpus::corpus() {
        let dir = parts.join(part.name);
        let program = dir.join(format!("{}.{}", part.name, part.file.extension()));
        let params = ImportParams::load(&dir.join("toolpath.yaml")).expect("part params");
        let reference = import_file(&program, None, &params, RefFrame::BaseLink)
            .expect("corpus part imports")
            .reference;
        group.bench_function(part.name, |b| {
            b.iter(|| plan(&robot, tcp, &reference, Method::Optimal, &cfg))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
