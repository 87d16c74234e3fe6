//! WAV recordings: one channel per sensor axis at the sensor rate, with a JSON sidecar
//! (`<name>.json` or `<name>.wav.json`) that says what the channels are.
//!
//! ```json
//! {
//!   "acc_unit": "V",
//!   "acc_channels": [0, 1, 2],
//!   "gyro_channels": [3, 4, 5],
//!   "gyro_unit": "deg/s",
//!   "scale": [1, 1, 1, 1, 1, 1],
//!   "acc_offset": [1.5, 1.5, 1.5],
//!   "acc_sensitivity": [0.3, 0.3, 0.3],
//!   "acc_full_scale": [0, 3],
//!   "placement": "+x,+y,+z",
//!   "pivot_radius_m": 0.2,
//!   "t0_s": 0.0
//! }
//! ```
//!
//! A value is `sample * scale[channel]` in `acc_unit` / `gyro_unit`. Without `scale`,
//! float samples are already in those units and integer samples are raw ADC counts.
//! Every channel must be listed in `acc_channels`, `gyro_channels` or
//! `ignored_channels`, so that no data is dropped silently.

use super::{check_timing, ReadError, Recording, RecordingMeta, SkippedRecord};
use serde::{Deserialize, Serialize};
use std::ffi::OsString;
use std::io;
use std::path::{Path, PathBuf};
use vestib_firmware::{AccUnit, AxisRemap, GyroUnit};

/// The JSON sidecar of a WAV recording. Unknown keys are an error, so that a misspelt
/// key is not silently ignored.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WavSidecar {
    /// Unit of the accelerometer values (after `scale`): `V`, `counts`, `g`, `m/s2`.
    /// May be left out for integer samples without `scale` (raw counts).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acc_unit: Option<String>,
    /// 0-based channels of accelerometer x, y, z. Default `[0, 1, 2]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acc_channels: Option<[usize; 3]>,
    /// 0-based channels of gyroscope x, y, z, when there is a gyroscope.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyro_channels: Option<[usize; 3]>,
    /// Unit of the gyroscope values (after `scale`): `deg/s` or `rad/s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyro_unit: Option<String>,
    /// 0-based channels that hold something else (a trigger, audio) and are not read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ignored_channels: Option<Vec<usize>>,
    /// Per channel: value = sample * scale (e.g. V per count). One entry per channel.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<Vec<f64>>,
    /// Raw reading at 0 g per sensor axis, acc unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acc_offset: Option<[f64; 3]>,
    /// Raw change per g per sensor axis, acc unit per g.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acc_sensitivity: Option<[f64; 3]>,
    /// Raw full-scale limits `[low, high]`, acc unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acc_full_scale: Option<[f64; 2]>,
    /// Sensor axes -> head frame, `+x,-z,+y` style.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub placement: Option<String>,
    /// Pivot-to-sensor radius, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pivot_radius_m: Option<f64>,
    /// Time of the first sample, s. Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t0_s: Option<f64>,
    /// Other metadata as `[key, value]` pairs, in order ([`RecordingMeta::extra`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extra: Option<Vec<(String, String)>>,
}

/// Shown when the sidecar is missing or wrong.
const MINIMAL_EXAMPLE: &str = r#"{"acc_unit": "V", "acc_channels": [0, 1, 2]}"#;
const KEYS: &str = "acc_unit, acc_channels, gyro_channels, gyro_unit, ignored_channels, \
                    scale, acc_offset, acc_sensitivity, acc_full_scale, placement, \
                    pivot_radius_m, t0_s, extra";

/// The sidecar file names looked for, in order: `<stem>.json`, `<name>.wav.json`.
fn sidecar_candidates(path: &Path) -> Vec<PathBuf> {
    let a = path.with_extension("json");
    let mut b = OsString::from(path.as_os_str());
    b.push(".json");
    let b = PathBuf::from(b);
    if a == b || a == path {
        vec![b]
    } else {
        vec![a, b]
    }
}

