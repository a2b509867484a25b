//! Parse speed (target ≥ 50 MB/s for G-code and CLSF) and the import of a ~300 KB program
//! (target ≤ 10 ms for parse + convert). Inputs: the sample windshield posted with a
//! 1 mm point step.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use uv_toolpath::clsf::parse_clsf;
use uv_toolpath::gcode::parse_gcode;
use uv_toolpath::windshield::{sample_files, WindshieldSpec};
use uv_toolpath::{import_bytes, Format, ImportParams, RefFrame};

fn inputs() -> (ImportParams, String, String) {
    let params = ImportParams::default();
    let spec = WindshieldSpec {
        point_step_mm: 1.1,
        ..WindshieldSpec::default()
    };
    let files = sample_files(&spec, &params).expect("the default machine is a BC machine");
    (params, files.gcode, files.clsf)
}

fn parse(c: &mut Criterion) {
    let (params, gcode, clsf) = inputs();
    eprintln!(
        "inputs: G-code {} bytes, CLSF {} bytes",
        gcode.len(),
        clsf.len()
    );
    let mut g = c.benchmark_group("parse");
    g.throughput(Throughput::Bytes(gcode.len() as u64));
    g.bench_function("gcode", |b| {
        b.iter(|| parse_gcode("bench.nc", black_box(gcode.as_bytes()), [false, true, true]))
    });
    g.throughput(Throughput::Bytes(clsf.len() as u64));
    g.bench_function("clsf", |b| {
        b.iter(|| parse_clsf("bench.cls", black_box(clsf.as_bytes())))
    });
    g.finish();

    let mut g = c.benchmark_group("import");
    let mut resampled = params.clone();
    resampled.resample.enabled = true;
    for (name, text, format) in [
        ("gcode", &gcode, Format::Gcode),
        ("clsf", &clsf, Format::Clsf),
    ] {
        g.throughput(Throughput::Bytes(text.len() as u64));
        g.bench_function(format!("{name}_{}kB", text.len() / 1000), |b| {
            b.iter(|| {
                import_bytes(
                    "bench",
                    black_box(text.as_bytes()),
                    None,
                    &params,
                    RefFrame::BaseLink,
                )
            })
        });
        g.bench_function(
            format!("{name}_{}kB_resampled_1mm", text.len() / 1000),
            |b| {
                b.iter(|| {
                    import_bytes(
                        "bench",
                        black_box(text.as_bytes()),
                        Some(format),
                        &resampled,
                        RefFrame::BaseLink,
                    )
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, parse);
criterion_main!(benches);
