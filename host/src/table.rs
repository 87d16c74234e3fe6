//! Tables in and out for the study analyses: [`Table`] reads any CSV with a header
//! (the files `vestib epochs`, `vestib dhi` and spreadsheets write) into named columns;
//! [`TextTable`] prints results laid out as SPSS's output viewer shows them, with its
//! number format ([`spss`]: three decimals, no leading zero, `.000` for p < 0.0005).

use std::path::{Path, PathBuf};

/// A CSV file's cells by column name. Delimiter (comma, semicolon or tab) detected from
/// the header; UTF-8 BOM and CRLF accepted; every row must have the header's width.
///
/// The cells are kept in one buffer (a million-row file is one allocation, not six
/// million); [`Table::cell`] reads one.
#[derive(Clone, Debug)]
pub struct Table {
    pub path: PathBuf,
    pub headers: Vec<String>,
    /// All cells, trimmed, row after row.
    buf: String,
    /// End of each cell in `buf` (row-major, `headers.len()` per row).
    ends: Vec<usize>,
    /// 1-based line number of each row in the file.
    pub lines: Vec<usize>,
}

/// Cells that mean "missing": empty, `NA`, `NaN`, `.` (SPSS's system-missing), `-`.
pub fn is_missing(cell: &str) -> bool {
    let c = cell.trim();
    c.is_empty()
        || c.eq_ignore_ascii_case("na")
        || c.eq_ignore_ascii_case("nan")
        || c == "."
        || c == "-"
}

impl Table {
    pub fn read(path: &Path) -> Result<Table, String> {
        let bytes =
            std::fs::read(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        let text = String::from_utf8(bytes).map_err(|e| {
            format!(
                "{}: not UTF-8 text (byte {}); save it as UTF-8 CSV",
                path.display(),
                e.utf8_error().valid_up_to()
            )
        })?;
        Self::parse(path, &text)
    }

    pub fn parse(path: &Path, text: &str) -> Result<Table, String> {
        let text = text.trim_start_matches('\u{feff}');
        let first = text.lines().next().unwrap_or("");
        if first.trim().is_empty() {
            return Err(format!(
                "{}: empty file or empty first line; expected a header line naming the columns",
                path.display()
            ));
        }
        let delimiter = [b',', b';', b'\t']
            .into_iter()
            .max_by_key(|&d| first.bytes().filter(|&b| b == d).count())
            .unwrap_or(b',');
        let mut reader = csv::ReaderBuilder::new()
            .delimiter(delimiter)
            .has_headers(true)
            .flexible(true)
            .from_reader(text.as_bytes());
        let headers: Vec<String> = reader
            .headers()
            .map_err(|e| format!("{}, line 1: {e}", path.display()))?
            .iter()
            .map(|h| h.trim().to_string())
            .collect();
        for (i, h) in headers.iter().enumerate() {
            if let Some(j) = headers[..i].iter().position(|o| o.eq_ignore_ascii_case(h)) {
                return Err(format!(
                    "{}, line 1: column `{h}` appears twice (columns {} and {}); rename one",
                    path.display(),
                    j + 1,
                    i + 1
                ));
            }
        }
        let ncol = headers.len();
        let mut buf = String::with_capacity(text.len());
        let mut ends = Vec::new();
        let mut lines = Vec::new();
        let mut rec = csv::StringRecord::new();
        loop {
            match reader.read_record(&mut rec) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => return Err(format!("{}: {e}", path.display())),
            }
            let line = rec.position().map_or(0, |p| p.line() as usize);
            if rec.len() == 1 && rec.get(0).is_some_and(|c| c.trim().is_empty()) {
                continue; // blank line
            }
            if rec.len() != ncol {
                return Err(format!(
                    "{}, line {line}: {} fields, but the header has {ncol} columns; every row needs one cell per column (empty for missing)",
                    path.display(),
                    rec.len(),
                ));
            }
            for c in rec.iter() {
                buf.push_str(c.trim());
                ends.push(buf.len());
            }
            lines.push(line);
        }
        Ok(Table {
            path: path.to_path_buf(),
            headers,
            buf,
            ends,
            lines,
        })
    }

    /// Rows (not counting the header).
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// The trimmed cell of row `r` (0-based), column `c`.
    pub fn cell(&self, r: usize, c: usize) -> &str {
        let i = r * self.headers.len() + c;
        let start = if i == 0 { 0 } else { self.ends[i - 1] };
        &self.buf[start..self.ends[i]]
    }

