#![no_main]
use libfuzzer_sys::fuzz_target;
use vestib::study::dhi::{score_str, Scale, SeverityBands};

// A Dizziness Handicap Inventory answers table, on both answer scales.
fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let bands = SeverityBands::default();
        let _ = score_str(text, "fuzz.csv", Scale::Original, &bands);
        let _ = score_str(text, "fuzz.csv", Scale::Pt5, &bands);
    }
});
