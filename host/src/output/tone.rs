//! A WAV tone at a computed cupula resonance (`vestib tone`), for research on the
//! thesis' hypothesis (Santos 2019, Contributions IV-V) that sound at the cupula's
//! target mode might help dislodge otoconia attached to it (cupulolithiasis). A research
//! tool for laboratory and model experiments, not a treatment: it has not been tested on
//! people, and sound pressure at the ear is not controlled by a WAV file.
//!
//! The frequency comes from a modal result (`vestib simulate` of a cupula scene writes
//! `modes.json`: `{"modes": [{"mode": 1, "frequency_hz": ...}, ...], "target_mode": k}`)
//! or from `--frequency-hz`. The tone: a sine, 16-bit PCM mono at 48 kHz, peak
//! amplitude `--amplitude` of full scale, with 20 ms raised-cosine fades so it starts
//! and ends without clicks.

use super::OutputError;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// Sample rate of the written tone, Hz.
pub const TONE_RATE_HZ: u32 = 48_000;
/// Fade-in and fade-out length, s.
pub const FADE_S: f64 = 0.02;

/// Why the frequency could not be taken from a modes file.
#[derive(Debug, thiserror::Error)]
pub enum ModesFileError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not JSON.
    #[error("{}: not JSON ({message}); pass a modes.json from `vestib simulate`", path.display())]
    NotJson {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// No `modes` list.
    #[error("{}: no \"modes\" list; pass the modes.json a cupula scene writes", path.display())]
    NoModes {
        /// The file.
        path: PathBuf,
    },
    /// The mode asked for is not in the file.
    #[error("{}: no mode {mode}; the file has modes 1-{count}", path.display())]
    NoMode {
        /// The file.
        path: PathBuf,
        /// The mode asked for.
        mode: usize,
        /// Modes in the file.
        count: usize,
    },
    /// No mode is audible.
    #[error("{}: no mode at or above {AUDIBLE_MIN_HZ} Hz; pass --mode N or --frequency-hz", path.display())]
    NoAudibleMode {
        /// The modes file.
        path: PathBuf,
    },
    /// The mode has no frequency.
    #[error("{}: mode {mode} has no frequency_hz", path.display())]
    NoFrequency {
        /// The file.
        path: PathBuf,
        /// The mode.
        mode: usize,
    },
}

/// The lowest audible frequency, Hz.
pub const AUDIBLE_MIN_HZ: f64 = 20.0;

/// The frequency of mode `mode` (1-based), or of the first audible mode (the lowest
/// mode at or above [`AUDIBLE_MIN_HZ`]), in a `modes.json` that `vestib simulate` of a
/// cupula scene wrote ([`super::modal::write_modes_json`]): `(Hz, mode)`.
pub fn frequency_from_result(
    path: &Path,
    mode: Option<usize>,
) -> Result<(f64, usize), ModesFileError> {
    let p = || path.to_path_buf();
    let text = std::fs::read_to_string(path)
        .map_err(|source| ModesFileError::Read { path: p(), source })?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| ModesFileError::NotJson {
            path: p(),
            message: e.to_string(),
        })?;
    let modes = v["modes"]
        .as_array()
        .ok_or_else(|| ModesFileError::NoModes { path: p() })?;
    let k = match mode {
        Some(k) => k,
        None => {
            let mut audible: Vec<(u64, f64)> = modes
                .iter()
                .filter_map(|m| Some((m["mode"].as_u64()?, m["frequency_hz"].as_f64()?)))
                .filter(|(_, f)| *f >= AUDIBLE_MIN_HZ)
                .collect();
            audible.sort_by_key(|(k, _)| *k);
            let (k, _) = audible
                .first()
                .ok_or_else(|| ModesFileError::NoAudibleMode { path: p() })?;
            *k as usize
        }
    };
    let entry = modes
        .iter()
        .find(|m| m["mode"].as_u64() == Some(k as u64))
        .ok_or_else(|| ModesFileError::NoMode {
            path: p(),
            mode: k,
            count: modes.len(),
        })?;
    let f = entry["frequency_hz"]
        .as_f64()
        .ok_or_else(|| ModesFileError::NoFrequency { path: p(), mode: k })?;
    Ok((f, k))
}

/// The tone's samples: a sine of `f_hz` for `seconds`, peak `amplitude` (0-1), with
/// raised-cosine fades.
pub fn tone_samples(f_hz: f64, seconds: f64, amplitude: f64) -> Vec<i16> {
    let n = (seconds * TONE_RATE_HZ as f64).round() as usize;
    let fade = ((FADE_S * TONE_RATE_HZ as f64) as usize).min(n / 2).max(1);
    (0..n)
        .map(|i| {
            let t = i as f64 / TONE_RATE_HZ as f64;
            let edge = i.min(n - 1 - i);
            let g = if edge < fade {
                0.5 - 0.5 * (PI * edge as f64 / fade as f64).cos()
            } else {
                1.0
            };
            (amplitude * g * (2.0 * PI * f_hz * t).sin() * i16::MAX as f64).round() as i16
        })
        .collect()
}

/// Writes the tone of [`tone_samples`] to `path`: 16-bit PCM mono at
/// [`TONE_RATE_HZ`].
pub fn write_tone_wav(
    path: &Path,
    f_hz: f64,
    seconds: f64,
    amplitude: f64,
) -> Result<(), OutputError> {
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: TONE_RATE_HZ,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let err = |e: hound::Error| OutputError::Write {
        path: path.to_path_buf(),
        source: match e {
            hound::Error::IoError(io) => io,
            other => std::io::Error::other(other.to_string()),
        },
    };
    let mut w = hound::WavWriter::create(path, spec).map_err(err)?;
    for s in tone_samples(f_hz, seconds, amplitude) {
        w.write_sample(s).map_err(err)?;
    }
    w.finalize().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tone_has_the_frequency_and_fades() {
        let f = 52.0;
        let s = tone_samples(f, 1.0, 0.5);
        assert_eq!(s.len(), 48_000);
        assert_eq!((s[0], *s.last().unwrap()), (0, 0));
        // Zero crossings (upward) in the steady part: one per period.
        let up = s[2000..46_000]
            .windows(2)
            .filter(|w| w[0] < 0 && w[1] >= 0)
            .count();
        let expected = f * 44_000.0 / 48_000.0;
        assert!((up as f64 - expected).abs() <= 1.0, "{up} vs {expected}");
        let peak = s.iter().map(|v| v.unsigned_abs()).max().unwrap();
        assert!((peak as f64 - 0.5 * 32767.0).abs() < 2.0, "{peak}");
    }

    #[test]
    fn result_file_errors_are_clear() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.json");
        std::fs::write(
            &p,
            r#"{"modes": [{"mode": 1, "frequency_hz": 52.5}], "target_mode": 1}"#,
        )
        .unwrap();
        assert_eq!(frequency_from_result(&p, None).unwrap(), (52.5, 1));
        let e = frequency_from_result(&p, Some(3)).unwrap_err().to_string();
        assert!(e.contains("no mode 3; the file has modes 1-1"), "{e}");
        std::fs::write(&p, "{}").unwrap();
        assert!(frequency_from_result(&p, None)
            .unwrap_err()
            .to_string()
            .contains("no \"modes\" list"));
    }
}
