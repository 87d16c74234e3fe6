//! The thesis' PA/dizziness analysis (Contribution VI) from the files the pipeline
//! writes. [`analyse`] reads and joins `vestib epochs` participants.csv (minutes per
//! day of each intensity), DHI answers ([`crate::study::dhi`]) and participant
//! information into one row per participant ([`Joined`]), writes nothing, and
//! computes each section of the report: the sample, DHI severity and subscales,
//! Spearman correlations of the DHI score with each intensity, the logistic
//! regression of dizziness on the four intensities (thesis Table 1 layout) with
//! Hosmer-Lemeshow, and the chi-square of sport impact by dizziness.
//! `crate::output::study` renders the [`Report`] as report.md, report.json, one CSV
//! per table and the thesis' Fig. 1.
//!
//! The statistics run on the joined table as CSV text (`analysis.csv`), read back by
//! the same table reader as `vestib stats`, so every number can be re-run with it.
//!
//! Joining: ids are matched exactly (trimmed). Every id missing from one of the files,
//! every participant whose PA data are not valid (too few valid days), and every
//! contradiction (dizziness "yes" without DHI answers, "no" with them) is listed in
//! the report and on stderr, never dropped silently.

use crate::study::analysis::{self, AnalysisError, LogitFit, SpearmanPair};
use crate::study::dhi::{self, DhiError, DhiScore, DhiSummary, Scale, SeverityBands};
use crate::study::stats::{self, ChiSquareTests, Crosstab, Descriptives, Frequency};
use crate::table::{yes_no, Table, TableError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The minutes-per-day columns of `vestib epochs` participants.csv, with the labels
/// of the thesis.
pub const INTENSITIES: [(&str, &str); 4] = [
    ("sedentary_min_per_day", "Sedentary PA"),
    ("light_min_per_day", "Light PA"),
    ("moderate_min_per_day", "Moderate PA"),
    ("vigorous_min_per_day", "Vigorous PA"),
];

/// Accepted names of the participant id column.
const ID_COLUMNS: [&str; 4] = ["participant", "id", "participant_id", "subject"];

/// What DHI score participants without dizziness get.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoDizzinessScore {
    /// 0: no handicap (the thesis did not give them the DHI).
    Zero,
    /// Left out of the correlations.
    Missing,
}

crate::named!(NoDizzinessScore, "score for no dizziness", {
    Zero => "zero",
    Missing => "missing",
});

/// What the study analysis reads and how.
#[derive(Clone, Debug)]
pub struct StudySettings {
    /// `vestib epochs` participants.csv.
    pub pa: PathBuf,
    /// DHI answers of the participants who reported dizziness.
    pub dhi: PathBuf,
    /// Participant information (id, dizziness, sport_impact, age_years, bmi_kg_m2).
    pub participants: Option<PathBuf>,
    /// DHI answer scale.
    pub scale: Scale,
    /// DHI severity bands.
    pub bands: SeverityBands,
    /// The bands as they were named (`thesis`, `jacobson` or `LABEL:MIN-MAX,...`), for
    /// the report's header.
    pub bands_name: String,
    /// DHI score of participants without dizziness in the correlations.
    pub no_dizziness_score: NoDizzinessScore,
    /// Permutations for permutation p-values of the correlations.
    pub permutations: Option<usize>,
    /// Seed of the permutations.
    pub seed: u64,
}

