//! Writes the sample part's print path: `tests/fixtures/windshield/windshield.{nc,cls,csv}`.
//!
//! `cargo run -p uv_toolpath --example gen_windshield [-- OUT_DIR]`; the machine, swath
//! width and overlap come from `params/toolpath.yaml`.

use std::path::PathBuf;

use uv_toolpath::windshield::{sample_files, WindshieldSpec};
use uv_toolpath::ImportParams;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let crate_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let params = ImportParams::load(&crate_dir.join("../../params/toolpath.yaml"))?;
    let out_dir = std::env::args().nth(1).map_or_else(
        || crate_dir.join("tests/fixtures/windshield"),
        PathBuf::from,
    );
    std::fs::create_dir_all(&out_dir)?;
    let files = sample_files(&WindshieldSpec::default(), &params)?;
    for (name, text) in [
        ("windshield.nc", &files.gcode),
        ("windshield.cls", &files.clsf),
        ("windshield.csv", &files.csv),
    ] {
        let path = out_dir.join(name);
        std::fs::write(&path, text)?;
        println!("wrote {} ({} bytes)", path.display(), text.len());
    }
    println!("{} swaths, {} CL points", files.swaths, files.points);
    Ok(())
}
