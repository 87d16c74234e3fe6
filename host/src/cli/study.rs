//! The flags of the study commands (`counts`, `epochs`, `dhi`, `stats`, `study`,
//! `synth cohort`), and their settings.

use super::recording::{read_options, InputArgs};
use super::values::*;
use clap::Args;
use std::path::PathBuf;

/// Which analysis `vestib stats` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum StatsTest {
    /// n, mean, SD, median, min, max of numeric columns; frequencies of text columns.
    Describe,
    /// Spearman rank correlation of each --x column with --y (ties averaged).
    Spearman,
    /// Binary logistic regression of --y (0/1 or two labels) on the --x columns.
    Logit,
    /// Crosstab of --x by --y with Pearson chi-square (Yates and Fisher for 2 x 2).
    Chi2,
}

#[derive(Args, Debug)]
pub struct StatsArgs {
    /// The analysis.
    #[arg(value_enum)]
    pub test: StatsTest,
    /// The data: a CSV file with a header line (comma, semicolon or tab).
    pub file: PathBuf,
    /// Column(s): predictors (logit), variables to correlate with --y (spearman), rows
    /// of the crosstab (chi2), variables to describe (describe; default every numeric
    /// column). Comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub x: Vec<String>,
    /// Column: outcome (logit), the other variable (spearman), columns of the crosstab
    /// (chi2). Not used by describe.
    #[arg(long)]
    pub y: Option<String>,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// logit: the value of --y that counts as the event (1), for text outcomes other
    /// than yes/no.
    #[arg(long)]
    pub event: Option<String>,
    /// logit: groups of the Hosmer-Lemeshow test.
    #[arg(long, default_value_t = 10)]
    pub hl_groups: usize,
    /// spearman: also a permutation p-value from this many random permutations (exact
    /// enumeration when n <= 8).
    #[arg(long)]
    pub permutations: Option<usize>,
    /// Seed of the permutation test.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print the time spent reading and fitting on stderr.
    #[arg(long)]
    pub timings: bool,
}

#[derive(Args, Debug)]
pub struct DhiArgs {
    /// Answers: wide (an id column and 25 item columns dhi1..dhi25) or long (id, item,
    /// answer) CSV.
    pub file: PathBuf,
    /// Answer scale: `pt5` (the thesis' Portuguese version, 0-4 per item) or
    /// `original` (Jacobson & Newman 1990: no 0, sometimes 2, yes 4).
    #[arg(long, default_value = "pt5")]
    pub scale: String,
    /// Severity bands: `thesis` (none 0, light 1-15, mild 16-35, moderate 36-53,
    /// severe 54-100), `jacobson`, or custom `label:min-max,...` covering 0-100.
    #[arg(long, default_value = "thesis")]
    pub bands: String,
    /// Write the scores here (CSV: id,total,physical,functional,emotional,severity,...).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the scores and summary as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct StudyArgs {
    /// Physical activity per participant: `vestib epochs` participants.csv (columns
    /// participant, valid, sedentary/light/moderate/vigorous_min_per_day).
    #[arg(long)]
    pub pa: PathBuf,
    /// DHI answers (as for `vestib dhi`) of the participants who reported dizziness.
    #[arg(long)]
    pub dhi: PathBuf,
    /// Participant information: id, and optionally dizziness (yes/no), sport_impact
    /// (high/low), age_years, bmi_kg_m2. Without it, dizziness = has DHI answers.
    #[arg(long)]
    pub participants: Option<PathBuf>,
    /// DHI answer scale (see `vestib dhi`).
    #[arg(long, default_value = "pt5")]
    pub scale: String,
    /// DHI severity bands (see `vestib dhi`).
    #[arg(long, default_value = "thesis")]
    pub bands: String,
    /// DHI score of participants without dizziness (not given the DHI, as in the
    /// thesis) in the correlations: `zero` (no handicap) or `missing` (left out).
    #[arg(long, default_value = "zero", value_parser = parse_from_str::<NoDizzinessScore>)]
    pub no_dizziness_score: NoDizzinessScore,
    /// Also permutation p-values for the Spearman correlations (this many).
    #[arg(long)]
    pub permutations: Option<usize>,
    /// Seed of the permutation test.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder: report.md, report.json, the tables as CSV, the figures as PNG.
    #[arg(long, default_value = "study-out")]
    pub out_dir: PathBuf,
}

pub use vestib::study::report::NoDizzinessScore;