/// Why the study could not be analysed.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// An input table could not be read, or lacks a column.
    #[error(transparent)]
    Table(#[from] TableError),
    /// The DHI file could not be scored.
    #[error(transparent)]
    Dhi(#[from] DhiError),
    /// A statistic could not be computed on data that every analysis needs.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// The inputs contradict each other or are too few.
    #[error("{0}")]
    Input(String),
}

/// One participant after the join.
#[derive(Clone, Debug)]
pub struct StudyRow {
    /// The participant's id.
    pub id: String,
    /// Sedentary, light, moderate, vigorous minutes per day.
    pub minutes: [f64; 4],
    /// Whether the participant reported dizziness.
    pub dizziness: bool,
    /// The DHI score, when the participant answered it.
    pub dhi: Option<DhiScore>,
    /// Sport impact (high/low), empty when not given.
    pub impact: String,
    /// Age, years (NaN when not given).
    pub age: f64,
    /// Body-mass index, kg/m^2 (NaN when not given).
    pub bmi: f64,
}

/// The joined participants and what the join noticed.
#[derive(Clone, Debug)]
pub struct Joined {
    /// The participants analysed, in the PA file's order.
    pub rows: Vec<StudyRow>,
    /// Participants left out or inconsistent, one sentence each.
    pub notes: Vec<String>,
    /// The DHI scorer's warnings.
    pub dhi_warnings: Vec<String>,
    /// Whether the participant file has a sport-impact column.
    pub has_impact: bool,
}

/// The sample table's numbers.
#[derive(Clone, Debug)]
pub struct Sample {
    /// Participants analysed.
    pub n: usize,
    /// With dizziness.
    pub dizzy: usize,
    /// Age and BMI, when the participant file gives them.
    pub age: Option<Descriptives>,
    /// See `age`.
    pub bmi: Option<Descriptives>,
    /// Sport impact frequencies.
    pub impacts: Vec<Frequency>,
    /// Minutes per day of each of [`INTENSITIES`].
    pub intensities: Vec<Descriptives>,
}

/// The DHI section: severity and subscales of the participants with a score.
#[derive(Clone, Debug)]
pub struct DhiSection {
    /// Counts per severity band.
    pub summary: DhiSummary,
    /// Participants with answers but no score: (id, why).
    pub unscored: Vec<(String, String)>,
    /// (label, maximum, descriptives) of physical, functional, emotional and total.
    pub subscales: Vec<(&'static str, f64, Descriptives)>,
}

/// Everything the report shows.
#[derive(Debug)]
pub struct Report {
    /// The joined participants.
    pub joined: Joined,
    /// The joined table as CSV text (`analysis.csv`), what the statistics ran on.
    pub analysis_csv: String,
    /// The sample.
    pub sample: Sample,
    /// DHI severity and subscales.
    pub dhi: DhiSection,
    /// Spearman's rho of the DHI score with each intensity.
    pub spearman: Vec<SpearmanPair>,
    /// The logistic regression of dizziness on the intensities, or why not.
    pub logit: Result<LogitFit, AnalysisError>,
    /// Chi-square of sport impact by dizziness, when there is a sport-impact column,
    /// or why not.
    pub chi2: Option<Result<(Crosstab, ChiSquareTests), AnalysisError>>,
    /// (light, DHI) and (vigorous, DHI) points of the thesis' Fig. 1.
    pub figure: [Vec<(f64, f64)>; 2],
}

/// The whole analysis: join, then each section.
pub fn analyse(s: &StudySettings) -> Result<Report, StudyError> {
    let joined = join(s)?;
    let analysis_csv = analysis_csv(&joined, s.no_dizziness_score);
    let table = Table::parse(Path::new("analysis.csv"), &analysis_csv)?;
    let xs: Vec<String> = INTENSITIES.iter().map(|(c, _)| c.to_string()).collect();
    let spearman = analysis::spearman_pairs(&table, &xs, "dhi_total", s.permutations, s.seed)?;
    let logit = analysis::fit_logit(&table, &xs, "dizziness", None, 10);
    let chi2 = joined
        .has_impact
        .then(|| analysis::crosstab_tests(&table, "sport_impact", "dizziness"));
    let points = |k: usize| {
        joined
            .rows
            .iter()
            .filter_map(|r| dhi_value(r, s.no_dizziness_score).map(|d| (r.minutes[k], d)))
            .collect()
    };
    Ok(Report {
        sample: sample(&joined.rows)?,
        dhi: dhi_section(&joined.rows, &s.bands),
        figure: [points(1), points(3)],
        spearman,
        logit,
        chi2,
        analysis_csv,
        joined,
    })
}

/// The participant information file, with its rows by id.
struct Info {
    table: Table,
    by_id: BTreeMap<String, usize>,
}

impl Info {
    fn read(path: &Path) -> Result<Self, StudyError> {
        let table = Table::read(path)?;
        let c = table.find_any(&["id", "participant", "participant_id", "subject"]);
        let c = c.ok_or_else(|| {
            StudyError::Input(format!(
                "{}: no id column (id or participant); the columns are: {}",
                path.display(),
                table.headers.join(", ")
            ))
        })?;
        let mut by_id = BTreeMap::new();
        for i in 0..table.len() {
            let id = table.cell(i, c);
            if let Some(prev) = by_id.insert(id.to_string(), i) {
                return Err(twice(path, id, table.lines[prev], table.lines[i]));
            }
        }
        Ok(Self { table, by_id })
    }

    /// The cell of participant row `row` in the first column of `names` present.
    fn cell(&self, row: usize, names: &[&str]) -> String {
        self.table
            .find_any(names)
            .map(|c| self.table.cell(row, c).to_string())
            .unwrap_or_default()
    }
}

fn twice(path: &Path, id: &str, a: usize, b: usize) -> StudyError {
    StudyError::Input(format!(
        "{}: participant `{id}` appears twice (lines {a} and {b}); keep one row per participant",
        path.display()
    ))
}

/// Reads the three files and joins them on the participant id.
pub fn join(s: &StudySettings) -> Result<Joined, StudyError> {
    let pa = Table::read(&s.pa)?;
    let pa_id = pa.find_any(&ID_COLUMNS).ok_or_else(|| {
        StudyError::Input(format!(
            "{}: no participant id column (participant or id); the columns are: {}",
            s.pa.display(),
            pa.headers.join(", ")
        ))
    })?;
    let mins: Vec<Vec<f64>> = INTENSITIES
        .iter()
        .map(|(c, _)| pa.numeric(c))
        .collect::<Result<_, _>>()?;
    let valid_col = pa.find("valid");
    let scored = dhi::score_file(&s.dhi, s.scale, &s.bands)?;
    let dhi_by_id: BTreeMap<String, DhiScore> = scored
        .scores
        .iter()
        .map(|d| (d.id.trim().to_string(), d.clone()))
        .collect();
    let info = s.participants.as_deref().map(Info::read).transpose()?;
    let mut joined = Joined {
        rows: Vec::new(),
        notes: Vec::new(),
        dhi_warnings: scored.warnings,
        has_impact: info
            .as_ref()
            .is_some_and(|i| i.table.find_any(&["sport_impact", "impact"]).is_some()),
    };
    let mut seen_pa: BTreeMap<String, usize> = BTreeMap::new();
    for i in 0..pa.len() {
        let id = pa.cell(i, pa_id).to_string();
        if let Some(prev) = seen_pa.insert(id.clone(), i) {
            return Err(twice(&s.pa, &id, pa.lines[prev], pa.lines[i]));
        }
        if valid_col.is_some_and(|v| !pa.cell(i, v).eq_ignore_ascii_case("true")) {
            joined.notes.push(format!(
                "`{id}`: PA data not valid (too few valid days); left out"
            ));
            continue;
        }
        let minutes = [mins[0][i], mins[1][i], mins[2][i], mins[3][i]];
        let dhi = dhi_by_id.get(&id).cloned();
        if let Some(row) = join_row(s, info.as_ref(), id, minutes, dhi, &mut joined.notes)? {
            joined.rows.push(row);
        }
    }
    for id in dhi_by_id.keys().filter(|id| !seen_pa.contains_key(*id)) {
        joined
            .notes
            .push(format!("`{id}`: has DHI answers but no PA data; left out"));
    }
    if let Some(info) = &info {
        for id in info.by_id.keys().filter(|id| !seen_pa.contains_key(*id)) {
            joined.notes.push(format!(
                "`{id}`: in the participant file but has no PA data; left out"
            ));
        }
    }
    if joined.rows.len() < 3 {
        return Err(StudyError::Input(format!(
            "only {} participants have valid PA data and information; the analysis needs at least 3",
            joined.rows.len()
        )));
    }
    Ok(joined)
}

/// One participant's row, or `None` (with a note) when the information file lacks it.
fn join_row(
    s: &StudySettings,
    info: Option<&Info>,
    id: String,
    minutes: [f64; 4],
    dhi: Option<DhiScore>,
    notes: &mut Vec<String>,
) -> Result<Option<StudyRow>, StudyError> {
    let info_row = info.and_then(|t| t.by_id.get(&id).copied());
    if info.is_some() && info_row.is_none() {
        notes.push(format!(
            "`{id}`: in the PA file but not in the participant file; left out"
        ));
        return Ok(None);
    }
    let cell = |names: &[&str]| match (info, info_row) {
        (Some(t), Some(r)) => t.cell(r, names),
        _ => String::new(),
    };
    let has_dizziness_column =
        info.is_some_and(|t| t.table.find_any(&["dizziness", "dizzy"]).is_some());
    let dizziness = if has_dizziness_column {
        let v = cell(&["dizziness", "dizzy"]);
        yes_no(&v).ok_or_else(|| {
            StudyError::Input(format!(
                "{}: participant `{id}`: dizziness `{}` is neither yes nor no",
                s.participants.as_deref().unwrap_or(Path::new("")).display(),
                v.to_lowercase()
            ))
        })?
    } else {
        dhi.is_some()
    };
    if dizziness && dhi.is_none() {
        notes.push(format!(
            "`{id}`: reported dizziness but has no DHI answers; DHI score missing"
        ));
    }
    if !dizziness && dhi.is_some() {
        notes.push(format!(
            "`{id}`: reported no dizziness but has DHI answers; the answers are used"
        ));
    }
    let num = |names: &[&str]| cell(names).parse::<f64>().unwrap_or(f64::NAN);
    Ok(Some(StudyRow {
        minutes,
        dizziness,
        impact: cell(&["sport_impact", "impact"]),
        age: num(&["age_years", "age"]),
        bmi: num(&["bmi_kg_m2", "bmi"]),
        dhi,
        id,
    }))
}

/// The DHI total a participant enters the correlations with: the score, 0 for no
/// dizziness (with [`NoDizzinessScore::Zero`]), else missing.
fn dhi_value(r: &StudyRow, no_dizziness: NoDizzinessScore) -> Option<f64> {
    match (&r.dhi, r.dizziness) {
        (Some(s), _) => s.total.map(f64::from),
        (None, false) if no_dizziness == NoDizzinessScore::Zero => Some(0.0),
        _ => None,
    }
}

/// The joined table as CSV (`analysis.csv`): id, dizziness, dhi_total, the four
/// intensities, sport_impact, age_years, bmi_kg_m2; missing values empty.
fn analysis_csv(j: &Joined, no_dizziness: NoDizzinessScore) -> String {
    let mut text = String::from(
        "id,dizziness,dhi_total,sedentary_min_per_day,light_min_per_day,moderate_min_per_day,vigorous_min_per_day,sport_impact,age_years,bmi_kg_m2\n",
    );
    let f = |v: f64| {
        if v.is_nan() {
            String::new()
        } else {
            format!("{v}")
        }
    };
    for r in &j.rows {
        text.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            r.id,
            if r.dizziness { "yes" } else { "no" },
            dhi_value(r, no_dizziness).map_or(String::new(), |v| v.to_string()),
            f(r.minutes[0]),
            f(r.minutes[1]),
            f(r.minutes[2]),
            f(r.minutes[3]),
            r.impact,
            f(r.age),
            f(r.bmi)
        ));
    }
    text
}

