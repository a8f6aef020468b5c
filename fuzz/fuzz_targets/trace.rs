//! Trace JSON: parse under small caps, then replay what parses.
#![no_main]
use libfuzzer_sys::fuzz_target;
#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let dir = std::env::temp_dir();
    if let Ok(trace) = protok_cli::trace::Trace::parse_with_limits(text, &dir, &common::LIMITS) {
        let _ = trace.render(common::device());
    }
});
