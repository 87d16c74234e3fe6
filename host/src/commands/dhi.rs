//! `vestib dhi`: score a file of DHI answers, print the severity distribution, and
//! write one row of scores per participant.

use super::CmdResult;
use std::path::PathBuf;
use vestib::output::dhi::write_scores_csv;
use vestib::output::text_table::TextTable;
use vestib::study::dhi::{self, Scale, SeverityBands};

/// What `vestib dhi` was asked.
#[derive(Clone, Debug)]
pub struct Dhi {
    /// The answers (wide or long CSV).
    pub file: PathBuf,
    /// The answer scale.
    pub scale: Scale,
    /// The severity bands.
    pub bands: SeverityBands,
    /// Where to write the scores, if anywhere.
    pub out: Option<PathBuf>,
    /// Print the scores and summary as JSON.
    pub json: bool,
}

/// Score, warn about what is missing, write, summarise.
pub fn run(a: &Dhi) -> CmdResult {
    let scored = dhi::score_file(&a.file, a.scale, &a.bands).map_err(|e| e.to_string())?;
    for w in &scored.warnings {
        eprintln!("warning: {}: {w}", a.file.display());
    }
    for s in scored.scores.iter().filter(|s| s.total.is_none()) {
        eprintln!(
            "warning: {}: participant `{}` has no score: {}",
            a.file.display(),
            s.id,
            s.missing_reason.as_deref().unwrap_or("missing answers")
        );
    }
    if let Some(out) = &a.out {
        write_scores_csv(out, &scored.scores).map_err(|e| e.to_string())?;
    }
    let summary = dhi::summary(&scored.scores, &a.bands);
    if a.json {
        let v = serde_json::json!({"scores": scored.scores, "summary": summary});
        println!("{v:#}");
        return Ok(());
    }
    let mut t = TextTable::new(
        &format!(
            "DHI ({} scale): {} participants, {} scored, {} missing",
            a.scale, summary.n, summary.scored, summary.missing
        ),
        &["Severity", "n", "% of scored"],
    );
    for (label, count, pct) in &summary.severity_counts {
        t.row(vec![label.clone(), count.to_string(), format!("{pct:.1}")]);
    }
    print!("{}", t.render());
    if summary.scored > 0 {
        let mut d = TextTable::new(
            "Descriptive statistics (scored participants)",
            &[
                "Score",
                "N",
                "Mean",
                "Std. Deviation",
                "Median",
                "Minimum",
                "Maximum",
            ],
        );
        let sd = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
        for (name, s) in &summary.subscales {
            d.row(vec![
                name.clone(),
                s.n.to_string(),
                format!("{:.2}", s.mean),
                sd(s.sd),
                format!("{:.1}", s.median),
                format!("{:.0}", s.min),
                format!("{:.0}", s.max),
            ]);
        }
        print!("{}", d.render());
    }
    if let Some(out) = &a.out {
        println!("wrote {}", out.display());
    }
    Ok(())
}
