//! Generic delimited IMU files: CSV, TSV, semicolon- or whitespace-separated text as
//! IMU loggers export it, taken as it is.
//!
//! How a file is understood:
//!
//! 1. **Lines**: `\n` or `\r\n` ends a line; blank lines and comment lines (`#`, `//`)
//!    are skipped anywhere. A leading UTF-8 byte-order mark is ignored.
//! 2. **Delimiter** (unless [`DelimitedOptions::delimiter`]): comma, semicolon, tab or
//!    runs of whitespace ([`RECORDING_DELIMITERS`]), whichever splits the first lines
//!    into the longest block of consistent numeric rows (ties in that order).
//!    Values are numbers or the missing-value tokens of [`crate::table::cells`] (NaN).
//! 3. **Data block**: the longest run of rows with the same field count of which at
//!    least half (and at least two) fields are numbers, extended upwards over numeric
//!    rows with another field count (reported as malformed rows). Anything before it is
//!    a preamble.
//! 4. **Header**: the line just before the data block, if it has the same field count.
//!    Without one, columns must be given by 1-based number.
//! 5. **Columns** by name or number from the options, otherwise recognised from the
//!    header names (see [`read_delimited`]).
//! 6. **Units** from the header (`Accelerometer X (g)`, `acc_x_g`, `t_ms`, ...), the
//!    options overriding them.

use super::TimingIssue;
use super::{
    check_timing, median_step_s, ReadError, Recording, RecordingMeta, SkippedRecord, TimeUnit,
};
use crate::table::cells::{parse_sample_value, unquote, LIST_SEPARATOR};
use crate::table::delimiter::{Delimiter, DelimiterError, RECORDING_DELIMITERS};
use crate::table::{for_each_chunk, ChunkError};
use std::convert::Infallible;
use std::fmt;
use std::path::Path;
use std::str::FromStr;
use vestib_firmware::{AccUnit, GyroUnit};

/// A column chosen on the command line: a header name or a 1-based column number.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ColumnSpec {
    /// A header name, matched case-insensitively: exactly, then without its unit
    /// (`Accelerometer X` for `Accelerometer X (g)`), then as a part of only one name.
    Name(String),
    /// A 1-based column (field) number.
    Index(usize),
}

impl ColumnSpec {
    /// All-digit text (after trimming) is a 1-based column number, anything else a name.
    pub fn parse(s: &str) -> Self {
        let s = s.trim();
        if !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()) {
            // More digits than a usize holds is still a number, one no column has.
            Self::Index(s.parse().unwrap_or(usize::MAX))
        } else {
            Self::Name(s.to_string())
        }
    }

    /// Parses the `COL,COL,COL` of `--acc` and `--gyro` (x, y, z in that order).
    pub fn parse_three(s: &str) -> Result<[Self; 3], ColumnSpecError> {
        let parts: Vec<&str> = s.split(LIST_SEPARATOR).collect();
        if parts.len() != 3 || parts.iter().any(|p| p.trim().is_empty()) {
            return Err(ColumnSpecError::NotThree {
                given: s.to_string(),
            });
        }
        Ok([
            Self::parse(parts[0]),
            Self::parse(parts[1]),
            Self::parse(parts[2]),
        ])
    }
}

/// Why the text of `--acc` or `--gyro` names no three columns (the flag is the
/// caller's to add).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ColumnSpecError {
    /// Not three non-empty names or numbers separated by commas.
    #[error(
        "expected three columns (x,y,z) separated by commas, such as `2,3,4` or \
         `ax,ay,az`, found `{given}`"
    )]
    NotThree {
        /// The text given.
        given: String,
    },
}

impl FromStr for ColumnSpec {
    type Err = Infallible;
    fn from_str(s: &str) -> Result<Self, Infallible> {
        Ok(Self::parse(s))
    }
}

impl fmt::Display for ColumnSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Name(n) => write!(f, "{n}"),
            Self::Index(i) => write!(f, "{i}"),
        }
    }
}

/// How to read a delimited file; every field left `None` is found from the file.
/// Also applied to vestib recordings, where the units and rate override the metadata.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DelimitedOptions {
    /// Accelerometer x, y, z columns (`--acc`).
    pub acc: Option<[ColumnSpec; 3]>,
    /// Gyroscope x, y, z columns (`--gyro`).
    pub gyro: Option<[ColumnSpec; 3]>,
    /// Time column (`--time`).
    pub time: Option<ColumnSpec>,
    /// Unit of the accelerometer columns (`--acc-unit`), overriding the header.
    pub acc_unit: Option<AccUnit>,
    /// Unit of the gyroscope columns (`--gyro-unit`), overriding the header.
    pub gyro_unit: Option<GyroUnit>,
    /// Unit of the time column (`--time-unit`), overriding the header.
    pub time_unit: Option<TimeUnit>,
    /// Sample rate, Hz (`--rate-hz`): gives t = i / rate when there is no time column,
    /// and overrides the rate estimated from the time column.
    pub rate_hz: Option<f64>,
    /// Field delimiter (`--delimiter`); `b' '` means runs of whitespace. ASCII only.
    pub delimiter: Option<u8>,
}

/// How many significant (non-blank, non-comment) lines are examined to find the
/// delimiter, the header and the start of the data.
const DETECT_LINES: usize = 4096;
/// Rows of numbers needed in a row to call it the data block (fewer when the file ends).
const MIN_RUN: usize = 3;

// ---------------------------------------------------------------------------------
// Lines and fields, shared with the vestib reader.

/// One line of a text file.
#[derive(Clone, Copy, Debug)]
pub(super) struct Line<'a> {
    /// 1-based line number.
    pub number: usize,
    /// Byte offset of the line's start in the text.
    pub offset: usize,
    /// The line without its `\n` / `\r\n`.
    pub text: &'a str,
    /// Whether a `\n` ends the line (false only for a last line without one).
    pub terminated: bool,
}

/// Iterates over the lines of a text, from a byte offset at a line start.
pub(super) struct Lines<'a> {
    text: &'a str,
    pos: usize,
    number: usize,
}

impl<'a> Lines<'a> {
    /// All lines of `text`.
    pub fn new(text: &'a str) -> Self {
        Self::from(text, 0, 1)
    }
    /// The lines from `offset` (a line start), numbering the first `number`.
    pub fn from(text: &'a str, offset: usize, number: usize) -> Self {
        Self {
            text,
            pos: offset,
            number,
        }
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = Line<'a>;
    fn next(&mut self) -> Option<Line<'a>> {
        let rest = self.text.get(self.pos..).filter(|r| !r.is_empty())?;
        let (body, terminated, len) = match rest.find('\n') {
            Some(i) => (&rest[..i], true, i + 1),
            None => (rest, false, rest.len()),
        };
        let line = Line {
            number: self.number,
            offset: self.pos,
            text: body.strip_suffix('\r').unwrap_or(body),
            terminated,
        };
        self.pos += len;
        self.number += 1;
        Some(line)
    }
}

/// Blank lines and comment lines (`#`, `//`), skipped everywhere.
pub(super) fn is_skippable(line: &str) -> bool {
    let t = line.trim_start();
    t.is_empty() || t.starts_with('#') || t.starts_with("//")
}

/// `text` without a leading UTF-8 byte-order mark.
pub(super) fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// The error for a field that is not a number, with a hint fitted to what it holds.
#[cold]
pub(super) fn number_error(
    path: &Path,
    line: usize,
    column: usize,
    column_name: Option<&str>,
    field: &str,
) -> ReadError {
    let named = match column_name {
        Some(n) => format!("column {column} ({n})"),
        None => format!("column {column}"),
    };
    let found = if field.is_empty() {
        "an empty field".to_string()
    } else {
        format!("`{}`", excerpt(field))
    };
    let hint = if field.contains(',') && field.replace(',', ".").parse::<f64>().is_ok() {
        "this looks like a decimal comma; re-export the file with decimal points".to_string()
    } else if let Some(c) = [';', '\t', ',', ' ']
        .into_iter()
        .find(|c| field.contains(*c))
    {
        format!(
            "the field contains {:?}: if that separates the fields, pass --delimiter {:?}",
            c, c
        )
    } else {
        "fix or delete the line; write NaN for a missing value".to_string()
    };
    ReadError::new(path, format!("expected a number in {named}, found {found}"))
        .at_line(line)
        .at_column(column)
        .hint(hint)
}

