//! What a cell means: the missing-value tokens and the number syntax of every CSV-like
//! input (study tables, DHI answers, epoch files, IMU recordings).

/// Cells that mean "no value", compared trimmed and ASCII case-insensitively: empty,
/// `NA`, `N/A`, `NaN` (R, pandas, Excel exports), `.` (SPSS's system-missing) and `-`.
pub const MISSING_TOKENS: [&str; 6] = ["", "NA", "N/A", "NaN", ".", "-"];

/// Whether a cell is one of the [`MISSING_TOKENS`].
pub fn is_missing(cell: &str) -> bool {
    let c = cell.trim();
    MISSING_TOKENS.iter().any(|m| c.eq_ignore_ascii_case(m))
}

/// A finite number written with `.` or a single `,` as the decimal mark (`1.5`, `1,5`,
/// `-2e-3`); `None` for anything else, including `inf` and `nan` spelled out.
pub fn parse_decimal(cell: &str) -> Option<f64> {
    let t = cell.trim();
    let owned;
    let t = if !t.contains('.') && t.matches(',').count() == 1 {
        owned = t.replace(',', ".");
        owned.as_str()
    } else {
        t
    };
    // Only digits, signs, a point and an exponent: keeps `inf` and `nan` out.
    if !t
        .bytes()
        .all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'e' | b'E'))
    {
        return None;
    }
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// Largest magnitude of a number in a study table (`vestib stats`, `vestib study`):
/// 1e15, beyond any count, score or measurement a study holds and where whole numbers
/// stop being exact in f64; sums of squares of such numbers stay finite.
pub const MAX_TABLE_MAGNITUDE: f64 = 1e15;

/// A sample value of a recording: anything Rust's `f64` parser takes (`1.5`, `-2e-3`,
/// `inf`, `NaN`: a sensor's out-of-range or missing readings are kept, and flagged
/// later), or NaN for a [`MISSING_TOKENS`] cell. Surrounding double quotes are ignored.
pub fn parse_sample_value(field: &str) -> Option<f64> {
    let f = unquote(field);
    match f.parse::<f64>() {
        Ok(v) => Some(v),
        Err(_) => is_missing(f).then_some(f64::NAN),
    }
}

/// The separator of a list inside one value or flag (`1.5,1.5,1.5`, `2,3,4`,
/// `none:0-0,light:1-15`): a comma, whatever the file's own delimiter.
pub const LIST_SEPARATOR: char = ',';

/// Exactly `N` comma-separated numbers (each trimmed; infinities allowed, NaN not),
/// as metadata values and flags write a vector: `1.5,1.5,1.5`.
pub fn numbers<const N: usize>(text: &str) -> Option<[f64; N]> {
    let mut out = [0.0; N];
    let mut parts = text.split(LIST_SEPARATOR);
    for slot in out.iter_mut() {
        *slot = parts
            .next()?
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| !v.is_nan())?;
    }
    parts.next().is_none().then_some(out)
}

/// A field without one pair of surrounding double quotes.
pub fn unquote(field: &str) -> &str {
    if field.len() >= 2 && field.starts_with('"') && field.ends_with('"') {
        &field[1..field.len() - 1]
    } else {
        field
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_tokens_and_numbers() {
        for m in ["", " ", "NA", "na", "N/A", "n/a", "NaN", "nan", ".", "-"] {
            assert!(is_missing(m), "{m:?}");
        }
        for v in ["0", "x", "none", "--"] {
            assert!(!is_missing(v), "{v:?}");
        }
        assert_eq!(parse_decimal("1,5"), Some(1.5));
        assert_eq!(parse_decimal(" -2e-3 "), Some(-2e-3));
        assert_eq!(parse_decimal("1.000,5"), None);
        assert_eq!(parse_decimal("inf"), None);
        assert_eq!(parse_decimal("nan"), None);
        assert_eq!(parse_decimal("1e999"), None);
        assert_eq!(parse_sample_value("\"1.5\""), Some(1.5));
        assert!(parse_sample_value("inf").is_some_and(f64::is_infinite));
        assert!(parse_sample_value("N/A").is_some_and(f64::is_nan));
        assert!(parse_sample_value("").is_some_and(f64::is_nan));
        assert_eq!(parse_sample_value("abc"), None);
        assert_eq!(
            numbers::<3>(" 1.5, 2,-inf"),
            Some([1.5, 2.0, f64::NEG_INFINITY])
        );
        assert_eq!(numbers::<3>("1,2"), None);
        assert_eq!(numbers::<3>("1,2,3,4"), None);
        assert_eq!(numbers::<2>("1,nan"), None);
    }
}
