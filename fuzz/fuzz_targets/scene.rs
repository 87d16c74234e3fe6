#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use vestib_sim::scene::SceneFile;

// Scene TOML, parsed and built (canal, free-vibration and SPH scenes) with the limits
// that refuse impossible runs before anything is allocated.
fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = SceneFile::from_toml(text, Path::new("/nonexistent/fuzz.toml"));
    }
});
