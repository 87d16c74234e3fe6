//! Result tables as SPSS's output viewer lays them out: [`TextTable`] printed as
//! text, Markdown or CSV, with SPSS's number format ([`spss`]: three decimals, no
//! leading zero, `.000` for p < 0.0005).

use super::OutputError;
use std::path::Path;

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
    pub fn write_csv(&self, path: &Path) -> Result<(), OutputError> {
        let io = |e: csv::Error| OutputError::Write {
            path: path.to_path_buf(),
            source: e.into(),
        };
        let mut w = csv::Writer::from_path(path).map_err(io)?;
        w.write_record(&self.headers).map_err(io)?;
        for r in &self.rows {
            let mut r = r.clone();
            r.resize(self.headers.len(), String::new());
            w.write_record(&r).map_err(io)?;
        }
        w.flush().map_err(OutputError::write(path))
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
}
