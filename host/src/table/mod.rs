//! The one reader of CSV-like tables: study tables (`vestib stats`, `vestib study`),
//! DHI answers, epoch files (ActiLife epoch CSV, `vestib counts` output), on the `csv`
//! crate.
//!
//! The rules, each defined once here:
//! - **Delimiter** ([`delimiter`]): comma, semicolon or tab, whichever occurs most
//!   often outside quotes in the header line (ties in that order), unless the caller
//!   fixes it.
//! - **Quotes**: a `"` quoted field may hold the delimiter, a line break and doubled
//!   quotes (RFC 4180).
//! - **Text**: UTF-8 (a byte-order mark is skipped), LF or CRLF line ends; every cell
//!   is trimmed.
//! - **Rows**: the header is the first non-blank line; blank lines and rows of empty
//!   cells (as spreadsheets leave them) are skipped; every other row has the header's
//!   number of fields. Line numbers are the file's own, counting blank lines.
//! - **Missing values and numbers** ([`cells`]): empty, `NA`, `N/A`, `NaN`, `.`, `-`;
//!   `.` or a single `,` as the decimal mark.
//!
//! [`Reader`] streams the rows (epoch files of a million rows are read without keeping
//! them); [`Table`] keeps every cell in one buffer and reads columns by name.

pub mod cells;
pub mod delimiter;

pub use cells::{is_missing, parse_decimal, MISSING_TOKENS};
pub use delimiter::Delimiter;

use std::path::{Path, PathBuf};

/// Why a table could not be read, or a column not used: the file, the line and column,
/// what was expected and what to do.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// The file could not be read at all.
    #[error("{}: cannot read the file: {source}\n  hint: check the path and that you may read it", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// Bytes that are not UTF-8.
    #[error(
        "{}, line {line}: the file is not UTF-8 text\n  hint: save it as UTF-8 (in Excel: \
         \"CSV UTF-8\"); Latin-1 / Windows-1252 exports with accented text must be \
         converted first",
        path.display()
    )]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// 1-based line of the first bad byte.
        line: usize,
    },
    /// No header line: the file is empty or blank.
    #[error("{}: the file is empty: expected a header line naming the columns\n  hint: check that the right file was given and saved completely", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// The CSV syntax is broken (an unbalanced quote, ...).
    #[error(
        "{}{}: cannot read the CSV: {message}\n  hint: check the quoting: a field with the \
         delimiter or a quote in it must be quoted, and quotes in it doubled",
        path.display(),
        line.map(|l| format!(", line {l}")).unwrap_or_default()
    )]
    Syntax {
        /// The file.
        path: PathBuf,
        /// 1-based line, when known.
        line: Option<usize>,
        /// The csv crate's description.
        message: String,
    },
    /// A row whose number of fields differs from the header's.
    #[error(
        "{}, line {line}: expected {expected} fields as in the header (line {header_line}), \
         found {found}\n  hint: check for a missing or extra delimiter ({delimiter}) on that \
         line; a field containing the delimiter must be quoted, and a missing value is an \
         empty field",
        path.display()
    )]
    FieldCount {
        /// The file.
        path: PathBuf,
        /// 1-based line of the row.
        line: usize,
        /// Fields in the row.
        found: usize,
        /// Fields in the header.
        expected: usize,
        /// 1-based line of the header.
        header_line: usize,
        /// The delimiter the table was read with.
        delimiter: Delimiter,
    },
    /// Two columns with the same name (case-insensitive).
    #[error("{}, line {line}: column `{name}` appears twice (columns {first} and {second}); rename one", path.display())]
    DuplicateColumn {
        /// The file.
        path: PathBuf,
        /// 1-based line of the header.
        line: usize,
        /// The repeated name.
        name: String,
        /// 1-based column numbers of the two.
        first: usize,
        /// See `first`.
        second: usize,
    },
    /// A column asked for by name is not there.
    #[error("{}: no column `{name}`; the columns are: {}", path.display(), columns.join(", "))]
    NoColumn {
        /// The file.
        path: PathBuf,
        /// The name asked for.
        name: String,
        /// The header's names.
        columns: Vec<String>,
    },
    /// A number too large for statistics on it to stay finite.
    #[error("{}, line {line}, column `{column}`: `{cell}` is beyond {max:e} in magnitude; no measurement in a study table is that large (its square would overflow the statistics)", path.display())]
    OutOfRange {
        /// The file.
        path: PathBuf,
        /// 1-based line of the row.
        line: usize,
        /// The column's name.
        column: String,
        /// The cell.
        cell: String,
        /// [`cells::MAX_TABLE_MAGNITUDE`].
        max: f64,
    },
    /// A cell of a numeric column that is neither a number nor missing.
    #[error("{}, line {line}, column `{column}`: `{cell}` is not a number (use an empty cell or NA for a missing value)", path.display())]
    NotNumber {
        /// The file.
        path: PathBuf,
        /// 1-based line of the row.
        line: usize,
        /// The column's name.
        column: String,
        /// The cell.
        cell: String,
    },
    /// A binary outcome column with other than two values, or a value that is not one.
    #[error("{}{}: {message}", path.display(), line.map(|l| format!(", line {l}")).unwrap_or_default())]
    NotBinary {
        /// The file.
        path: PathBuf,
        /// 1-based line of the offending row, when one is.
        line: Option<usize>,
        /// What was found and what to do.
        message: String,
    },
}

