//! vestib's own recording format: CSV with `# key: value` metadata. Writing and reading
//! back gives the same recording, bit for bit.
//!
//! ```text
//! # vestib-recording v1
//! # rate_hz: 200
//! # acc_unit: V
//! # acc_offset: 1.5,1.5,1.5
//! # acc_sensitivity: 0.3,0.3,0.3
//! # acc_full_scale: 0,3
//! # gyro_unit: deg/s
//! # placement: +x,+y,+z
//! # pivot_radius_m: 0.2
//! # operator: JD
//! t_s,ax,ay,az,gx,gy,gz
//! 0,1.5,1.5,1.8,0.1,0,0
//! ```
//!
//! - `rate_hz`: nominal sample rate, Hz. `acc_unit`: `V | counts | g | m/s2`.
//!   `acc_offset`: raw reading at 0 g per sensor axis (acc unit). `acc_sensitivity`: raw
//!   change per g per axis (acc unit per g). `acc_full_scale`: raw `low,high` limits.
//!   `gyro_unit`: `deg/s | rad/s`. `placement`: sensor axes -> head frame.
//!   `pivot_radius_m`: pivot-to-sensor radius, m.
//! - Any other `# key: value` line (key of letters, digits, `_`, `-`, `.`) is kept in
//!   [`RecordingMeta::extra`] in file order; other `#` lines are comments.
//! - Columns: time in s, accelerometer in `acc_unit`, gyroscope (optional) in
//!   `gyro_unit`, sensor axes.

use super::delimited::{
    check_rate_option, excerpt, is_skippable, number_error, strip_bom, Line, Lines,
};
use super::{check_timing, DelimitedOptions, ReadError, Recording, RecordingMeta, SkippedRecord};
use crate::table::cells::{numbers as numbers_or_inf, parse_sample_value};
use crate::table::Delimiter;
use std::io::{self, Write};
use std::path::Path;
use vestib_firmware::{AccUnit, AxisRemap, GyroUnit};

/// The start of the first line of a vestib recording; the version follows it.
pub const VESTIB_FORMAT_TAG: &str = "# vestib-recording";
/// The format version this code reads and writes.
const VERSION: &str = "v1";
/// Column names without and with the gyroscope.
const COLUMNS_ACC: [&str; 4] = ["t_s", "ax", "ay", "az"];
const COLUMNS_GYRO: [&str; 7] = ["t_s", "ax", "ay", "az", "gx", "gy", "gz"];
/// Metadata keys with a meaning, in the order they are written.
const KNOWN_KEYS: [&str; 8] = [
    "rate_hz",
    "acc_unit",
    "acc_offset",
    "acc_sensitivity",
    "acc_full_scale",
    "gyro_unit",
    "placement",
    "pivot_radius_m",
];

/// Reads a vestib recording. `opts.rate_hz`, `opts.acc_unit` and `opts.gyro_unit`
/// override the file's metadata (and a bad value for an overridden key is then not an
/// error); the column options do not apply, the columns being fixed. `meta.rate_hz` is
/// what the file (or `opts`) says, never estimated, so that a recording reads back as
/// written.
pub fn read_vestib_csv(
    path: &Path,
    text: &str,
    opts: &DelimitedOptions,
) -> Result<Recording, ReadError> {
    check_rate_option(path, opts)?;
    let mut lines = Lines::new(strip_bom(text));
    check_tag(path, lines.next().map(|l| l.text))?;
    let (meta, header) = read_head(path, &mut lines, opts)?;
    let names = columns_of(path, &header)?;
    let mut rec = Recording {
        source: path.to_path_buf(),
        meta,
        gyro: (names.len() == COLUMNS_GYRO.len()).then(Vec::new),
        ..Recording::default()
    };
    let sample_lines = read_rows(path, lines, &header, names, &mut rec)?;
    if rec.acc.is_empty() {
        return Err(ReadError::new(
            path,
            format!("no samples after the header on line {}", header.number),
        )
        .at_line(header.number)
        .hint("check that the recording was saved completely"));
    }
    rec.timing = check_timing(&rec.t_s, Some(&sample_lines));
    Ok(rec)
}

