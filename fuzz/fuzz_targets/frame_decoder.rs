#![no_main]
use libfuzzer_sys::fuzz_target;
use vestib_firmware::wire::frame::FrameDecoder;

// The binary serial frame decoder: any byte stream, fed byte by byte.
fuzz_target!(|data: &[u8]| {
    let mut d = FrameDecoder::new();
    for &b in data {
        let _ = d.push(b);
    }
});