fn read_sidecar(path: &Path) -> Result<(PathBuf, WavSidecar), ReadError> {
    let candidates = sidecar_candidates(path);
    let found: Vec<&PathBuf> = candidates.iter().filter(|p| p.is_file()).collect();
    let names = candidates
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(" and ");
    let sidecar = match found.as_slice() {
        [one] => (*one).clone(),
        [] => {
            return Err(ReadError::new(
                path,
                format!("no sidecar JSON saying what the channels are: looked for {names}"),
            )
            .hint(format!(
                "create {} with at least the unit and channels, e.g. {MINIMAL_EXAMPLE}",
                candidates[0].display()
            )))
        }
        _ => {
            return Err(ReadError::new(
                path,
                format!("two sidecars found, {names}: cannot tell which one applies"),
            )
            .hint("delete or rename the one that does not belong to this recording"))
        }
    };
    let text = std::fs::read_to_string(&sidecar).map_err(|e| {
        ReadError::new(&sidecar, format!("cannot read the sidecar: {e}"))
            .hint("check that it is a readable UTF-8 text file")
    })?;
    let parsed: WavSidecar = serde_json::from_str(&text).map_err(|e| {
        // serde_json ends its message with the position, which ReadError shows itself.
        let full = e.to_string();
        let position = format!(" at line {} column {}", e.line(), e.column());
        let what = full.strip_suffix(&position).unwrap_or(&full);
        let err = ReadError::new(&sidecar, format!("the sidecar is not valid: {what}"))
            .hint(format!("the keys are: {KEYS}; e.g. {MINIMAL_EXAMPLE}"));
        if e.line() > 0 {
            err.at_line(e.line()).at_column(e.column())
        } else {
            err
        }
    })?;
    Ok((sidecar, parsed))
}

/// How channels map onto the recording.
struct Channels {
    count: usize,
    acc: [usize; 3],
    gyro: Option<[usize; 3]>,
    /// Per channel.
    scale: Vec<f64>,
}

fn channels(
    wav: &Path,
    sidecar_path: &Path,
    sc: &WavSidecar,
    count: usize,
) -> Result<Channels, ReadError> {
    let err = |m: String| ReadError::new(sidecar_path, m);
    let acc = sc.acc_channels.unwrap_or([0, 1, 2]);
    let ignored = sc.ignored_channels.clone().unwrap_or_default();
    let lists: [(&str, &[usize]); 3] = [
        ("acc_channels", &acc),
        (
            "gyro_channels",
            sc.gyro_channels.as_ref().map_or(&[][..], |g| &g[..]),
        ),
        ("ignored_channels", &ignored),
    ];
    let mut owner: Vec<Option<&str>> = vec![None; count];
    for (key, list) in lists {
        for &c in list {
            let Some(slot) = owner.get_mut(c) else {
                return Err(err(format!(
                    "`{key}` names channel {c}, but {} has {count} channel(s), numbered 0 to {}",
                    wav.display(),
                    count.saturating_sub(1)
                ))
                .hint("channels are numbered from 0; fix the sidecar to match the file"));
            };
            if let Some(other) = slot {
                let m = if *other == key {
                    format!("channel {c} appears twice in `{key}`")
                } else {
                    format!("channel {c} is in both `{other}` and `{key}`")
                };
                return Err(err(m).hint("each channel holds one axis"));
            }
            *slot = Some(key);
        }
    }
    if let Some(c) = owner.iter().position(Option::is_none) {
        return Err(err(format!(
            "channel {c} of the {count} channels in {} is not listed in the sidecar",
            wav.display()
        ))
        .hint("list it in `gyro_channels` (with the others), or in `ignored_channels`"));
    }
    let scale = match &sc.scale {
        None => vec![1.0; count],
        Some(s) if s.len() != count => {
            return Err(err(format!(
                "`scale` has {} entries but {} has {count} channels",
                s.len(),
                wav.display()
            ))
            .hint("give one scale per channel, in channel order"))
        }
        Some(s) if s.iter().any(|v| !v.is_finite()) => {
            return Err(err("`scale` entries must be finite numbers".into()))
        }
        Some(s) => s.clone(),
    };
    Ok(Channels {
        count,
        acc,
        gyro: sc.gyro_channels,
        scale,
    })
}