/// The metadata lines up to the column header, and the header line.
fn read_head<'a>(
    path: &Path,
    lines: &mut Lines<'a>,
    opts: &DelimitedOptions,
) -> Result<(RecordingMeta, Line<'a>), ReadError> {
    let mut meta = MetaReader::new(path, opts);
    for line in lines {
        let t = line.text.trim();
        if t.is_empty() {
            continue;
        }
        match t.strip_prefix('#') {
            Some(body) => meta.line(line.number, body)?,
            None => return Ok((meta.finish(), line)),
        }
    }
    Err(
        ReadError::new(path, "the file ends before the column header").hint(format!(
            "after the `#` metadata lines, expected the header `{}`",
            COLUMNS_GYRO.join(",")
        )),
    )
}

/// The column names of the header line: [`COLUMNS_ACC`] or [`COLUMNS_GYRO`].
fn columns_of(path: &Path, header: &Line) -> Result<&'static [&'static str], ReadError> {
    let mut names: Vec<&str> = Vec::new();
    Delimiter::Byte(b',').split(header.text, &mut names);
    if names == COLUMNS_ACC {
        Ok(&COLUMNS_ACC)
    } else if names == COLUMNS_GYRO {
        Ok(&COLUMNS_GYRO)
    } else {
        Err(ReadError::new(
            path,
            format!(
                "expected the column header `{}` or `{}`, found `{}`",
                COLUMNS_ACC.join(","),
                COLUMNS_GYRO.join(","),
                excerpt(header.text)
            ),
        )
        .at_line(header.number)
        .hint("a vestib recording has fixed columns; read other layouts without the tag line"))
    }
}

/// Reads the data rows into `rec`; returns the 1-based line of each sample.
fn read_rows(
    path: &Path,
    lines: Lines,
    header: &Line,
    names: &[&str],
    rec: &mut Recording,
) -> Result<Vec<usize>, ReadError> {
    let mut sample_lines = Vec::new();
    let mut fields: Vec<&str> = Vec::with_capacity(names.len());
    for line in lines {
        if is_skippable(line.text) {
            continue;
        }
        Delimiter::Byte(b',').split(line.text, &mut fields);
        if fields.len() != names.len() {
            if !line.terminated && fields.len() < names.len() {
                rec.skipped.push(SkippedRecord {
                    line: line.number,
                    reason: format!(
                        "the last line has {} of {} fields and no line end (a truncated write?)",
                        fields.len(),
                        names.len()
                    ),
                });
                continue;
            }
            return Err(ReadError::new(
                path,
                format!(
                    "expected {} fields as in the header on line {}, found {}",
                    names.len(),
                    header.number,
                    fields.len()
                ),
            )
            .at_line(line.number)
            .at_column(fields.len().min(names.len()) + 1)
            .hint("fix or delete the line; every row needs a value (or NaN) for every column"));
        }
        let mut v = [0.0f64; 7];
        for (c, field) in fields.iter().enumerate() {
            v[c] = parse_sample_value(field)
                .ok_or_else(|| number_error(path, line.number, c + 1, Some(names[c]), field))?;
        }
        super::check_time_stamp(path, line.number, 1, v[0])?;
        rec.t_s.push(v[0]);
        rec.acc.push([v[1], v[2], v[3]]);
        if let Some(g) = rec.gyro.as_mut() {
            g.push([v[4], v[5], v[6]]);
        }
        sample_lines.push(line.number);
    }
    Ok(sample_lines)
}

fn check_tag(path: &Path, first: Option<&str>) -> Result<(), ReadError> {
    let first = first.unwrap_or("").trim();
    let Some(version) = first.strip_prefix(VESTIB_FORMAT_TAG) else {
        return Err(ReadError::new(
            path,
            format!("expected `{VESTIB_FORMAT_TAG} {VERSION}` on the first line"),
        )
        .at_line(1)
        .hint("this is not a vestib recording; read it as a generic delimited file"));
    };
    match version.trim() {
        VERSION => Ok(()),
        other => Err(ReadError::new(
            path,
            format!(
                "unsupported vestib recording version `{}`: this vestib reads {VERSION}",
                excerpt(other)
            ),
        )
        .at_line(1)
        .hint("use a newer vestib, or write the file again as v1")),
    }
}

