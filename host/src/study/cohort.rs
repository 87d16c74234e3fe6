//! A demonstration PA/dizziness study (`vestib synth cohort`) with a known effect, in the
//! shape of the thesis' Contribution VI (52 young women, a hip-worn ActiGraph for seven
//! days, the Portuguese DHI for those who report dizziness).
//!
//! Per participant it writes a week of 60 s (or 5 s) epochs as an ActiLife epoch CSV
//! (axis 1, as a hip-worn GT1M), which `vestib epochs` reads, optionally gzipped; one row of DHI answers (pt5 scale, 0-4) if the
//! participant reports dizziness; and a row of participant information. `truth.csv`
//! holds what was generated, so tests can check what the pipeline recovers.
//!
//! ## The built-in effect (stated, so a user can check the analysis finds it)
//!
//! - Worn minutes per day are drawn per participant and per day: light ~ N(300, 60),
//!   moderate ~ N(30, 12), vigorous ~ Gamma(shape 2, mean 5) minutes, the rest of the
//!   11-15 h wear sedentary. Every worn minute's axis-1 count lies inside its Troiano
//!   2008 class, so `vestib epochs` recovers the minutes exactly. One day in ten is
//!   worn only 4-7 h (invalid under the 8 h rule).
//! - Dizziness (yes/no) ~ Bernoulli(logistic(1.0 + 0.16 (V - 5) - 0.004 (L - 300)))
//!   with V, L the participant's mean vigorous and light minutes per day: an odds ratio
//!   of exp(0.16) = 1.17 per daily vigorous minute (the thesis reports 1.164) and a
//!   prevalence near the thesis' 67.3 % (seed 1, n = 52: 38 of 52, 73.1 %).
//! - DHI total (dizzy only) = round(10 + 1.5 (V - 5) - 0.04 (L - 300) + N(0, 4)),
//!   clamped to 1-60, spread over the 25 items with the physical items three times and
//!   the functional twice as likely as the emotional ones to take each point (the
//!   thesis: physical most affected, then functional, then emotional).
//! - Sport impact (high/low) is drawn independently of everything: no effect.

use crate::study::dhi::{subscale_of, Subscale, N_ITEMS};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Gamma, Normal};
use vestib_firmware::epochs::CutPoints;

/// The top of the vigorous class in the cohort, counts/min (a hip-worn ActiGraph's
/// counts when running stay below 10 000).
const VIGOROUS_MAX: u32 = 9500;

/// Axis-1 counts per minute inside each Troiano 2008 class (lower, upper inclusive),
/// from [`CutPoints::TROIANO_2008`]: sedentary, light, moderate, vigorous.
fn class_ranges() -> [(u32, u32); 4] {
    let c = CutPoints::TROIANO_2008;
    [
        (0, c.light_min - 1),
        (c.light_min, c.moderate_min - 1),
        (c.moderate_min, c.vigorous_min - 1),
        (c.vigorous_min, VIGOROUS_MAX),
    ]
}

/// How big a cohort and how its files look.
#[derive(Clone, Copy, Debug)]
pub struct CohortSettings {
    /// Participants.
    pub n: usize,
    /// Random seed: the same seed gives the same cohort.
    pub seed: u64,
    /// Days of recording per participant.
    pub days: usize,
    /// Epoch length of the epoch files, s: 60 or 5.
    pub epoch_s: u32,
}

/// Why [`CohortSettings`] cannot make a cohort; the message names the flag.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CohortError {
    /// No participants.
    #[error("--n 0: the cohort needs at least one participant")]
    NoParticipants,
    /// An epoch length other than 60 s or 5 s.
    #[error("--epoch-s {epoch_s}: use 60 (one count per minute) or 5 (the thesis' epochs)")]
    EpochLength {
        /// The epoch length given, s.
        epoch_s: u32,
    },
    /// More participants than [`crate::limits::COHORT_PARTICIPANTS`] or days outside 1
    /// to [`MAX_DAYS`].
    #[error(
        "--n {n} --days {days}: use 1 to {MAX_DAYS} days and {}",
        crate::limits::COHORT_PARTICIPANTS.hint()
    )]
    TooLarge {
        /// Participants asked for.
        n: usize,
        /// Days asked for.
        days: usize,
    },
}

/// Most days of recording per synthetic participant: a year (accelerometer studies
/// wear a device for a week, rarely a month).
pub const MAX_DAYS: usize = 366;

impl CohortSettings {
    /// Checks the settings: at least one participant, 60 s or 5 s epochs.
    pub fn validate(&self) -> Result<(), CohortError> {
        if self.n == 0 {
            return Err(CohortError::NoParticipants);
        }
        if !crate::limits::COHORT_PARTICIPANTS.allows(self.n as f64)
            || self.days == 0
            || self.days > MAX_DAYS
        {
            return Err(CohortError::TooLarge {
                n: self.n,
                days: self.days,
            });
        }
        if self.epoch_s != 5 && self.epoch_s != 60 {
            return Err(CohortError::EpochLength {
                epoch_s: self.epoch_s,
            });
        }
        Ok(())
    }
}