/// The units the values are in, from the sidecar and the sample format.
fn units(
    sidecar_path: &Path,
    sc: &WavSidecar,
    integer: bool,
) -> Result<(AccUnit, Option<GyroUnit>), ReadError> {
    let err = |m: String| ReadError::new(sidecar_path, m);
    let raw_counts = integer && sc.scale.is_none();
    let acc = match sc.acc_unit.as_deref() {
        None if raw_counts => AccUnit::AdcCounts,
        None => {
            let why = if integer {
                "sample * scale is in acc_unit"
            } else {
                "float samples are in acc_unit"
            };
            return Err(err(format!("`acc_unit` is missing: {why}"))
                .hint(format!("add \"acc_unit\": one of {}", AccUnit::CHOICES)));
        }
        Some(text) => AccUnit::parse(text).ok_or_else(|| {
            err(format!(
                "`acc_unit` \"{text}\" is not one of {}",
                AccUnit::CHOICES
            ))
            .hint(format!("use one of {}", AccUnit::CHOICES))
        })?,
    };
    if raw_counts && acc != AccUnit::AdcCounts {
        return Err(err(format!(
            "integer samples without `scale` are raw ADC counts, but `acc_unit` is {}",
            acc.name()
        ))
        .hint("add `scale` (acc unit per count, per channel) or set \"acc_unit\": \"counts\""));
    }
    let gyro = match (sc.gyro_channels, sc.gyro_unit.as_deref()) {
        (None, _) => None,
        (Some(_), None) => {
            return Err(
                err("`gyro_channels` are given but `gyro_unit` is missing".into())
                    .hint(format!("add \"gyro_unit\": one of {}", GyroUnit::CHOICES)),
            )
        }
        (Some(_), Some(_)) if raw_counts => {
            return Err(err(
                "integer gyroscope samples need `scale` to be in deg/s or rad/s".into(),
            )
            .hint("add `scale` (gyro unit per count for the gyro channels)"))
        }
        (Some(_), Some(text)) => Some(GyroUnit::parse(text).ok_or_else(|| {
            err(format!(
                "`gyro_unit` \"{text}\" is not one of {}",
                GyroUnit::CHOICES
            ))
            .hint(format!("use one of {}", GyroUnit::CHOICES))
        })?),
    };
    Ok((acc, gyro))
}

/// Metadata from the sidecar, checked.
fn sidecar_meta(sidecar_path: &Path, sc: &WavSidecar) -> Result<RecordingMeta, ReadError> {
    let err = |m: String| ReadError::new(sidecar_path, m);
    if let Some(o) = sc.acc_offset {
        if o.iter().any(|v| !v.is_finite()) {
            return Err(err("`acc_offset` must be three finite numbers".into()));
        }
    }
    if let Some(s) = sc.acc_sensitivity {
        if s.iter().any(|v| !v.is_finite() || *v == 0.0) {
            return Err(err(
                "`acc_sensitivity` must be three non-zero numbers (raw units per g)".into(),
            ));
        }
    }
    if let Some([lo, hi]) = sc.acc_full_scale {
        if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
            return Err(err(
                "`acc_full_scale` must be [low, high] with low < high".into()
            ));
        }
    }
    if let Some(p) = &sc.placement {
        AxisRemap::parse(p).map_err(|e| err(format!("`placement` \"{p}\" is not valid: {e}")))?;
    }
    if let Some(r) = sc.pivot_radius_m {
        if !(r.is_finite() && r > 0.0) {
            return Err(err(
                "`pivot_radius_m` must be a positive number of metres".into()
            ));
        }
    }
    Ok(RecordingMeta {
        acc_offset: sc.acc_offset,
        acc_sensitivity: sc.acc_sensitivity,
        acc_full_scale: sc.acc_full_scale.map(|[lo, hi]| (lo, hi)),
        placement: sc.placement.clone(),
        pivot_radius_m: sc.pivot_radius_m,
        extra: sc.extra.clone().unwrap_or_default(),
        ..RecordingMeta::default()
    })
}

/// Samples as read: complete frames, and the 1-based frame where the data broke off.
struct Frames {
    acc: Vec<[f64; 3]>,
    gyro: Option<Vec<[f64; 3]>>,
    truncated_at: Option<(usize, String)>,
}

