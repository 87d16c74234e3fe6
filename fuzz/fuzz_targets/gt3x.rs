#![no_main]
use libfuzzer_sys::fuzz_target;
use vestib::study::devices::read_gt3x;

// An ActiGraph .gt3x: a zip holding info.txt and log.bin (or activity.bin).
fuzz_target!(|data: &[u8]| {
    let path = vestib_fuzz::scratch_file("fuzz.gt3x", data);
    let _ = read_gt3x(&path);
});
