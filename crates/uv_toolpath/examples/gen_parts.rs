//! Writes the parts corpus (`parts/` at the repository root, or OUT_DIR):
//! `cargo run -p uv_toolpath --example gen_parts [-- OUT_DIR]`; with `--outside OUT_DIR`,
//! the parts outside the corpus (`corpus::outside_corpus`) instead.

use std::path::PathBuf;

use uv_toolpath::corpus::{corpus, outside_corpus, part_files, readme};
use uv_toolpath::ImportParams;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let crate_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let params = ImportParams::load(&crate_dir.join("../../params/toolpath.yaml"))?;
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let outside = args.iter().any(|a| a == "--outside");
    args.retain(|a| a != "--outside");
    if let Some(flag) = args.iter().find(|a| a.starts_with("--")) {
        return Err(
            format!("{flag}: unknown option; usage: gen_parts [--outside] [OUT_DIR]").into(),
        );
    }
    let out_dir = match args.as_slice() {
        [dir] => PathBuf::from(dir),
        [] if outside => return Err("--outside needs OUT_DIR (not parts/)".into()),
        [] => crate_dir.join("../../parts"),
        _ => return Err("usage: gen_parts [--outside] [OUT_DIR]".into()),
    };
    let parts = if outside { outside_corpus() } else { corpus() };
    for part in &parts {
        let dir = out_dir.join(part.name);
        std::fs::create_dir_all(&dir)?;
        let files = part_files(part, &params)?;
        for (name, text) in &files.files {
            std::fs::write(dir.join(name), text)?;
        }
        println!(
            "{:<16} {:>6} CL points, {} bytes",
            part.name,
            files.points,
            files.files[0].1.len()
        );
    }
    if !outside {
        // the outside parts are only for the fine-tuning measurement: no README of the corpus
        std::fs::write(out_dir.join("README.md"), readme(&parts))?;
    }
    Ok(())
}
