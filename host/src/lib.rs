//! # vestib
//!
//! The host library of vestib (the `vestib` binary's `cli` and `commands` sit on it;
//! the library parses no flags). `ARCHITECTURE.md` maps the tree. Three data flows:
//!
//! - A recording: [`recording`] (read any layout, units checked) -> [`motion`]
//!   (calibration + one head-motion estimator from `vestib-firmware`; [`motion::sampled`]
//!   turns it into the simulator's `SampledMotion`) -> [`replay`] (the canal simulator of
//!   `vestib-sim` on that motion) -> [`output`] (CSV, JSON, plots, VTK). [`synth`] makes
//!   recordings from known motion, with ground truth. [`sweep`] runs a canal scene
//!   over ranges of its parameters (grid or Latin hypercube, in parallel).
//! - A physical-activity study: raw files and epoch exports ([`study::devices`]) ->
//!   counts ([`study::counts`], firmware `activity`) -> epochs, wear and intensity
//!   minutes ([`study::epochs`]) -> DHI scores ([`study::dhi`]) -> the joined analysis
//!   ([`study::analysis`], [`study::report`]) on [`study::stats`], printed as SPSS does
//!   ([`output`]). [`study::cohort`] makes a cohort with a known effect.
//! - A live sensor: [`serial`] port -> frames or CSV lines -> the same pipeline per
//!   sample, recorded as it arrives.
//!
//! One rule, one place: tables (delimiters, quotes, missing values, numbers) in
//! [`table`]; dates and times in [`clock`]; named choices in [`choice`].

#![forbid(unsafe_code)]
// Index loops over parallel per-axis arrays read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod batch;
pub mod choice;
pub mod clock;
pub mod limits;
pub mod motion;
pub mod output;
pub mod recording;
pub mod replay;
pub mod serial;
pub mod study;
pub mod sweep;
pub mod synth;
pub mod table;
#[cfg(any(test, feature = "testdata"))]
pub mod testdata;
