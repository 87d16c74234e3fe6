//! How fields are separated: the delimiters vestib recognises, their names in messages,
//! how a delimiter is found from a header line, and a field splitter for line-based
//! readers.

use std::fmt;

/// A field separator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Delimiter {
    /// One ASCII byte; fields are trimmed, and a `"` quoted field may hold the byte.
    Byte(u8),
    /// Runs of spaces and tabs; leading and trailing white space is ignored (IMU text
    /// exports; tables never use it).
    Whitespace,
}

/// The one-byte delimiters of tables, in order of preference on a tie.
const TABLE_DELIMITERS: [u8; 3] = [b',', b';', b'\t'];

/// The delimiters a recording's layout is tried with, in order of preference on a tie.
pub const RECORDING_DELIMITERS: [Delimiter; 4] = [
    Delimiter::Byte(b','),
    Delimiter::Byte(b';'),
    Delimiter::Byte(b'\t'),
    Delimiter::Whitespace,
];

/// Why a delimiter given by the user cannot be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DelimiterError {
    /// A line end or the quote character.
    #[error("{0:?} cannot separate fields")]
    Reserved(char),
    /// Not one ASCII byte.
    #[error("the delimiter byte 0x{0:02x} is not ASCII")]
    NotAscii(u8),
}

/// Why the text of `--delimiter` names no delimiter vestib can use (the flag is the
/// caller's to add).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DelimiterOptionError {
    /// Neither one ASCII character nor `tab` or `space`.
    #[error("`{given}`: expected one ASCII character, `tab` or `space`")]
    Unknown {
        /// The text given.
        given: String,
    },
    /// One character that cannot separate fields (a line end or the quote).
    #[error("`{given}`: {source}")]
    Unusable {
        /// The text given.
        given: String,
        /// Why the character cannot be used.
        #[source]
        source: DelimiterError,
    },
}

impl Delimiter {
    /// The delimiter of `--delimiter`: `b' '` is runs of white space.
    pub fn from_byte(b: u8) -> Result<Self, DelimiterError> {
        match b {
            b' ' => Ok(Self::Whitespace),
            b'\n' | b'\r' | b'"' => Err(DelimiterError::Reserved(b as char)),
            _ if b.is_ascii() => Ok(Self::Byte(b)),
            _ => Err(DelimiterError::NotAscii(b)),
        }
    }

    /// Parses the text of `--delimiter`: one ASCII character, `tab` (or `\t`) or
    /// `space`, as the byte [`Delimiter::from_byte`] takes.
    pub fn parse_option(s: &str) -> Result<u8, DelimiterOptionError> {
        let b = match s {
            "tab" | "\\t" => b'\t',
            "space" | " " => b' ',
            _ if s.len() == 1 && s.is_ascii() => s.as_bytes()[0],
            _ => {
                return Err(DelimiterOptionError::Unknown {
                    given: s.to_string(),
                })
            }
        };
        Self::from_byte(b)
            .map(|_| b)
            .map_err(|source| DelimiterOptionError::Unusable {
                given: s.to_string(),
                source,
            })
    }

    /// Splits `line` into `out` (cleared first), without allocating once `out` is big
    /// enough. Fields are trimmed; with a byte delimiter, a `"` quoted field may hold it.
    pub fn split<'a>(self, line: &'a str, out: &mut Vec<&'a str>) {
        out.clear();
        match self {
            Self::Whitespace => out.extend(line.split_ascii_whitespace()),
            Self::Byte(b) if line.contains('"') => split_quoted(line, b, out),
            Self::Byte(b) => out.extend(line.split(b as char).map(str::trim_ascii)),
        }
    }
}

impl fmt::Display for Delimiter {
    /// `comma`, `semicolon`, `tab`, `whitespace`, or the character in backquotes.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Byte(b',') => f.write_str("comma"),
            Self::Byte(b';') => f.write_str("semicolon"),
            Self::Byte(b'\t') => f.write_str("tab"),
            Self::Byte(b) => write!(f, "`{}`", *b as char),
            Self::Whitespace => f.write_str("whitespace"),
        }
    }
}

/// Splits on `delim` outside double quotes.
fn split_quoted<'a>(line: &'a str, delim: u8, out: &mut Vec<&'a str>) {
    let mut start = 0;
    let mut quoted = false;
    for (i, &c) in line.as_bytes().iter().enumerate() {
        if c == b'"' {
            quoted = !quoted;
        } else if c == delim && !quoted {
            out.push(line[start..i].trim_ascii());
            start = i + 1;
        }
    }
    out.push(line[start..].trim_ascii());
}

/// The delimiter of a table from its header line: whichever of comma, semicolon and
/// tab occurs most often outside double quotes (ties in that order; comma if none).
pub fn detect(header: &str) -> u8 {
    let mut counts = [0usize; TABLE_DELIMITERS.len()];
    let mut quoted = false;
    for b in header.bytes() {
        if b == b'"' {
            quoted = !quoted;
        } else if !quoted {
            if let Some(k) = TABLE_DELIMITERS.iter().position(|&d| d == b) {
                counts[k] += 1;
            }
        }
    }
    let mut best = 0;
    for k in 1..counts.len() {
        if counts[k] > counts[best] {
            best = k;
        }
    }
    TABLE_DELIMITERS[best]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detection_and_splitting() {
        assert_eq!(detect("id;x;y"), b';');
        assert_eq!(detect("id\tx"), b'\t');
        assert_eq!(detect("\"a;b\",c"), b',');
        assert_eq!(detect("a,b;c"), b',');
        assert_eq!(detect("single"), b',');
        let mut out = Vec::new();
        Delimiter::Byte(b',').split(" 1, \"a,b\" ,3", &mut out);
        assert_eq!(out, ["1", "\"a,b\"", "3"]);
        Delimiter::Whitespace.split("  1 \t 2  3 ", &mut out);
        assert_eq!(out, ["1", "2", "3"]);
        assert_eq!(Delimiter::parse_option("tab"), Ok(b'\t'));
        assert_eq!(Delimiter::parse_option("space"), Ok(b' '));
        assert!(Delimiter::parse_option("ab").is_err());
        assert!(Delimiter::parse_option("\"").is_err());
        assert_eq!(Delimiter::Byte(b';').to_string(), "semicolon");
        assert_eq!(Delimiter::Byte(b'|').to_string(), "`|`");
    }
}