fn read_frames<R, S>(
    wav: &Path,
    reader: &mut hound::WavReader<R>,
    ch: &Channels,
) -> Result<Frames, ReadError>
where
    R: io::Read,
    S: hound::Sample + Into<f64>,
{
    // The data chunk's header states the frame count; a damaged one can claim gigabytes,
    // so room is made for no more frames than the file's bytes can hold.
    let spec = reader.spec();
    let frame_bytes = u64::from(spec.channels) * u64::from(spec.bits_per_sample).div_ceil(8);
    let file_bytes = std::fs::metadata(wav).map_or(0, |m| m.len());
    let frames = u64::from(reader.duration()).min(file_bytes / frame_bytes.max(1)) as usize;
    let mut out = Frames {
        acc: Vec::with_capacity(frames),
        gyro: ch.gyro.map(|_| Vec::with_capacity(frames)),
        truncated_at: None,
    };
    let mut frame = vec![0.0f64; ch.count];
    let pick = |f: &[f64], c: [usize; 3]| [f[c[0]], f[c[1]], f[c[2]]];
    for (i, sample) in reader.samples::<S>().enumerate() {
        let c = i % ch.count;
        match sample {
            Ok(s) => frame[c] = s.into() * ch.scale[c],
            // hound reports a data chunk that ends early as an I/O error (kind `Other`).
            Err(hound::Error::IoError(e)) => {
                out.truncated_at = Some((i / ch.count + 1, e.to_string()));
                break;
            }
            Err(e) => {
                return Err(ReadError::new(
                    wav,
                    format!(
                        "cannot read sample {} (frame {}): {e}",
                        i + 1,
                        i / ch.count + 1
                    ),
                )
                .hint("the file may be damaged; re-export it"))
            }
        }
        if c + 1 == ch.count {
            out.acc.push(pick(&frame, ch.acc));
            if let (Some(g), Some(gc)) = (out.gyro.as_mut(), ch.gyro) {
                g.push(pick(&frame, gc));
            }
        }
    }
    Ok(out)
}

/// Reads a WAV recording and its sidecar (see the module docs). Time stamps are
/// `t0_s + i / rate`, s; `meta.rate_hz` is the WAV sample rate. A data chunk that ends
/// early (a truncated write) keeps the complete frames and lists the cut in
/// [`Recording::skipped`] (with the 1-based frame number as `line`).
pub fn read_wav(path: &Path) -> Result<Recording, ReadError> {
    let mut reader = hound::WavReader::open(path).map_err(|e| {
        ReadError::new(path, format!("not a readable WAV file: {e}"))
            .hint("vestib reads PCM integer and 32-bit float WAV files")
    })?;
    let (sidecar_path, sc) = read_sidecar(path)?;
    let spec = reader.spec();
    let ch = channels(path, &sidecar_path, &sc, usize::from(spec.channels))?;
    let integer = spec.sample_format == hound::SampleFormat::Int;
    let (acc_unit, gyro_unit) = units(&sidecar_path, &sc, integer)?;
    let mut meta = sidecar_meta(&sidecar_path, &sc)?;
    let t0 = sc.t0_s.unwrap_or(0.0);
    if t0.is_nan() || t0.abs() > super::MAX_TIME_STAMP_S {
        return Err(ReadError::new(
            &sidecar_path,
            format!(
                "`t0_s` must be a finite number of s, at most {:e} in magnitude",
                super::MAX_TIME_STAMP_S
            ),
        ));
    }
    if spec.sample_rate == 0 {
        return Err(
            ReadError::new(path, "the WAV header gives a sample rate of 0 Hz")
                .hint("the file is damaged; re-export it"),
        );
    }
    let frames = match spec.sample_format {
        hound::SampleFormat::Float => read_frames::<_, f32>(path, &mut reader, &ch)?,
        hound::SampleFormat::Int => read_frames::<_, i32>(path, &mut reader, &ch)?,
    };
    if frames.acc.is_empty() {
        return Err(
            ReadError::new(path, "the WAV file has no complete sample frames")
                .hint("check that the recording was saved completely"),
        );
    }
    let rate = f64::from(spec.sample_rate);
    meta.rate_hz = Some(rate);
    meta.acc_unit = Some(acc_unit);
    meta.gyro_unit = gyro_unit;
    let t_s: Vec<f64> = (0..frames.acc.len())
        .map(|i| t0 + i as f64 / rate)
        .collect();
    let skipped = frames
        .truncated_at
        .map(|(frame, why)| SkippedRecord {
            line: frame,
            reason: format!(
                "the data ends inside frame {frame} ({why}): a truncated write? The frames \
                 from there on are missing"
            ),
        })
        .into_iter()
        .collect();
    Ok(Recording {
        source: path.to_path_buf(),
        meta,
        timing: check_timing(&t_s, None),
        t_s,
        acc: frames.acc,
        gyro: frames.gyro,
        skipped,
    })
}