/// At most 40 characters of `s`, for messages.
pub(super) fn excerpt(s: &str) -> String {
    const MAX: usize = 40;
    if s.chars().count() <= MAX {
        s.to_string()
    } else {
        let cut: String = s.chars().take(MAX).collect();
        format!("{cut}...")
    }
}

/// Checks `opts.rate_hz`: a positive finite number of Hz.
pub(super) fn check_rate_option(path: &Path, opts: &DelimitedOptions) -> Result<(), ReadError> {
    match opts.rate_hz {
        Some(rate) if !super::valid_rate_hz(rate) => Err(ReadError::new(
            path,
            format!(
                "the sample rate must be a positive number of Hz, at most {:e}, not {rate}",
                super::MAX_RATE_HZ
            ),
        )
        .hint("pass --rate-hz with the sensor's rate, e.g. --rate-hz 200")),
        _ => Ok(()),
    }
}

/// The delimiter of `--delimiter` (`b' '` is runs of white space), as an error that
/// names the file and the fix.
fn delimiter_option(path: &Path, b: u8) -> Result<Delimiter, ReadError> {
    Delimiter::from_byte(b).map_err(|e| {
        let hint = match e {
            DelimiterError::Reserved(_) => "pass --delimiter with one of , ; | or a tab or space",
            DelimiterError::NotAscii(_) => {
                "pass --delimiter with one ASCII character such as , ; | or a tab"
            }
        };
        ReadError::new(path, e.to_string()).hint(hint)
    })
}

// ---------------------------------------------------------------------------------
// Layout: delimiter, data block, header.

/// Where the data is and how it is split.
struct Layout<'a> {
    delim: Delimiter,
    /// Fields per data row.
    fields: usize,
    /// The first data row.
    first_row: Line<'a>,
    header: Option<Header>,
    /// The significant line just before the data when it is not the header:
    /// (line number, field count).
    before_data: Option<(usize, usize)>,
}

/// The header line: names without surrounding quotes and whitespace.
struct Header {
    line: usize,
    names: Vec<String>,
}

/// Per line under one delimiter: field count and whether it looks like a data row
/// (at least two fields are numbers, and at least half of them).
#[derive(Clone, Copy)]
struct LineClass {
    fields: usize,
    numeric: bool,
}

fn classify<'a>(line: &'a str, delim: Delimiter, buf: &mut Vec<&'a str>) -> LineClass {
    delim.split(line, buf);
    // An empty field is a missing value in a data row, but does not make a line look
    // like one.
    let numbers = buf
        .iter()
        .filter(|f| !f.is_empty() && parse_sample_value(f).is_some())
        .count();
    LineClass {
        fields: buf.len(),
        numeric: numbers >= 2 && 2 * numbers >= buf.len(),
    }
}

/// A candidate data block under one delimiter.
struct Block {
    delim: Delimiter,
    /// Index into the significant lines.
    start: usize,
    fields: usize,
    run: usize,
    classes: Vec<LineClass>,
}

/// The longest run (the later one on a tie) of numeric rows with the same field count
/// that has at least [`MIN_RUN`] rows or reaches the end of the file (a short last line
/// aside): (index of its first line, length).
fn best_block(sig: &[Line], classes: &[LineClass], covers_file: bool) -> Option<(usize, usize)> {
    let n = classes.len();
    let mut best: Option<(usize, usize)> = None;
    let mut i = 0;
    while i < n {
        if !classes[i].numeric {
            i += 1;
            continue;
        }
        let k = classes[i].fields;
        let mut j = i;
        while j < n && classes[j].numeric && classes[j].fields == k {
            j += 1;
        }
        let run = j - i;
        let at_end = covers_file && (j == n || (j + 1 == n && !sig[n - 1].terminated));
        if (run >= MIN_RUN || at_end) && best.is_none_or(|(_, r)| run >= r) {
            best = Some((i, run));
        }
        i = j;
    }
    best
}

fn detect_layout<'a>(
    path: &Path,
    text: &'a str,
    opts: &DelimitedOptions,
) -> Result<Layout<'a>, ReadError> {
    let mut sig: Vec<Line<'a>> = Vec::new();
    let mut covers_file = true;
    for line in Lines::new(text) {
        if is_skippable(line.text) {
            continue;
        }
        if sig.len() == DETECT_LINES {
            covers_file = false;
            break;
        }
        sig.push(line);
    }
    let Some(last) = sig.last() else {
        return Err(
            ReadError::new(path, "the file has no data: only blank or comment lines")
                .hint("check that the recording was saved completely"),
        );
    };
    let delims: Vec<Delimiter> = match opts.delimiter {
        Some(b) => vec![delimiter_option(path, b)?],
        None => RECORDING_DELIMITERS.to_vec(),
    };
    let mut buf = Vec::new();
    let mut best: Option<Block> = None;
    for delim in delims {
        let classes: Vec<LineClass> = sig
            .iter()
            .map(|l| classify(l.text, delim, &mut buf))
            .collect();
        if let Some((start, run)) = best_block(&sig, &classes, covers_file) {
            if best.as_ref().is_none_or(|b| run > b.run) {
                let fields = classes[start].fields;
                best = Some(Block {
                    delim,
                    start,
                    fields,
                    run,
                    classes,
                });
            }
        }
    }
    let Some(block) = best else {
        let seen = if covers_file {
            String::new()
        } else {
            format!(" in the first {DETECT_LINES} lines")
        };
        return Err(ReadError::new(
            path,
            format!(
                "found no rows of numbers{seen}: the last text line is `{}`",
                excerpt(last.text)
            ),
        )
        .at_line(last.number)
        .hint(
            "expected a header line followed by one row of numbers per sample, separated \
             by commas, tabs, semicolons or spaces (or pass --delimiter)",
        ));
    };
    // Malformed rows just above the block (wrong field count) belong to the data, to be
    // reported as such, not to the preamble.
    let mut start = block.start;
    while start > 0 && block.classes[start - 1].numeric {
        start -= 1;
    }
    // A header line that matches the first data row sets the field count, even when a
    // short file has more malformed rows than good ones.
    let fields = match start.checked_sub(1) {
        Some(h) if block.classes[h].fields == block.classes[start].fields => {
            block.classes[h].fields
        }
        _ => block.fields,
    };
    let (header, before_data) = match start.checked_sub(1) {
        Some(h) if block.classes[h].fields == fields => {
            let line = sig[h];
            block.delim.split(line.text, &mut buf);
            let names = buf
                .iter()
                .map(|n| unquote(n).trim().replace("\"\"", "\""))
                .collect();
            (
                Some(Header {
                    line: line.number,
                    names,
                }),
                None,
            )
        }
        Some(h) => (None, Some((sig[h].number, block.classes[h].fields))),
        None => (None, None),
    };
    Ok(Layout {
        delim: block.delim,
        fields,
        first_row: sig[start],
        header,
        before_data,
    })
}

// ---------------------------------------------------------------------------------
// Header names: kind, axis and unit.

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Acc,
    Gyro,
    Time,
}

/// What a header name says.
#[derive(Clone, Debug, PartialEq)]
struct NameInfo {
    /// The name without its unit, lower case.
    base: String,
    /// The unit text: in `(...)` or `[...]` at the end, or a known `_unit` suffix.
    unit: Option<String>,
    kind: Option<Kind>,
    /// 0 = x, 1 = y, 2 = z.
    axis: Option<usize>,
}

/// Names (without unit, lower case, alphanumerics only) taken for a time column.
const TIME_NAMES: [&str; 12] = [
    "t",
    "time",
    "times",
    "timestamp",
    "timestamps",
    "ts",
    "sampletime",
    "elapsedtime",
    "timeelapsed",
    "elapsed",
    "reltime",
    "relativetime",
];

/// Stems that, directly followed by x/y/z, name a sensor axis (`accx`, `gyroz`, `ax`).
const AXIS_STEMS: [&str; 10] = [
    "a",
    "acc",
    "accl",
    "accel",
    "acceleration",
    "accelerometer",
    "g",
    "gyr",
    "gyro",
    "gyroscope",
];

