#![no_main]
use libfuzzer_sys::fuzz_target;
use vestib_firmware::wire::csv_line::CsvLineParser;

// The serial CSV line parser, fed byte by byte with the firmware's line capacity.
fuzz_target!(|data: &[u8]| {
    let mut p = CsvLineParser::<128>::new();
    for &b in data {
        let _ = p.push(b);
    }
});