/// How to read a table; [`Options::default`] detects the delimiter and takes the first
/// non-blank line as the header.
#[derive(Clone, Copy, Debug, Default)]
pub struct Options {
    /// The delimiter; `None`: detected from the header line ([`delimiter::detect`]).
    pub delimiter: Option<u8>,
    /// `false`: there is no header line, the first row is data and the columns are
    /// named by number (`1`, `2`, ...).
    pub no_header: bool,
    /// Reject two columns with the same name (case-insensitive).
    pub unique_names: bool,
}

/// The text of a file: UTF-8 checked, byte-order mark removed.
pub fn read_text(path: &Path) -> Result<String, TableError> {
    let bytes = std::fs::read(path).map_err(|source| TableError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    text_of(path, bytes)
}

/// `bytes` as UTF-8 text; the error names the line of the first bad byte.
pub fn text_of(path: &Path, bytes: Vec<u8>) -> Result<String, TableError> {
    match String::from_utf8(bytes) {
        Ok(mut text) => {
            if text.starts_with('\u{feff}') {
                text.drain(..'\u{feff}'.len_utf8());
            }
            Ok(text)
        }
        Err(e) => {
            let upto = &e.as_bytes()[..e.utf8_error().valid_up_to()];
            let line = upto.iter().filter(|b| **b == b'\n').count() + 1;
            Err(TableError::NotUtf8 {
                path: path.to_path_buf(),
                line,
            })
        }
    }
}

/// Longest line [`for_each_chunk`] holds, bytes (a longer one is not a table's row).
pub const MAX_CHUNK_LINE: usize = 16 << 20;

/// Why [`for_each_chunk`] stopped: the file (reading, UTF-8, a line too long), or the
/// caller's error on a chunk.
#[derive(Debug)]
pub enum ChunkError<E> {
    /// Reading the text failed.
    Table(TableError),
    /// The caller's function failed.
    Rows(E),
}

/// The text of `path` from byte `at` (a line start) to its end, in pieces of about
/// `chunk_bytes` that end at a line end (the last may not), each handed to `f` with the
/// 1-based number of its first line (`first_line` for the first). Memory stays at a
/// few pieces whatever the file's size: the readers that stream a long file (counts of
/// a week-long CSV) use it.
pub fn for_each_chunk<E>(
    path: &Path,
    at: u64,
    chunk_bytes: usize,
    first_line: usize,
    mut f: impl FnMut(&str, usize) -> Result<(), E>,
) -> Result<(), ChunkError<E>> {
    use std::io::{Read, Seek, SeekFrom};
    let io = |source| {
        ChunkError::Table(TableError::Read {
            path: path.to_path_buf(),
            source,
        })
    };
    let mut file = std::fs::File::open(path).map_err(io)?;
    file.seek(SeekFrom::Start(at)).map_err(io)?;
    let chunk_bytes = chunk_bytes.max(1);
    let mut carry: Vec<u8> = Vec::with_capacity(2 * chunk_bytes);
    let mut buf = vec![0u8; chunk_bytes];
    let mut line = first_line;
    loop {
        let n = file.read(&mut buf).map_err(io)?;
        carry.extend_from_slice(&buf[..n]);
        let end = match (n, carry.iter().rposition(|b| *b == b'\n')) {
            (0, _) => carry.len(),
            (_, Some(i)) => i + 1,
            (_, None) if carry.len() > MAX_CHUNK_LINE => {
                return Err(ChunkError::Table(TableError::Syntax {
                    path: path.to_path_buf(),
                    line: Some(line),
                    message: format!("a line longer than {} MiB", MAX_CHUNK_LINE >> 20),
                }));
            }
            (_, None) => continue,
        };
        let text = std::str::from_utf8(&carry[..end]).map_err(|e| {
            let upto = &carry[..e.valid_up_to()];
            ChunkError::Table(TableError::NotUtf8 {
                path: path.to_path_buf(),
                line: line + upto.iter().filter(|b| **b == b'\n').count(),
            })
        })?;
        if !text.is_empty() {
            f(text, line).map_err(ChunkError::Rows)?;
        }
        line += text.bytes().filter(|b| *b == b'\n').count();
        carry.drain(..end);
        if n == 0 {
            return Ok(());
        }
    }
}

/// The rows of a table, one at a time.
pub struct Reader<'t> {
    path: &'t Path,
    text: &'t [u8],
    csv: csv::Reader<&'t [u8]>,
    delimiter: u8,
    headers: Vec<String>,
    header_line: usize,
    /// A first data row read while finding the header (headerless tables).
    pending: Option<(usize, csv::StringRecord)>,
    /// The record as the csv crate parsed it, and its cells trimmed: two buffers
    /// reused row after row (the csv crate's own trimming allocates a record per row).
    raw: csv::StringRecord,
    record: csv::StringRecord,
    /// Line counting: byte position scanned so far and the line it is on.
    scanned: usize,
    line: usize,
}

