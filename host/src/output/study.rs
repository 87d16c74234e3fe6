//! The study report on disk: `analysis.csv` (the joined table), one CSV per table,
//! `report.md` (the tables in the thesis' layout, with notes), `report.json` and the
//! thesis' Fig. 1 (`dhi_vs_pa.png`).

use super::plot::{figure_title, plot_scatter, ScatterPanel};
use super::stats::{chi2_json, chi2_tables, logit_json};
use super::text_table::{spss, TextTable};
use super::OutputError;
use crate::study::report::{NoDizzinessScore, Report, StudySettings, INTENSITIES};
use serde_json::json;
use std::path::Path;

/// Writes every output of `r` into `dir` (created if needed).
pub fn write_report(dir: &Path, r: &Report, s: &StudySettings) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(OutputError::write(dir))?;
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(OutputError::write(&path))
    };
    write("analysis.csv", &r.analysis_csv)?;
    let mut md = header(s);
    let mut report = json!({"participants": r.joined.rows.len(), "notes": r.joined.notes});
    for (name, t) in [
        ("sample", sample_table(r)),
        ("dhi_severity", severity_table(r)),
        ("dhi_subscales", subscale_table(r)),
    ] {
        emit(&mut md, dir, name, &t)?;
    }
    md.push_str(&subscale_order(r));
    report["dizziness_percent"] = json!(100.0 * r.sample.dizzy as f64 / r.sample.n as f64);
    emit(&mut md, dir, "spearman", &spearman_table(r, s))?;
    report["spearman"] = json!(r
        .spearman
        .iter()
        .map(
            |p| json!({"x": p.x, "y": "dhi_total", "n": p.result.n, "r": p.result.r,
            "p": p.result.p, "permutation_p": p.permutation.as_ref().map(|p| p.p)})
        )
        .collect::<Vec<_>>());
    report["logit"] = logit_section(&mut md, dir, r)?;
    if let Some(chi2) = &r.chi2 {
        report["chi2"] = chi2_section(&mut md, dir, chi2)?;
    }
    figure(&mut md, dir, r, s)?;
    if !r.joined.notes.is_empty() {
        md.push_str("## Participants not analysed or inconsistent\n\n");
        for n in &r.joined.notes {
            md.push_str(&format!("- {n}\n"));
        }
        md.push('\n');
    }
    write("report.md", &md)?;
    let json_text = serde_json::to_string_pretty(&report).unwrap_or_default();
    write("report.json", &json_text)
}

/// A table into the Markdown report and as `<name>.csv`.
fn emit(md: &mut String, dir: &Path, name: &str, t: &TextTable) -> Result<(), OutputError> {
    md.push_str(&t.markdown());
    md.push('\n');
    t.write_csv(&dir.join(format!("{name}.csv")))
}

fn header(s: &StudySettings) -> String {
    let mut md = String::from("# PA and dizziness: study report\n\n");
    md.push_str(&format!(
        "Made by `vestib study` {} from `{}`, `{}`{}. DHI scale `{}`, severity bands `{}`; \
         participants without dizziness (not given the DHI) score {} in the correlations. \
         Every number below can be re-run with `vestib stats` on `analysis.csv`.\n\n",
        env!("CARGO_PKG_VERSION"),
        s.pa.display(),
        s.dhi.display(),
        s.participants
            .as_ref()
            .map_or(String::new(), |p| format!(", `{}`", p.display())),
        s.scale,
        s.bands_name,
        match s.no_dizziness_score {
            NoDizzinessScore::Zero => "0",
            NoDizzinessScore::Missing => "missing (left out)",
        }
    ));
    md
}