/// `key: value` in a `#` line (text after the `#`), or `None` for a comment.
fn split_meta(body: &str) -> Option<(&str, &str)> {
    let (key, value) = body.split_once(':')?;
    let key = key.trim();
    is_key(key).then(|| (key, value.trim()))
}

/// Letters, digits, `_`, `-`, `.`; not empty.
fn is_key(key: &str) -> bool {
    !key.is_empty()
        && key
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'))
}

/// Collects metadata lines, applying the command-line overrides.
struct MetaReader<'a> {
    path: &'a Path,
    opts: &'a DelimitedOptions,
    meta: RecordingMeta,
    /// Line of each known key seen, to report duplicates.
    seen: [Option<usize>; KNOWN_KEYS.len()],
    /// The file's own `acc_unit`, when a flag overrides it.
    file_acc_unit: Option<AccUnit>,
}

impl<'a> MetaReader<'a> {
    fn new(path: &'a Path, opts: &'a DelimitedOptions) -> Self {
        Self {
            path,
            opts,
            meta: RecordingMeta::default(),
            seen: [None; KNOWN_KEYS.len()],
            file_acc_unit: None,
        }
    }

    /// One `#` line (the text after `#`), at 1-based `line`.
    fn line(&mut self, line: usize, body: &str) -> Result<(), ReadError> {
        let Some((key, value)) = split_meta(body) else {
            return Ok(());
        };
        let Some(i) = KNOWN_KEYS.iter().position(|k| *k == key) else {
            self.meta.extra.push((key.to_string(), value.to_string()));
            return Ok(());
        };
        if let Some(first) = self.seen[i] {
            return Err(ReadError::new(
                self.path,
                format!("`{key}` is given twice, on lines {first} and {line}"),
            )
            .at_line(line)
            .hint("delete one of the two lines"));
        }
        self.seen[i] = Some(line);
        let overridden = match key {
            "rate_hz" => self.opts.rate_hz.is_some(),
            "acc_unit" => self.opts.acc_unit.is_some(),
            "gyro_unit" => self.opts.gyro_unit.is_some(),
            _ => false,
        };
        if overridden {
            if key == "acc_unit" {
                self.file_acc_unit = value.parse().ok();
            }
            return Ok(());
        }
        apply_meta(&mut self.meta, key, value)
            .map_err(|(message, hint)| ReadError::new(self.path, message).at_line(line).hint(hint))
    }

    fn finish(self) -> RecordingMeta {
        let mut meta = self.meta;
        if let Some(r) = self.opts.rate_hz {
            meta.rate_hz = Some(r);
        }
        if let Some(u) = self.opts.acc_unit {
            // The file's offset, sensitivity and full scale are in the file's unit: a
            // flag that changes the unit leaves them behind.
            if self.file_acc_unit != Some(u) {
                meta.acc_offset = None;
                meta.acc_sensitivity = None;
                meta.acc_full_scale = None;
            }
            meta.acc_unit = Some(u);
        }
        if let Some(u) = self.opts.gyro_unit {
            meta.gyro_unit = Some(u);
        }
        meta
    }
}

