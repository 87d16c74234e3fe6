//! # vestib
//!
//! The host side of vestib. A recording travels:
//! [`recording`] (read any layout) -> [`motion`] (calibration + one head-motion
//! estimator from `vestib-firmware`) -> CSV, summary and [`plot`]s. [`synth`] makes
//! recordings from known motion (`vestib_sim::motion::kinematics`), with ground truth.
//! [`cli`] and [`commands`] are the `vestib` binary.
//!
//! A physical-activity study travels: raw files ([`actigraph`], [`axivity`]) ->
//! counts ([`pa_commands`], firmware `activity`) -> epochs, wear and intensity minutes
//! ([`study_epochs`]) -> with DHI answers ([`dhi`]) and participant information the
//! joined analysis ([`study_report`]) on the statistics of [`stats`], printed as SPSS
//! does ([`table`], [`stats_commands`]). [`synth_cohort`] makes a cohort with a known
//! effect.
//!
//! A live sensor: [`serial`] port -> frames or CSV lines -> the same pipeline per sample.

#![forbid(unsafe_code)]
// Index loops over parallel per-axis arrays read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod choice;
pub mod cli;
pub mod clock;
pub mod commands;
pub mod motion;
pub mod output;
pub mod recording;
pub mod replay;
pub mod serial;
pub mod study;
pub mod synth;
pub mod table;
#[cfg(any(test, feature = "testdata"))]
pub mod testdata;