impl<'t> Reader<'t> {
    /// A reader over `text` (no byte-order mark), whose first line is line
    /// `first_line` of the file `path` (1 for a whole file; more when a caller has
    /// consumed a preamble).
    pub fn new(
        path: &'t Path,
        text: &'t str,
        first_line: usize,
        opts: Options,
    ) -> Result<Self, TableError> {
        let header_text =
            text.lines()
                .find(|l| !l.trim().is_empty())
                .ok_or_else(|| TableError::Empty {
                    path: path.to_path_buf(),
                })?;
        let delimiter = opts
            .delimiter
            .unwrap_or_else(|| delimiter::detect(header_text));
        let csv = csv::ReaderBuilder::new()
            .delimiter(delimiter)
            .has_headers(false)
            .flexible(true)
            .from_reader(text.as_bytes());
        let mut reader = Reader {
            path,
            text: text.as_bytes(),
            csv,
            delimiter,
            headers: Vec::new(),
            header_line: first_line,
            pending: None,
            raw: csv::StringRecord::new(),
            record: csv::StringRecord::new(),
            scanned: 0,
            line: first_line,
        };
        let line = reader.next_record()?.ok_or_else(|| TableError::Empty {
            path: path.to_path_buf(),
        })?;
        let first = reader.record.clone();
        reader.header_line = line;
        if opts.no_header {
            reader.headers = (1..=first.len()).map(|i| i.to_string()).collect();
            reader.pending = Some((line, first));
        } else {
            reader.headers = first.iter().map(str::to_string).collect();
        }
        if opts.unique_names {
            reader.check_unique()?;
        }
        Ok(reader)
    }

    fn check_unique(&self) -> Result<(), TableError> {
        let h = &self.headers;
        for (i, name) in h.iter().enumerate() {
            if let Some(j) = h[..i].iter().position(|o| o.eq_ignore_ascii_case(name)) {
                return Err(TableError::DuplicateColumn {
                    path: self.path.to_path_buf(),
                    line: self.header_line,
                    name: name.clone(),
                    first: j + 1,
                    second: i + 1,
                });
            }
        }
        Ok(())
    }

    /// The column names (trimmed), or `1`, `2`, ... without a header.
    pub fn headers(&self) -> &[String] {
        &self.headers
    }

    /// The 1-based line of the header (of the first row without one).
    pub fn header_line(&self) -> usize {
        self.header_line
    }

    /// The first cell of a headerless table's first row, before it is read.
    pub fn first_cell(&self) -> Option<&str> {
        self.pending.as_ref().and_then(|(_, rec)| rec.get(0))
    }

    /// The delimiter in use.
    pub fn delimiter(&self) -> u8 {
        self.delimiter
    }