/// Splits a trailing unit off a header name: `Time (s)`, `acc [g]`, `t_ms`, `ax_g`.
fn split_unit(name: &str) -> (&str, Option<&str>) {
    let name = name.trim();
    for (open, close) in [('(', ')'), ('[', ']')] {
        if let Some(inner) = name.strip_suffix(close) {
            if let Some(i) = inner.rfind(open) {
                let base = inner[..i].trim_end();
                if !base.is_empty() {
                    return (base, Some(inner[i + 1..].trim()));
                }
            }
        }
    }
    if let Some((base, suffix)) = name.rsplit_once('_') {
        let known = AccUnit::parse(suffix).is_some()
            || GyroUnit::parse(suffix).is_some()
            || TimeUnit::parse(suffix).is_some();
        if known && !base.is_empty() {
            return (base, Some(suffix));
        }
    }
    (name, None)
}

fn name_info(name: &str) -> NameInfo {
    let (base, unit) = split_unit(name);
    let base = base.to_lowercase();
    let tokens: Vec<&str> = base
        .split(|c: char| !c.is_alphanumeric())
        .filter(|t| !t.is_empty())
        .collect();
    let compact: String = tokens.concat();
    let axis_of = |t: &str| {
        vestib_firmware::frame::AXIS_NAMES
            .iter()
            .position(|a| *a == t)
    };
    let axis_tokens: Vec<usize> = tokens.iter().filter_map(|t| axis_of(t)).collect();
    let axis = match axis_tokens.as_slice() {
        [a] => Some(*a),
        [] => tokens.last().and_then(|t| {
            let (i, _) = t.char_indices().last()?;
            let (stem, letter) = t.split_at(i);
            AXIS_STEMS
                .contains(&stem)
                .then(|| axis_of(letter))
                .flatten()
        }),
        _ => None,
    };
    let is_acc = (compact.contains("acc") && !compact.contains("accur"))
        || matches!(compact.as_str(), "ax" | "ay" | "az");
    let is_gyro = compact.contains("gyr") || matches!(compact.as_str(), "gx" | "gy" | "gz");
    let kind = if TIME_NAMES.contains(&compact.as_str()) {
        Some(Kind::Time)
    } else if is_acc && !is_gyro && axis.is_some() {
        Some(Kind::Acc)
    } else if is_gyro && !is_acc && axis.is_some() {
        Some(Kind::Gyro)
    } else {
        None
    };
    NameInfo {
        base,
        unit: unit.map(str::to_string),
        kind,
        axis,
    }
}

// ---------------------------------------------------------------------------------
// Columns.

/// The columns in use, 0-based.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Columns {
    time: Option<usize>,
    acc: [usize; 3],
    gyro: Option<[usize; 3]>,
}

/// What a column is for, for messages.
#[derive(Clone, Copy)]
struct Role {
    what: &'static str,
    flag: &'static str,
}

const ACC: Role = Role {
    what: "accelerometer",
    flag: "--acc",
};
const GYRO: Role = Role {
    what: "gyroscope",
    flag: "--gyro",
};
const TIME: Role = Role {
    what: "time",
    flag: "--time",
};

/// Everything the column and unit logic needs to know about the file.
struct Context<'p, 'l> {
    path: &'p Path,
    layout: &'l Layout<'l>,
    infos: Vec<NameInfo>,
}

impl Context<'_, '_> {
    fn header(&self) -> Option<&Header> {
        self.layout.header.as_ref()
    }

    /// `5 (Accelerometer X (g))` or `5` for 0-based column `c`.
    fn describe(&self, c: usize) -> String {
        match self.header().and_then(|h| h.names.get(c)) {
            Some(n) => format!("{} ({n})", c + 1),
            None => format!("{}", c + 1),
        }
    }

    fn name_of(&self, c: usize) -> Option<&str> {
        self.header()
            .and_then(|h| h.names.get(c))
            .map(String::as_str)
    }