fn invalid(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, message)
}

fn hound_to_io(e: hound::Error) -> io::Error {
    match e {
        hound::Error::IoError(e) => e,
        other => io::Error::other(other),
    }
}

/// The WAV sample rate of `rec`: `meta.rate_hz`, which must be a whole number of Hz.
fn integer_rate(rec: &Recording) -> io::Result<u32> {
    let rate = rec.meta.rate_hz.ok_or_else(|| {
        invalid("the recording has no rate_hz; a WAV file needs its sample rate".into())
    })?;
    if !(rate >= 1.0 && rate <= f64::from(u32::MAX) && rate.fract() == 0.0) {
        return Err(invalid(format!(
            "a WAV file needs a whole number of Hz as its rate, not {rate}; write the vestib \
             CSV format instead"
        )));
    }
    Ok(rate as u32)
}

/// The sidecar describing `rec` as written by [`write_wav`].
fn sidecar_for(rec: &Recording) -> io::Result<WavSidecar> {
    let m = &rec.meta;
    let acc_unit = m.acc_unit.ok_or_else(|| {
        invalid("the accelerometer unit is unknown; the WAV sidecar needs acc_unit".into())
    })?;
    let gyro_unit = match (&rec.gyro, m.gyro_unit) {
        (None, _) => None,
        (Some(_), Some(u)) => Some(u.name().to_string()),
        (Some(_), None) => {
            return Err(invalid(
                "the gyroscope unit is unknown; the WAV sidecar needs gyro_unit".into(),
            ))
        }
    };
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let numbers_ok = m.acc_offset.is_none_or(|v| finite(&v))
        && m.acc_sensitivity.is_none_or(|v| finite(&v))
        && m.acc_full_scale.is_none_or(|(lo, hi)| finite(&[lo, hi]))
        && m.pivot_radius_m.is_none_or(f64::is_finite);
    if !numbers_ok {
        return Err(invalid(
            "JSON cannot hold NaN or infinite metadata (acc_offset, acc_sensitivity, \
             acc_full_scale, pivot_radius_m)"
                .into(),
        ));
    }
    let t0 = rec.t_s.first().copied().unwrap_or(0.0);
    Ok(WavSidecar {
        acc_unit: Some(acc_unit.name().to_string()),
        acc_channels: Some([0, 1, 2]),
        gyro_channels: rec.gyro.as_ref().map(|_| [3, 4, 5]),
        gyro_unit,
        ignored_channels: None,
        scale: None,
        acc_offset: m.acc_offset,
        acc_sensitivity: m.acc_sensitivity,
        acc_full_scale: m.acc_full_scale.map(|(lo, hi)| [lo, hi]),
        placement: m.placement.clone(),
        pivot_radius_m: m.pivot_radius_m,
        t0_s: Some(t0),
        extra: (!m.extra.is_empty()).then(|| m.extra.clone()),
    })
}

/// Checks that the time stamps are `t0 + i / rate` (within 0.1 % of a sample period),
/// since a WAV file keeps only the first time and the rate.
fn check_regular(rec: &Recording, rate: u32) -> io::Result<()> {
    let rate = f64::from(rate);
    let t0 = rec.t_s.first().copied().unwrap_or(0.0);
    let tolerance = 1e-3 / rate;
    if let Some(i) = (0..rec.t_s.len()).find(|&i| {
        let d = rec.t_s[i] - (t0 + i as f64 / rate);
        d.is_nan() || d.abs() > tolerance
    }) {
        return Err(invalid(format!(
            "sample {i} is at {} s, not at t0 + i / rate = {} s; a WAV file cannot keep \
             irregular time stamps: write the vestib CSV format instead",
            rec.t_s[i],
            t0 + i as f64 / rate
        )));
    }
    Ok(())
}

