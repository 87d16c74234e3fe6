//! # vestib-firmware
//!
//! The part of vestib that runs on the sensor: `no_std`, no allocation, fixed memory.
//! A sample travels through it in this order:
//!
//! 1. [`calibrate`]: raw volts / ADC counts / g / m/s^2 -> m/s^2 and rad/s, axes remapped
//!    onto the head frame ([`frame::AxisRemap`]); the six-position static calibration.
//! 2. [`filter`]: Butterworth biquads, running mean, zero-mean.
//! 3. [`motion`]: head-motion estimators behind one trait: tilt, planar pendulum, gyro
//!    fusion.
//!
//! Physical activity takes a branch of its own from the raw acceleration in g:
//! [`activity`] turns it into ActiGraph counts per epoch, and [`epochs`] aggregates
//! them into minutes, classifies their intensity and finds non-wear and MVPA bouts.
//!
//! Samples arrive over serial through [`wire`]: COBS/CRC-32C binary frames or CSV lines.
//!
//! ## Conventions
//!
//! - **Units**: SI inside (m/s^2, rad, rad/s, s); time stamps are `f64` seconds.
//! - **Head frame**: +x nasal (forward), +y left, +z up (Reid's frame, as in Della
//!   Santina et al. 2005). A sensor mounted any way is mapped onto it with an
//!   [`frame::AxisRemap`] such as `+x,-z,+y`.
//! - **Earth frame**: NWU (+z up). Without a magnetometer "north" is the head's initial
//!   forward direction, and yaw drifts.
//! - **Quaternions** ([`quat::Quat`]): Hamilton, scalar first, rotating head-frame
//!   vectors into the earth frame (`v_e = q v_h q*`).
//! - **Accelerometers** measure specific force `f = a - g_vec`: at rest `+9.81 m/s^2`
//!   pointing up.
//! - **Angles**: right-hand rule. Pitch about +y: positive = nose down (flexion); roll
//!   about +x: positive = right ear down.
//!
//! ## Bad samples
//!
//! A NaN, infinite or saturated sample never panics. It is flagged
//! ([`sample::SampleFlags`]) and the estimator holds its estimate or predicts without a
//! correction, then recovers on the next good sample.
//!
//! ## Memory
//!
//! Each stage documents its size in bytes (`core::mem::size_of`), checked by a unit
//! test so the docs stay true.

#![cfg_attr(not(test), no_std)]
// `deny`, not `forbid`: one module, `activity::counts_x86`, allows it (AVX2 intrinsics).
#![deny(unsafe_code)]
#![warn(missing_docs)]
// Index loops over parallel per-axis arrays read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod activity;
pub mod calibrate;
pub mod epochs;
pub mod filter;
pub mod frame;
pub mod math;
pub mod motion;
pub mod quat;
pub mod sample;
pub mod units;
pub mod wire;

pub use calibrate::{Calibration, STANDARD_GRAVITY_MPS2};
pub use frame::{AxisRemap, SignedAxis};
pub use math::Vec3;
pub use motion::{
    AccelerometerTilt, HeadMotionEstimator, MahonyFusion, MotionEstimate, PlanarPendulum,
};
pub use quat::Quat;
pub use sample::{ImuSample, SampleFlags};
pub use units::{AccUnit, GyroUnit, TimeUnit, UnknownUnit};

#[cfg(test)]
mod memory_docs {
    //! The byte counts written in the stages' docs.
    use super::*;
    use core::mem::size_of;

    #[test]
    fn documented_sizes_hold() {
        std::println!(
            "clock {} remap {} cal {} six {} biquad {} mean200 {} tilt {} pend {} mahony {}",
            size_of::<sample::SampleClock>(),
            size_of::<AxisRemap>(),
            size_of::<Calibration>(),
            size_of::<calibrate::SixPositionCalibrator>(),
            size_of::<filter::Biquad3>(),
            size_of::<filter::RunningMean<200>>(),
            size_of::<AccelerometerTilt>(),
            size_of::<PlanarPendulum>(),
            size_of::<MahonyFusion>()
        );
        assert_eq!(size_of::<sample::SampleClock>(), 16);
        assert_eq!(size_of::<AxisRemap>(), 6);
        assert_eq!(size_of::<Calibration>(), 52);
        assert_eq!(size_of::<calibrate::SixPositionCalibrator>(), 472);
        assert_eq!(size_of::<filter::Biquad3>(), 48);
        assert_eq!(size_of::<filter::RunningMean<200>>(), 12 * 200 + 48);
        assert_eq!(size_of::<AccelerometerTilt>(), 48);
        assert_eq!(size_of::<PlanarPendulum>(), 48 * 256 + 96);
        assert_eq!(size_of::<PlanarPendulum<128>>(), 48 * 128 + 96);
        assert_eq!(size_of::<MahonyFusion>(), 88);
        assert_eq!(size_of::<epochs::EpochAggregator>(), 28);
        assert_eq!(size_of::<epochs::Troiano2008>(), 44);
        assert_eq!(size_of::<epochs::Choi2011>(), 60);
        assert_eq!(size_of::<epochs::MvpaBouts>(), 44);
        assert_eq!(size_of::<activity::ActivityCounter>(), 3432);
    }
}
