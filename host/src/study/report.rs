//! `vestib study`: the thesis' PA/dizziness analysis (Contribution VI) from the files
//! the pipeline writes. The data travel: `vestib epochs` participants.csv (minutes per
//! day of each intensity) + DHI answers ([`crate::dhi`]) + participant information ->
//! one joined row per participant (`analysis.csv`, so every number can be re-run with
//! `vestib stats`) -> the tables of the thesis: sample, DHI severity and subscales,
//! Spearman correlations of the DHI score with each intensity, the logistic regression
//! of dizziness on the four intensities (thesis Table 1 layout) with Hosmer-Lemeshow,
//! and the chi-square of sport impact by dizziness -> report.md, report.json, one CSV
//! per table, and the thesis' Fig. 1 (DHI score against light and vigorous minutes).
//!
//! Joining: ids are matched exactly (trimmed). Every id missing from one of the files,
//! every participant whose PA data are not valid (too few valid days), and every
//! contradiction (dizziness "yes" without DHI answers, "no" with them) is listed in
//! the report and on stderr, never dropped silently.

use crate::cli::{NoDizzinessScore, StudyArgs};
use crate::commands::CmdResult;
use crate::output::text_table::{spss, TextTable};
use crate::stats_commands as sc;
use crate::study::dhi;
use crate::study::stats;
use crate::table::Table;
use serde_json::json;
use std::collections::BTreeMap;
use std::path::Path;

/// The minutes-per-day columns of `vestib epochs` participants.csv, with the labels
/// of the thesis.
const INTENSITIES: [(&str, &str); 4] = [
    ("sedentary_min_per_day", "Sedentary PA"),
    ("light_min_per_day", "Light PA"),
    ("moderate_min_per_day", "Moderate PA"),
    ("vigorous_min_per_day", "Vigorous PA"),
];

/// One participant after the join.
#[derive(Clone, Debug)]
struct Row {
    id: String,
    minutes: [f64; 4],
    dizziness: bool,
    dhi: Option<dhi::DhiScore>,
    impact: String,
    age: f64,
    bmi: f64,
}

