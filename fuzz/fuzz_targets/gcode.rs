//! G-code parser and the full G-code import (frames, resampling) must never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use uv_toolpath::{import_bytes, Format, FrameId, ImportParams};

fuzz_target!(|data: &[u8]| {
    let _ = uv_toolpath::gcode::parse_gcode("fuzz.nc", data, [true, true, true]);
    let mut params = ImportParams::default();
    params.resample.enabled = data.first().is_some_and(|b| b & 1 == 1);
    params.resample.step_mm = 25.0;
    if let Err(e) = import_bytes("fuzz.nc", data, Some(Format::Gcode), &params, FrameId::BaseLink) {
        let msg = e.to_string();
        assert!(msg.starts_with("fuzz.nc:") && !msg.contains('\n'), "{msg}");
    }
    let _ = uv_toolpath::detect_format("fuzz", data);
});
