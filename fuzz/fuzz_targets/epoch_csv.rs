#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use vestib::study::devices::{actilife_raw, counts_csv, epoch_csv};

// ActiLife's CSV exports: epoch (counts) files with their 10-line header, RAW files, and
// plain count tables; the same text through each text reader.
fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let p = Path::new("fuzz.csv");
        let _ = epoch_csv::read_epoch_csv_text(p, text);
        let _ = counts_csv::read_counts_csv_text(p, text);
        let _ = actilife_raw::read_actilife_raw_text(p, text, None);
    }
});
