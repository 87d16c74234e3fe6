//! Device clocks and the calendar, in one place (on `chrono`).
//!
//! Accelerometers keep their owner's local wall time without a zone: ActiGraph,
//! Axivity and vestib's own counts files all give times that way. vestib carries such
//! a time as **device-clock seconds since 1970**: the wall time written as if it were
//! UTC (so 2023-06-13 08:34:00 on the device is 1686645240 whatever its zone). A zone,
//! when known, is applied only where days are split (`study::epochs`).

use chrono::{DateTime, NaiveDate, NaiveDateTime};

/// The text form of a device-clock time, `YYYY-MM-DD HH:MM:SS`.
const CLOCK_FORMAT: &str = "%Y-%m-%d %H:%M:%S";

/// `YYYY-MM-DD HH:MM:SS` of device-clock seconds since 1970 (the whole second at or
/// before `t_s`). Times chrono cannot represent (beyond +-262 000 years, or NaN) are
/// written as the number of seconds.
pub fn format_clock(t_s: f64) -> String {
    let secs = t_s.floor();
    if !(secs >= i64::MIN as f64 && secs <= i64::MAX as f64) {
        return format!("{t_s}");
    }
    match DateTime::from_timestamp(secs as i64, 0) {
        Some(t) => t.naive_utc().format(CLOCK_FORMAT).to_string(),
        None => format!("{t_s}"),
    }
}

/// Device-clock seconds since 1970 of `YYYY-MM-DD HH:MM:SS`, or of any ISO 8601 date
/// and time ([`parse_iso_clock`]: `2012-06-27T10:54:00Z`, fractions, a zone), whose
/// wall time is kept.
pub fn parse_clock(s: &str) -> Option<f64> {
    match NaiveDateTime::parse_from_str(s.trim(), CLOCK_FORMAT) {
        Ok(t) => Some(t.and_utc().timestamp() as f64),
        Err(_) => parse_iso_clock(s).map(|(t, _zone)| t),
    }
}

/// Device-clock seconds since 1970 of an ISO 8601 date and time,
/// `YYYY-MM-DDTHH:MM:SS[.fff]` (or a space for the `T`), with the zone it names, if
/// any (`Z`, `+01:00`, `-0500`) as seconds east of UTC. The wall time is kept as
/// written: that is the device's clock; the zone is reported beside it.
pub fn parse_iso_clock(s: &str) -> Option<(f64, Option<i32>)> {
    let s = s.trim();
    let (wall, zone) = split_zone(s);
    let t = [
        "%Y-%m-%dT%H:%M:%S%.f",
        "%Y-%m-%d %H:%M:%S%.f",
        "%Y-%m-%dT%H:%M",
    ]
    .iter()
    .find_map(|f| NaiveDateTime::parse_from_str(wall, f).ok())?;
    let utc = t.and_utc();
    let secs = utc.timestamp() as f64 + f64::from(utc.timestamp_subsec_nanos()) * 1e-9;
    Some((secs, zone))
}

/// An ISO 8601 time split into its wall time and its zone (seconds east of UTC).
fn split_zone(s: &str) -> (&str, Option<i32>) {
    if let Some(w) = s.strip_suffix('Z').or_else(|| s.strip_suffix('z')) {
        return (w, Some(0));
    }
    // A zone is a sign after the time part: look past the date's own hyphens.
    let Some(t_at) = s.find(['T', ' ']) else {
        return (s, None);
    };
    let Some(k) = s[t_at..].rfind(['+', '-']).map(|k| k + t_at) else {
        return (s, None);
    };
    let digits: String = s[k + 1..].chars().filter(|c| *c != ':').collect();
    let (hh, mm) = match digits.len() {
        2 => (digits.parse::<i32>().ok(), Some(0)),
        4 => (
            digits[..2].parse::<i32>().ok(),
            digits[2..].parse::<i32>().ok(),
        ),
        _ => return (s, None),
    };
    match (hh, mm) {
        (Some(h), Some(m)) if h <= 14 && m < 60 => {
            let sign = if s.as_bytes()[k] == b'-' { -1 } else { 1 };
            (&s[..k], Some(sign * (h * 3600 + m * 60)))
        }
        _ => (s, None),
    }
}

/// Days since 1970-01-01 of a proleptic Gregorian date; `None` for a date that does
/// not exist (month 13, February 30).
pub fn days_since_1970(year: i64, month: i64, day: i64) -> Option<i64> {
    let date = NaiveDate::from_ymd_opt(
        i32::try_from(year).ok()?,
        u32::try_from(month).ok()?,
        u32::try_from(day).ok()?,
    )?;
    let epoch = NaiveDate::from_ymd_opt(1970, 1, 1)?;
    Some((date - epoch).num_days())
}

/// The wall time of device-clock seconds since 1970, as a zone-less date and time.
pub fn naive_of(t_s: f64) -> NaiveDateTime {
    DateTime::from_timestamp(t_s.floor() as i64, 0)
        .map(|d| d.naive_utc())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_format() {
        assert_eq!(format_clock(0.0), "1970-01-01 00:00:00");
        assert_eq!(format_clock(1_686_645_240.0), "2023-06-13 08:34:00");
        assert_eq!(format_clock(951_782_400.0), "2000-02-29 00:00:00");
        assert_eq!(format_clock(-0.5), "1969-12-31 23:59:59");
        assert_eq!(format_clock(f64::NAN), "NaN");
        assert_eq!(parse_clock(" 2023-06-13 08:34:00 "), Some(1_686_645_240.0));
        assert_eq!(parse_clock("2023-06-13"), None);
        assert_eq!(parse_clock("2023-06-13T08:34:00Z"), Some(1_686_645_240.0));
        assert_eq!(
            parse_clock("2023-06-13T08:34:00+01:00"),
            Some(1_686_645_240.0)
        );
    }

    #[test]
    fn iso_8601_times_keep_the_wall_clock_and_report_the_zone() {
        let t = 1_340_794_440.0; // 2012-06-27 10:54:00
        assert_eq!(parse_iso_clock("2012-06-27T10:54:00Z"), Some((t, Some(0))));
        assert_eq!(parse_iso_clock("2012-06-27T10:54:00"), Some((t, None)));
        assert_eq!(parse_iso_clock("2012-06-27 10:54:00"), Some((t, None)));
        assert_eq!(parse_iso_clock("2012-06-27T10:54"), Some((t, None)));
        assert_eq!(
            parse_iso_clock("2012-06-27T10:54:00.250+01:00"),
            Some((t + 0.25, Some(3600)))
        );
        assert_eq!(
            parse_iso_clock("2012-06-27T10:54:00.1234567-0500"),
            Some((t + 0.1234567, Some(-18_000)))
        );
        assert_eq!(parse_iso_clock("2012-06-27"), None);
        assert_eq!(parse_iso_clock("27/06/2012 10:54:00"), None);
    }

    #[test]
    fn civil_days() {
        assert_eq!(days_since_1970(1970, 1, 1), Some(0));
        assert_eq!(days_since_1970(2023, 6, 13), Some(19_521));
        assert_eq!(days_since_1970(2000, 3, 1), Some(11_017));
        assert_eq!(days_since_1970(1969, 12, 31), Some(-1));
        assert_eq!(days_since_1970(2023, 2, 30), None);
        assert_eq!(days_since_1970(2023, 13, 1), None);
        assert_eq!(naive_of(1_686_645_240.0).date().to_string(), "2023-06-13");
    }
}
