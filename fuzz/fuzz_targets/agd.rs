#![no_main]
use libfuzzer_sys::fuzz_target;
use vestib::study::devices::read_agd;

// An ActiLife .agd: a SQLite file with settings and data tables.
fuzz_target!(|data: &[u8]| {
    let path = vestib_fuzz::scratch_file("fuzz.agd", data);
    let _ = read_agd(&path);
});