/// Sets known key `key` from its text; on failure (message, hint).
fn apply_meta(meta: &mut RecordingMeta, key: &str, value: &str) -> Result<(), (String, String)> {
    let fix = |flag: Option<&str>| match flag {
        Some(f) => format!("fix the `{key}` line, or override it with {f}"),
        None => format!("fix or delete the `{key}` line"),
    };
    let bad = |expected: &str, flag: Option<&str>| {
        (
            format!(
                "`{key}: {}` is not valid: expected {expected}",
                excerpt(value)
            ),
            fix(flag),
        )
    };
    match key {
        "rate_hz" => {
            let r = numbers::<1>(value).filter(|[r]| super::valid_rate_hz(*r));
            meta.rate_hz = Some(
                r.ok_or_else(|| bad("a positive number of Hz, at most 1e6", Some("--rate-hz")))?[0],
            );
        }
        "acc_unit" => {
            let u = AccUnit::parse(value).ok_or_else(|| {
                bad(
                    &format!("one of {}", AccUnit::CHOICES.replace('|', ", ")),
                    Some("--acc-unit"),
                )
            })?;
            meta.acc_unit = Some(u);
        }
        "gyro_unit" => {
            let u = GyroUnit::parse(value).ok_or_else(|| {
                bad(
                    &format!("one of {}", GyroUnit::CHOICES.replace('|', ", ")),
                    Some("--gyro-unit"),
                )
            })?;
            meta.gyro_unit = Some(u);
        }
        "acc_offset" => {
            meta.acc_offset =
                Some(numbers::<3>(value).ok_or_else(|| bad("three numbers x,y,z", None))?);
        }
        "acc_sensitivity" => {
            let s = numbers::<3>(value).filter(|s| s.iter().all(|v| *v != 0.0));
            meta.acc_sensitivity =
                Some(s.ok_or_else(|| bad("three non-zero numbers x,y,z (raw units per g)", None))?);
        }
        "acc_full_scale" => {
            let fs = numbers_or_inf::<2>(value).filter(|[lo, hi]| lo < hi);
            let [lo, hi] = fs.ok_or_else(|| bad("two numbers low,high with low < high", None))?;
            meta.acc_full_scale = Some((lo, hi));
        }
        "placement" => {
            AxisRemap::parse(value).map_err(|e| {
                (
                    format!("`placement: {}` is not valid: {e}", excerpt(value)),
                    fix(None),
                )
            })?;
            meta.placement = Some(value.to_string());
        }
        "pivot_radius_m" => {
            let r = numbers::<1>(value).filter(|[r]| *r > 0.0);
            meta.pivot_radius_m =
                Some(r.ok_or_else(|| bad("a positive number of metres", None))?[0]);
        }
        _ => meta.extra.push((key.to_string(), value.to_string())),
    }
    Ok(())
}

/// Exactly `N` finite comma-separated numbers.
fn numbers<const N: usize>(value: &str) -> Option<[f64; N]> {
    numbers_or_inf::<N>(value).filter(|v| v.iter().all(|x| x.is_finite()))
}

/// The known metadata of `meta` as `(key, value)` text, in [`KNOWN_KEYS`] order.
fn known_meta_text(meta: &RecordingMeta) -> Vec<(&'static str, String)> {
    let three = |v: [f64; 3]| format!("{},{},{}", v[0], v[1], v[2]);
    let mut out = Vec::new();
    if let Some(r) = meta.rate_hz {
        out.push(("rate_hz", format!("{r}")));
    }
    if let Some(u) = meta.acc_unit {
        out.push(("acc_unit", u.name().to_string()));
    }
    if let Some(v) = meta.acc_offset {
        out.push(("acc_offset", three(v)));
    }
    if let Some(v) = meta.acc_sensitivity {
        out.push(("acc_sensitivity", three(v)));
    }
    if let Some((lo, hi)) = meta.acc_full_scale {
        out.push(("acc_full_scale", format!("{lo},{hi}")));
    }
    if let Some(u) = meta.gyro_unit {
        out.push(("gyro_unit", u.name().to_string()));
    }
    if let Some(p) = &meta.placement {
        out.push(("placement", p.clone()));
    }
    if let Some(r) = meta.pivot_radius_m {
        out.push(("pivot_radius_m", format!("{r}")));
    }
    out
}

fn invalid(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, message)
}