fn sample_table(r: &Report) -> TextTable {
    let s = &r.sample;
    let mut t = TextTable::new("Sample", &["", "n", "Mean", "SD", "%"]);
    let blank = String::new;
    t.row(vec![
        "Participants".into(),
        s.n.to_string(),
        blank(),
        blank(),
        blank(),
    ]);
    for (label, d) in [("Age (years)", &s.age), ("BMI (kg/m^2)", &s.bmi)] {
        if let Some(d) = d {
            t.row(vec![
                label.into(),
                d.n.to_string(),
                format!("{:.1}", d.mean),
                d.sd.map_or(String::new(), |s| format!("{s:.1}")),
                blank(),
            ]);
        }
    }
    t.row(vec![
        "Dizziness: yes".into(),
        s.dizzy.to_string(),
        blank(),
        blank(),
        format!("{:.1}", 100.0 * s.dizzy as f64 / s.n as f64),
    ]);
    for f in s.impacts.iter().filter(|f| !f.value.is_empty()) {
        t.row(vec![
            format!("Sport impact: {}", f.value),
            f.count.to_string(),
            blank(),
            blank(),
            format!("{:.1}", f.percent),
        ]);
    }
    for ((_, label), d) in INTENSITIES.iter().zip(&s.intensities) {
        t.row(vec![
            format!("{label} (min/day)"),
            d.n.to_string(),
            format!("{:.1}", d.mean),
            d.sd.map_or(String::new(), |s| format!("{s:.1}")),
            blank(),
        ]);
    }
    t
}

fn severity_table(r: &Report) -> TextTable {
    let d = &r.dhi;
    let mut t = TextTable::new(
        "DHI handicap (participants with a DHI score)",
        &["Severity", "n", "%"],
    );
    for (label, count, pct) in &d.summary.severity_counts {
        t.row(vec![label.clone(), count.to_string(), format!("{pct:.1}")]);
    }
    if d.summary.missing > 0 {
        t.note(format!(
            "{} participant(s) with DHI answers have no score (a missing or invalid answer): {}.",
            d.summary.missing,
            d.unscored
                .iter()
                .map(|(id, why)| format!("{id} ({why})"))
                .collect::<Vec<_>>()
                .join("; ")
        ));
    }
    t
}

fn subscale_table(r: &Report) -> TextTable {
    let mut t = TextTable::new(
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
    for (label, max, d) in &r.dhi.subscales {
        t.row(vec![
            label.to_string(),
            format!("{max}"),
            d.n.to_string(),
            format!("{:.2}", d.mean),
            d.sd.map_or(String::new(), |s| format!("{s:.2}")),
            format!("{:.1}", 100.0 * d.mean / max),
        ]);
    }
    t
}

/// The subscales ordered by their mean share of the maximum.
fn subscale_order(r: &Report) -> String {
    let mut order: Vec<(&str, f64)> = r
        .dhi
        .subscales
        .iter()
        .filter(|(l, _, _)| *l != "Total")
        .map(|(l, max, d)| (*l, d.mean / max))
        .collect();
    order.sort_by(|x, y| y.1.total_cmp(&x.1));
    format!(
        "Subscales by share of their maximum: {}.\n\n",
        order
            .iter()
            .map(|(l, v)| format!("{l} {:.1} %", 100.0 * v))
            .collect::<Vec<_>>()
            .join(" > ")
    )
}

fn spearman_table(r: &Report, s: &StudySettings) -> TextTable {
    let mut t = TextTable::new(
        "Spearman correlation of the DHI score with PA (min/day)",
        &["Variable", "rho", "P value", "N"],
    );
    if s.permutations.is_some() {
        t.headers.push("P (permutation)".into());
    }
    for (p, (_, label)) in r.spearman.iter().zip(INTENSITIES) {
        let mut cells = vec![
            label.to_string(),
            spss(p.result.r, 3),
            spss(p.result.p, 3),
            p.result.n.to_string(),
        ];
        if let Some(perm) = &p.permutation {
            cells.push(spss(perm.p, 3));
        }
        t.row(cells);
    }
    t.note("Two-sided p from t = r sqrt((n - 2) / (1 - r^2)), n - 2 df (as SPSS).");
    t
}

/// Table 1 of the thesis and the Hosmer-Lemeshow test; the JSON of the section.
fn logit_section(
    md: &mut String,
    dir: &Path,
    r: &Report,
) -> Result<serde_json::Value, OutputError> {
    let fit = match &r.logit {
        Ok(f) => f,
        Err(e) => {
            md.push_str(&format!("**Logistic regression: not estimable.** {e}\n\n"));
            return Ok(json!({"error": e.to_string()}));
        }
    };
    let f = &fit.fit;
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
    let labels = INTENSITIES.iter().map(|(_, l)| *l).chain(["Constant"]);
    for (c, label) in f.coefficients.iter().zip(labels) {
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
        f.n,
        spss(f.minus2ll, 3),
        spss(f.cox_snell_r2, 3),
        spss(f.nagelkerke_r2, 3),
        f.omnibus.df,
        spss(f.omnibus.chi2, 3),
        spss(f.omnibus.p, 3)
    ));
    emit(md, dir, "logit", &lt)?;
    match &fit.hosmer_lemeshow {
        Ok(h) => {
            let mut ht = TextTable::new("Hosmer and Lemeshow Test", &["Chi-square", "df", "Sig."]);
            ht.row(vec![spss(h.chi2, 3), h.df.to_string(), spss(h.p, 3)]);
            ht.note(if h.p > 0.05 {
                "p > 0.05: no evidence against the model's fit."
            } else {
                "p <= 0.05: the model fits poorly."
            });
            emit(md, dir, "hosmer_lemeshow", &ht)?;
        }
        Err(e) => md.push_str(&format!("Hosmer and Lemeshow test not computed: {e}\n\n")),
    }
    Ok(logit_json(f, fit.hosmer_lemeshow.as_ref().ok()))
}