/// What was generated for one participant.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TruthRow {
    /// `P01`, `P02`, ...
    pub id: String,
    /// Mean worn minutes per day over the days with at least 8 h of wear.
    pub sedentary_min_per_day: f64,
    /// See `sedentary_min_per_day`.
    pub light_min_per_day: f64,
    /// See `sedentary_min_per_day`.
    pub moderate_min_per_day: f64,
    /// See `sedentary_min_per_day`.
    pub vigorous_min_per_day: f64,
    /// Days with at least 8 h of wear.
    pub valid_days: usize,
    /// `yes` or `no`.
    pub dizziness: String,
    /// Empty when the DHI was not administered (no dizziness).
    pub dhi_total: Option<u32>,
}

/// One generated participant.
#[derive(Clone, Debug)]
pub struct Participant {
    /// What was generated, for checking the pipeline.
    pub truth: TruthRow,
    /// Age, years.
    pub age_years: i32,
    /// Body-mass index, kg/m^2.
    pub bmi_kg_m2: f64,
    /// `high` or `low`.
    pub sport_impact: &'static str,
    /// The 25 answers (pt5 scale) of the participants with dizziness.
    pub dhi_answers: Option<[u8; N_ITEMS]>,
    /// Axis-1 counts of every minute of the recording, from Monday 00:00.
    pub minutes: Vec<u32>,
}

/// Minutes of each class in one day: (sedentary, light, moderate, vigorous).
type DayPlan = [usize; 4];

/// Generates the cohort participant by participant, handing each to `emit` (which
/// writes its files) so that only one recording is in memory at a time.
pub fn generate<E>(
    s: &CohortSettings,
    mut emit: impl FnMut(Participant) -> Result<(), E>,
) -> Result<(), E> {
    let mut rng = StdRng::seed_from_u64(s.seed);
    let width = s.n.to_string().len().max(2);
    for p in 0..s.n {
        let id = format!("P{:0width$}", p + 1);
        emit(participant(&mut rng, id, s.days))?;
    }
    Ok(())
}

/// One participant's activity, dizziness, DHI answers and minutes, in the draw order
/// that fixes the cohort of a seed.
fn participant(rng: &mut StdRng, id: String, days: usize) -> Participant {
    let light = normal(rng, 300.0, 60.0).clamp(120.0, 480.0);
    let moderate = normal(rng, 30.0, 12.0).clamp(5.0, 80.0);
    let vigorous: f64 = Gamma::new(2.0, 2.5).expect("valid gamma").sample(rng);
    let vigorous = vigorous.min(30.0);
    let plans: Vec<(DayPlan, usize)> = (0..days)
        .map(|_| day_plan(rng, light, moderate, vigorous))
        .collect();
    let valid: Vec<&DayPlan> = plans
        .iter()
        .filter(|(_, wear)| *wear >= 8 * 60)
        .map(|(d, _)| d)
        .collect();
    let mean = |k: usize| {
        if valid.is_empty() {
            f64::NAN
        } else {
            valid.iter().map(|d| d[k] as f64).sum::<f64>() / valid.len() as f64
        }
    };
    let (v_mean, l_mean) = (mean(3), mean(1));
    let logit = 1.0 + 0.16 * (v_mean - 5.0) - 0.004 * (l_mean - 300.0);
    let dizzy = rng.gen::<f64>() < 1.0 / (1.0 + (-logit).exp());
    let age_years = rng.gen_range(19..=34);
    let bmi_kg_m2 = normal(rng, 21.3, 1.9);
    let sport_impact = if rng.gen::<bool>() { "high" } else { "low" };
    let (mut dhi_total, mut dhi_answers) = (None, None);
    if dizzy {
        let total = (10.0 + 1.5 * (v_mean - 5.0) - 0.04 * (l_mean - 300.0) + normal(rng, 0.0, 4.0))
            .round()
            .clamp(1.0, 60.0) as u32;
        dhi_answers = Some(spread_dhi(rng, total));
        dhi_total = Some(total);
    }
    let minutes = week_minutes(rng, &plans);
    let truth = TruthRow {
        id,
        sedentary_min_per_day: mean(0),
        light_min_per_day: l_mean,
        moderate_min_per_day: mean(2),
        vigorous_min_per_day: v_mean,
        valid_days: valid.len(),
        dizziness: if dizzy { "yes" } else { "no" }.into(),
        dhi_total,
    };
    Participant {
        truth,
        age_years,
        bmi_kg_m2,
        sport_impact,
        dhi_answers,
        minutes,
    }
}