    /// Index of a column by name (case-insensitive).
    pub fn column(&self, name: &str) -> Result<usize, String> {
        self.find(name).ok_or_else(|| {
            format!(
                "{}: no column `{name}`; the columns are: {}",
                self.path.display(),
                self.headers.join(", ")
            )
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
    pub fn numeric(&self, name: &str) -> Result<Vec<f64>, String> {
        let c = self.column(name)?;
        self.numeric_at(c)
    }

    pub fn numeric_at(&self, c: usize) -> Result<Vec<f64>, String> {
        (0..self.len())
            .map(|r| {
                let cell = self.cell(r, c);
                if is_missing(cell) {
                    return Ok(f64::NAN);
                }
                let parsed = if cell.contains(',') {
                    cell.replace(',', ".").parse::<f64>()
                } else {
                    cell.parse::<f64>()
                };
                parsed.ok().filter(|v| v.is_finite()).ok_or_else(|| {
                    format!(
                        "{}, line {}, column `{}`: `{cell}` is not a number (use an empty cell or NA for a missing value)",
                        self.path.display(),
                        self.lines[r],
                        self.headers[c]
                    )
                })
            })
            .collect()
    }

    /// A text column (trimmed cells; missing cells are empty strings).
    pub fn text(&self, name: &str) -> Result<Vec<String>, String> {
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
    /// (or, by default, one of yes/true/y/sim/1) is 1. Missing cells are NaN.
    pub fn binary(&self, name: &str, event: Option<&str>) -> Result<Vec<f64>, String> {
        let c = self.column(name)?;
        let cells: Vec<&str> = (0..self.len()).map(|r| self.cell(r, c)).collect();
        let mut labels: Vec<String> = Vec::new();
        for cell in &cells {
            if !is_missing(cell) && !labels.iter().any(|l| l.eq_ignore_ascii_case(cell)) {
                labels.push(cell.to_string());
            }
        }
        let numeric01 = labels
            .iter()
            .all(|l| matches!(l.parse::<f64>(), Ok(v) if v == 0.0 || v == 1.0));
        let is_event = |cell: &str| -> Option<bool> {
            if let Some(e) = event {
                return Some(cell.eq_ignore_ascii_case(e));
            }
            if numeric01 {
                return cell.parse::<f64>().ok().map(|v| v == 1.0);
            }
            let l = cell.to_ascii_lowercase();
            if ["yes", "true", "y", "sim", "s"].contains(&l.as_str()) {
                Some(true)
            } else if ["no", "false", "n", "não", "nao"].contains(&l.as_str()) {
                Some(false)
            } else {
                None
            }
        };
        if labels.len() > 2 {
            return Err(format!(
                "{}: outcome `{}` has {} distinct values ({}); a binary outcome needs two",
                self.path.display(),
                self.headers[c],
                labels.len(),
                labels.join(", ")
            ));
        }
        if let Some(e) = event {
            if !labels.iter().any(|l| l.eq_ignore_ascii_case(e)) {
                return Err(format!(
                    "{}: --event `{e}` does not occur in `{}` (values: {})",
                    self.path.display(),
                    self.headers[c],
                    labels.join(", ")
                ));
            }
        }
        cells
            .iter()
            .zip(&self.lines)
            .map(|(cell, line)| {
                if is_missing(cell) {
                    return Ok(f64::NAN);
                }
                match is_event(cell) {
                    Some(true) => Ok(1.0),
                    Some(false) => Ok(0.0),
                    None => Err(format!(
                        "{}, line {line}, column `{}`: `{cell}` is neither 0/1 nor yes/no; name the event value with --event (values: {})",
                        self.path.display(),
                        self.headers[c],
                        labels.join(", ")
                    )),
                }
            })
            .collect()
    }
}

/// A number as SPSS prints it with `decimals` places: no leading zero (`.030`,
/// `-.301`), `.000` for values that round to zero.
pub fn spss(v: f64, decimals: usize) -> String {
    if v.is_nan() {
        return ".".into(); // SPSS's system-missing
    }
    if v.is_infinite() {
        return if v > 0.0 { "Inf".into() } else { "-Inf".into() };
    }
    let s = format!("{v:.decimals$}");
    let s = if s.starts_with("-") && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string() // -.000 -> .000
    } else {
        s
    };
    if let Some(rest) = s.strip_prefix("0.") {
        format!(".{rest}")
    } else if let Some(rest) = s.strip_prefix("-0.") {
        format!("-.{rest}")
    } else {
        s
    }
}

/// A table printed as SPSS's text output: a title, headers, rows, footnotes. The first
/// column is left-aligned, the others right-aligned.
#[derive(Clone, Debug, Default)]
pub struct TextTable {
    pub title: String,
    pub headers: Vec<String>,
    pub rows: Vec<Vec<String>>,
    pub notes: Vec<String>,
}

impl TextTable {
    pub fn new(title: &str, headers: &[&str]) -> Self {
        Self {
            title: title.into(),
            headers: headers.iter().map(|h| h.to_string()).collect(),
            ..Self::default()
        }
    }

    pub fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }

    pub fn note(&mut self, note: impl Into<String>) {
        self.notes.push(note.into());
    }

    /// Plain text with aligned columns.
    pub fn render(&self) -> String {
        let ncol = self
            .rows
            .iter()
            .map(|r| r.len())
            .chain([self.headers.len()])
            .max()
            .unwrap_or(0);
        let mut width = vec![0usize; ncol];
        for r in self.rows.iter().chain([&self.headers]) {
            for (i, c) in r.iter().enumerate() {
                width[i] = width[i].max(c.chars().count());
            }
        }
        let line = |cells: &[String]| {
            let mut s = String::new();
            for i in 0..ncol {
                let c = cells.get(i).map(String::as_str).unwrap_or("");
                let pad = width[i] - c.chars().count();
                if i == 0 {
                    s.push_str(c);
                    s.push_str(&" ".repeat(pad));
                } else {
                    s.push_str("  ");
                    s.push_str(&" ".repeat(pad));
                    s.push_str(c);
                }
            }
            s.trim_end().to_string()
        };
        let total: usize = width.iter().sum::<usize>() + 2 * ncol.saturating_sub(1);
        let mut out = format!(
            "{}\n{}\n",
            self.title,
            "=".repeat(total.max(self.title.len()))
        );
        out.push_str(&line(&self.headers));
        out.push('\n');
        out.push_str(&"-".repeat(total));
        out.push('\n');
        for r in &self.rows {
            out.push_str(&line(r));
            out.push('\n');
        }
        out.push_str(&"-".repeat(total));
        out.push('\n');
        for n in &self.notes {
            out.push_str(n);
            out.push('\n');
        }
        out
    }

    /// A Markdown table (for the study report), footnotes as a list below.
    pub fn markdown(&self) -> String {
        let mut out = format!("**{}**\n\n", self.title);
        out.push_str(&format!("| {} |\n", self.headers.join(" | ")));
        out.push_str(&format!(
            "|{}\n",
            self.headers
                .iter()
                .enumerate()
                .map(|(i, _)| if i == 0 { "---|" } else { "---:|" })
                .collect::<String>()
        ));
        for r in &self.rows {
            out.push_str(&format!("| {} |\n", r.join(" | ")));
        }
        for n in &self.notes {
            out.push_str(&format!("\n{n}\n"));
        }
        out
    }

    /// The table as CSV (headers, rows).
    pub fn write_csv(&self, path: &Path) -> Result<(), String> {
        let mut w = csv::Writer::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
        w.write_record(&self.headers)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        for r in &self.rows {
            let mut r = r.clone();
            r.resize(self.headers.len(), String::new());
            w.write_record(&r)
                .map_err(|e| format!("{}: {e}", path.display()))?;
        }
        w.flush().map_err(|e| format!("{}: {e}", path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spss_number_format() {
        assert_eq!(spss(0.0302, 3), ".030");
        assert_eq!(spss(-0.301, 3), "-.301");
        assert_eq!(spss(0.00004, 3), ".000");
        assert_eq!(spss(-0.00004, 3), ".000");
        assert_eq!(spss(1.1642, 3), "1.164");
        assert_eq!(spss(52.0, 0), "52");
        assert_eq!(spss(f64::NAN, 3), ".");
    }

    #[test]
    fn reads_semicolons_bom_crlf_and_reports_bad_cells() {
        let p = Path::new("t.csv");
        let t = Table::parse(
            p,
            "\u{feff}id;x;y\r\nA;1,5;yes\r\nB;NA;no\r\n\r\nC;3;yes\r\n",
        )
        .unwrap();
        assert_eq!(t.headers, ["id", "x", "y"]);
        let x = t.numeric("X").unwrap();
        assert_eq!(x[0], 1.5);
        assert!(x[1].is_nan());
        assert_eq!(t.binary("y", None).unwrap(), [1.0, 0.0, 1.0]);
        let t = Table::parse(p, "id,x\nA,1\nB,abc\n").unwrap();
        let e = t.numeric("x").unwrap_err();
        assert!(
            e.contains("t.csv, line 3, column `x`: `abc` is not a number"),
            "{e}"
        );
        let e = t.numeric("z").unwrap_err();
        assert!(e.contains("no column `z`; the columns are: id, x"), "{e}");
        let e = Table::parse(p, "id,x\nA,1,2\n").unwrap_err();
        assert!(e.contains("line 2: 3 fields, but the header has 2"), "{e}");
        let e = Table::parse(p, "id,x,X\n").unwrap_err();
        assert!(e.contains("column `X` appears twice"), "{e}");
        let t = Table::parse(p, "id,g\nA,red\nB,blue\nC,green\n").unwrap();
        let e = t.binary("g", None).unwrap_err();
        assert!(e.contains("3 distinct values"), "{e}");
    }
}