#[derive(Args, Debug)]
pub struct EpochsArgs {
    /// Epoch files (AGD, ActiLife CSV, `vestib counts` output) or raw files (.gt3x,
    /// .cwa, ActiLife RAW CSV: counted as `vestib counts FILE` does, 60 s epochs), one
    /// per participant (the file stem names the participant).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Non-wear rule: troiano or choi.
    #[arg(long, default_value = "troiano", value_parser = parse_from_str::<vestib::study::epochs::NonWearRule>)]
    pub nonwear: vestib::study::epochs::NonWearRule,
    /// The counts the non-wear rule looks at: axis1 (ActiLife's default, for Troiano and
    /// Choi alike) or vm (the vector magnitude, ActiLife's Choi option).
    #[arg(long, default_value = "axis1", value_parser = parse_from_str::<vestib::study::epochs::NonWearAxis>)]
    pub nonwear_axis: vestib::study::epochs::NonWearAxis,
    /// Hours of wear for a valid day (thesis 8; NHANES 10).
    #[arg(value_parser = parse_finite, long, default_value_t = 8.0)]
    pub min_wear_h: f64,
    /// Valid days for a valid participant (thesis 5; NHANES 4).
    #[arg(long, default_value_t = 5)]
    pub min_days: usize,
    /// Cut points: `troiano` (Troiano 2008: 100, 2020, 5999 counts/min) or
    /// `LIGHT,MODERATE,VIGOROUS` lower bounds, or a file holding them.
    #[arg(long, default_value = "troiano")]
    pub cutpoints: String,
    /// IANA time zone of the devices' local clock (e.g. Europe/Lisbon), for days split
    /// at local midnight across daylight-saving changes. Default: the device clock.
    #[arg(long)]
    pub timezone: Option<String>,
    /// Also write every minute with its flags (<participant>.minutes.csv).
    #[arg(long)]
    pub per_epoch: bool,
    /// Count minutes with samples the reader filled in (the device's idle sleep) as
    /// non-wear (needs `vestib counts` output, which carries them).
    #[arg(long)]
    pub filled_as_nonwear: bool,
    /// Also draw each participant's recording (<participant>.png).
    #[arg(long)]
    pub plot: bool,
    /// Output folder for days.csv and participants.csv.
    #[arg(long, default_value = "epochs-out")]
    pub out_dir: PathBuf,
}

#[derive(Args, Debug)]
pub struct CountsArgs {
    /// The raw recording.
    pub file: PathBuf,
    #[command(flatten)]
    pub input: InputArgs,
    /// Epoch length, s.
    #[arg(long, default_value_t = 60)]
    pub epoch_s: u16,
    /// Output axis order, e.g. `y,x,z`. Default: ActiLife's Axis1 = Y, Axis2 = X,
    /// Axis3 = Z for ActiGraph files, x,y,z for the others.
    #[arg(long, value_name = "A,B,C", value_parser = parse_from_str::<vestib_firmware::frame::AxisOrder>)]
    pub axis_order: Option<vestib_firmware::frame::AxisOrder>,
    /// Output CSV (`timestamp, axis1, axis2, axis3, vm`). Default: <FILE stem>.counts<N>s.csv.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Print a JSON summary.
    #[arg(long)]
    pub json: bool,
}

/// The DHI answer scale and severity bands of `--scale` and `--bands`.
fn dhi_scale_and_bands(
    scale: &str,
    bands: &str,
) -> Result<(vestib::study::dhi::Scale, vestib::study::dhi::SeverityBands), String> {
    let scale = scale.parse().map_err(|e| format!("--scale: {e}"))?;
    let bands = bands.parse().map_err(|e| format!("--bands: {e}"))?;
    Ok((scale, bands))
}

impl SynthCohortArgs {
    /// The settings of `vestib synth cohort` (checked when it runs).
    pub fn settings(&self) -> crate::commands::synth::SynthCohort {
        crate::commands::synth::SynthCohort {
            settings: vestib::study::cohort::CohortSettings {
                n: self.n,
                seed: self.seed,
                days: self.days,
                epoch_s: self.epoch_s,
            },
            gzip: self.gzip,
            out_dir: self.out_dir.clone(),
        }
    }
}

/// `--permutations` within [`vestib::limits::PERMUTATIONS`] (1e7 resolve p down to
/// 1e-7, far below any reported threshold, in seconds per pair; more only costs time).
fn check_permutations(p: Option<usize>) -> Result<(), String> {
    let limit = vestib::limits::PERMUTATIONS;
    match p {
        Some(n) if n == 0 || !limit.allows(n as f64) => Err(format!(
            "--permutations {n}: use at least 1, {}",
            limit.hint()
        )),
        _ => Ok(()),
    }
}

impl StudyArgs {
    /// The validated settings of `vestib study`.
    pub fn settings(&self) -> Result<crate::commands::study::Study, String> {
        check_permutations(self.permutations)?;
        let (scale, bands) = dhi_scale_and_bands(&self.scale, &self.bands)?;
        Ok(crate::commands::study::Study {
            settings: vestib::study::report::StudySettings {
                pa: self.pa.clone(),
                dhi: self.dhi.clone(),
                participants: self.participants.clone(),
                scale,
                bands,
                bands_name: self.bands.clone(),
                no_dizziness_score: self.no_dizziness_score,
                permutations: self.permutations,
                seed: self.seed,
            },
            out_dir: self.out_dir.clone(),
        })
    }
}

