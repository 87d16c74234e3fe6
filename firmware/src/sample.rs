//! What travels between stages: one calibrated sample in, flags alongside.

use crate::math::Vec3;
use core::ops::{BitOr, BitOrAssign};

/// One calibrated IMU sample in the head frame (see the crate docs for the frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample {
    /// Sample time, seconds, from any origin; only differences are used. `f64` because a
    /// 32-bit float loses 0.25 ms of resolution after one hour.
    pub t_s: f64,
    /// Specific force (what an accelerometer measures: acceleration minus gravity),
    /// m/s^2. At rest it points up with magnitude ~9.81.
    pub acc_mps2: Vec3,
    /// Angular velocity of the head relative to the earth, rad/s, when a gyroscope exists.
    pub gyro_rad_s: Option<Vec3>,
    /// What calibration noticed about this sample (non-finite, saturated).
    pub flags: SampleFlags,
}

impl ImuSample {
    /// An accelerometer-only sample with no flags.
    pub fn accel(t_s: f64, acc_mps2: Vec3) -> Self {
        Self {
            t_s,
            acc_mps2,
            gyro_rad_s: None,
            flags: SampleFlags::NONE,
        }
    }

    /// A 6-axis sample with no flags.
    pub fn imu(t_s: f64, acc_mps2: Vec3, gyro_rad_s: Vec3) -> Self {
        Self {
            t_s,
            acc_mps2,
            gyro_rad_s: Some(gyro_rad_s),
            flags: SampleFlags::NONE,
        }
    }
}

/// Bit set describing why a sample or an estimate is not ordinary. Flags never stop a
/// stream: a flagged sample is passed on, and estimators hold or recover.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct SampleFlags(pub u16);

impl SampleFlags {
    /// No flag: an ordinary sample or estimate.
    pub const NONE: Self = Self(0);
    /// An input value was NaN or infinite; the estimate was held.
    pub const NON_FINITE: Self = Self(1 << 0);
    /// An accelerometer axis was at or beyond the sensor's full scale.
    pub const SATURATED: Self = Self(1 << 1);
    /// |specific force| was too far from 1 g for gravity to be trusted this sample.
    pub const DYNAMIC: Self = Self(1 << 2);
    /// The time since the previous sample exceeded the estimator's `max_dt_s`; the
    /// step was taken with `max_dt_s`.
    pub const GAP: Self = Self(1 << 3);
    /// The timestamp did not increase; the sample was used without a time step.
    pub const NON_MONOTONIC: Self = Self(1 << 4);
    /// The estimate was held from the previous sample.
    pub const HELD: Self = Self(1 << 5);
    /// The estimator has not yet seen a usable sample (initial state).
    pub const UNINITIALIZED: Self = Self(1 << 6);
    /// A gyroscope axis was non-finite; the estimator fell back to the accelerometer.
    pub const GYRO_INVALID: Self = Self(1 << 7);

    /// Every flag of `other` is set.
    pub const fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }
    /// At least one flag of `other` is set.
    pub const fn intersects(self, other: Self) -> bool {
        self.0 & other.0 != 0
    }
    /// No flag is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }
    /// Sets the flags of `other` (as `|=`).
    pub fn insert(&mut self, other: Self) {
        self.0 |= other.0;
    }

    /// Short names of the set flags, for logs and CSV columns.
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        const NAMES: [(SampleFlags, &str); 8] = [
            (SampleFlags::NON_FINITE, "non_finite"),
            (SampleFlags::SATURATED, "saturated"),
            (SampleFlags::DYNAMIC, "dynamic"),
            (SampleFlags::GAP, "gap"),
            (SampleFlags::NON_MONOTONIC, "non_monotonic"),
            (SampleFlags::HELD, "held"),
            (SampleFlags::UNINITIALIZED, "uninitialized"),
            (SampleFlags::GYRO_INVALID, "gyro_invalid"),
        ];
        NAMES
            .into_iter()
            .filter(move |(f, _)| self.contains(*f))
            .map(|(_, n)| n)
    }
}

impl BitOr for SampleFlags {
    type Output = Self;
    fn bitor(self, rhs: Self) -> Self {
        Self(self.0 | rhs.0)
    }
}

impl BitOrAssign for SampleFlags {
    fn bitor_assign(&mut self, rhs: Self) {
        self.0 |= rhs.0;
    }
}

/// Turns timestamps into time steps the same way for every estimator: the actual
/// difference between samples, so jitter and small gaps do not bias integration; a gap
/// longer than `max_dt_s` is flagged and stepped with `max_dt_s`; a timestamp that does
/// not increase gives no step. Memory: 16 bytes.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SampleClock {
    last_t_s: Option<f64>,
}

impl SampleClock {
    /// Time step to the sample at `t_s` in seconds, with the flags that it earned.
    /// `None` for the first sample. A non-finite timestamp is flagged and ignored.
    pub(crate) fn step(&mut self, t_s: f64, max_dt_s: f32) -> (Option<f32>, SampleFlags) {
        if !t_s.is_finite() {
            return (None, SampleFlags::NON_FINITE);
        }
        let Some(last) = self.last_t_s else {
            self.last_t_s = Some(t_s);
            return (None, SampleFlags::NONE);
        };
        let dt = t_s - last;
        if dt <= 0.0 {
            // Keep the later of the two so one bad stamp does not create a false gap.
            return (None, SampleFlags::NON_MONOTONIC);
        }
        self.last_t_s = Some(t_s);
        if dt > max_dt_s as f64 {
            (Some(max_dt_s), SampleFlags::GAP)
        } else {
            (Some(dt as f32), SampleFlags::NONE)
        }
    }

    pub(crate) fn reset(&mut self) {
        self.last_t_s = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_uses_actual_differences_and_flags_gaps() {
        let mut c = SampleClock::default();
        assert_eq!(c.step(0.0, 0.1), (None, SampleFlags::NONE));
        let (dt, f) = c.step(0.006, 0.1);
        assert!((dt.unwrap() - 0.006).abs() < 1e-7 && f.is_empty());
        assert_eq!(c.step(0.5, 0.1), (Some(0.1), SampleFlags::GAP));
        assert_eq!(c.step(0.4, 0.1), (None, SampleFlags::NON_MONOTONIC));
        let (dt, _) = c.step(0.505, 0.1);
        assert!((dt.unwrap() - 0.005).abs() < 1e-6);
        assert_eq!(c.step(f64::NAN, 0.1), (None, SampleFlags::NON_FINITE));
    }

    #[test]
    fn flag_names() {
        let f = SampleFlags::SATURATED | SampleFlags::HELD;
        let names: heapless::Vec<&str, 8> = f.names().collect();
        assert_eq!(names.as_slice(), &["saturated", "held"]);
    }
}
