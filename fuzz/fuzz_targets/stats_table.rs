#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use vestib::study::analysis::{describe_columns, spearman_pairs};
use vestib::table::Table;

// The statistics commands' table: parsed, every numeric column described, and the first
// column's Spearman correlation with each of the others.
fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(t) = Table::parse(Path::new("fuzz.csv"), text) else {
        return;
    };
    let _ = describe_columns(&t, &[]);
    if let Some((y, xs)) = t.headers.split_first() {
        let _ = spearman_pairs(&t, xs, y, Some(20), 1);
    }
});
