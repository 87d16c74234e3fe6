//! The unit vocabulary: which units raw accelerometer, gyroscope and time values can be
//! in, how each is spelled, and one parser for all of them.
//!
//! Every place that reads a unit — a command-line flag, a `# acc_unit:` header line, a
//! column suffix such as `ax_g` or `(lsb)`, a WAV sidecar, a serial frame's unit code
//! ([`crate::wire::frame`]) — goes through these types, so a spelling accepted in one
//! place is accepted in all of them. Each unit has one canonical spelling
//! ([`AccUnit::name`], ...) that is what vestib writes and what its messages list.
//!
//! Matching is ASCII case-insensitive (`G` is g, `MS` is ms) and ignores surrounding
//! white space; the non-ASCII spellings (`m/s²`, `°/s`, `µs`, `μs`) match as written.

use core::fmt;
use core::str::FromStr;

/// What unit raw accelerometer values are in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccUnit {
    /// Analog output voltage, V (BIOPAC-style); needs offset (V at 0 g) and V/g.
    Volts,
    /// Integer ADC counts (LSB); needs offset (counts at 0 g) and counts/g.
    AdcCounts,
    /// Already in g (standard gravities, 9.80665 m/s^2).
    G,
    /// Already in m/s^2.
    Mps2,
}

/// What unit raw gyroscope values are in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GyroUnit {
    /// Degrees per second.
    DegPerS,
    /// Radians per second.
    RadPerS,
}

/// What unit the values of a time column are in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeUnit {
    /// Seconds.
    Seconds,
    /// Milliseconds.
    Milliseconds,
    /// Microseconds.
    Microseconds,
}

/// A unit spelling that none of the tables knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownUnit {
    /// What kind of unit was asked for: `accelerometer`, `gyroscope` or `time`.
    pub kind: &'static str,
    /// The canonical spellings of that kind, for the message (`V|counts|g|m/s2`).
    pub choices: &'static str,
}

impl fmt::Display for UnknownUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let article = if self.kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
            "an"
        } else {
            "a"
        };
        write!(f, "not {article} {} unit; use one of ", self.kind)?;
        // `V|counts|g` printed as `V, counts, g`.
        for (i, choice) in self.choices.split('|').enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            f.write_str(choice)?;
        }
        Ok(())
    }
}

impl core::error::Error for UnknownUnit {}

/// Looks `text` up in a spelling table (ASCII case-insensitive, trimmed).
fn lookup<T: Copy>(table: &[(&str, T)], text: &str) -> Option<T> {
    let t = text.trim();
    table
        .iter()
        .find(|(spelling, _)| spelling.eq_ignore_ascii_case(t))
        .map(|(_, unit)| *unit)
}

impl AccUnit {
    /// Every unit, in the order of [`AccUnit::CHOICES`].
    pub const ALL: [Self; 4] = [Self::Volts, Self::AdcCounts, Self::G, Self::Mps2];

    /// The canonical spellings, for messages and `--help`.
    pub const CHOICES: &'static str = "V|counts|g|m/s2";

    /// Every accepted spelling and its unit (the first of each unit is canonical).
    pub const SPELLINGS: &'static [(&'static str, Self)] = &[
        ("V", Self::Volts),
        ("volt", Self::Volts),
        ("volts", Self::Volts),
        ("counts", Self::AdcCounts),
        ("count", Self::AdcCounts),
        ("adc", Self::AdcCounts),
        ("lsb", Self::AdcCounts),
        ("g", Self::G),
        ("gee", Self::G),
        ("m/s2", Self::Mps2),
        ("m/s^2", Self::Mps2),
        ("m/s\u{b2}", Self::Mps2),
        ("m s-2", Self::Mps2),
        ("m*s^-2", Self::Mps2),
        ("ms-2", Self::Mps2),
        ("mps2", Self::Mps2),
        ("ms2", Self::Mps2),
    ];

    /// The unit a spelling names, if any (`V`, `volts`, `counts`, `adc`, `lsb`, `g`,
    /// `m/s2`, `m/s^2`, `m/s²`, `mps2`, ...).
    pub fn parse(text: &str) -> Option<Self> {
        lookup(Self::SPELLINGS, text)
    }

    /// The canonical spelling (`V`, `counts`, `g`, `m/s2`): what vestib writes.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Volts => "V",
            Self::AdcCounts => "counts",
            Self::G => "g",
            Self::Mps2 => "m/s2",
        }
    }
}