    /// Reads the next non-blank record into `self.record` (cells trimmed) and returns
    /// its 1-based line, whatever its width.
    fn next_record(&mut self) -> Result<Option<usize>, TableError> {
        loop {
            let more = self
                .csv
                .read_record(&mut self.raw)
                .map_err(|e| TableError::Syntax {
                    path: self.path.to_path_buf(),
                    line: e.position().map(|p| self.line_at(p.byte())),
                    message: e.to_string(),
                })?;
            if !more {
                return Ok(None);
            }
            if self.raw.iter().any(|c| c.trim().len() != c.len()) {
                self.record.clear();
                for cell in self.raw.iter() {
                    self.record.push_field(cell.trim());
                }
                self.record.set_position(self.raw.position().cloned());
            } else {
                std::mem::swap(&mut self.raw, &mut self.record);
            }
            if self.record.iter().all(str::is_empty) {
                continue; // a blank line, or a row of empty cells
            }
            let line = match self.record.position().map(csv::Position::byte) {
                Some(byte) => self.line_at(byte),
                None => self.line,
            };
            return Ok(Some(line));
        }
    }

    /// The line of the first character at or after byte `pos` that is not a line end
    /// (the csv crate's record position is where the previous record ended).
    fn line_at(&mut self, pos: u64) -> usize {
        let mut at = usize::try_from(pos)
            .unwrap_or(usize::MAX)
            .min(self.text.len());
        while matches!(self.text.get(at), Some(b'\r' | b'\n')) {
            at += 1;
        }
        if at >= self.scanned {
            self.line += self.text[self.scanned..at.min(self.text.len())]
                .iter()
                .filter(|b| **b == b'\n')
                .count();
            self.scanned = at;
        }
        self.line
    }

    /// The next data row (line, cells), each with the header's number of fields;
    /// `None` at the end. The cells are borrowed until the next call.
    pub fn next_row(&mut self) -> Result<Option<(usize, &csv::StringRecord)>, TableError> {
        let line = match self.pending.take() {
            Some((line, rec)) => {
                self.record = rec;
                line
            }
            None => match self.next_record()? {
                Some(line) => line,
                None => return Ok(None),
            },
        };
        if self.record.len() != self.headers.len() {
            return Err(TableError::FieldCount {
                path: self.path.to_path_buf(),
                line,
                found: self.record.len(),
                expected: self.headers.len(),
                header_line: self.header_line,
                delimiter: Delimiter::Byte(self.delimiter),
            });
        }
        Ok(Some((line, &self.record)))
    }
}

/// A table's cells by column name, kept in one buffer (a million-row file is one
/// allocation, not six million); [`Table::cell`] reads one.
#[derive(Clone, Debug)]
pub struct Table {
    /// The file (or the name given to [`Table::parse`]).
    pub path: PathBuf,
    /// Column names, trimmed.
    pub headers: Vec<String>,
    /// 1-based line of the header.
    pub header_line: usize,
    /// The delimiter the table was read with.
    pub delimiter: u8,
    /// All cells, trimmed, row after row.
    buf: String,
    /// End of each cell in `buf` (row-major, `headers.len()` per row).
    ends: Vec<usize>,
    /// 1-based line number of each row in the file.
    pub lines: Vec<usize>,
}

impl Table {
    /// Reads a table file (column names unique, delimiter detected).
    pub fn read(path: &Path) -> Result<Table, TableError> {
        let text = read_text(path)?;
        Self::parse(path, &text)
    }

    /// [`Table::read`] on text already read; `path` names it in messages.
    pub fn parse(path: &Path, text: &str) -> Result<Table, TableError> {
        let opts = Options {
            unique_names: true,
            ..Options::default()
        };
        Self::parse_with(path, text.trim_start_matches('\u{feff}'), opts)
    }

    /// A table from text (no byte-order mark) with the given options.
    pub fn parse_with(path: &Path, text: &str, opts: Options) -> Result<Table, TableError> {
        let mut reader = Reader::new(path, text, 1, opts)?;
        let mut buf = String::with_capacity(text.len());
        let mut ends = Vec::new();
        let mut lines = Vec::new();
        while let Some((line, rec)) = reader.next_row()? {
            for c in rec.iter() {
                buf.push_str(c);
                ends.push(buf.len());
            }
            lines.push(line);
        }
        Ok(Table {
            path: path.to_path_buf(),
            headers: reader.headers,
            header_line: reader.header_line,
            delimiter: reader.delimiter,
            buf,
            ends,
            lines,
        })
    }

    /// Rows (not counting the header).
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// Whether the table has no rows.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// The trimmed cell of row `r` (0-based), column `c`.
    pub fn cell(&self, r: usize, c: usize) -> &str {
        let i = r * self.headers.len() + c;
        let start = if i == 0 { 0 } else { self.ends[i - 1] };
        &self.buf[start..self.ends[i]]
    }

