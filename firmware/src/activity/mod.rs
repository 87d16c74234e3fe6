//! Physical activity from the raw accelerometer: ActiGraph counts.
//!
//! The data travel: raw acceleration in g at the device rate -> resampled to 30 Hz as
//! ActiLife does -> [`counts`] (band-pass, gain, dead-band and saturation, 10 Hz blocks, epoch
//! sums) -> one [`EpochCounts`] per epoch, which [`crate::epochs`] aggregates and
//! classifies.

pub mod counts;
#[cfg(target_arch = "x86_64")]
mod counts_x86;
mod resample;

pub use counts::{vector_magnitude, ActivityCounter, CountsParams, CountsParamsError, EpochCounts};