fn normal(rng: &mut StdRng, mean: f64, sd: f64) -> f64 {
    Normal::new(mean, sd).expect("finite sd").sample(rng)
}

/// One day: minutes of each class while worn, and the worn minutes.
fn day_plan(rng: &mut StdRng, light: f64, moderate: f64, vigorous: f64) -> (DayPlan, usize) {
    let short = rng.gen::<f64>() < 0.1;
    let wear = if short {
        rng.gen_range(4 * 60..7 * 60)
    } else {
        rng.gen_range(11 * 60..=15 * 60)
    };
    let scale = wear as f64 / (13.0 * 60.0);
    let draw = |rng: &mut StdRng, mean: f64| {
        (normal(rng, mean, 0.2 * mean + 1.0) * scale)
            .round()
            .max(0.0) as usize
    };
    let v = draw(rng, vigorous);
    let m = draw(rng, moderate);
    let l = draw(rng, light).min(wear - v - m);
    ([wear - l - m - v, l, m, v], wear)
}

/// DHI answers (0-4 each) summing to `total`, each point going to a non-full item with
/// weight 3 (physical), 2 (functional) or 1 (emotional).
fn spread_dhi(rng: &mut StdRng, total: u32) -> [u8; 25] {
    let weight = |item: usize| match subscale_of(item as u8) {
        Some(Subscale::Physical) => 3.0,
        Some(Subscale::Functional) => 2.0,
        _ => 1.0,
    };
    let mut a = [0u8; 25];
    for _ in 0..total.min(100) {
        let open: f64 = (1..=25).filter(|&i| a[i - 1] < 4).map(&weight).sum();
        let mut r = rng.gen::<f64>() * open;
        for i in 1..=25 {
            if a[i - 1] >= 4 {
                continue;
            }
            r -= weight(i);
            if r <= 0.0 {
                a[i - 1] += 1;
                break;
            }
        }
    }
    a
}

/// The minutes of the recording (it starts on Monday 3 March 2014 at 00:00, device
/// clock): each day is worn from a random morning start for its wear minutes, the
/// classes in blocks (vigorous and moderate in bouts of up to 20 min) in random order;
/// sedentary minutes are never 0 for long inside wear, so only the unworn hours are
/// non-wear.
fn week_minutes(rng: &mut StdRng, plans: &[(DayPlan, usize)]) -> Vec<u32> {
    let ranges = class_ranges();
    let mut minutes: Vec<u32> = Vec::with_capacity(plans.len() * 1440);
    for (plan, wear) in plans {
        // Off by 23:00 at the latest, so every unworn stretch (also the last one, at
        // the end of the file) is at least 60 min of zeros: non-wear by Troiano.
        let start = rng.gen_range(6 * 60..=(23 * 60 - wear).min(9 * 60));
        let mut blocks: Vec<(usize, usize)> = Vec::new(); // (class, length)
        for (class, &mins) in plan.iter().enumerate() {
            let mut left = mins;
            while left > 0 {
                let len = match class {
                    0 => left.min(rng.gen_range(20..=90)),
                    1 => left.min(rng.gen_range(5..=40)),
                    _ => left.min(rng.gen_range(3..=20)),
                };
                blocks.push((class, len));
                left -= len;
            }
        }
        // Fisher-Yates shuffle of the blocks.
        for i in (1..blocks.len()).rev() {
            let j = rng.gen_range(0..=i);
            blocks.swap(i, j);
        }
        let mut day = vec![0u32; 1440];
        let mut t = start;
        for (class, len) in blocks {
            let (lo, hi) = ranges[class];
            for m in &mut day[t..t + len] {
                // Sedentary minutes: 1-99 counts (a worn sensor is rarely at 0 for
                // long; zero runs of 60 min would read as non-wear).
                *m = rng.gen_range(lo.max(1)..=hi);
            }
            t += len;
        }
        minutes.extend(day);
    }
    minutes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dhi_answers_sum_to_the_total_and_stay_in_range() {
        let mut rng = StdRng::seed_from_u64(3);
        for total in [0u32, 1, 17, 60, 100] {
            let a = spread_dhi(&mut rng, total);
            assert_eq!(a.iter().map(|&v| v as u32).sum::<u32>(), total);
            assert!(a.iter().all(|&v| v <= 4));
        }
    }

    #[test]
    fn classes_follow_the_troiano_cut_points() {
        assert_eq!(
            class_ranges(),
            [(0, 99), (100, 2019), (2020, 5998), (5999, 9500)]
        );
    }

    #[test]
    fn day_plans_add_up_to_the_wear() {
        let mut rng = StdRng::seed_from_u64(9);
        for _ in 0..500 {
            let (d, wear) = day_plan(&mut rng, 480.0, 80.0, 30.0);
            assert_eq!(d.iter().sum::<usize>(), wear);
            assert!(wear <= 15 * 60);
        }
    }
}