/// The sample: n, age and BMI, dizziness, sport impact, minutes per intensity.
fn sample(rows: &[StudyRow]) -> Result<Sample, StudyError> {
    let described = |v: Vec<f64>| stats::describe(&v).ok().filter(|d| d.n > 0);
    let intensities = (0..INTENSITIES.len())
        .map(|i| stats::describe(&rows.iter().map(|r| r.minutes[i]).collect::<Vec<_>>()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|source| AnalysisError::Stats {
            what: "PA minutes per day".into(),
            source,
        })?;
    Ok(Sample {
        n: rows.len(),
        dizzy: rows.iter().filter(|r| r.dizziness).count(),
        age: described(rows.iter().map(|r| r.age).collect()),
        bmi: described(rows.iter().map(|r| r.bmi).collect()),
        impacts: stats::frequencies(&rows.iter().map(|r| r.impact.clone()).collect::<Vec<_>>()),
        intensities,
    })
}

/// Severity counts and subscale descriptives of the participants with a DHI score.
fn dhi_section(rows: &[StudyRow], bands: &SeverityBands) -> DhiSection {
    let scores: Vec<DhiScore> = rows.iter().filter_map(|r| r.dhi.clone()).collect();
    let unscored = scores
        .iter()
        .filter(|s| s.total.is_none())
        .map(|s| {
            let why = s.missing_reason.as_deref().unwrap_or("missing");
            (s.id.clone(), why.to_string())
        })
        .collect();
    type Get = fn(&DhiScore) -> Option<u32>;
    let parts: [(&'static str, f64, Get); 4] = [
        ("Physical", 28.0, |s| s.physical),
        ("Functional", 36.0, |s| s.functional),
        ("Emotional", 36.0, |s| s.emotional),
        ("Total", 100.0, |s| s.total),
    ];
    let subscales = parts
        .iter()
        .filter_map(|&(label, max, get)| {
            let v: Vec<f64> = scores
                .iter()
                .map(|s| get(s).map_or(f64::NAN, f64::from))
                .collect();
            let d = stats::describe(&v).ok().filter(|d| d.n > 0)?;
            Some((label, max, d))
        })
        .collect();
    DhiSection {
        summary: dhi::summary(&scores, bands),
        unscored,
        subscales,
    }
}
