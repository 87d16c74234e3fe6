//! `vestib tone`: a WAV tone at a computed cupula resonance (a research tool, not a
//! treatment).

use super::CmdResult;
use std::path::PathBuf;
use vestib::output::tone::{frequency_from_result, write_tone_wav};

/// Where the frequency comes from.
#[derive(Clone, Debug)]
pub enum ToneFrequency {
    /// A mode of a cupula scene's `modes.json` (its target mode when `None`).
    Mode {
        /// The modes file.
        from: PathBuf,
        /// The mode, from 1.
        mode: Option<usize>,
    },
    /// The frequency itself, Hz.
    Hz(f64),
}

/// What `vestib tone` was asked (validated: duration and amplitude in range).
#[derive(Clone, Debug)]
pub struct Tone {
    /// The frequency.
    pub frequency: ToneFrequency,
    /// Duration, s.
    pub seconds: f64,
    /// Peak amplitude, fraction of full scale.
    pub amplitude: f64,
    /// The WAV file.
    pub out: PathBuf,
}

/// The frequency, checked audible; the WAV; a line saying what was written.
pub fn run(a: &Tone) -> CmdResult {
    let (f, label) = match &a.frequency {
        ToneFrequency::Mode { from, mode } => {
            let (f, k) = frequency_from_result(from, *mode).map_err(|e| e.to_string())?;
            let why = if mode.is_none() {
                ", the first audible one (>= 20 Hz)"
            } else {
                ""
            };
            (f, format!("mode {k} of {}{why}", from.display()))
        }
        ToneFrequency::Hz(f) => (*f, "--frequency-hz".to_string()),
    };
    if !(20.0..=20_000.0).contains(&f) {
        return Err(format!(
            "{f:.3} Hz is outside the audible range 20 Hz - 20 kHz; a WAV tone is not meaningful there"
        ));
    }
    write_tone_wav(&a.out, f, a.seconds, a.amplitude).map_err(|e| e.to_string())?;
    println!(
        "wrote {}: {f:.3} Hz ({label}), {} s, 48 kHz 16-bit mono, peak {:.0} % of full scale \
         (a research tool, not a treatment)",
        a.out.display(),
        a.seconds,
        100.0 * a.amplitude
    );
    Ok(())
}