impl DhiArgs {
    /// The validated settings of `vestib dhi`.
    pub fn settings(&self) -> Result<crate::commands::dhi::Dhi, String> {
        let (scale, bands) = dhi_scale_and_bands(&self.scale, &self.bands)?;
        Ok(crate::commands::dhi::Dhi {
            file: self.file.clone(),
            scale,
            bands,
            out: self.out.clone(),
            json: self.json,
        })
    }
}

impl StatsArgs {
    /// The validated settings of `vestib stats`: --y where the test needs one, one
    /// --x column for chi2.
    pub fn settings(&self) -> Result<crate::commands::stats::Stats, String> {
        use crate::commands::stats::Test;
        let name = format!("{:?}", self.test).to_lowercase();
        check_permutations(self.permutations)?;
        let y = || {
            self.y
                .clone()
                .ok_or_else(|| format!("vestib stats {name}: --y column is required"))
        };
        if self.x.is_empty() && self.test != StatsTest::Describe {
            return Err(format!(
                "vestib stats {name}: --x column(s) are required, e.g. --x age,bmi"
            ));
        }
        let test = match self.test {
            StatsTest::Describe => Test::Describe,
            StatsTest::Spearman => Test::Spearman {
                y: y()?,
                permutations: self.permutations,
                seed: self.seed,
            },
            StatsTest::Logit => Test::Logit {
                y: y()?,
                event: self.event.clone(),
                hl_groups: self.hl_groups,
            },
            StatsTest::Chi2 => {
                let y = y()?;
                if self.x.len() != 1 {
                    return Err(format!(
                        "vestib stats chi2: --x takes one column (got {}: {})",
                        self.x.len(),
                        self.x.join(",")
                    ));
                }
                Test::Chi2 { y }
            }
        };
        Ok(crate::commands::stats::Stats {
            test,
            file: self.file.clone(),
            x: self.x.clone(),
            json: self.json,
            timings: self.timings,
        })
    }
}

impl EpochsArgs {
    /// The validated settings of `vestib epochs`.
    pub fn settings(&self) -> Result<crate::commands::epochs::Epochs, String> {
        if !(0.0..=24.0).contains(&self.min_wear_h) {
            return Err(format!(
                "--min-wear-h {}: give hours in [0, 24] (0 makes every day valid)",
                self.min_wear_h
            ));
        }
        // A file holding the cut points, or the cut points themselves.
        let cut = std::path::Path::new(&self.cutpoints);
        let text = if cut.is_file() {
            std::fs::read_to_string(cut)
                .map_err(|e| format!("--cutpoints {}: {e}", cut.display()))?
        } else {
            self.cutpoints.clone()
        };
        let cutpoints = vestib::study::epochs::parse_cutpoints(&text)
            .map_err(|e| format!("--cutpoints {e}, or a file holding them"))?;
        let timezone = match &self.timezone {
            Some(z) => Some(z.parse::<chrono_tz::Tz>().map_err(|_| {
                format!(
                    "--timezone `{z}`: not an IANA time zone name (e.g. Europe/Lisbon, \
                     America/New_York)"
                )
            })?),
            None => None,
        };
        Ok(crate::commands::epochs::Epochs {
            files: self.files.clone(),
            params: vestib::study::epochs::StudyParams {
                nonwear: self.nonwear,
                nonwear_axis: self.nonwear_axis,
                cutpoints,
                min_wear_h: self.min_wear_h,
                min_days: self.min_days,
                timezone,
                filled_as_nonwear: self.filled_as_nonwear,
            },
            per_epoch: self.per_epoch,
            plot: self.plot,
            out_dir: self.out_dir.clone(),
        })
    }
}

impl CountsArgs {
    /// The validated settings of `vestib counts`.
    pub fn settings(&self) -> Result<crate::commands::counts::Counts, String> {
        Ok(crate::commands::counts::Counts {
            file: self.file.clone(),
            settings: vestib::study::counts::CountsSettings {
                epoch_s: self.epoch_s,
                axis_order: self.axis_order,
                read: read_options(&self.input)?,
            },
            out: self.out.clone(),
            json: self.json,
        })
    }
}

#[derive(Args, Debug)]
pub struct SynthCohortArgs {
    /// Participants (the thesis had 52).
    #[arg(long, default_value_t = 52)]
    pub n: usize,
    /// Random seed: the same seed writes the same cohort.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Days of recording per participant.
    #[arg(long, default_value_t = 7)]
    pub days: usize,
    /// Epoch length, s: 60, or 5 as the thesis recorded (12 times larger files).
    #[arg(long, default_value_t = 60)]
    pub epoch_s: u32,
    /// Write the epoch files gzip-compressed (`P01.csv.gz`; `vestib epochs` reads them).
    #[arg(long)]
    pub gzip: bool,
    /// Output folder: epochs/, dhi.csv, info.csv, truth.csv.
    #[arg(long, default_value = "cohort")]
    pub out_dir: PathBuf,
}
