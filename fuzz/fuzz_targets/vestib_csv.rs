#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use vestib::recording::{read_vestib_csv, DelimitedOptions};

// vestib's own recording CSV (the '# vestib' header, metadata lines, fixed columns).
fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = read_vestib_csv(Path::new("fuzz.csv"), text, &DelimitedOptions::default());
    }
});