/// Where [`write_wav`] puts the sidecar: `<stem>.json`, unless only a `<name>.wav.json`
/// exists already (which is then replaced, so that just one sidecar is found).
fn sidecar_path_for_writing(path: &Path) -> PathBuf {
    let candidates = sidecar_candidates(path);
    match candidates.as_slice() {
        [a, b] if !a.exists() && b.exists() => b.clone(),
        _ => candidates[0].clone(),
    }
}

/// Writes `rec` as a 32-bit float WAV file (channels acc x, y, z, then gyro x, y, z)
/// and its sidecar JSON next to it. Values are rounded to `f32` (about 7 significant
/// digits); reading back gives the same values when they are `f32`-exact. Fails with
/// `InvalidInput`, before writing anything, when the recording does not fit: no
/// samples, no whole-number `meta.rate_hz`, irregular time stamps, unknown units, or
/// non-finite metadata.
pub fn write_wav(path: &Path, rec: &Recording) -> io::Result<()> {
    let n = rec.t_s.len();
    if n == 0 {
        return Err(invalid("the recording has no samples".into()));
    }
    if rec.acc.len() != n || rec.gyro.as_ref().is_some_and(|g| g.len() != n) {
        return Err(invalid(
            "the recording has different numbers of time stamps and samples".into(),
        ));
    }
    let rate = integer_rate(rec)?;
    check_regular(rec, rate)?;
    let sidecar = sidecar_for(rec)?;
    let json = serde_json::to_string_pretty(&sidecar).map_err(io::Error::other)?;
    let spec = hound::WavSpec {
        channels: if rec.gyro.is_some() { 6 } else { 3 },
        sample_rate: rate,
        bits_per_sample: 32,
        sample_format: hound::SampleFormat::Float,
    };
    let mut w = hound::WavWriter::create(path, spec).map_err(hound_to_io)?;
    for i in 0..n {
        for v in rec.acc[i] {
            w.write_sample(v as f32).map_err(hound_to_io)?;
        }
        if let Some(g) = &rec.gyro {
            for v in g[i] {
                w.write_sample(v as f32).map_err(hound_to_io)?;
            }
        }
    }
    w.finalize().map_err(hound_to_io)?;
    std::fs::write(sidecar_path_for_writing(path), json + "\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f32_exact(x: f64) -> f64 {
        f64::from(x as f32)
    }

    fn recording(path: &Path, with_gyro: bool) -> Recording {
        let n = 400;
        let t_s = (0..n).map(|i| 3.0 + i as f64 / 200.0).collect();
        let acc = (0..n)
            .map(|i| {
                let x = i as f64 * 0.01;
                [
                    f32_exact(1.5 + x.sin() * 0.3),
                    f32_exact(1.5),
                    f32_exact(1.8 - x),
                ]
            })
            .collect();
        let gyro = with_gyro.then(|| {
            (0..n)
                .map(|i| [f32_exact(i as f64 * 0.37), -0.0, f32_exact(-12.25)])
                .collect()
        });
        Recording {
            source: path.to_path_buf(),
            meta: RecordingMeta {
                rate_hz: Some(200.0),
                acc_unit: Some(AccUnit::Volts),
                gyro_unit: with_gyro.then_some(GyroUnit::RadPerS),
                acc_offset: Some([1.5, 1.49, 1.51]),
                acc_sensitivity: Some([0.3, 0.31, 0.29]),
                acc_full_scale: Some((0.0, 3.3)),
                placement: Some("+y,-x,+z".into()),
                pivot_radius_m: Some(0.21),
                extra: vec![("subject".into(), "S07".into())],
            },
            t_s,
            acc,
            gyro,
            ..Recording::default()
        }
    }

    #[test]
    fn float_round_trip_with_and_without_gyro() {
        let dir = tempfile::tempdir().expect("temp dir");
        for with_gyro in [true, false] {
            let path = dir.path().join(format!("rec{with_gyro}.wav"));
            let rec = recording(&path, with_gyro);
            write_wav(&path, &rec).expect("writes");
            assert!(path.with_extension("json").is_file());
            let back = read_wav(&path).expect("reads back");
            assert_eq!(back, rec);
        }
    }

    fn write_int16(path: &Path, channels: u16, frames: &[Vec<i16>]) {
        let spec = hound::WavSpec {
            channels,
            sample_rate: 100,
            bits_per_sample: 16,
            sample_format: hound::SampleFormat::Int,
        };
        let mut w = hound::WavWriter::create(path, spec).expect("create");
        for f in frames {
            for s in f {
                w.write_sample(*s).expect("sample");
            }
        }
        w.finalize().expect("finalize");
    }

    #[test]
    fn int16_with_scale_and_as_raw_counts() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("adc.wav");
        let frames: Vec<Vec<i16>> = (0..50i16)
            .map(|i| vec![i, -i, 1000 + i, 7, i * 2, -32768])
            .collect();
        write_int16(&path, 6, &frames);
        let sidecar = dir.path().join("adc.wav.json");
        std::fs::write(
            &sidecar,
            r#"{"acc_unit": "V", "acc_channels": [2, 1, 0], "gyro_channels": [3, 4, 5],
                "gyro_unit": "deg/s", "scale": [0.001, 0.001, 0.001, 0.5, 0.5, 0.5],
                "t0_s": 10.0}"#,
        )
        .expect("sidecar");
        let rec = read_wav(&path).expect("reads");
        assert_eq!(rec.acc.len(), 50);
        assert_eq!(rec.acc[3], [1003.0 * 0.001, -3.0 * 0.001, 3.0 * 0.001]);
        assert_eq!(rec.gyro.as_ref().expect("gyro")[3], [3.5, 3.0, -16384.0]);
        assert_eq!(rec.meta.acc_unit, Some(AccUnit::Volts));
        assert_eq!(rec.meta.gyro_unit, Some(GyroUnit::DegPerS));
        assert_eq!(rec.meta.rate_hz, Some(100.0));
        assert_eq!(rec.t_s[0], 10.0);
        assert_eq!(rec.t_s[49], 10.49);

        // Without scale: raw counts, and the gyro channels ignored.
        std::fs::write(
            &sidecar,
            r#"{"acc_channels": [0, 1, 2], "ignored_channels": [3, 4, 5]}"#,
        )
        .expect("sidecar");
        let rec = read_wav(&path).expect("reads");
        assert_eq!(rec.meta.acc_unit, Some(AccUnit::AdcCounts));
        assert_eq!(rec.acc[3], [3.0, -3.0, 1003.0]);
        assert_eq!(rec.gyro, None);

        // Raw counts cannot be volts.
        std::fs::write(
            &sidecar,
            r#"{"acc_unit": "V", "ignored_channels": [3, 4, 5]}"#,
        )
        .expect("sidecar");
        let e = read_wav(&path).expect_err("counts vs V");
        assert!(e.message.contains("raw ADC counts"), "{e}");
    }

    #[test]
    fn missing_sidecar_says_where_it_looked() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("x.wav");
        write_int16(&path, 3, &[vec![1, 2, 3]]);
        let e = read_wav(&path).expect_err("no sidecar");
        assert!(e.message.contains("x.json"), "{e}");
        assert!(e.message.contains("x.wav.json"), "{e}");
        assert!(e
            .hint
            .as_deref()
            .unwrap_or("")
            .contains(r#""acc_channels": [0, 1, 2]"#));

        std::fs::write(dir.path().join("x.json"), "{}").expect("sidecar");
        std::fs::write(dir.path().join("x.wav.json"), "{}").expect("sidecar");
        let e = read_wav(&path).expect_err("two sidecars");
        assert!(e.message.contains("two sidecars"), "{e}");
    }

    #[test]
    fn sidecar_errors() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("s.wav");
        write_int16(&path, 3, &[vec![1, 2, 3], vec![4, 5, 6]]);
        let sidecar = dir.path().join("s.json");
        let check = |json: &str, needle: &str| {
            std::fs::write(&sidecar, json).expect("sidecar");
            let e = read_wav(&path).expect_err(json);
            assert!(e.to_string().contains(needle), "{json}: {e}");
            e
        };
        let e = check(
            r#"{"acc_unit": "V",
            "colour": "red"}"#,
            "unknown field `colour`",
        );
        assert_eq!(e.path, sidecar);
        assert_eq!(e.line, Some(2));
        assert!(!e.message.contains("at line"), "{e}");
        check(
            r#"{"gyro_channels": [3, 4, 5], "gyro_unit": "deg/s"}"#,
            "names channel 3",
        );
        check(r#"{"scale": [1, 1]}"#, "`scale` has 2 entries");
        check(r#"{"acc_channels": [0, 0, 1]}"#, "channel 0 appears twice");
        check(
            r#"{"acc_unit": "furlongs", "scale": [1, 1, 1]}"#,
            "not one of V|counts|g|m/s2",
        );
        check(r#"{"placement": "+x,+y,-z"}"#, "mirror image");
        check("not json", "not valid");
    }

    #[test]
    fn unlisted_channels_are_an_error() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("six.wav");
        write_int16(&path, 6, &[vec![0; 6]]);
        std::fs::write(dir.path().join("six.json"), "{}").expect("sidecar");
        let e = read_wav(&path).expect_err("unlisted");
        assert!(e.message.contains("channel 3 of the 6 channels"), "{e}");
    }

    #[test]
    fn truncated_data_keeps_complete_frames() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("cut.wav");
        let rec = recording(&path, false);
        write_wav(&path, &rec).expect("writes");
        let bytes = std::fs::read(&path).expect("read");
        // Cut 1.5 frames (3 channels of 4 bytes) off the end.
        std::fs::write(&path, &bytes[..bytes.len() - 18]).expect("cut");
        let back = read_wav(&path).expect("reads");
        assert_eq!(back.acc.len(), 398);
        assert_eq!(back.acc[..], rec.acc[..398]);
        assert_eq!(back.skipped.len(), 1);
        assert_eq!(back.skipped[0].line, 399);
    }

    /// Fuzzing (issue 18) found a data chunk whose header claims 2.9 GB in a 2 KB file;
    /// room was made for all of it before reading. Now the file's size bounds it.
    #[test]
    fn a_data_chunk_claiming_gigabytes_reads_what_is_there() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("claims.wav");
        let rec = recording(&path, false);
        write_wav(&path, &rec).expect("writes");
        let mut bytes = std::fs::read(&path).expect("read");
        let at = bytes
            .windows(4)
            .position(|w| w == b"data")
            .expect("data chunk")
            + 4;
        bytes[at..at + 4].copy_from_slice(&0xFFFF_FF00u32.to_le_bytes());
        std::fs::write(&path, &bytes).expect("patch");
        let back = read_wav(&path).expect("reads the frames there are");
        assert_eq!(back.acc[..], rec.acc[..]);
        assert_eq!(
            back.skipped.len(),
            1,
            "the claimed rest is reported missing"
        );
    }

    #[test]
    fn write_refuses_what_wav_cannot_hold() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("w.wav");
        let mut rec = recording(&path, true);
        rec.meta.rate_hz = Some(49.4);
        assert!(write_wav(&path, &rec).is_err());
        let mut rec = recording(&path, true);
        rec.t_s[10] += 0.002;
        let e = write_wav(&path, &rec).expect_err("irregular");
        assert!(e.to_string().contains("sample 10"), "{e}");
        let mut rec = recording(&path, true);
        rec.meta.gyro_unit = None;
        assert!(write_wav(&path, &rec).is_err());
        assert!(!path.exists());
    }

    #[test]
    fn not_a_wav_file() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("bad.wav");
        std::fs::write(&path, b"RIFF....not really").expect("write");
        std::fs::write(dir.path().join("bad.json"), "{}").expect("sidecar");
        let e = read_wav(&path).expect_err("bad");
        assert!(e.message.contains("not a readable WAV file"), "{e}");
        let e = read_wav(&dir.path().join("absent.wav")).expect_err("absent");
        assert!(e.message.contains("not a readable WAV file"), "{e}");
    }
}
