#![no_main]
use libfuzzer_sys::fuzz_target;
use vestib::recording::read_wav;

// A WAV recording and its JSON sidecar: the input is the sidecar's text, a 0xFF byte,
// then the WAV bytes (without a 0xFF, all of it is the WAV and the sidecar is "{}").
fuzz_target!(|data: &[u8]| {
    let (sidecar, wav) = match data.iter().position(|&b| b == 0xFF) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (&b"{}"[..], data),
    };
    vestib_fuzz::scratch_file("rec.json", sidecar);
    let path = vestib_fuzz::scratch_file("rec.wav", wav);
    let _ = read_wav(&path);
});