    /// The cells of row `r`.
    pub fn row(&self, r: usize) -> impl Iterator<Item = &str> {
        (0..self.headers.len()).map(move |c| self.cell(r, c))
    }

    /// Index of a column by name (case-insensitive).
    pub fn column(&self, name: &str) -> Result<usize, TableError> {
        self.find(name).ok_or_else(|| TableError::NoColumn {
            path: self.path.clone(),
            name: name.to_string(),
            columns: self.headers.clone(),
        })
    }

    /// Index of a column by name (case-insensitive), if present.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.headers
            .iter()
            .position(|h| h.eq_ignore_ascii_case(name.trim()))
    }

    /// The first of several accepted names that is present.
    pub fn find_any(&self, names: &[&str]) -> Option<usize> {
        names.iter().find_map(|n| self.find(n))
    }

    /// A numeric column; missing cells ([`is_missing`]) are NaN, text is an error that
    /// names the line.
    pub fn numeric(&self, name: &str) -> Result<Vec<f64>, TableError> {
        let c = self.column(name)?;
        self.numeric_at(c)
    }

    /// [`Table::numeric`] of column index `c`.
    pub fn numeric_at(&self, c: usize) -> Result<Vec<f64>, TableError> {
        (0..self.len())
            .map(|r| {
                let cell = self.cell(r, c);
                if is_missing(cell) {
                    return Ok(f64::NAN);
                }
                let v = parse_decimal(cell).ok_or_else(|| TableError::NotNumber {
                    path: self.path.clone(),
                    line: self.lines[r],
                    column: self.headers[c].clone(),
                    cell: cell.to_string(),
                })?;
                if v.abs() > cells::MAX_TABLE_MAGNITUDE {
                    return Err(TableError::OutOfRange {
                        path: self.path.clone(),
                        line: self.lines[r],
                        column: self.headers[c].clone(),
                        cell: cell.to_string(),
                        max: cells::MAX_TABLE_MAGNITUDE,
                    });
                }
                Ok(v)
            })
            .collect()
    }

    /// A text column (trimmed cells; missing cells are empty strings).
    pub fn text(&self, name: &str) -> Result<Vec<String>, TableError> {
        let c = self.column(name)?;
        Ok((0..self.len())
            .map(|r| {
                let cell = self.cell(r, c);
                if is_missing(cell) {
                    String::new()
                } else {
                    cell.to_string()
                }
            })
            .collect())
    }

    /// A 0/1 outcome from a column: numbers 0 and 1, or two labels of which `event`
    /// (or, by default, one of yes/true/y/sim/s) is 1. Missing cells are NaN.
    pub fn binary(&self, name: &str, event: Option<&str>) -> Result<Vec<f64>, TableError> {
        let c = self.column(name)?;
        let cells: Vec<&str> = (0..self.len()).map(|r| self.cell(r, c)).collect();
        let mut labels: Vec<String> = Vec::new();
        for cell in &cells {
            if !is_missing(cell) && !labels.iter().any(|l| l.eq_ignore_ascii_case(cell)) {
                labels.push(cell.to_string());
            }
        }
        let err = |line: Option<usize>, message: String| TableError::NotBinary {
            path: self.path.clone(),
            line,
            message,
        };
        if labels.len() > 2 {
            return Err(err(
                None,
                format!(
                    "outcome `{}` has {} distinct values ({}); a binary outcome needs two",
                    self.headers[c],
                    labels.len(),
                    labels.join(", ")
                ),
            ));
        }
        if let Some(e) = event {
            if !labels.iter().any(|l| l.eq_ignore_ascii_case(e)) {
                return Err(err(
                    None,
                    format!(
                        "--event `{e}` does not occur in `{}` (values: {})",
                        self.headers[c],
                        labels.join(", ")
                    ),
                ));
            }
        }
        let numeric01 = labels
            .iter()
            .all(|l| matches!(l.parse::<f64>(), Ok(v) if v == 0.0 || v == 1.0));
        cells
            .iter()
            .zip(&self.lines)
            .map(|(cell, line)| {
                if is_missing(cell) {
                    return Ok(f64::NAN);
                }
                let is_event = match event {
                    Some(e) => Some(cell.eq_ignore_ascii_case(e)),
                    None if numeric01 => cell.parse::<f64>().ok().map(|v| v == 1.0),
                    None => yes_no(cell),
                };
                match is_event {
                    Some(true) => Ok(1.0),
                    Some(false) => Ok(0.0),
                    None => Err(err(
                        Some(*line),
                        format!(
                            "column `{}`: `{cell}` is neither 0/1 nor yes/no; name the event \
                             value with --event (values: {})",
                            self.headers[c],
                            labels.join(", ")
                        ),
                    )),
                }
            })
            .collect()
    }
}

