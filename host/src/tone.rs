//! `vestib tone`: a WAV file at a computed cupula resonance, for research on the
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

use crate::cli::ToneArgs;
use crate::commands::CmdResult;
use std::f64::consts::PI;
use std::path::Path;

/// Sample rate of the written tone, Hz.
pub const TONE_RATE_HZ: u32 = 48_000;
/// Fade-in and fade-out length, s.
pub const FADE_S: f64 = 0.02;

/// The frequency of mode `mode` (1-based), or of the result's target mode.
pub fn frequency_from_result(path: &Path, mode: Option<usize>) -> Result<(f64, usize), String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        format!(
            "{}: not JSON ({e}); pass a modes.json from `vestib simulate`",
            path.display()
        )
    })?;
    let modes = v["modes"].as_array().ok_or_else(|| {
        format!(
            "{}: no \"modes\" list; pass the modes.json a cupula scene writes",
            path.display()
        )
    })?;
    let k = match mode {
        Some(k) => k,
        None => v["target_mode"].as_u64().map(|k| k as usize).unwrap_or(1),
    };
    let entry = modes
        .iter()
        .find(|m| m["mode"].as_u64() == Some(k as u64))
        .ok_or_else(|| {
            format!(
                "{}: no mode {k}; the file has modes 1-{}",
                path.display(),
                modes.len()
            )
        })?;
    let f = entry["frequency_hz"]
        .as_f64()
        .ok_or_else(|| format!("{}: mode {k} has no frequency_hz", path.display()))?;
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

pub fn run(a: &ToneArgs) -> CmdResult {
    let (f, label) = match (&a.from, a.frequency_hz) {
        (Some(p), None) => {
            let (f, k) = frequency_from_result(p, a.mode)?;
            (f, format!("mode {k} of {}", p.display()))
        }
        (None, Some(f)) => (f, "--frequency-hz".to_string()),
        (Some(_), Some(_)) => {
            return Err("give either --from RESULT.json or --frequency-hz, not both".into())
        }
        (None, None) => {
            return Err(
                "give --from RESULT.json (a cupula scene's modes.json) or --frequency-hz".into(),
            )
        }
    };
    if !(20.0..=20_000.0).contains(&f) {
        return Err(format!(
            "{f:.3} Hz is outside the audible range 20 Hz - 20 kHz; a WAV tone is not meaningful there"
        ));
    }
    if !(a.seconds.is_finite() && a.seconds > 0.0 && a.seconds <= 3600.0) {
        return Err(format!(
            "--seconds {}: give a duration between 0 and 3600 s",
            a.seconds
        ));
    }
    if !(a.amplitude > 0.0 && a.amplitude <= 1.0) {
        return Err(format!(
            "--amplitude {}: give a fraction of full scale in (0, 1]",
            a.amplitude
        ));
    }
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: TONE_RATE_HZ,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let err = |e: hound::Error| format!("{}: {e}", a.out.display());
    let mut w = hound::WavWriter::create(&a.out, spec).map_err(err)?;
    for s in tone_samples(f, a.seconds, a.amplitude) {
        w.write_sample(s).map_err(err)?;
    }
    w.finalize().map_err(err)?;
    println!(
        "wrote {}: {f:.3} Hz ({label}), {} s, 48 kHz 16-bit mono, peak {:.0} % of full scale \
         (a research tool, not a treatment)",
        a.out.display(),
        a.seconds,
        100.0 * a.amplitude
    );
    Ok(())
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
        let e = frequency_from_result(&p, Some(3)).unwrap_err();
        assert!(e.contains("no mode 3; the file has modes 1-1"), "{e}");
        std::fs::write(&p, "{}").unwrap();
        assert!(frequency_from_result(&p, None)
            .unwrap_err()
            .contains("no \"modes\" list"));
    }
}