impl GyroUnit {
    /// Every unit, in the order of [`GyroUnit::CHOICES`].
    pub const ALL: [Self; 2] = [Self::DegPerS, Self::RadPerS];

    /// The canonical spellings, for messages and `--help`.
    pub const CHOICES: &'static str = "deg/s|rad/s";

    /// Every accepted spelling and its unit (the first of each unit is canonical).
    pub const SPELLINGS: &'static [(&'static str, Self)] = &[
        ("deg/s", Self::DegPerS),
        ("dps", Self::DegPerS),
        ("\u{b0}/s", Self::DegPerS),
        ("\u{ba}/s", Self::DegPerS),
        ("deg/sec", Self::DegPerS),
        ("degrees/s", Self::DegPerS),
        ("degree/s", Self::DegPerS),
        ("deg s-1", Self::DegPerS),
        ("deg*s^-1", Self::DegPerS),
        ("degs", Self::DegPerS),
        ("degps", Self::DegPerS),
        ("rad/s", Self::RadPerS),
        ("rad/sec", Self::RadPerS),
        ("radians/s", Self::RadPerS),
        ("rad s-1", Self::RadPerS),
        ("rad*s^-1", Self::RadPerS),
        ("rads", Self::RadPerS),
        ("radps", Self::RadPerS),
    ];

    /// The unit a spelling names, if any (`deg/s`, `dps`, `°/s`, `rad/s`, ...).
    pub fn parse(text: &str) -> Option<Self> {
        lookup(Self::SPELLINGS, text)
    }

    /// The canonical spelling (`deg/s`, `rad/s`): what vestib writes.
    pub const fn name(self) -> &'static str {
        match self {
            Self::DegPerS => "deg/s",
            Self::RadPerS => "rad/s",
        }
    }

    /// Factor from this unit to rad/s.
    pub fn to_rad_s(self) -> f32 {
        match self {
            Self::DegPerS => core::f32::consts::PI / 180.0,
            Self::RadPerS => 1.0,
        }
    }
}

impl TimeUnit {
    /// Every unit, in the order of [`TimeUnit::CHOICES`].
    pub const ALL: [Self; 3] = [Self::Seconds, Self::Milliseconds, Self::Microseconds];

    /// The canonical spellings, for messages and `--help`.
    pub const CHOICES: &'static str = "s|ms|us";

    /// Every accepted spelling and its unit (the first of each unit is canonical).
    pub const SPELLINGS: &'static [(&'static str, Self)] = &[
        ("s", Self::Seconds),
        ("sec", Self::Seconds),
        ("secs", Self::Seconds),
        ("second", Self::Seconds),
        ("seconds", Self::Seconds),
        ("ms", Self::Milliseconds),
        ("msec", Self::Milliseconds),
        ("msecs", Self::Milliseconds),
        ("millisecond", Self::Milliseconds),
        ("milliseconds", Self::Milliseconds),
        ("us", Self::Microseconds),
        ("\u{b5}s", Self::Microseconds),
        ("\u{3bc}s", Self::Microseconds),
        ("usec", Self::Microseconds),
        ("usecs", Self::Microseconds),
        ("microsecond", Self::Microseconds),
        ("microseconds", Self::Microseconds),
    ];

    /// The unit a spelling names, if any (`s`, `sec`, `ms`, `us`, `µs`, `usec`, ...).
    pub fn parse(text: &str) -> Option<Self> {
        lookup(Self::SPELLINGS, text)
    }

    /// The canonical spelling (`s`, `ms`, `us`): what vestib writes.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Seconds => "s",
            Self::Milliseconds => "ms",
            Self::Microseconds => "us",
        }
    }

    /// Factor from this unit to seconds.
    pub fn to_seconds(self) -> f64 {
        match self {
            Self::Seconds => 1.0,
            Self::Milliseconds => 1e-3,
            Self::Microseconds => 1e-6,
        }
    }

    /// A time stamp in this unit -> seconds. Divides by 1e3 or 1e6 rather than
    /// multiplying by 1e-3 or 1e-6, so an integer count of ms or us gives the same
    /// `f64` as parsing the decimal number of seconds.
    pub fn value_to_seconds(self, t: f64) -> f64 {
        match self {
            Self::Seconds => t,
            Self::Milliseconds => t / 1e3,
            Self::Microseconds => t / 1e6,
        }
    }
}

