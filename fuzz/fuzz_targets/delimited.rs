#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use vestib::recording::{read_delimited, DelimitedOptions};

// A generic IMU CSV/TSV: delimiter, header, columns, units and rate all found from it.
fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = read_delimited(Path::new("fuzz.csv"), text, &DelimitedOptions::default());
    }
});
