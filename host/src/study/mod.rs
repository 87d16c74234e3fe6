//! The physical-activity / dizziness study stack (thesis Contribution VI), from device
//! files to the report:
//!
//! [`devices`] (ActiGraph GT3X / AGD / epoch CSV, Axivity CWA, `vestib counts` output)
//! -> [`counts`] (raw acceleration -> ActiGraph activity counts, with the firmware's
//! count algorithm) -> [`epochs`] (minutes, wear, intensity, bouts -> per-day and
//! per-participant minutes) -> with DHI answers ([`dhi`]) and participant information
//! -> [`report`] (the joined analysis on [`stats`], as SPSS reports it). [`cohort`]
//! makes a synthetic cohort with a known effect.
//!
//! Nothing here parses command-line arguments or draws: the commands hand in settings,
//! and `crate::output` renders what comes back.

pub mod analysis;
pub mod cohort;
pub mod counts;
pub mod devices;
pub mod dhi;
pub mod epochs;
pub mod report;
pub mod stats;