macro_rules! unit_text {
    ($unit:ty, $kind:literal) => {
        impl FromStr for $unit {
            type Err = UnknownUnit;
            fn from_str(s: &str) -> Result<Self, UnknownUnit> {
                Self::parse(s).ok_or(UnknownUnit {
                    kind: $kind,
                    choices: Self::CHOICES,
                })
            }
        }

        impl fmt::Display for $unit {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

unit_text!(AccUnit, "accelerometer");
unit_text!(GyroUnit, "gyroscope");
unit_text!(TimeUnit, "time");

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;

    #[test]
    fn spellings() {
        for s in ["V", "v", "volts", " Volt "] {
            assert_eq!(AccUnit::parse(s), Some(AccUnit::Volts), "{s}");
        }
        for s in ["counts", "ADC", "lsb", "LSB"] {
            assert_eq!(AccUnit::parse(s), Some(AccUnit::AdcCounts), "{s}");
        }
        for s in ["g", "G"] {
            assert_eq!(AccUnit::parse(s), Some(AccUnit::G), "{s}");
        }
        for s in ["m/s2", "m/s^2", "m/s²", "mps2", "M/S2"] {
            assert_eq!(AccUnit::parse(s), Some(AccUnit::Mps2), "{s}");
        }
        for s in ["deg/s", "dps", "°/s", "DEG/S"] {
            assert_eq!(GyroUnit::parse(s), Some(GyroUnit::DegPerS), "{s}");
        }
        for s in ["rad/s", "rads"] {
            assert_eq!(GyroUnit::parse(s), Some(GyroUnit::RadPerS), "{s}");
        }
        for s in ["s", "sec"] {
            assert_eq!(TimeUnit::parse(s), Some(TimeUnit::Seconds), "{s}");
        }
        assert_eq!(TimeUnit::parse("ms"), Some(TimeUnit::Milliseconds));
        for s in ["us", "µs", "μs", "usec"] {
            assert_eq!(TimeUnit::parse(s), Some(TimeUnit::Microseconds), "{s}");
        }
        for s in ["mg", "furlongs", ""] {
            assert_eq!(AccUnit::parse(s), None, "{s}");
            assert_eq!(GyroUnit::parse(s), None, "{s}");
            assert_eq!(TimeUnit::parse(s), None, "{s}");
        }
    }

    #[test]
    fn canonical_names_round_trip_and_lead_their_tables() {
        for u in AccUnit::ALL {
            assert_eq!(AccUnit::parse(u.name()), Some(u));
            let first = AccUnit::SPELLINGS.iter().find(|(_, v)| *v == u).unwrap();
            assert_eq!(first.0, u.name());
            assert!(AccUnit::CHOICES.split('|').any(|c| c == u.name()));
        }
        for u in GyroUnit::ALL {
            assert_eq!(GyroUnit::parse(u.name()), Some(u));
            let first = GyroUnit::SPELLINGS.iter().find(|(_, v)| *v == u).unwrap();
            assert_eq!(first.0, u.name());
        }
        for u in TimeUnit::ALL {
            assert_eq!(TimeUnit::parse(u.name()), Some(u));
            let first = TimeUnit::SPELLINGS.iter().find(|(_, v)| *v == u).unwrap();
            assert_eq!(first.0, u.name());
        }
        assert_eq!(
            TimeUnit::Microseconds.value_to_seconds(392093562.0),
            392.093562
        );
    }

    #[test]
    fn unknown_units_name_the_choices() {
        let e = "mg".parse::<AccUnit>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "not an accelerometer unit; use one of V, counts, g, m/s2"
        );
        let e = "rpm".parse::<GyroUnit>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "not a gyroscope unit; use one of deg/s, rad/s"
        );
        assert_eq!("MS".parse::<TimeUnit>(), Ok(TimeUnit::Milliseconds));
        assert_eq!(AccUnit::Mps2.to_string(), "m/s2");
    }
}
