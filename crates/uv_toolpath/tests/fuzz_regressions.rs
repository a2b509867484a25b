//! Replays every input in `fuzz/regressions/` (crashers the fuzzers once found, plus
//! seeds) through the parsers and the import: none may panic, errors must be one line
//! naming the file.

#![allow(clippy::unwrap_used, clippy::field_reassign_with_default)]

use std::path::Path;

use uv_toolpath::{import_bytes, Format, ImportParams, RefFrame};

#[test]
fn fuzz_regressions_do_not_panic() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return;
    };
    let mut params = ImportParams::default();
    params.resample.enabled = true;
    params.resample.step_mm = 25.0;
    for entry in entries.flatten() {
        let bytes = std::fs::read(entry.path()).unwrap();
        for format in [
            None,
            Some(Format::Gcode),
            Some(Format::Clsf),
            Some(Format::Csv),
        ] {
            if let Err(e) = import_bytes("r", &bytes, format, &params, RefFrame::BaseLink) {
                let msg = e.to_string();
                assert!(
                    msg.starts_with("r:") && !msg.contains('\n'),
                    "{}: {msg}",
                    entry.path().display()
                );
            }
        }
    }
}