/// `yes`/`no` and their spellings in English and Portuguese (`y`, `true`, `sim`, `s`;
/// `n`, `false`, `não`, `nao`), case-insensitive: the one reading of a yes/no cell.
pub fn yes_no(cell: &str) -> Option<bool> {
    let l = cell.trim().to_lowercase();
    if ["yes", "true", "y", "sim", "s", "1"].contains(&l.as_str()) {
        Some(true)
    } else if ["no", "false", "n", "não", "nao", "0"].contains(&l.as_str()) {
        Some(false)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_semicolons_bom_crlf_and_reports_bad_cells() {
        let p = Path::new("t.csv");
        let t = Table::parse(
            p,
            "\u{feff}id;x;y\r\nA;1,5;yes\r\nB;NA;no\r\n\r\nC;3;yes\r\n",
        )
        .unwrap();
        assert_eq!(t.headers, ["id", "x", "y"]);
        assert_eq!(t.lines, [2, 3, 5]);
        let x = t.numeric("X").unwrap();
        assert_eq!(x[0], 1.5);
        assert!(x[1].is_nan());
        assert_eq!(t.binary("y", None).unwrap(), [1.0, 0.0, 1.0]);
        let t = Table::parse(p, "id,x\nA,1\nB,abc\n").unwrap();
        let e = t.numeric("x").unwrap_err().to_string();
        assert!(
            e.contains("t.csv, line 3, column `x`: `abc` is not a number"),
            "{e}"
        );
        let e = t.numeric("z").unwrap_err().to_string();
        assert!(e.contains("no column `z`; the columns are: id, x"), "{e}");
        let e = Table::parse(p, "id,x\nA,1,2\n").unwrap_err().to_string();
        assert!(
            e.contains("line 2: expected 2 fields as in the header (line 1), found 3"),
            "{e}"
        );
        let e = Table::parse(p, "id,x,X\n").unwrap_err().to_string();
        assert!(e.contains("column `X` appears twice"), "{e}");
        let t = Table::parse(p, "id,g\nA,red\nB,blue\nC,green\n").unwrap();
        let e = t.binary("g", None).unwrap_err().to_string();
        assert!(e.contains("3 distinct values"), "{e}");
    }

    #[test]
    fn line_numbers_quotes_and_headerless_tables() {
        let p = Path::new("q.csv");
        // A quoted field over two lines, blank lines and a row of empty cells.
        let text = "\r\n\"a\",b\r\n\"x\r\ny\",1\r\n,\r\n\r\nz,2\r\nw,oops,3\r\n";
        let mut r = Reader::new(p, text, 1, Options::default()).unwrap();
        assert_eq!(r.header_line(), 2);
        assert_eq!(r.headers(), ["a", "b"]);
        let (line, rec) = r.next_row().unwrap().unwrap();
        assert_eq!((line, &rec[0]), (3, "x\r\ny"));
        let (line, _) = r.next_row().unwrap().unwrap();
        assert_eq!(line, 7);
        let e = r.next_row().unwrap_err().to_string();
        assert!(e.starts_with("q.csv, line 8: expected 2 fields"), "{e}");
        assert!(e.contains("(comma)"), "{e}");
        // A preamble consumed by the caller: lines continue from `first_line`.
        let opts = Options {
            no_header: true,
            ..Options::default()
        };
        let mut r = Reader::new(p, "1;2;3\n4;5;6\n", 11, opts).unwrap();
        assert_eq!(r.headers(), ["1", "2", "3"]);
        assert_eq!(r.next_row().unwrap().unwrap().0, 11);
        assert_eq!(r.next_row().unwrap().unwrap().0, 12);
        assert!(r.next_row().unwrap().is_none());
        let e = Table::parse(p, " \n\n").unwrap_err().to_string();
        assert!(e.starts_with("q.csv: the file is empty"), "{e}");
        let e = text_of(p, b"a,b\n\xff,1\n".to_vec())
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("q.csv, line 2: the file is not UTF-8 text"),
            "{e}"
        );
    }
}