/// Checks that `rec` can be written so that it reads back the same, or says why not.
fn check_writable(rec: &Recording) -> io::Result<()> {
    let n = rec.t_s.len();
    if n == 0 {
        return Err(invalid("the recording has no samples".to_string()));
    }
    if rec.acc.len() != n {
        return Err(invalid(format!(
            "the recording has {n} time stamps but {} accelerometer samples",
            rec.acc.len()
        )));
    }
    if let Some(g) = &rec.gyro {
        if g.len() != n {
            return Err(invalid(format!(
                "the recording has {n} time stamps but {} gyroscope samples",
                g.len()
            )));
        }
    }
    for (key, value) in known_meta_text(&rec.meta) {
        let mut scratch = RecordingMeta::default();
        if value.trim() != value || value.contains(['\n', '\r']) {
            return Err(invalid(format!(
                "metadata `{key}` = {value:?} would not read back"
            )));
        }
        apply_meta(&mut scratch, key, &value).map_err(|(m, _)| invalid(m))?;
    }
    for (key, value) in &rec.meta.extra {
        if !is_key(key) || KNOWN_KEYS.contains(&key.as_str()) {
            return Err(invalid(format!(
                "metadata key {key:?} cannot be written: keys are letters, digits, `_`, `-`, \
                 `.` and not one of {}",
                KNOWN_KEYS.join(", ")
            )));
        }
        if value.trim() != value || value.contains(['\n', '\r']) {
            return Err(invalid(format!(
                "metadata value {value:?} of `{key}` cannot be written: no line breaks or \
                 leading/trailing whitespace"
            )));
        }
    }
    Ok(())
}

