//! The shipped sample part: G-code, CLSF and CSV import to the same TCP frames, the files
//! are what the generator writes, and the part lands where the KR210 reaches it.

#![allow(clippy::unwrap_used, clippy::field_reassign_with_default)]

use std::path::{Path, PathBuf};

use uv_toolpath::windshield::{sample_files, WindshieldSpec};
use uv_toolpath::{import_file, Format, ImportParams, RefFrame, ReferencePath};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}
fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/windshield")
        .join(name)
}
fn params() -> ImportParams {
    ImportParams::load(&repo().join("params/toolpath.yaml")).unwrap()
}

/// Largest position (mm) and rotation (rad) difference between two paths point by point.
fn max_difference(a: &ReferencePath, b: &ReferencePath) -> (f64, f64) {
    assert_eq!(a.points.len(), b.points.len());
    let mut worst = (0.0f64, 0.0f64);
    for (p, q) in a.points.iter().zip(&b.points) {
        assert_eq!(p.print, q.print);
        let d_mm = (p.position_m - q.position_m).norm() * 1e3;
        let r = p.frame_from_tcp.transpose() * q.frame_from_tcp;
        let angle = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
        // acos loses precision near 0: use the skew part instead.
        let skew = nalgebra::Vector3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        );
        let angle = angle.min((skew.norm() / 2.0).asin());
        worst = (worst.0.max(d_mm), worst.1.max(angle));
    }
    worst
}

#[test]
fn params_file_matches_the_documented_defaults() {
    assert_eq!(params(), ImportParams::default());
}

#[test]
fn gcode_clsf_and_csv_give_the_same_frames() {
    let params = params();
    let g = import_file(
        &fixture("windshield.nc"),
        None,
        &params,
        RefFrame::Workpiece,
    )
    .unwrap();
    let c = import_file(
        &fixture("windshield.cls"),
        None,
        &params,
        RefFrame::Workpiece,
    )
    .unwrap();
    let v = import_file(
        &fixture("windshield.csv"),
        None,
        &params,
        RefFrame::Workpiece,
    )
    .unwrap();
    assert_eq!(g.summary.format, Format::Gcode);
    assert_eq!(c.summary.format, Format::Clsf);
    assert_eq!(v.summary.format, Format::Csv);
    assert!(g.summary.warnings.is_empty(), "{:?}", g.summary.warnings);
    assert!(c.summary.warnings.is_empty(), "{:?}", c.summary.warnings);
    assert!(g.reference.points.len() >= 2000);
    let (d_mm, d_rad) = max_difference(&g.reference, &c.reference);
    eprintln!(
        "G-code vs CLSF: max {d_mm:e} mm, {d_rad:e} rad over {} points",
        g.reference.points.len()
    );
    assert!(
        d_mm <= 1e-6 && d_rad <= 1e-6,
        "G-code vs CLSF: {d_mm:e} mm, {d_rad:e} rad"
    );
    let (d_mm, d_rad) = max_difference(&g.reference, &v.reference);
    assert!(
        d_mm <= 1e-6 && d_rad <= 1e-6,
        "G-code vs CSV: {d_mm:e} mm, {d_rad:e} rad"
    );
    // and with resampling on, the same holds
    let mut resampled = params.clone();
    resampled.resample.enabled = true;
    let g = import_file(
        &fixture("windshield.nc"),
        None,
        &resampled,
        RefFrame::BaseLink,
    )
    .unwrap();
    let c = import_file(
        &fixture("windshield.cls"),
        None,
        &resampled,
        RefFrame::BaseLink,
    )
    .unwrap();
    let (d_mm, d_rad) = max_difference(&g.reference, &c.reference);
    assert!(
        d_mm <= 1e-6 && d_rad <= 1e-6,
        "resampled: {d_mm:e} mm, {d_rad:e} rad"
    );
}

#[test]
fn swath_structure_is_kept() {
    let g = import_file(
        &fixture("windshield.nc"),
        None,
        &params(),
        RefFrame::Workpiece,
    )
    .unwrap();
    let s = &g.summary;
    assert_eq!(s.print_runs, 9, "{s}");
    assert_eq!(s.print_points, 9 * 240);
    // every print run goes +x (one-way) and every frame is orthonormal with Z into the part
    for w in g.reference.points.windows(2) {
        let r = w[1].frame_from_tcp;
        assert!((r.transpose() * r - nalgebra::Matrix3::identity()).norm() < 1e-9);
        assert!(r[(2, 2)] < -0.7, "TCP Z must point down into the part");
        if w[1].print {
            assert!(w[1].position_m[0] > w[0].position_m[0]);
            assert!(r[(0, 0)] > 0.7, "X along the +x feed");
        }
    }
}

#[test]
fn shipped_files_are_what_the_generator_writes() {
    let files = sample_files(&WindshieldSpec::default(), &params()).unwrap();
    for (name, text) in [
        ("windshield.nc", &files.gcode),
        ("windshield.cls", &files.clsf),
        ("windshield.csv", &files.csv),
    ] {
        let shipped = std::fs::read_to_string(fixture(name)).unwrap();
        assert!(
            shipped == *text,
            "{name} is stale: run `cargo run -p uv_toolpath --example gen_windshield`"
        );
    }
    let total: usize = files.gcode.len() + files.clsf.len() + files.csv.len();
    assert!(total < 700_000, "{total} bytes");
}

#[test]
fn part_is_placed_in_front_of_the_robot() {
    let g = import_file(
        &fixture("windshield.nc"),
        None,
        &params(),
        RefFrame::BaseLink,
    )
    .unwrap();
    let s = &g.summary;
    // x 1.5..1.9 m, |y| ≤ ~0.35 m (retracts along the tilted normals), z 0.78..1.2 m in base_link
    assert!(s.bbox_min_m[0] > 1.4 && s.bbox_max_m[0] < 2.0, "{s}");
    assert!(s.bbox_min_m[1] > -0.36 && s.bbox_max_m[1] < 0.36, "{s}");
    assert!(s.bbox_min_m[2] > 0.78 && s.bbox_max_m[2] < 1.2, "{s}");
    // TCP print points: wrist centre (0.15 + 0.215 m back along TCP Z) within 2.3 m of axis 2
    let shoulder = nalgebra::Vector3::new(0.33, 0.0, 0.645);
    for p in g.reference.points.iter().filter(|p| p.print) {
        let z = p.frame_from_tcp.column(2).into_owned();
        let wrist = p.position_m - z * (0.152 + 0.215);
        let reach = (wrist - shoulder).norm();
        assert!((0.3..2.3).contains(&reach), "wrist {reach} m from axis 2");
    }
}
