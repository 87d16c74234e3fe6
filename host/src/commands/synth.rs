//! `vestib synth maneuver|cohort`: recordings from known motion with their ground
//! truth, and a demonstration study with a known effect.

use super::{sibling, CmdResult};
use std::path::PathBuf;
use vestib::output::cohort::CohortWriter;
use vestib::recording;
use vestib::study::cohort::{self, CohortSettings};
use vestib::synth::{self, Maneuver, ManeuverOptions, SensorModel};

/// What `vestib synth maneuver` was asked.
#[derive(Clone, Debug)]
pub struct SynthManeuver {
    /// Which maneuver.
    pub name: Maneuver,
    /// The sensor: rate, unit, errors, noise, gyroscope, seed.
    pub sensor: SensorModel,
    /// Clinical maneuvers: side, preset, parameters.
    pub options: ManeuverOptions,
    /// Pivot-to-sensor radius, m.
    pub pivot_radius_m: f64,
    /// Output recording; default `<name>.csv`.
    pub out: Option<PathBuf>,
}

/// The recording of a maneuver from its exact kinematics, and its ground truth.
pub fn maneuver(a: &SynthManeuver) -> CmdResult {
    let s = synth::synthesize_with(a.name, &a.options, &a.sensor, a.pivot_radius_m)
        .map_err(|e| e.to_string())?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.csv", a.name.name())));
    let mut rec = s.recording;
    let command: Vec<String> = std::env::args()
        .skip(1)
        .map(|a| a.trim().to_string())
        .collect();
    rec.meta
        .extra
        .push(("command".into(), format!("vestib {}", command.join(" "))));
    let file = std::fs::File::create(&out)
        .map_err(|e| format!("{}: cannot create the output: {e}", out.display()))?;
    recording::write_vestib_csv(std::io::BufWriter::new(file), &rec)
        .map_err(|e| format!("{}: {e}", out.display()))?;
    let truth = sibling(&out, ".truth.csv");
    synth::write_truth(&truth, &s.truth).map_err(|e| format!("{}: {e}", truth.display()))?;
    println!(
        "wrote {} ({} samples at {} Hz)",
        out.display(),
        rec.t_s.len(),
        a.sensor.rate_hz
    );
    println!("truth {}", truth.display());
    println!(
        "sensor errors drawn: offset {:?} g, gain {:?}",
        s.errors.offset_g.map(|v| (v * 1e5).round() / 1e5),
        s.errors.gain.map(|v| (v * 1e5).round() / 1e5)
    );
    Ok(())
}

/// What `vestib synth cohort` was asked.
#[derive(Clone, Debug)]
pub struct SynthCohort {
    /// Size, seed, days and epoch length.
    pub settings: CohortSettings,
    /// Write the epoch files gzip-compressed.
    pub gzip: bool,
    /// Output folder.
    pub out_dir: PathBuf,
}

/// Generate the cohort, writing each participant's epochs as it comes.
pub fn cohort(a: &SynthCohort) -> CmdResult {
    let s = &a.settings;
    s.validate().map_err(|e| e.to_string())?;
    let mut writer = CohortWriter::new(&a.out_dir, s.epoch_s, a.gzip).map_err(|e| e.to_string())?;
    cohort::generate(s, |p| writer.add(p)).map_err(|e| e.to_string())?;
    let truth = writer.finish().map_err(|e| e.to_string())?;
    let dizzy = truth.iter().filter(|t| t.dizziness == "yes").count();
    println!(
        "{} participants ({} with dizziness, {:.1} %), {} days of {} s epochs each, seed {}",
        s.n,
        dizzy,
        100.0 * dizzy as f64 / s.n as f64,
        s.days,
        s.epoch_s,
        s.seed
    );
    println!(
        "wrote {0}/epochs/, {0}/dhi.csv (pt5 scale), {0}/info.csv, {0}/truth.csv",
        a.out_dir.display()
    );
    Ok(())
}