/// Writes `rec` in the vestib format. Numbers are written with Rust's shortest
/// round-trip formatting, so reading back gives the same `f64` bits (NaN payloads
/// aside). Fails with `InvalidInput`, before writing anything, when the recording
/// could not read back the same: sample counts that differ, invalid metadata values,
/// or `extra` keys/values that do not fit a `# key: value` line.
pub fn write_vestib_csv<W: Write>(w: W, rec: &Recording) -> io::Result<()> {
    check_writable(rec)?;
    let mut w = io::BufWriter::new(w);
    writeln!(w, "{VESTIB_FORMAT_TAG} {VERSION}")?;
    let extra = rec.meta.extra.iter().map(|(k, v)| (k.as_str(), v.clone()));
    for (key, value) in known_meta_text(&rec.meta).into_iter().chain(extra) {
        if value.is_empty() {
            writeln!(w, "# {key}:")?;
        } else {
            writeln!(w, "# {key}: {value}")?;
        }
    }
    match &rec.gyro {
        Some(gyro) => {
            writeln!(w, "{}", COLUMNS_GYRO.join(","))?;
            for ((t, a), g) in rec.t_s.iter().zip(&rec.acc).zip(gyro) {
                writeln!(
                    w,
                    "{t},{},{},{},{},{},{}",
                    a[0], a[1], a[2], g[0], g[1], g[2]
                )?;
            }
        }
        None => {
            writeln!(w, "{}", COLUMNS_ACC.join(","))?;
            for (t, a) in rec.t_s.iter().zip(&rec.acc) {
                writeln!(w, "{t},{},{},{}", a[0], a[1], a[2])?;
            }
        }
    }
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::TimingIssue;
    use vestib_firmware::{AccUnit, GyroUnit};

    fn path() -> &'static Path {
        Path::new("rec.csv")
    }

    fn write(rec: &Recording) -> String {
        let mut out = Vec::new();
        write_vestib_csv(&mut out, rec).expect("writes");
        String::from_utf8(out).expect("utf-8")
    }

    fn read(text: &str) -> Result<Recording, ReadError> {
        read_vestib_csv(path(), text, &DelimitedOptions::default())
    }

    fn sample_recording(with_gyro: bool) -> Recording {
        let n = 50;
        let t_s: Vec<f64> = (0..n).map(|i| 12.5 + i as f64 / 200.0).collect();
        let acc = (0..n)
            .map(|i| {
                let x = i as f64;
                [1.5 + 0.1 * (x * 0.3).sin(), 1.5 - 1e-17 * x, 1.8 + x / 3.0]
            })
            .collect();
        let gyro = with_gyro.then(|| {
            (0..n)
                .map(|i| [i as f64 * 0.7, -0.0, std::f64::consts::PI / (i + 1) as f64])
                .collect()
        });
        Recording {
            source: path().to_path_buf(),
            meta: RecordingMeta {
                rate_hz: Some(200.0),
                acc_unit: Some(AccUnit::Volts),
                gyro_unit: with_gyro.then_some(GyroUnit::DegPerS),
                acc_offset: Some([1.5, 1.49, 1.51]),
                acc_sensitivity: Some([0.3, 0.3, 0.2999]),
                acc_full_scale: Some((0.0, 3.3)),
                placement: Some("+x,-z,+y".into()),
                pivot_radius_m: Some(0.2),
                extra: vec![
                    ("operator".into(), "J. Doe: lab 2".into()),
                    ("subject".into(), "S07".into()),
                    ("empty".into(), String::new()),
                ],
            },
            t_s,
            acc,
            gyro,
            ..Recording::default()
        }
    }

    #[test]
    fn round_trip_with_gyro_is_exact() {
        let rec = sample_recording(true);
        let text = write(&rec);
        assert!(text.starts_with("# vestib-recording v1\n# rate_hz: 200\n# acc_unit: V\n"));
        assert!(text.contains("\n# empty:\nt_s,ax,ay,az,gx,gy,gz\n"));
        let back = read(&text).expect("reads back");
        assert_eq!(back, rec);
        // Bit-exact, including -0.
        let g = back.gyro.as_ref().expect("gyro");
        assert!(g[3][1].is_sign_negative());
    }

    #[test]
    fn round_trip_without_gyro_and_minimal_meta() {
        let mut rec = sample_recording(false);
        assert_eq!(read(&write(&rec)).expect("reads"), rec);
        rec.meta = RecordingMeta::default();
        rec.acc[3] = [f64::NAN, f64::INFINITY, -1e-300];
        let back = read(&write(&rec)).expect("reads");
        assert_eq!(back.meta, RecordingMeta::default());
        assert!(back.acc[3][0].is_nan());
        assert_eq!(back.acc[3][1], f64::INFINITY);
        assert_eq!(back.acc[3][2].to_bits(), (-1e-300f64).to_bits());
        assert_eq!(back.t_s, rec.t_s);
    }

    #[test]
    fn unwritable_recordings_are_refused() {
        let mut rec = sample_recording(false);
        rec.meta.extra.push(("bad key".into(), "x".into()));
        let e = write_vestib_csv(Vec::new(), &rec).expect_err("bad key");
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        let mut rec = sample_recording(false);
        rec.meta.extra.push(("note".into(), "two\nlines".into()));
        assert!(write_vestib_csv(Vec::new(), &rec).is_err());
        let mut rec = sample_recording(false);
        rec.meta.rate_hz = Some(-1.0);
        assert!(write_vestib_csv(Vec::new(), &rec).is_err());
        let mut rec = sample_recording(false);
        rec.acc.pop();
        assert!(write_vestib_csv(Vec::new(), &rec).is_err());
    }

    #[test]
    fn reads_the_documented_example() {
        let text = "# vestib-recording v1\n# rate_hz: 200\n# acc_unit: V\n\
                    # acc_offset: 1.5,1.5,1.5\n# acc_sensitivity: 0.3,0.3,0.3\n\
                    # acc_full_scale: 0,3\n# gyro_unit: deg/s\n# placement: +x,+y,+z\n\
                    # pivot_radius_m: 0.2\n# just a comment line\n# Recorded at 12:30 today\n\
                    # any_other_key: value\nt_s,ax,ay,az\n0.000000,1.5,1.5,1.8\n\
                    0.005000,1.5,1.5,1.8\n";
        let rec = read(text).expect("reads");
        let m = &rec.meta;
        assert_eq!(m.rate_hz, Some(200.0));
        assert_eq!(m.acc_unit, Some(AccUnit::Volts));
        assert_eq!(m.acc_offset, Some([1.5; 3]));
        assert_eq!(m.acc_sensitivity, Some([0.3; 3]));
        assert_eq!(m.acc_full_scale, Some((0.0, 3.0)));
        assert_eq!(m.gyro_unit, Some(GyroUnit::DegPerS));
        assert_eq!(m.placement.as_deref(), Some("+x,+y,+z"));
        assert_eq!(m.pivot_radius_m, Some(0.2));
        assert_eq!(m.extra, vec![("any_other_key".into(), "value".into())]);
        assert_eq!(rec.t_s, vec![0.0, 0.005]);
        assert_eq!(rec.acc, vec![[1.5, 1.5, 1.8]; 2]);
        assert_eq!(rec.gyro, None);
    }

    #[test]
    fn bad_metadata_names_line_and_accepted_values() {
        let e = read("# vestib-recording v1\n# rate_hz: fast\nt_s,ax,ay,az\n0,1,2,3\n")
            .expect_err("rate");
        assert_eq!(e.line, Some(2));
        assert!(e.message.contains("`rate_hz: fast`"), "{e}");
        assert!(e.message.contains("positive number of Hz"), "{e}");
        assert!(e.hint.as_deref().unwrap_or("").contains("--rate-hz"));

        let text =
            "# vestib-recording v1\n# rate_hz: 100\n# acc_unit: furlongs\nt_s,ax,ay,az\n0,1,2,3\n";
        let e = read(text).expect_err("unit");
        assert_eq!(e.line, Some(3));
        assert!(e.message.contains("one of V, counts, g, m/s2"), "{e}");
        // The command line overrides the file, bad value and all.
        let opts = DelimitedOptions {
            acc_unit: Some(AccUnit::G),
            rate_hz: Some(50.0),
            ..Default::default()
        };
        let rec = read_vestib_csv(path(), text, &opts).expect("overridden");
        assert_eq!(rec.meta.acc_unit, Some(AccUnit::G));
        assert_eq!(rec.meta.rate_hz, Some(50.0));

        let e = read("# vestib-recording v1\n# placement: +x,+x,+z\nt_s,ax,ay,az\n")
            .expect_err("placement");
        assert!(e.message.contains("used twice"), "{e}");
        let e = read("# vestib-recording v1\n# rate_hz: 1\n# rate_hz: 2\nt_s,ax,ay,az\n")
            .expect_err("twice");
        assert!(e.message.contains("lines 2 and 3"), "{e}");
        let e = read("# vestib-recording v2\nt_s,ax,ay,az\n").expect_err("version");
        assert!(e.message.contains("`v2`"), "{e}");
    }

    #[test]
    fn data_errors_and_truncation() {
        let head = "# vestib-recording v1\nt_s,ax,ay,az\n";
        let e = read(&format!("{head}0,1,2,3\n0.1,1,x,3\n")).expect_err("text");
        assert_eq!((e.line, e.column), (Some(4), Some(3)));
        assert_eq!(e.message, "expected a number in column 3 (ay), found `x`");
        let e = read(&format!("{head}0,1,2\n")).expect_err("count");
        assert_eq!(e.line, Some(3));
        assert!(e
            .message
            .contains("expected 4 fields as in the header on line 2, found 3"));
        let e = read("# vestib-recording v1\nt,ax,ay,az\n").expect_err("header");
        assert_eq!(e.line, Some(2));

        let rec = read(&format!("{head}0,1,2,3\n0.1,1,2,3\n0.2,1,")).expect("truncated");
        assert_eq!(rec.acc.len(), 2);
        assert_eq!(rec.skipped[0].line, 5);

        let rows = "0,1,2,3\n0.1,1,2,3\n0.2,1,2,3\n0.3,1,2,3\n0.7,1,2,3\n0.6,NaN,2,3\n";
        let rec = read(&format!("{head}{rows}")).expect("timing");
        assert!(rec.acc[5][0].is_nan());
        assert!(
            matches!(
                rec.timing.as_slice(),
                [
                    TimingIssue::Gap {
                        index: 4,
                        line: Some(7),
                        ..
                    },
                    TimingIssue::NonMonotonic {
                        index: 5,
                        line: Some(8),
                        ..
                    }
                ]
            ),
            "{:?}",
            rec.timing
        );
        let e = read(head).expect_err("no samples");
        assert_eq!(e.line, Some(2));
    }
}
