//! Import the sample windshield (uv_toolpath fixture) into `ref.json` and plan MOVE on it,
//! printing the point spacing: `cargo run -p uv_rl --release --example windshield_ref -- OUT_DIR`.
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "/tmp/ws".into()));
    std::fs::create_dir_all(&out)?;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let params = uv_toolpath::ImportParams::load(&root.join("params/toolpath.yaml"))?;
    let imp = uv_toolpath::import_file(
        &root.join("crates/uv_toolpath/tests/fixtures/windshield/windshield.nc"),
        None,
        &params,
        uv_toolpath::RefFrame::Workpiece,
    )?;
    let r = &imp.reference;
    r.save(&out.join("ref.json"))?;
    let ds: Vec<f64> = r
        .points
        .windows(2)
        .map(|w| (w[1].s_m - w[0].s_m) * 1000.0)
        .collect();
    let mut sorted = ds.clone();
    sorted.sort_by(f64::total_cmp);
    println!(
        "points {} length {:.1} mm, ds min {:.3} median {:.3} max {:.3} mm, print {}",
        r.points.len(),
        r.points.last().map(|p| p.s_m * 1000.0).unwrap_or(0.0),
        sorted[0],
        sorted[sorted.len() / 2],
        sorted[sorted.len() - 1],
        r.points.iter().filter(|p| p.print).count()
    );
    let big: Vec<(usize, f64)> = ds
        .iter()
        .copied()
        .enumerate()
        .filter(|(_, d)| *d > 3.0)
        .take(20)
        .collect();
    println!("ds > 3 mm: {big:?}");
    Ok(())
}
