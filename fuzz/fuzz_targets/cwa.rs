#![no_main]
use libfuzzer_sys::fuzz_target;
use vestib::study::devices::cwa::read_cwa;

// An Axivity .cwa: 512-byte header and data blocks.
fuzz_target!(|data: &[u8]| {
    let path = vestib_fuzz::scratch_file("fuzz.cwa", data);
    let _ = read_cwa(&path);
});
