//! Value parsers of the flags: each turns one flag's text into a typed value through
//! the vocabulary's own `FromStr` (units, delimiters, axis orders, methods, ...), so a
//! spelling means the same on the command line as in a file.

use vestib::synth::Maneuver;

/// Any `FromStr` type whose error displays, as a clap value parser.
pub(super) fn parse_from_str<T: std::str::FromStr>(s: &str) -> Result<T, String>
where
    T::Err: std::fmt::Display,
{
    s.parse::<T>().map_err(|e| e.to_string())
}

/// Largest magnitude any numeric flag may have: no option of vestib means anything
/// beyond 1e9 in its unit (seconds: 31 years; Hz; metres; hours; g), and larger values
/// are typos that overflow what is computed from them (step counts, buffer sizes).
/// Each command's `settings()` then checks its own, narrower range.
pub(super) const MAX_OPTION_MAGNITUDE: f64 = 1e9;

/// A finite number of at most [`MAX_OPTION_MAGNITUDE`]: the one value parser of every
/// f64 flag (`nan`, `inf` and `1e308` are refused here, naming the flag via clap).
pub(super) fn parse_finite(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: expected a number"))?;
    finite(v).map_err(|e| format!("`{s}`: {e}"))
}

/// [`parse_finite`] for the f32 flags.
pub(super) fn parse_finite_f32(s: &str) -> Result<f32, String> {
    parse_finite(s).map(|v| v as f32)
}

/// The rule of [`parse_finite`] on a value already read.
fn finite(v: f64) -> Result<f64, String> {
    if v.is_finite() && v.abs() <= MAX_OPTION_MAGNITUDE {
        Ok(v)
    } else {
        Err(format!(
            "expected a finite number of magnitude at most {MAX_OPTION_MAGNITUDE:e}"
        ))
    }
}

/// `value` for `flag` in `(lo, hi]` (false for NaN), else an error naming both.
pub(super) fn check_range(
    flag: &str,
    value: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<(), String> {
    if value > lo && value <= hi {
        Ok(())
    } else {
        Err(format!(
            "{flag} {value}: give a value in ({lo}, {hi}] {unit}"
        ))
    }
}

/// An accelerometer unit (`vestib_firmware::units`).
pub(super) fn parse_acc_unit(s: &str) -> Result<vestib_firmware::AccUnit, String> {
    s.parse().map_err(|e| format!("`{s}`: {e}"))
}

/// A gyroscope unit (`vestib_firmware::units`).
pub(super) fn parse_gyro_unit(s: &str) -> Result<vestib_firmware::GyroUnit, String> {
    s.parse().map_err(|e| format!("`{s}`: {e}"))
}

/// A time unit (`vestib_firmware::units`).
pub(super) fn parse_time_unit(s: &str) -> Result<vestib_firmware::TimeUnit, String> {
    s.parse().map_err(|e| format!("`{s}`: {e}"))
}

/// The affected ear of a clinical maneuver.
pub(super) fn parse_side(s: &str) -> Result<vestib_sim::motion::Side, String> {
    s.parse()
        .map_err(|e: vestib_sim::UnknownName| e.to_string())
}

/// `KEY=VALUE`, both trimmed.
pub(super) fn parse_key_value(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(format!("`{s}`: expected KEY=VALUE, e.g. hold_s=30")),
    }
}

/// An integrator of the canal simulator.
pub(super) fn parse_integrator(s: &str) -> Result<vestib_sim::integrate::IntegratorKind, String> {
    s.parse()
        .map_err(|e: vestib_sim::integrate::UnknownIntegrator| e.to_string())
}

/// A field delimiter: one ASCII character, `tab` or `space` (`vestib::table::delimiter`).
pub(super) fn parse_delimiter(s: &str) -> Result<u8, String> {
    vestib::table::Delimiter::parse_option(s).map_err(|e| e.to_string())
}

/// Three numbers separated by commas, `X,Y,Z` (`vestib::table::cells::numbers`).
pub(super) fn parse_triple(s: &str) -> Result<[f64; 3], String> {
    let v = vestib::table::cells::numbers::<3>(s).ok_or_else(|| {
        format!("`{s}`: expected three numbers separated by commas, e.g. 1.5,1.5,1.5")
    })?;
    for x in v {
        finite(x).map_err(|e| format!("`{s}`: {e} in each of X,Y,Z"))?;
    }
    Ok(v)
}

/// A number of seconds >= 0, for `flag`.
pub(super) fn check_seconds(flag: &str, v: Option<f64>) -> Result<(), String> {
    match v {
        Some(s) if !(s >= 0.0 && s.is_finite()) => {
            Err(format!("{flag}: expected a number of seconds >= 0"))
        }
        _ => Ok(()),
    }
}

/// A maneuver of `vestib synth maneuver`, listed with its description in `--help`.
pub(super) fn maneuver_parser() -> impl clap::builder::TypedValueParser<Value = Maneuver> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    let values = Maneuver::ALL
        .iter()
        .map(|m| PossibleValue::new(m.name()).help(m.help()));
    PossibleValuesParser::new(values).try_map(|s| s.parse::<Maneuver>())
}