pub fn run(a: &StudyArgs) -> CmdResult {
    let scale: dhi::Scale = a.scale.parse().map_err(|e| format!("--scale: {e}"))?;
    let bands = parse_bands(&a.bands)?;
    std::fs::create_dir_all(&a.out_dir)
        .map_err(|e| format!("{}: cannot create: {e}", a.out_dir.display()))?;

    // --- read and join ---------------------------------------------------------------
    let pa = Table::read(&a.pa)?;
    let pa_id = pa
        .find_any(&["participant", "id", "participant_id", "subject"])
        .ok_or_else(|| {
            format!(
                "{}: no participant id column (participant or id); the columns are: {}",
                a.pa.display(),
                pa.headers.join(", ")
            )
        })?;
    let mins: Vec<Vec<f64>> = INTENSITIES
        .iter()
        .map(|(c, _)| pa.numeric(c))
        .collect::<Result<_, _>>()?;
    let valid_col = pa.find("valid");
    let scored = dhi::score_file(&a.dhi, scale, &bands).map_err(|e| e.to_string())?;
    for w in &scored.warnings {
        eprintln!("warning: {}: {w}", a.dhi.display());
    }
    let dhi_by_id: BTreeMap<String, dhi::DhiScore> = scored
        .scores
        .iter()
        .map(|s| (s.id.trim().to_string(), s.clone()))
        .collect();
    let info = match &a.participants {
        Some(p) => Some(Table::read(p)?),
        None => None,
    };
    let mut info_by_id: BTreeMap<String, usize> = BTreeMap::new();
    if let Some(t) = &info {
        let c = t
            .find_any(&["id", "participant", "participant_id", "subject"])
            .ok_or_else(|| {
                format!(
                    "{}: no id column (id or participant); the columns are: {}",
                    t.path.display(),
                    t.headers.join(", ")
                )
            })?;
        for i in 0..t.len() {
            let id = t.cell(i, c);
            if let Some(prev) = info_by_id.insert(id.to_string(), i) {
                return Err(format!(
                    "{}: participant `{id}` appears twice (lines {} and {}); keep one row per participant",
                    t.path.display(),
                    t.lines[prev],
                    t.lines[i]
                ));
            }
        }
    }
    let info_col = |names: &[&str]| info.as_ref().and_then(|t| t.find_any(names));
    let (diz_col, impact_col, age_col, bmi_col) = (
        info_col(&["dizziness", "dizzy"]),
        info_col(&["sport_impact", "impact"]),
        info_col(&["age_years", "age"]),
        info_col(&["bmi_kg_m2", "bmi"]),
    );

    let mut notes: Vec<String> = Vec::new();
    let mut rows: Vec<Row> = Vec::new();
    let mut seen_pa: BTreeMap<String, usize> = BTreeMap::new();
    for i in 0..pa.len() {
        let id = pa.cell(i, pa_id).to_string();
        if let Some(prev) = seen_pa.insert(id.clone(), i) {
            return Err(format!(
                "{}: participant `{id}` appears twice (lines {} and {}); keep one row per participant",
                a.pa.display(),
                pa.lines[prev],
                pa.lines[i]
            ));
        }
        if let Some(v) = valid_col {
            if !pa.cell(i, v).eq_ignore_ascii_case("true") {
                notes.push(format!(
                    "`{id}`: PA data not valid (too few valid days); left out"
                ));
                continue;
            }
        }
        let minutes = [mins[0][i], mins[1][i], mins[2][i], mins[3][i]];
        let info_row = info_by_id.get(&id).copied();
        if info.is_some() && info_row.is_none() {
            notes.push(format!(
                "`{id}`: in the PA file but not in the participant file; left out"
            ));
            continue;
        }
        let cell = |c: Option<usize>| -> String {
            match (&info, info_row, c) {
                (Some(t), Some(r), Some(c)) => t.cell(r, c).to_string(),
                _ => String::new(),
            }
        };
        let dhi = dhi_by_id.get(&id).cloned();
        let dizziness = match diz_col {
            Some(c) => {
                let v = cell(Some(c)).to_ascii_lowercase();
                match v.as_str() {
                    "yes" | "1" | "true" | "sim" => true,
                    "no" | "0" | "false" | "não" | "nao" => false,
                    other => {
                        return Err(format!(
                            "{}: participant `{id}`: dizziness `{other}` is neither yes nor no",
                            a.participants.as_ref().expect("info").display()
                        ))
                    }
                }
            }
            None => dhi.is_some(),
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
        let num = |c: Option<usize>| cell(c).parse::<f64>().unwrap_or(f64::NAN);
        rows.push(Row {
            id,
            minutes,
            dizziness,
            dhi,
            impact: cell(impact_col),
            age: num(age_col),
            bmi: num(bmi_col),
        });
    }
    for id in dhi_by_id.keys() {
        if !seen_pa.contains_key(id) {
            notes.push(format!("`{id}`: has DHI answers but no PA data; left out"));
        }
    }
    for id in info_by_id.keys() {
        if !seen_pa.contains_key(id) {
            notes.push(format!(
                "`{id}`: in the participant file but has no PA data; left out"
            ));
        }
    }
    for n in &notes {
        eprintln!("note: {n}");
    }
    if rows.len() < 3 {
        return Err(format!(
            "only {} participants have valid PA data and information; the analysis needs at least 3",
            rows.len()
        ));
    }

    // --- the joined table, re-runnable with `vestib stats` ---------------------------
    let analysis_path = a.out_dir.join("analysis.csv");
    let dhi_value = |r: &Row| -> Option<f64> {
        match (&r.dhi, r.dizziness) {
            (Some(s), _) => s.total.map(|t| t as f64),
            (None, false) if a.no_dizziness_score == NoDizzinessScore::Zero => Some(0.0),
            _ => None,
        }
    };
    let mut text = String::from(
        "id,dizziness,dhi_total,sedentary_min_per_day,light_min_per_day,moderate_min_per_day,vigorous_min_per_day,sport_impact,age_years,bmi_kg_m2\n",
    );
    for r in &rows {
        let f = |v: f64| {
            if v.is_nan() {
                String::new()
            } else {
                format!("{v}")
            }
        };
        text.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            r.id,
            if r.dizziness { "yes" } else { "no" },
            dhi_value(r).map_or(String::new(), |v| v.to_string()),
            f(r.minutes[0]),
            f(r.minutes[1]),
            f(r.minutes[2]),
            f(r.minutes[3]),
            r.impact,
            f(r.age),
            f(r.bmi)
        ));
    }
    std::fs::write(&analysis_path, &text)
        .map_err(|e| format!("{}: {e}", analysis_path.display()))?;
    let t = Table::parse(&analysis_path, &text)?;

    let mut md = String::from("# PA and dizziness: study report\n\n");
    md.push_str(&format!(
        "Made by `vestib study` {} from `{}`, `{}`{}. DHI scale `{}`, severity bands `{}`; \
         participants without dizziness (not given the DHI) score {} in the correlations. \
         Every number below can be re-run with `vestib stats` on `analysis.csv`.\n\n",
        env!("CARGO_PKG_VERSION"),
        a.pa.display(),
        a.dhi.display(),
        a.participants
            .as_ref()
            .map_or(String::new(), |p| format!(", `{}`", p.display())),
        a.scale,
        a.bands,
        match a.no_dizziness_score {
            NoDizzinessScore::Zero => "0",
            NoDizzinessScore::Missing => "missing (left out)",
        }
    ));
    let mut report = json!({"participants": rows.len(), "notes": notes});

    // --- sample ----------------------------------------------------------------------
    let mut sample = TextTable::new("Sample", &["", "n", "Mean", "SD", "%"]);
    let n = rows.len();
    let dizzy = rows.iter().filter(|r| r.dizziness).count();
    sample.row(vec![
        "Participants".into(),
        n.to_string(),
        String::new(),
        String::new(),
        String::new(),
    ]);
    for (label, v) in [
        (
            "Age (years)",
            rows.iter().map(|r| r.age).collect::<Vec<_>>(),
        ),
        ("BMI (kg/m^2)", rows.iter().map(|r| r.bmi).collect()),
    ] {
        if let Ok(d) = stats::describe(&v) {
            if d.n > 0 {
                sample.row(vec![
                    label.into(),
                    d.n.to_string(),
                    format!("{:.1}", d.mean),
                    d.sd.map_or(String::new(), |s| format!("{s:.1}")),
                    String::new(),
                ]);
            }
        }
    }
    sample.row(vec![
        "Dizziness: yes".into(),
        dizzy.to_string(),
        String::new(),
        String::new(),
        format!("{:.1}", 100.0 * dizzy as f64 / n as f64),
    ]);
    let impacts = stats::frequencies(&rows.iter().map(|r| r.impact.clone()).collect::<Vec<_>>());
    for f in impacts.iter().filter(|f| !f.value.is_empty()) {
        sample.row(vec![
            format!("Sport impact: {}", f.value),
            f.count.to_string(),
            String::new(),
            String::new(),
            format!("{:.1}", f.percent),
        ]);
    }
    for (i, (_, label)) in INTENSITIES.iter().enumerate() {
        let d = stats::describe(&rows.iter().map(|r| r.minutes[i]).collect::<Vec<_>>())
            .map_err(|e| e.to_string())?;
        sample.row(vec![
            format!("{label} (min/day)"),
            d.n.to_string(),
            format!("{:.1}", d.mean),
            d.sd.map_or(String::new(), |s| format!("{s:.1}")),
            String::new(),
        ]);
    }
    emit(&mut md, &a.out_dir, "sample", &sample)?;
    report["dizziness_percent"] = json!(100.0 * dizzy as f64 / n as f64);

    // --- DHI -------------------------------------------------------------------------
    let scores: Vec<dhi::DhiScore> = rows.iter().filter_map(|r| r.dhi.clone()).collect();
    let summary = dhi::summary(&scores, &bands);
    let mut sev = TextTable::new(
        "DHI handicap (participants with a DHI score)",
        &["Severity", "n", "%"],
    );
    for (label, count, pct) in &summary.severity_counts {
        sev.row(vec![label.clone(), count.to_string(), format!("{pct:.1}")]);
    }
    if summary.missing > 0 {
        sev.note(format!(
            "{} participant(s) with DHI answers have no score (a missing or invalid answer): {}.",
            summary.missing,
            scores
                .iter()
                .filter(|s| s.total.is_none())
                .map(|s| format!(
                    "{} ({})",
                    s.id,
                    s.missing_reason.as_deref().unwrap_or("missing")
                ))
                .collect::<Vec<_>>()
                .join("; ")
        ));
    }
    emit(&mut md, &a.out_dir, "dhi_severity", &sev)?;
    let mut sub = TextTable::new(
        "DHI subscales (participants with a DHI score)",
        &[
            "Subscale",
            "Maximum",
            "n",
            "Mean",
            "SD",
            "Mean % of maximum",
        ],
    );
    let mut sub_means = Vec::new();
    for (label, max, get) in [
        (
            "Physical",
            28.0,
            (|s: &dhi::DhiScore| s.physical) as fn(&dhi::DhiScore) -> Option<u32>,
        ),
        ("Functional", 36.0, |s: &dhi::DhiScore| s.functional),
        ("Emotional", 36.0, |s: &dhi::DhiScore| s.emotional),
        ("Total", 100.0, |s: &dhi::DhiScore| s.total),
    ] {
        let v: Vec<f64> = scores
            .iter()
            .map(|s| get(s).map_or(f64::NAN, |v| v as f64))
            .collect();
        if let Ok(d) = stats::describe(&v) {
            if d.n > 0 {
                sub.row(vec![
                    label.into(),
                    format!("{max}"),
                    d.n.to_string(),
                    format!("{:.2}", d.mean),
                    d.sd.map_or(String::new(), |s| format!("{s:.2}")),
                    format!("{:.1}", 100.0 * d.mean / max),
                ]);
                sub_means.push((label, d.mean / max));
            }
        }
    }
    emit(&mut md, &a.out_dir, "dhi_subscales", &sub)?;
    let mut order = sub_means
        .iter()
        .filter(|(l, _)| *l != "Total")
        .collect::<Vec<_>>();
    order.sort_by(|x, y| y.1.total_cmp(&x.1));
    md.push_str(&format!(
        "Subscales by share of their maximum: {}.\n\n",
        order
            .iter()
            .map(|(l, v)| format!("{l} {:.1} %", 100.0 * v))
            .collect::<Vec<_>>()
            .join(" > ")
    ));

    // --- Spearman --------------------------------------------------------------------
    let xs: Vec<String> = INTENSITIES.iter().map(|(c, _)| c.to_string()).collect();
    let sp = sc::spearman_pairs(&t, &xs, "dhi_total", a.permutations, a.seed)?;
    let mut spt = TextTable::new(
        "Spearman correlation of the DHI score with PA (min/day)",
        &["Variable", "rho", "P value", "N"],
    );
    if a.permutations.is_some() {
        spt.headers.push("P (permutation)".into());
    }
    for ((_, r, p), (_, label)) in sp.iter().zip(INTENSITIES) {
        let mut cells = vec![
            label.to_string(),
            spss(r.r, 3),
            spss(r.p, 3),
            r.n.to_string(),
        ];
        if let Some(p) = p {
            cells.push(spss(p.p, 3));
        }
        spt.row(cells);
    }
    spt.note("Two-sided p from t = r sqrt((n - 2) / (1 - r^2)), n - 2 df (as SPSS).");
    emit(&mut md, &a.out_dir, "spearman", &spt)?;
    report["spearman"] = json!(sp
        .iter()
        .map(
            |(x, r, p)| json!({"x": x, "y": "dhi_total", "n": r.n, "r": r.r, "p": r.p,
            "permutation_p": p.as_ref().map(|p| p.p)})
        )
        .collect::<Vec<_>>());

    // --- logistic regression -----------------------------------------------------------
    match sc::fit_logit(&t, &xs, "dizziness", None, 10) {
        Ok((fit, hl)) => {
            let mut lt = TextTable::new(
                "Table 1 - Relationship between PA levels and dizziness incidence",
                &[
                    "Variables",
                    "β estimate",
                    "Standard error",
                    "Wald",
                    "OR",
                    "95% CI",
                    "P value",
                ],
            );
            for (c, label) in fit
                .coefficients
                .iter()
                .zip(INTENSITIES.iter().map(|(_, l)| *l).chain(["Constant"]))
            {
                lt.row(vec![
                    label.to_string(),
                    spss(c.b, 3),
                    spss(c.se, 3),
                    spss(c.wald, 3),
                    spss(c.odds_ratio, 3),
                    if c.name == "const" {
                        String::new()
                    } else {
                        format!("{}-{}", spss(c.ci_low, 3), spss(c.ci_high, 3))
                    },
                    format!("{}{}", spss(c.p, 3), if c.p < 0.05 { "*" } else { "" }),
                ]);
            }
            lt.note(format!(
                "Dizziness (yes = 1) on PA minutes per day, n = {}. -2LL {}, Cox & Snell R^2 {}, \
                 Nagelkerke R^2 {}; omnibus chi2({}) = {}, p = {}. PA: physical activity; OR: odds ratio; \
                 * p < 0.05.",
                fit.n,
                spss(fit.minus2ll, 3),
                spss(fit.cox_snell_r2, 3),
                spss(fit.nagelkerke_r2, 3),
                fit.omnibus.df,
                spss(fit.omnibus.chi2, 3),
                spss(fit.omnibus.p, 3)
            ));
            emit(&mut md, &a.out_dir, "logit", &lt)?;
            match &hl {
                Ok(h) => {
                    let mut ht =
                        TextTable::new("Hosmer and Lemeshow Test", &["Chi-square", "df", "Sig."]);
                    ht.row(vec![spss(h.chi2, 3), h.df.to_string(), spss(h.p, 3)]);
                    ht.note(if h.p > 0.05 {
                        "p > 0.05: no evidence against the model's fit."
                    } else {
                        "p <= 0.05: the model fits poorly."
                    });
                    emit(&mut md, &a.out_dir, "hosmer_lemeshow", &ht)?;
                }
                Err(e) => md.push_str(&format!("Hosmer and Lemeshow test not computed: {e}\n\n")),
            }
            report["logit"] = sc::logit_json(&fit, hl.as_ref().ok());
        }
        Err(e) => {
            md.push_str(&format!("**Logistic regression: not estimable.** {e}\n\n"));
            report["logit"] = json!({"error": e});
        }
    }

    // --- chi-square ------------------------------------------------------------------
    if impact_col.is_some() {
        match sc::crosstab_tests(&t, "sport_impact", "dizziness") {
            Ok((ct, r)) => {
                md.push_str("```\n");
                md.push_str(&sc::chi2_tables("sport_impact", "dizziness", &ct, &r));
                md.push_str("```\n\n");
                let mut ctab = TextTable::new(
                    "Chi-square: sport impact by dizziness",
                    &["Test", "Value", "df", "P value"],
                );
                ctab.row(vec![
                    "Pearson".into(),
                    spss(r.chi2, 3),
                    r.df.to_string(),
                    spss(r.p, 3),
                ]);
                if let (Some(c), Some(p)) = (r.yates_chi2, r.yates_p) {
                    ctab.row(vec!["Yates".into(), spss(c, 3), "1".into(), spss(p, 3)]);
                }
                if let Some(f) = &r.fisher {
                    ctab.row(vec![
                        "Fisher exact".into(),
                        String::new(),
                        String::new(),
                        spss(f.p_two_sided, 3),
                    ]);
                }
                ctab.write_csv(&a.out_dir.join("chi2.csv"))?;
                report["chi2"] = sc::chi2_json(&ct, &r);
            }
            Err(e) => {
                md.push_str(&format!(
                    "Chi-square of sport impact by dizziness not computed: {e}\n\n"
                ));
                report["chi2"] = json!({"error": e});
            }
        }
    }

    // --- Figure 1 --------------------------------------------------------------------
    let pts = |k: usize| -> Vec<(f64, f64)> {
        rows.iter()
            .filter_map(|r| dhi_value(r).map(|d| (r.minutes[k], d)))
            .collect()
    };
    let (light, vig) = (pts(1), pts(3));
    let fig = a.out_dir.join("dhi_vs_pa.png");
    crate::output::plot::plot_scatter(
        &fig,
        "DHI score against light (A) and vigorous (B) PA",
        &[
            crate::output::plot::ScatterPanel {
                title: "A: light PA",
                x_label: "light PA (min/day)",
                y_label: "DHI score",
                points: &light,
            },
            crate::output::plot::ScatterPanel {
                title: "B: vigorous PA",
                x_label: "vigorous PA (min/day)",
                y_label: "DHI score",
                points: &vig,
            },
        ],
    )?;
    md.push_str("![DHI score against light and vigorous PA](dhi_vs_pa.png)\n\n");

    if !notes.is_empty() {
        md.push_str("## Participants not analysed or inconsistent\n\n");
        for n in &notes {
            md.push_str(&format!("- {n}\n"));
        }
        md.push('\n');
    }
    let md_path = a.out_dir.join("report.md");
    std::fs::write(&md_path, &md).map_err(|e| format!("{}: {e}", md_path.display()))?;
    let json_path = a.out_dir.join("report.json");
    std::fs::write(
        &json_path,
        serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?,
    )
    .map_err(|e| format!("{}: {e}", json_path.display()))?;
    println!(
        "{} participants analysed ({} with dizziness), {} noted; wrote {}/report.md, report.json, analysis.csv, the tables as CSV and dhi_vs_pa.png",
        rows.len(),
        dizzy,
        notes.len(),
        a.out_dir.display()
    );
    Ok(())
}

/// `thesis`, `jacobson`, or custom bands.
pub fn parse_bands(s: &str) -> Result<dhi::SeverityBands, String> {
    match s {
        "thesis" => Ok(dhi::SeverityBands::thesis()),
        "jacobson" => Ok(dhi::SeverityBands::jacobson()),
        other => other.parse().map_err(|e| format!("--bands: {e}")),
    }
}

/// A table into the Markdown report and as `<name>.csv`.
fn emit(md: &mut String, dir: &Path, name: &str, t: &TextTable) -> CmdResult {
    md.push_str(&t.markdown());
    md.push('\n');
    t.write_csv(&dir.join(format!("{name}.csv")))
}