/// The chi-square of sport impact by dizziness; the JSON of the section.
fn chi2_section(
    md: &mut String,
    dir: &Path,
    chi2: &Result<
        (
            crate::study::stats::Crosstab,
            crate::study::stats::ChiSquareTests,
        ),
        crate::study::analysis::AnalysisError,
    >,
) -> Result<serde_json::Value, OutputError> {
    let (ct, r) = match chi2 {
        Ok(x) => x,
        Err(e) => {
            md.push_str(&format!(
                "Chi-square of sport impact by dizziness not computed: {e}\n\n"
            ));
            return Ok(json!({"error": e.to_string()}));
        }
    };
    md.push_str("```\n");
    md.push_str(&chi2_tables("sport_impact", "dizziness", ct, r));
    md.push_str("```\n\n");
    let mut t = TextTable::new(
        "Chi-square: sport impact by dizziness",
        &["Test", "Value", "df", "P value"],
    );
    t.row(vec![
        "Pearson".into(),
        spss(r.chi2, 3),
        r.df.to_string(),
        spss(r.p, 3),
    ]);
    if let (Some(c), Some(p)) = (r.yates_chi2, r.yates_p) {
        t.row(vec!["Yates".into(), spss(c, 3), "1".into(), spss(p, 3)]);
    }
    if let Some(f) = &r.fisher {
        t.row(vec![
            "Fisher exact".into(),
            String::new(),
            String::new(),
            spss(f.p_two_sided, 3),
        ]);
    }
    t.write_csv(&dir.join("chi2.csv"))?;
    Ok(chi2_json(ct, r))
}

/// The thesis' Fig. 1: DHI score against light (A) and vigorous (B) minutes.
fn figure(md: &mut String, dir: &Path, r: &Report, s: &StudySettings) -> Result<(), OutputError> {
    let [light, vig] = &r.figure;
    let mut inputs = vec![s.pa.as_path(), s.dhi.as_path()];
    inputs.extend(s.participants.as_deref());
    plot_scatter(
        &dir.join("dhi_vs_pa.png"),
        &figure_title(&inputs, "DHI score against light (A) and vigorous (B) PA"),
        &[
            ScatterPanel {
                title: "A: light PA",
                x_label: "light PA (min/day)",
                y_label: "DHI score",
                points: light,
                x_range: None,
                y_range: None,
            },
            ScatterPanel {
                title: "B: vigorous PA",
                x_label: "vigorous PA (min/day)",
                y_label: "DHI score",
                points: vig,
                x_range: None,
                y_range: None,
            },
        ],
    )?;
    md.push_str("![DHI score against light and vigorous PA](dhi_vs_pa.png)\n\n");
    Ok(())
}
