//! CLSF parser, the CSV parser and the full CLSF import must never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use uv_toolpath::{import_bytes, Format, FrameId, ImportParams};

fuzz_target!(|data: &[u8]| {
    let _ = uv_toolpath::clsf::parse_clsf("fuzz.cls", data);
    let _ = uv_toolpath::csv::parse_csv("fuzz.csv", data);
    let mut params = ImportParams::default();
    params.resample.enabled = data.first().is_some_and(|b| b & 1 == 1);
    params.resample.step_mm = 25.0;
    if let Err(e) = import_bytes("fuzz.cls", data, Some(Format::Clsf), &params, FrameId::Workpiece) {
        let msg = e.to_string();
        assert!(msg.starts_with("fuzz.cls:") && !msg.contains('\n'), "{msg}");
    }
});
