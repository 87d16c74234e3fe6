//! `vestib dhi`: score a file of DHI answers ([`crate::dhi`]), print the severity
//! distribution and subscale means, and write one row of scores per participant.

use crate::cli::DhiArgs;
use crate::commands::CmdResult;
use crate::output::text_table::TextTable;
use crate::study::dhi;

pub fn run(a: &DhiArgs) -> CmdResult {
    let scale: dhi::Scale = a.scale.parse().map_err(|e| format!("--scale: {e}"))?;
    let bands = crate::study::report::parse_bands(&a.bands)?;
    let scored = dhi::score_file(&a.file, scale, &bands).map_err(|e| e.to_string())?;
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
        crate::output::dhi::write_scores_csv(out, &scored.scores).map_err(|e| e.to_string())?;
    }
    let summary = dhi::summary(&scored.scores, &bands);
    if a.json {
        let v = serde_json::json!({"scores": scored.scores, "summary": summary});
        println!(
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?
        );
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
    if let Some(out) = &a.out {
        println!("wrote {}", out.display());
    }
    Ok(())
}