    /// `the header on line 1 has: Time (s), ...` or why there is no header.
    fn header_summary(&self) -> String {
        match self.header() {
            Some(h) => format!(
                "the header on line {} has columns: {}",
                h.line,
                h.names
                    .iter()
                    .enumerate()
                    .map(|(i, n)| format!("{}: {n}", i + 1))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            None => self.no_header_reason(),
        }
    }

    fn no_header_reason(&self) -> String {
        let first = self.layout.first_row.number;
        match self.layout.before_data {
            Some((line, fields)) => format!(
                "the file has no header: line {line}, just before the data on line {first}, \
                 has {fields} fields but the data rows have {}",
                self.layout.fields
            ),
            None => format!("the file has no header: the data starts on line {first}"),
        }
    }

    fn err(&self, message: impl Into<String>) -> ReadError {
        let e = ReadError::new(self.path, message);
        match self.header() {
            Some(h) => e.at_line(h.line),
            None => e,
        }
    }

    /// Resolves one column given on the command line.
    fn resolve(&self, spec: &ColumnSpec, role: Role) -> Result<usize, ReadError> {
        let k = self.layout.fields;
        match spec {
            ColumnSpec::Index(0) => Err(self
                .err(format!("{} column 0 does not exist", role.what))
                .hint(format!("columns are numbered from 1 in {}", role.flag))),
            ColumnSpec::Index(i) if *i > k => Err(self
                .err(format!(
                    "{} column {i} does not exist: the data rows have {k} fields",
                    role.what
                ))
                .hint(format!("pass {} with column numbers 1 to {k}", role.flag))),
            ColumnSpec::Index(i) => Ok(i - 1),
            ColumnSpec::Name(name) => self.resolve_name(name, role),
        }
    }

    fn resolve_name(&self, name: &str, role: Role) -> Result<usize, ReadError> {
        let Some(header) = self.header() else {
            return Err(ReadError::new(
                self.path,
                format!(
                    "{} column `{name}` is given by name, but {}",
                    role.what,
                    self.no_header_reason()
                ),
            )
            .at_line(self.layout.first_row.number)
            .hint(format!(
                "give columns by 1-based number, e.g. {} 2,3,4",
                role.flag
            )));
        };
        let want = name.trim().to_lowercase();
        let exact: Vec<usize> = (0..header.names.len())
            .filter(|&c| header.names[c].to_lowercase() == want)
            .collect();
        let without_unit: Vec<usize> = (0..header.names.len())
            .filter(|&c| self.infos[c].base == want)
            .collect();
        let part: Vec<usize> = (0..header.names.len())
            .filter(|&c| header.names[c].to_lowercase().contains(&want))
            .collect();
        let found = [exact, without_unit, part]
            .into_iter()
            .find(|m| !m.is_empty())
            .unwrap_or_default();
        match found.as_slice() {
            [c] => Ok(*c),
            [] => Err(self
                .err(format!(
                    "no column named `{name}` ({} {}); {}",
                    role.what,
                    role.flag,
                    self.header_summary()
                ))
                .hint(
                    "names match case-insensitively, in full, without the unit, or by a part \
                     of only one name; or give 1-based column numbers",
                )),
            many => Err(self
                .err(format!(
                    "`{name}` ({} {}) matches several columns: {}",
                    role.what,
                    role.flag,
                    many.iter()
                        .map(|c| self.describe(*c))
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
                .hint(format!(
                    "use the full name or the column number in {}",
                    role.flag
                ))),
        }
    }

    /// x, y, z columns recognised from the header names: `None` when no name is of this
    /// kind, an error when some axis is missing or has several candidates.
    fn auto_three(&self, kind: Kind, role: Role) -> Result<Option<[usize; 3]>, ReadError> {
        let mut per_axis: [Vec<usize>; 3] = Default::default();
        for (c, info) in self.infos.iter().enumerate() {
            if let (Some(k), Some(a)) = (info.kind, info.axis) {
                if k == kind {
                    per_axis[a].push(c);
                }
            }
        }
        if per_axis.iter().all(Vec::is_empty) {
            return Ok(None);
        }
        if let [[x], [y], [z]] = [
            per_axis[0].as_slice(),
            per_axis[1].as_slice(),
            per_axis[2].as_slice(),
        ] {
            return Ok(Some([*x, *y, *z]));
        }
        let list = |cols: &[usize]| match cols {
            [] => "none".to_string(),
            _ => cols
                .iter()
                .map(|c| self.describe(*c))
                .collect::<Vec<_>>()
                .join(" or "),
        };
        let example: Vec<String> = per_axis
            .iter()
            .map(|cols| cols.first().map_or("COL".into(), |c| (c + 1).to_string()))
            .collect();
        Err(self
            .err(format!(
                "cannot tell which columns are the {} x, y, z: x: {}; y: {}; z: {}",
                role.what,
                list(&per_axis[0]),
                list(&per_axis[1]),
                list(&per_axis[2])
            ))
            .hint(format!(
                "choose them with {} COL,COL,COL (header names or 1-based numbers), e.g. {} {}",
                role.flag,
                role.flag,
                example.join(",")
            )))
    }

    fn three(
        &self,
        given: &Option<[ColumnSpec; 3]>,
        kind: Kind,
        role: Role,
    ) -> Result<Option<[usize; 3]>, ReadError> {
        match given {
            Some([x, y, z]) => Ok(Some([
                self.resolve(x, role)?,
                self.resolve(y, role)?,
                self.resolve(z, role)?,
            ])),
            None => self.auto_three(kind, role),
        }
    }

    fn time_column(&self, given: &Option<ColumnSpec>) -> Result<Option<usize>, ReadError> {
        if let Some(spec) = given {
            return self.resolve(spec, TIME).map(Some);
        }
        let found: Vec<usize> = (0..self.infos.len())
            .filter(|&c| self.infos[c].kind == Some(Kind::Time))
            .collect();
        match found.as_slice() {
            [] => Ok(None),
            [c] => Ok(Some(*c)),
            many => Err(self
                .err(format!(
                    "several columns could be the time: {}",
                    many.iter()
                        .map(|c| self.describe(*c))
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
                .hint(format!(
                    "choose one with --time COL, e.g. --time {}",
                    many[0] + 1
                ))),
        }
    }

    fn columns(&self, opts: &DelimitedOptions) -> Result<Columns, ReadError> {
        let Some(acc) = self.three(&opts.acc, Kind::Acc, ACC)? else {
            let hint = if self.header().is_some() {
                "choose them with --acc COL,COL,COL (header names or 1-based numbers)"
            } else {
                "choose them with --acc COL,COL,COL (1-based numbers), e.g. --acc 2,3,4"
            };
            return Err(self
                .err(format!(
                    "no accelerometer columns found: {}",
                    self.header_summary()
                ))
                .hint(hint));
        };
        let gyro = self.three(&opts.gyro, Kind::Gyro, GYRO)?;
        let time = self.time_column(&opts.time)?;
        if time.is_none() && opts.rate_hz.is_none() {
            return Err(self
                .err(format!("no time column found: {}", self.header_summary()))
                .hint("pass --time COL (name or 1-based number) or --rate-hz HZ"));
        }
        Ok(Columns { time, acc, gyro })
    }

    /// The unit shared by columns `cols`, parsed with `parse`, for the error naming a
    /// column whose unit is missing or unknown.
    fn unit_of<U: Copy + PartialEq>(
        &self,
        cols: &[usize],
        role: Role,
        parse: impl Fn(&str) -> Option<U>,
        flag_and_choices: &str,
    ) -> Result<U, ReadError> {
        let mut found: Option<(usize, U)> = None;
        for &c in cols {
            let unit = self.infos.get(c).and_then(|i| i.unit.as_deref());
            let parsed = unit.and_then(&parse);
            let Some(u) = parsed else {
                let what = match unit {
                    Some(text) => format!("its unit `{text}` is not one vestib knows"),
                    None if self.header().is_some() => "its name gives no unit".to_string(),
                    None => "the file has no header to give its unit".to_string(),
                };
                return Err(self
                    .err(format!(
                        "the unit of {} column {} is unknown: {what}",
                        role.what,
                        self.describe(c)
                    ))
                    .at_column(c + 1)
                    .hint(format!("pass {flag_and_choices}")));
            };
            match found {
                Some((first, v)) if v != u => {
                    return Err(self
                        .err(format!(
                            "{} columns {} and {} have different units",
                            role.what,
                            self.describe(first),
                            self.describe(c)
                        ))
                        .at_column(c + 1)
                        .hint(format!("pass {flag_and_choices} to say which is right")));
                }
                _ => found = Some((c, u)),
            }
        }
        // `cols` is never empty; the fallback only keeps this free of panics.
        found.map(|(_, u)| u).ok_or_else(|| self.err("no columns"))
    }

    /// The units of the columns in use: `opts`, else the header. When more than one
    /// cannot be resolved, one error lists them all with the flag that fixes each.
    fn units(
        &self,
        cols: &Columns,
        opts: &DelimitedOptions,
    ) -> Result<(AccUnit, Option<GyroUnit>, Option<TimeUnit>), ReadError> {
        let acc_unit = match opts.acc_unit {
            Some(u) => Ok(u),
            None => self.unit_of(
                &cols.acc,
                ACC,
                AccUnit::parse,
                &format!("--acc-unit {}", AccUnit::CHOICES),
            ),
        };
        let gyro_unit = match (cols.gyro, opts.gyro_unit) {
            (None, _) => Ok(None),
            (Some(_), Some(u)) => Ok(Some(u)),
            (Some(g), None) => self
                .unit_of(
                    &g,
                    GYRO,
                    GyroUnit::parse,
                    &format!("--gyro-unit {}", GyroUnit::CHOICES),
                )
                .map(Some),
        };
        let time_unit = match (cols.time, opts.time_unit) {
            (None, _) => Ok(None),
            (Some(_), Some(u)) => Ok(Some(u)),
            (Some(t), None) => self
                .unit_of(
                    &[t],
                    TIME,
                    TimeUnit::parse,
                    &format!("--time-unit {}", TimeUnit::CHOICES),
                )
                .map(Some),
        };
        match (acc_unit, gyro_unit, time_unit) {
            (Ok(a), Ok(g), Ok(t)) => Ok((a, g, t)),
            (a, g, t) => {
                let errors: Vec<ReadError> =
                    [a.err(), g.err(), t.err()].into_iter().flatten().collect();
                Err(self.all_of(errors))
            }
        }
    }

    /// One error for several: each problem on its own line with its fix.
    fn all_of(&self, mut errors: Vec<ReadError>) -> ReadError {
        if errors.len() == 1 {
            return errors.remove(0);
        }
        let mut message = format!("{} things cannot be resolved:", errors.len());
        for e in &errors {
            let at = e
                .column
                .map(|c| format!("column {c}: "))
                .unwrap_or_default();
            message += &format!("\n  - {at}{}", e.message);
            if let Some(h) = &e.hint {
                message += &format!(" ({h})");
            }
        }
        let hints: Vec<&str> = errors.iter().filter_map(|e| e.hint.as_deref()).collect();
        let mut out = self.err(message);
        if !hints.is_empty() {
            out = out.hint(hints.join("; "));
        }
        out
    }

    /// `source_columns` metadata: which columns were read, e.g.
    /// `time=1 (Time (s)); acc=5 (Accelerometer X (g)),6 (...),7 (...)`.
    fn source_columns(&self, cols: &Columns) -> String {
        let three = |c: [usize; 3]| c.map(|c| self.describe(c)).join(",");
        let mut parts = Vec::new();
        if let Some(t) = cols.time {
            parts.push(format!("time={}", self.describe(t)));
        }
        parts.push(format!("acc={}", three(cols.acc)));
        if let Some(g) = cols.gyro {
            parts.push(format!("gyro={}", three(g)));
        }
        parts.join("; ")
    }
}

// ---------------------------------------------------------------------------------
// Reading.

/// Reads a delimited text file of IMU samples.
///
/// Columns come from `opts` or are recognised from the header (names compared in lower
/// case, unit removed):
/// - **accelerometer**: contains `acc` (not `accur`) and names one axis: a lone `x`,
///   `y` or `z` word (`Accelerometer X (g)`, `acc_x`) or a stem directly followed by
///   the letter (`AccX`, `accel_z`), or exactly `ax`, `ay`, `az`;
/// - **gyroscope**: the same with `gyr` (`Gyroscope X (deg/s)`, `gyro_x`, `GyrZ`), or
///   exactly `gx`, `gy`, `gz`;
/// - **time**: `t`, `time`, `timestamp`, `ts`, `t_s`, `time_ms`, `Timestamp (us)`, ...
///
/// Several candidates for one role are an error naming them and the flag to choose
/// with. Gyroscope columns are optional. Units come from `(unit)`, `[unit]` or a
/// `_unit` suffix unless `opts` gives them. Time stamps are converted to seconds and
/// kept as given; without a time column t = i / `opts.rate_hz`.
///
/// Errors name the file, the 1-based line and column, and what was expected. A last
/// line that is short and has no line end (a truncated write) is skipped and listed in
/// [`Recording::skipped`]. `NaN`, `nan`, `NA` read as NaN.
pub fn read_delimited(
    path: &Path,
    text: &str,
    opts: &DelimitedOptions,
) -> Result<Recording, ReadError> {
    let text = strip_bom(text);
    if text.trim().is_empty() {
        return Err(
            ReadError::new(path, "the file is empty: expected a header and samples")
                .hint("check that the recording was saved completely"),
        );
    }
    check_rate_option(path, opts)?;
    with_layout(path, text, opts, |s| whole_file(path, text, opts, s))
}

/// What reading a delimited text settles before its rows: the layout, the columns,
/// the units, the options with the preamble's rate. [`read_delimited`] and
/// [`DelimitedStream`] both go through it.
struct Settled<'c, 'p, 'l> {
    ctx: &'c Context<'p, 'l>,
    cols: Columns,
    acc_unit: AccUnit,
    gyro_unit: Option<GyroUnit>,
    time_unit: Option<TimeUnit>,
    /// The options, with the rate the preamble states when the user gives none.
    stated: DelimitedOptions,
}

/// Detects the layout of `text`, resolves its columns and units, and runs `f` on them.
fn with_layout<T>(
    path: &Path,
    text: &str,
    opts: &DelimitedOptions,
    f: impl FnOnce(&Settled) -> Result<T, ReadError>,
) -> Result<T, ReadError> {
    let layout = detect_layout(path, text, opts)?;
    // A rate the preamble states (`// Sample rate: 50.0Hz`, `Sample Rate: 100 Hz`,
    // ActiLife's `at 30 Hz`) when the user gives none.
    let data_line = layout
        .header
        .as_ref()
        .map_or(layout.first_row.number, |h| h.line);
    let mut stated = opts.clone();
    stated.rate_hz = opts.rate_hz.or_else(|| preamble_rate_hz(text, data_line));
    let infos = match &layout.header {
        Some(h) => h.names.iter().map(|n| name_info(n)).collect(),
        None => Vec::new(),
    };
    let ctx = Context {
        path,
        layout: &layout,
        infos,
    };
    let cols = ctx.columns(&stated)?;
    let (acc_unit, gyro_unit, time_unit) = ctx.units(&cols, &stated)?;
    f(&Settled {
        ctx: &ctx,
        cols,
        acc_unit,
        gyro_unit,
        time_unit,
        stated,
    })
}

/// The rows of a whole text, as a recording.
fn whole_file(
    path: &Path,
    text: &str,
    given: &DelimitedOptions,
    s: &Settled,
) -> Result<Recording, ReadError> {
    let (ctx, cols, opts) = (s.ctx, &s.cols, &s.stated);
    let (acc_unit, gyro_unit, time_unit) = (s.acc_unit, s.gyro_unit, s.time_unit);
    let given_rate_hz = given.rate_hz;
    let rows = parse_rows(ctx, text, cols, time_unit)?;
    let t_s = match cols.time {
        Some(_) => rows.t,
        None => {
            let rate = opts.rate_hz.unwrap_or(1.0);
            (0..rows.acc.len()).map(|i| i as f64 / rate).collect()
        }
    };
    let mut timing = check_timing(&t_s, Some(&rows.lines));
    // A broken time column (repeated or constant stamps) gives way to the user's rate.
    let broken = timing
        .iter()
        .filter(|i| matches!(i, TimingIssue::NonMonotonic { .. }))
        .count();
    let t_s = match (cols.time, given_rate_hz) {
        (Some(_), Some(rate)) if broken > 0 => {
            let t: Vec<f64> = (0..t_s.len()).map(|i| i as f64 / rate).collect();
            timing = vec![TimingIssue::Replaced {
                broken,
                rate_hz: rate,
            }];
            t
        }
        _ => t_s,
    };
    let rate_hz = opts
        .rate_hz
        .or_else(|| median_step_s(&t_s).map(|h| 1.0 / h));
    let meta = RecordingMeta {
        rate_hz,
        acc_unit: Some(acc_unit),
        gyro_unit,
        extra: vec![("source_columns".to_string(), ctx.source_columns(cols))],
        ..RecordingMeta::default()
    };
    Ok(Recording {
        source: path.to_path_buf(),
        meta,
        t_s,
        acc: rows.acc,
        gyro: rows.gyro,
        timing,
        skipped: rows.skipped,
    })
}

/// The rest of a delimited file after its first bytes, parsed with their layout a
/// chunk at a time (see [`super::RecordingStream`]).
#[derive(Clone, Debug)]
pub struct DelimitedRest {
    /// The first bytes, to a line end, whose layout the rest follows.
    prefix: String,
    opts: DelimitedOptions,
    /// Byte offset in the file where the rest starts.
    at: u64,
    /// 1-based number of the rest's first line.
    first_line: usize,
}

impl DelimitedRest {
    pub(super) fn new(prefix: String, opts: DelimitedOptions, at: u64) -> Self {
        let first_line = prefix.bytes().filter(|b| *b == b'\n').count() + 1;
        Self {
            prefix,
            opts,
            at,
            first_line,
        }
    }

    /// Hands the accelerometer values of every row after the prefix to `f`, in file
    /// order, up to `chunk_bytes` of text at a time (values in the file's unit; the
    /// time column is not read: the prefix gives the rate). Rows the whole-file reader
    /// would stop at stop this one with the same error; a last row cut short is
    /// skipped and returned.
    pub fn for_each(
        &self,
        path: &Path,
        chunk_bytes: usize,
        f: &mut dyn FnMut(&[[f64; 3]]),
    ) -> Result<Vec<SkippedRecord>, ReadError> {
        let text = strip_bom(&self.prefix);
        with_layout(path, text, &self.opts, |s| {
            let mut samples = Vec::new();
            let mut skipped = Vec::new();
            let read = for_each_chunk(path, self.at, chunk_bytes, self.first_line, |text, line| {
                samples.clear();
                let mut fields: Vec<&str> = Vec::with_capacity(s.ctx.layout.fields);
                for l in Lines::from(text, 0, line) {
                    if is_skippable(l.text) {
                        continue;
                    }
                    s.ctx.layout.delim.split(l.text, &mut fields);
                    match parse_row(s.ctx, &l, &fields, &s.cols) {
                        Ok((_, acc, _)) => samples.push(acc),
                        Err(RowProblem::Truncated(r)) => skipped.push(r),
                        Err(RowProblem::Error(e)) => return Err(e),
                    }
                }
                if !samples.is_empty() {
                    f(&samples);
                }
                Ok(())
            });
            match read {
                Ok(()) => Ok(skipped),
                Err(ChunkError::Rows(e)) => Err(e),
                Err(ChunkError::Table(e)) => Err(ReadError::from_table(path, e)),
            }
        })
    }
}

/// The sample rate stated in the lines before line `before` (1-based): a line that
/// names a rate (`Sample rate: 100.0Hz`, `Update Rate: 60 Hz`) or says `at N Hz`, Hz.
pub(super) fn preamble_rate_hz(text: &str, before: usize) -> Option<f64> {
    text.lines()
        .take(before.saturating_sub(1))
        .find_map(|line| {
            let l = line.to_ascii_lowercase();
            let hz = l.find("hz")?;
            let head = l[..hz].trim_end();
            // After the last character that is not part of the number (which may be
            // several bytes long: the fuzzer found `Ր01hz`).
            let start = head
                .char_indices()
                .rev()
                .find(|&(_, c)| !(c.is_ascii_digit() || c == '.'))
                .map_or(0, |(i, c)| i + c.len_utf8());
            let number: f64 = head[start..].parse().ok()?;
            let before_number = head[..start].trim_end();
            let names_rate =
                l.contains("rate") || before_number.ends_with(" at") || before_number == "at";
            (names_rate && super::valid_rate_hz(number)).then_some(number)
        })
}

/// The parsed data block.
struct Rows {
    /// Time stamps in seconds (empty without a time column).
    t: Vec<f64>,
    acc: Vec<[f64; 3]>,
    gyro: Option<Vec<[f64; 3]>>,
    /// 1-based file line of each sample.
    lines: Vec<usize>,
    skipped: Vec<SkippedRecord>,
}

/// Why a row could not be read: an error, or a truncated last line to skip.
enum RowProblem {
    Error(ReadError),
    Truncated(SkippedRecord),
}

fn parse_rows(
    ctx: &Context,
    text: &str,
    cols: &Columns,
    time_unit: Option<TimeUnit>,
) -> Result<Rows, ReadError> {
    let layout = ctx.layout;
    let first = layout.first_row;
    // Rough row count from the first row's length, to allocate once.
    let estimate = ((text.len() - first.offset) / (first.text.len() + 1).max(8)).min(1 << 22);
    let mut rows = Rows {
        t: Vec::with_capacity(if cols.time.is_some() { estimate } else { 0 }),
        acc: Vec::with_capacity(estimate),
        gyro: cols.gyro.map(|_| Vec::with_capacity(estimate)),
        lines: Vec::with_capacity(estimate),
        skipped: Vec::new(),
    };
    let mut fields: Vec<&str> = Vec::with_capacity(layout.fields);
    for line in Lines::from(text, first.offset, first.number) {
        if is_skippable(line.text) {
            continue;
        }
        layout.delim.split(line.text, &mut fields);
        match parse_row(ctx, &line, &fields, cols) {
            Ok((t, acc, gyro)) => {
                if let (Some(t), Some(unit), Some(c)) = (t, time_unit, cols.time) {
                    let t = unit.value_to_seconds(t);
                    super::check_time_stamp(ctx.path, line.number, c + 1, t)?;
                    rows.t.push(t);
                }
                rows.acc.push(acc);
                if let (Some(g), Some(v)) = (rows.gyro.as_mut(), gyro) {
                    g.push(v);
                }
                rows.lines.push(line.number);
            }
            Err(RowProblem::Truncated(s)) => rows.skipped.push(s),
            Err(RowProblem::Error(e)) => return Err(e),
        }
    }
    if rows.acc.is_empty() {
        return Err(
            ReadError::new(ctx.path, "the file has no complete data row")
                .at_line(first.number)
                .hint("check that the recording was saved completely"),
        );
    }
    Ok(rows)
}

type Sample = (Option<f64>, [f64; 3], Option<[f64; 3]>);

fn parse_row(
    ctx: &Context,
    line: &Line,
    fields: &[&str],
    cols: &Columns,
) -> Result<Sample, RowProblem> {
    let k = ctx.layout.fields;
    if fields.len() != k {
        if !line.terminated && fields.len() < k {
            return Err(RowProblem::Truncated(truncated(line, fields.len(), k)));
        }
        return Err(RowProblem::Error(field_count_error(
            ctx,
            line,
            fields.len(),
        )));
    }
    let num = |c: usize| -> Result<f64, RowProblem> {
        let field = fields[c];
        parse_sample_value(field).ok_or_else(|| {
            if !line.terminated && field.is_empty() {
                RowProblem::Truncated(truncated(line, c, k))
            } else {
                RowProblem::Error(number_error(
                    ctx.path,
                    line.number,
                    c + 1,
                    ctx.name_of(c),
                    field,
                ))
            }
        })
    };
    let three = |c: [usize; 3]| -> Result<[f64; 3], RowProblem> {
        Ok([num(c[0])?, num(c[1])?, num(c[2])?])
    };
    let t = cols.time.map(&num).transpose()?;
    let acc = three(cols.acc)?;
    let gyro = cols.gyro.map(three).transpose()?;
    Ok((t, acc, gyro))
}

#[cold]
fn truncated(line: &Line, found: usize, expected: usize) -> SkippedRecord {
    SkippedRecord {
        line: line.number,
        reason: format!(
            "the last line has {found} of {expected} fields and no line end \
             (a truncated write?)"
        ),
    }
}

#[cold]
fn field_count_error(ctx: &Context, line: &Line, found: usize) -> ReadError {
    let k = ctx.layout.fields;
    let as_in = match ctx.header() {
        Some(h) => format!("as in the header on line {}", h.line),
        None => format!("as on line {}", ctx.layout.first_row.number),
    };
    ReadError::new(
        ctx.path,
        format!("expected {k} fields {as_in}, found {found}"),
    )
    .at_line(line.number)
    .at_column(found.min(k) + 1)
    .hint(format!(
        "fields are {} separated; fix or delete the line: every row needs a value (or \
             NaN) for every column",
        ctx.layout.delim
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path() -> &'static Path {
        Path::new("test.csv")
    }

    fn read(text: &str, opts: &DelimitedOptions) -> Result<Recording, ReadError> {
        read_delimited(path(), text, opts)
    }

    fn three(s: &str) -> Option<[ColumnSpec; 3]> {
        Some(ColumnSpec::parse_three(s).expect("three columns"))
    }

    #[test]
    fn preamble_rates_as_devices_state_them() {
        let rate = |pre: &str| preamble_rate_hz(&format!("{pre}\nt,ax,ay,az\n"), 2);
        assert_eq!(rate("// Sample rate: 50.0Hz"), Some(50.0));
        assert_eq!(rate("Sample Rate: 100 Hz"), Some(100.0));
        assert_eq!(
            rate("--- ActiLife v6.13.4 date format M/d/yyyy at 30 Hz  Filter Normal"),
            Some(30.0)
        );
        assert_eq!(rate("Low-pass filter 5 Hz"), None);
        assert_eq!(rate("Sample rate: fast"), None);
        // Only lines before the header count.
        assert_eq!(preamble_rate_hz("t,ax,ay,az\n# rate 10 Hz\n", 1), None);
        // Fuzzing (issue 18): a multi-byte letter just before the number panicked on a
        // byte index inside it.
        assert_eq!(rate("Sample rate \u{550}100Hz"), Some(100.0));
        assert_eq!(
            preamble_rate_hz("Tros\u{550}01hzensit3\n.454688,-44", 2),
            None
        );
    }

    #[test]
    fn column_spec_parse() {
        assert_eq!(ColumnSpec::parse(" 12 "), ColumnSpec::Index(12));
        assert_eq!(ColumnSpec::parse("acc_x"), ColumnSpec::Name("acc_x".into()));
        assert_eq!(ColumnSpec::parse("x1"), ColumnSpec::Name("x1".into()));
        assert_eq!(
            ColumnSpec::parse_three("2,ay, 4").expect("ok"),
            [
                ColumnSpec::Index(2),
                ColumnSpec::Name("ay".into()),
                ColumnSpec::Index(4)
            ]
        );
        assert!(ColumnSpec::parse_three("2,3").is_err());
        assert!(ColumnSpec::parse_three("2,,4").is_err());
    }

    #[test]
    fn header_names_are_recognised() {
        let cases = [
            ("Accelerometer X (g)", Some(Kind::Acc), Some(0), Some("g")),
            ("acc_y", Some(Kind::Acc), Some(1), None),
            ("AccZ", Some(Kind::Acc), Some(2), None),
            ("ax", Some(Kind::Acc), Some(0), None),
            ("acc_x_g", Some(Kind::Acc), Some(0), Some("g")),
            ("accel_z [m/s^2]", Some(Kind::Acc), Some(2), Some("m/s^2")),
            (
                "Gyroscope Y (deg/s)",
                Some(Kind::Gyro),
                Some(1),
                Some("deg/s"),
            ),
            ("gz", Some(Kind::Gyro), Some(2), None),
            ("GyroX_dps", Some(Kind::Gyro), Some(0), Some("dps")),
            ("Time (s)", Some(Kind::Time), None, Some("s")),
            ("Timestamp (us)", Some(Kind::Time), None, Some("us")),
            ("t_s", Some(Kind::Time), None, Some("s")),
            ("time_ms", Some(Kind::Time), None, Some("ms")),
            ("Magnetometer X (uT)", None, Some(0), Some("uT")),
            ("Acc max", None, None, None),
            ("Barometer (hPa)", None, None, Some("hPa")),
        ];
        for (name, kind, axis, unit) in cases {
            let info = name_info(name);
            assert_eq!(info.kind, kind, "{name}");
            if kind != Some(Kind::Time) {
                assert_eq!(info.axis, axis, "{name}");
            }
            assert_eq!(info.unit.as_deref(), unit, "{name}");
        }
    }

    #[test]
    fn ngimu_file_is_auto_detected() {
        let Some(p) = crate::testdata::shared_data("imu/ngimu/sensors.csv", "ngimu_file") else {
            return;
        };
        let text = std::fs::read_to_string(&p).expect("readable");
        let rec = read_delimited(&p, &text, &DelimitedOptions::default()).expect("reads");
        assert_eq!(rec.t_s.len(), 499);
        assert_eq!(rec.acc.len(), 499);
        assert_eq!(rec.acc[0], [0.02310539, 0.008920567, 1.00004]);
        let gyro = rec.gyro.as_ref().expect("gyro found");
        assert_eq!(gyro.len(), 499);
        assert_eq!(gyro[0], [-4.378757, -0.2601407, -0.002004489]);
        assert_eq!(rec.t_s[0], 0.0);
        assert_eq!(rec.t_s[1], 0.020248413);
        assert_eq!(rec.meta.acc_unit, Some(AccUnit::G));
        assert_eq!(rec.meta.gyro_unit, Some(GyroUnit::DegPerS));
        let rate = rec.meta.rate_hz.expect("rate");
        assert!((rate - 49.4).abs() < 0.1, "rate {rate}");
        assert!(rec.skipped.is_empty());
        let (key, cols) = &rec.meta.extra[0];
        assert_eq!(key, "source_columns");
        assert!(cols.starts_with("time=1 (Time (s)); acc=5 (Accelerometer X (g))"));
    }

    #[test]
    fn xio3_file_time_in_microseconds() {
        let Some(p) = crate::testdata::shared_data("imu/xio3/Inertial.csv", "xio3_file") else {
            return;
        };
        let text = std::fs::read_to_string(&p).expect("readable");
        let rec = read_delimited(&p, &text, &DelimitedOptions::default()).expect("reads");
        assert_eq!(rec.acc.len(), 500);
        assert_eq!(rec.t_s[0], 392.093562);
        assert_eq!(rec.t_s[1], 392.113596);
        assert_eq!(rec.acc[0], [-0.003369, -0.004980, 0.997518]);
        assert_eq!(
            rec.gyro.as_ref().expect("gyro")[0],
            [0.032334, 0.119268, 0.027162]
        );
        assert_eq!(rec.meta.acc_unit, Some(AccUnit::G));
        let rate = rec.meta.rate_hz.expect("rate");
        assert!(rate > 40.0 && rate < 60.0, "rate {rate}");
    }

    #[test]
    fn semicolon_file_with_preamble() {
        let text = "Exported by Logger 2.1\nSubject: 12\n\nt_ms;acc_x_g;acc_y_g;acc_z_g\n\
                    0;0.1;0.2;1.0\n10;0.1;0.2;1.1\n20;0.1;0.3;1.0\n";
        let rec = read(text, &DelimitedOptions::default()).expect("reads");
        assert_eq!(rec.t_s, vec![0.0, 0.01, 0.02]);
        assert_eq!(rec.acc[1], [0.1, 0.2, 1.1]);
        assert_eq!(rec.gyro, None);
        assert_eq!(rec.meta.acc_unit, Some(AccUnit::G));
        assert_eq!(rec.meta.rate_hz, Some(100.0));
    }

    #[test]
    fn numeric_preamble_table_is_not_the_data() {
        let text = "Calibration matrix:\n1,0,0\n0,1,0\n0,0,1\nt_s,ax_g,ay_g,az_g\n\
                    0,0.1,0.2,1\n0.1,0.1,0.2,1\n0.2,0.1,0.2,1\n";
        let rec = read(text, &DelimitedOptions::default()).expect("reads");
        assert_eq!(rec.t_s, vec![0.0, 0.1, 0.2]);
        assert_eq!(rec.acc[0], [0.1, 0.2, 1.0]);
    }

    #[test]
    fn tab_file_with_comments_and_units_in_brackets() {
        let text = "// device 7\n# free comment\nrecorded on Monday\n\
                    time [s]\tax [m/s2]\tay [m/s2]\taz [m/s2]\tgx [rad/s]\tgy [rad/s]\tgz [rad/s]\n\
                    0.00\t0\t0\t9.8\t0.1\t0.2\t0.3\n\
                    0.01\t0\t0.1\t9.8\t0.1\t0.2\t0.3\n\
                    # a pause marker\n\
                    0.02\t0\t0.2\t9.8\t0.1\t0.2\t0.4\n";
        let rec = read(text, &DelimitedOptions::default()).expect("reads");
        assert_eq!(rec.acc.len(), 3);
        assert_eq!(rec.acc[2], [0.0, 0.2, 9.8]);
        assert_eq!(rec.gyro.as_ref().expect("gyro")[2], [0.1, 0.2, 0.4]);
        assert_eq!(rec.meta.acc_unit, Some(AccUnit::Mps2));
        assert_eq!(rec.meta.gyro_unit, Some(GyroUnit::RadPerS));
        assert!(rec.timing.is_empty(), "{:?}", rec.timing);
    }

    #[test]
    fn whitespace_file_with_preamble() {
        let text = "IMU log, sensor 3\nrate unknown\n  t_s    AccX_g   AccY_g   AccZ_g\n\
                    0.0   0.01  0.02  0.98\n   0.5   0.01  0.02  0.99  \n1.0 0.0 0.0 1.0\n";
        let rec = read(text, &DelimitedOptions::default()).expect("reads");
        assert_eq!(rec.t_s, vec![0.0, 0.5, 1.0]);
        assert_eq!(rec.acc[1], [0.01, 0.02, 0.99]);
        assert_eq!(rec.meta.rate_hz, Some(2.0));
    }

    #[test]
    fn headerless_file_with_index_columns_and_rate() {
        let text = "1,0.1,0.2,0.9\n2,0.1,0.2,1.0\n3,0.2,0.2,1.0\n4,0.2,0.3,1.0\n";
        let opts = DelimitedOptions {
            acc: three("2,3,4"),
            acc_unit: Some(AccUnit::G),
            rate_hz: Some(100.0),
            ..Default::default()
        };
        let rec = read(text, &opts).expect("reads");
        assert_eq!(rec.t_s, vec![0.0, 0.01, 0.02, 0.03]);
        assert_eq!(rec.acc[3], [0.2, 0.3, 1.0]);
        assert_eq!(rec.meta.rate_hz, Some(100.0));

        // Without a unit the error names the column and the flag.
        let opts = DelimitedOptions {
            acc_unit: None,
            ..opts
        };
        let e = read(text, &opts).expect_err("unit unknown");
        assert_eq!(e.column, Some(2));
        assert!(e.message.contains("accelerometer column 2"), "{e}");
        assert!(e
            .hint
            .as_deref()
            .unwrap_or("")
            .contains("--acc-unit V|counts|g|m/s2"));

        // Names without a header: error pointing at numbers.
        let opts = DelimitedOptions {
            acc: three("ax,ay,az"),
            acc_unit: Some(AccUnit::G),
            rate_hz: Some(100.0),
            ..Default::default()
        };
        let e = read(text, &opts).expect_err("no header");
        assert!(e.message.contains("no header"), "{e}");
        assert!(e.hint.as_deref().unwrap_or("").contains("--acc 2,3,4"));

        // Neither a time column nor a rate.
        let opts = DelimitedOptions {
            acc: three("2,3,4"),
            acc_unit: Some(AccUnit::G),
            ..Default::default()
        };
        let e = read(text, &opts).expect_err("no time");
        assert!(e.hint.as_deref().unwrap_or("").contains("--rate-hz"), "{e}");
    }

    #[test]
    fn columns_by_name_and_options_override_units() {
        let text = "time,a1,a2,a3,acc_x\n0,1,2,3,9\n1,1,2,3,9\n2,1,2,3,9\n";
        let opts = DelimitedOptions {
            acc: three("A1,a2,4"),
            time: Some(ColumnSpec::parse("TIME")),
            time_unit: Some(TimeUnit::Milliseconds),
            acc_unit: Some(AccUnit::Volts),
            ..Default::default()
        };
        let rec = read(text, &opts).expect("reads");
        assert_eq!(rec.acc[0], [1.0, 2.0, 3.0]);
        assert_eq!(rec.t_s[2], 0.002);
        assert_eq!(rec.meta.acc_unit, Some(AccUnit::Volts));

        let opts = DelimitedOptions {
            acc: three("a,a2,a3"),
            ..opts
        };
        let e = read(text, &opts).expect_err("ambiguous");
        assert!(e.message.contains("matches several columns"), "{e}");
        assert_eq!(e.line, Some(1));
    }

    #[test]
    fn ambiguous_auto_detection_lists_candidates() {
        let text = "t (s),Acc X (g),Acc Y (g),Acc Z (g),\
                    High-g Acc X (g),High-g Acc Y (g),High-g Acc Z (g)\n\
                    0,0,0,1,0,0,1\n0.1,0,0,1,0,0,1\n0.2,0,0,1,0,0,1\n";
        let e = read(text, &DelimitedOptions::default()).expect_err("ambiguous");
        assert!(
            e.message.contains("2 (Acc X (g)) or 5 (High-g Acc X (g))"),
            "{e}"
        );
        assert!(
            e.hint.as_deref().unwrap_or("").contains("--acc 2,3,4"),
            "{e}"
        );
        let opts = DelimitedOptions {
            acc: three("5,6,7"),
            ..Default::default()
        };
        assert_eq!(read(text, &opts).expect("chosen").acc.len(), 3);
    }

    #[test]
    fn unknown_units_name_the_column_and_flag() {
        let text = "t_s,ax (mg),ay (mg),az (mg)\n0,1,2,3\n1,1,2,3\n2,1,2,3\n";
        let e = read(text, &DelimitedOptions::default()).expect_err("unit");
        assert_eq!((e.line, e.column), (Some(1), Some(2)));
        assert!(e.message.contains("`mg`"), "{e}");
        assert!(e.hint.as_deref().unwrap_or("").contains("--acc-unit"));

        let text = "time,ax_g,ay_g,az_g\n0,1,2,3\n1,1,2,3\n2,1,2,3\n";
        let e = read(text, &DelimitedOptions::default()).expect_err("time unit");
        assert!(
            e.hint
                .as_deref()
                .unwrap_or("")
                .contains("--time-unit s|ms|us"),
            "{e}"
        );

        let text = "t_s,ax_g,ay_g,az_g,gx,gy,gz\n0,1,2,3,0,0,0\n1,1,2,3,0,0,0\n2,1,2,3,0,0,0\n";
        let e = read(text, &DelimitedOptions::default()).expect_err("gyro unit");
        assert!(
            e.hint
                .as_deref()
                .unwrap_or("")
                .contains("--gyro-unit deg/s|rad/s"),
            "{e}"
        );
    }

    #[test]
    fn wrong_field_count_names_line_and_header() {
        let text = "t_s,ax_g,ay_g,az_g\n0,1,2,3\n0.1,1,2,3\n0.2,1,2\n0.3,1,2,3\n";
        let e = read(text, &DelimitedOptions::default()).expect_err("short row");
        assert_eq!(e.line, Some(4));
        assert_eq!(e.column, Some(4));
        assert!(
            e.message
                .contains("expected 4 fields as in the header on line 1, found 3"),
            "{e}"
        );
        // A bad second row is still reported as such, not taken as preamble.
        let text = "t_s,ax_g,ay_g,az_g\n0,1,2,3\n0.1,1,2,3,4\n0.2,1,2,3\n0.3,1,2,3\n0.4,1,2,3\n";
        let e = read(text, &DelimitedOptions::default()).expect_err("long row");
        assert_eq!(e.line, Some(3));
        assert!(e.message.contains("found 5"), "{e}");
        // In a two-row file the header still sets the field count.
        let text = "t_s,ax_g,ay_g,az_g\n0,1,2,3\n0.1,1,2\n";
        let e = read(text, &DelimitedOptions::default()).expect_err("short last row");
        assert_eq!(e.line, Some(3));
        assert!(e
            .message
            .contains("expected 4 fields as in the header on line 1, found 3"));
    }

    #[test]
    fn text_in_a_number_field() {
        let text = "t_s,ax_g,ay_g,az_g\n0,1,2,3\n0.1,1,abc,3\n0.2,1,2,3\n0.3,1,2,3\n";
        let e = read(text, &DelimitedOptions::default()).expect_err("text");
        assert_eq!((e.line, e.column), (Some(3), Some(3)));
        assert_eq!(
            e.message,
            "expected a number in column 3 (ay_g), found `abc`"
        );
        assert!(e.to_string().starts_with("test.csv, line 3, column 3: "));
    }

    #[test]
    fn empty_and_header_only_files() {
        let e = read("", &DelimitedOptions::default()).expect_err("empty");
        assert!(e.message.contains("empty"), "{e}");
        let e = read("  \n\n", &DelimitedOptions::default()).expect_err("blank");
        assert!(e.message.contains("empty"), "{e}");
        let e = read("# only a comment\n", &DelimitedOptions::default()).expect_err("comment");
        assert!(e.message.contains("no data"), "{e}");
        let e = read("t_s,ax_g,ay_g,az_g\n", &DelimitedOptions::default()).expect_err("header");
        assert_eq!(e.line, Some(1));
        assert!(e.message.contains("no rows of numbers"), "{e}");
    }

    #[test]
    fn gaps_and_non_monotonic_time_are_reported() {
        let text = "t_s,ax_g,ay_g,az_g\n0.0,0,0,1\n0.1,0,0,1\n0.2,0,0,1\n0.5,0,0,1\n\
                    0.6,0,0,1\n0.55,0,0,1\n0.65,0,0,1\n";
        let rec = read(text, &DelimitedOptions::default()).expect("reads");
        assert_eq!(rec.timing.len(), 2, "{:?}", rec.timing);
        match rec.timing[0] {
            TimingIssue::Gap { index, line, .. } => assert_eq!((index, line), (3, Some(5))),
            ref other => panic!("expected a gap, got {other:?}"),
        }
        match rec.timing[1] {
            TimingIssue::NonMonotonic { index, line, .. } => {
                assert_eq!((index, line), (5, Some(7)))
            }
            ref other => panic!("expected non-monotonic, got {other:?}"),
        }
    }

    #[test]
    fn truncated_last_line_is_skipped() {
        let text = "t_s,ax_g,ay_g,az_g\r\n0,1,2,3\r\n0.1,1,2,3\r\n0.2,1,2,3\r\n0.3,1,";
        let rec = read(text, &DelimitedOptions::default()).expect("reads");
        assert_eq!(rec.acc.len(), 3);
        assert_eq!(rec.skipped.len(), 1);
        assert_eq!(rec.skipped[0].line, 5);
        assert!(rec.skipped[0].reason.contains("truncated"));
        // The same line with a line end is an error.
        let e = read(&format!("{text}\n"), &DelimitedOptions::default()).expect_err("short");
        assert_eq!(e.line, Some(5));
    }

    #[test]
    fn nan_tokens_are_kept() {
        let text = "t_s,ax_g,ay_g,az_g\n0,NaN,2,3\n0.1,1,nan,3\n0.2,1,2,NA\n0.3,1,2,3\n";
        let rec = read(text, &DelimitedOptions::default()).expect("reads");
        assert!(rec.acc[0][0].is_nan());
        assert!(rec.acc[1][1].is_nan());
        assert!(rec.acc[2][2].is_nan());
        assert_eq!(rec.acc[3], [1.0, 2.0, 3.0]);
    }

    #[test]
    fn quoted_header_and_explicit_delimiter() {
        let text = "\u{feff}\"Time (s)\"|\"Acc, X (g)\"|\"Acc, Y (g)\"|\"Acc, Z (g)\"\n\
                    0|1|2|3\n1|1|2|3\n";
        let opts = DelimitedOptions {
            delimiter: Some(b'|'),
            ..Default::default()
        };
        let rec = read(text, &opts).expect("reads");
        assert_eq!(rec.acc, vec![[1.0, 2.0, 3.0]; 2]);
        let text = "\"Time (s)\",\"Acc, X (g)\",\"Acc, Y (g)\",\"Acc, Z (g)\"\n\
                    \"0\",\"1\",\"2\",\"3\"\n0.5,1,2,3\n1,1,2,3\n";
        let rec = read(text, &DelimitedOptions::default()).expect("reads");
        assert_eq!(rec.t_s, vec![0.0, 0.5, 1.0]);
    }

    #[test]
    fn no_panic_on_odd_input() {
        let inputs = [
            "\n\n,\n",
            ",,,,\n,,,\n",
            "1\n2\n3\n",
            "a,b\n1,2\n",
            "\"\n\"\"\n",
            "t_s,ax_g,ay_g,az_g\n0,1,2,3\n\u{0}\u{1},\n",
            "é,ü\n1,2\n3,4\n5,6\n",
            "ax (),ay [],az (\n1,2,3\n",
        ];
        for text in inputs {
            let _ = read(text, &DelimitedOptions::default());
            let opts = DelimitedOptions {
                acc: three("1,2,99"),
                rate_hz: Some(1.0),
                delimiter: Some(0xff),
                ..Default::default()
            };
            let _ = read(text, &opts);
        }
    }
}
