//! Files of a parameter sweep: `sweep.csv` (one row per run, in run order: the
//! parameters' values and the outcomes), `design.json` (what reproduces it), one
//! scatter figure per outcome with a panel per parameter, and the text summary.
//! Nothing here depends on the number of threads or on wall time, so a sweep writes
//! the same bytes however it was run.

use super::plot::{figure_title, plot_scatter, ScatterPanel};
use super::OutputError;
use crate::sweep::outcome::{ranges, sensitivity};
use crate::sweep::{DesignKind, Plan, SweepRuns, OUTCOME_COLUMNS};
use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

/// Each outcome's figure file and its axis label, in [`OUTCOME_COLUMNS`]' order.
pub const OUTCOME_FIGURES: [(&str, &str); 5] = [
    ("clearance.png", "clearance (mass fraction repositioned)"),
    ("peak_spv.png", "peak slow-phase velocity (deg/s)"),
    ("latency.png", "latency of the strongest episode (s)"),
    ("duration.png", "duration of the strongest episode (s)"),
    ("episodes.png", "positional nystagmus episodes"),
];

/// Writes `sweep.csv`, `design.json` and the figures into `dir` (created if missing);
/// returns the names of the files written. `command` is the command line that
/// reproduces the sweep.
pub fn write_all(
    dir: &Path,
    plan: &Plan,
    runs: &SweepRuns,
    command: &str,
) -> Result<Vec<String>, OutputError> {
    std::fs::create_dir_all(dir).map_err(OutputError::write(dir))?;
    let p = dir.join("sweep.csv");
    write_csv(&p, plan, runs).map_err(OutputError::write(&p))?;
    let p = dir.join("design.json");
    let text = serde_json::to_string_pretty(&design_json(plan, command)).unwrap_or_default();
    std::fs::write(&p, text + "\n").map_err(OutputError::write(&p))?;
    let mut files = vec!["sweep.csv".to_string(), "design.json".to_string()];
    files.extend(plot_outcomes(dir, plan, runs)?);
    Ok(files)
}

/// `run`, each parameter's column, then [`OUTCOME_COLUMNS`]; numbers in their
/// shortest exact form, an empty cell where an outcome is empty.
pub fn write_csv(path: &Path, plan: &Plan, runs: &SweepRuns) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    write!(w, "run")?;
    for p in &plan.params {
        write!(w, ",{}", p.column)?;
    }
    writeln!(w, ",{}", OUTCOME_COLUMNS.join(","))?;
    for (run, (values, o)) in plan.values.iter().zip(&runs.outcomes).enumerate() {
        write!(w, "{run}")?;
        for v in values {
            write!(w, ",{v}")?;
        }
        let cell = |v: Option<f64>| v.map_or_else(String::new, |v| v.to_string());
        writeln!(
            w,
            ",{},{},{},{},{}",
            cell(o.clearance),
            o.peak_spv_deg_s,
            cell(o.latency_s),
            cell(o.duration_s),
            o.episodes
        )?;
    }
    w.flush()
}

/// What reproduces the sweep: the scene, each parameter (as given, its key, column,
/// range, points), the design and seed, the outcomes and vestib's version.
pub fn design_json(plan: &Plan, command: &str) -> serde_json::Value {
    let params: Vec<serde_json::Value> = plan
        .params
        .iter()
        .map(|p| {
            let mut v = serde_json::json!({
                "name": p.vary.name,
                "path": p.path.to_string(),
                "column": p.column,
                "lo": p.vary.lo,
                "hi": p.vary.hi,
                "integer": p.integer,
            });
            if plan.design == DesignKind::Grid {
                v["points"] = p
                    .vary
                    .points
                    .unwrap_or(crate::sweep::design::DEFAULT_POINTS)
                    .into();
            }
            v
        })
        .collect();
    let mut d = serde_json::json!({
        "vestib_version": env!("CARGO_PKG_VERSION"),
        "command": command,
        "scene": plan.scene_path.display().to_string(),
        "scene_name": plan.scene_name,
        "design": plan.design.name(),
        "runs": plan.runs(),
        "parameters": params,
        "outcomes": OUTCOME_COLUMNS,
    });
    if let DesignKind::Lhs { seed, .. } = plan.design {
        d["seed"] = seed.into();
    }
    d
}

/// One scatter figure per outcome that has a value in some run (a panel per
/// parameter: the outcome against the parameter's value); the files written.
pub fn plot_outcomes(
    dir: &Path,
    plan: &Plan,
    runs: &SweepRuns,
) -> Result<Vec<String>, OutputError> {
    let mut files = Vec::new();
    let paths: Vec<String> = plan.params.iter().map(|p| p.path.to_string()).collect();
    for (k, (file, label)) in OUTCOME_FIGURES.iter().enumerate() {
        if runs.outcomes.iter().all(|o| o.values()[k].is_none()) {
            continue;
        }
        let points: Vec<Vec<(f64, f64)>> = (0..plan.params.len())
            .map(|j| {
                plan.values
                    .iter()
                    .zip(&runs.outcomes)
                    .map(|(row, o)| (row[j], o.values()[k].unwrap_or(f64::NAN)))
                    .collect()
            })
            .collect();
        let panels: Vec<ScatterPanel> = plan
            .params
            .iter()
            .zip(&points)
            .zip(&paths)
            .map(|((p, pts), path)| ScatterPanel {
                title: path,
                x_label: &p.column,
                y_label: label,
                points: pts,
                x_range: Some((p.vary.lo, p.vary.hi)),
                // A fraction: the whole of 0..1, so that no clearance reads as none.
                y_range: (k == 0).then_some((0.0, 1.0)),
            })
            .collect();
        let title = figure_title(
            &[plan.scene_path.as_path()],
            &format!("{} over {} runs", OUTCOME_COLUMNS[k], plan.runs()),
        );
        plot_scatter(&dir.join(file), &title, &panels)?;
        files.push(file.to_string());
    }
    Ok(files)
}

/// A number for the summary: three significant figures, no exponent in 1e-3..1e6.
fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.2e}");
    }
    let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The text summary: the runs, the time they took, each outcome's range and, per
/// parameter, each outcome at the low and high end of its range with Spearman's rho.
pub fn describe(plan: &Plan, runs: &SweepRuns, wall_s: f64) -> String {
    let mut s = String::new();
    let n = plan.runs();
    let design = match plan.design {
        DesignKind::Grid => {
            let points: Vec<String> = plan
                .params
                .iter()
                .map(|p| {
                    let pts = p
                        .vary
                        .points
                        .unwrap_or(crate::sweep::design::DEFAULT_POINTS);
                    format!("{} {pts}", p.column)
                })
                .collect();
            format!("grid of {}", points.join(" x "))
        }
        DesignKind::Lhs { seed, .. } => format!("Latin hypercube, seed {seed}"),
    };
    let _ = writeln!(
        s,
        "sweep of {} ({}): {n} run{} ({design}) in {} s on {} thread{} ({} s per run and thread)",
        plan.scene_path.display(),
        plan.scene_name,
        if n == 1 { "" } else { "s" },
        num(wall_s),
        runs.threads,
        if runs.threads == 1 { "" } else { "s" },
        num(wall_s * runs.threads as f64 / n.max(1) as f64),
    );
    let width = OUTCOME_COLUMNS.iter().map(|c| c.len()).max().unwrap_or(0);
    let _ = writeln!(s, "outcomes over the runs:");
    let with_episode = runs.outcomes.iter().filter(|o| o.episodes > 0).count();
    let outcome_ranges = ranges(&runs.outcomes);
    for (k, r) in outcome_ranges.iter().enumerate() {
        let what = match (k, r) {
            (0, None) if !runs.loose_otoconia => "empty: the scene has no loose otoconia".into(),
            (_, None) => "empty: no run had a positional nystagmus".into(),
            (_, Some((a, b))) => format!("{} to {}", num(*a), num(*b)),
        };
        let note = if (k == 2 || k == 3) && r.is_some() {
            format!(" ({with_episode} of {n} runs had an episode)")
        } else {
            String::new()
        };
        let _ = writeln!(s, "  {:<width$}  {what}{note}", OUTCOME_COLUMNS[k]);
    }
    let lo_hi: Vec<(f64, f64)> = plan.params.iter().map(|p| (p.vary.lo, p.vary.hi)).collect();
    let sens = sensitivity(&plan.values, &lo_hi, &runs.outcomes);
    let _ = writeln!(
        s,
        "per parameter: each outcome at the low -> high end of its range (mean over the runs \
         in its lowest and highest fifth), Spearman's rho over the runs:"
    );
    let opt = |v: Option<f64>| v.map_or_else(|| "-".to_string(), num);
    for (p, row) in plan.params.iter().zip(&sens) {
        let _ = writeln!(
            s,
            "  {} ({} to {}, {})",
            p.column,
            num(p.vary.lo),
            num(p.vary.hi),
            p.path
        );
        for (k, se) in row.iter().enumerate() {
            if outcome_ranges[k].is_none() {
                continue;
            }
            let rho = se
                .spearman_rho
                .map_or_else(|| "rho -".to_string(), |r| format!("rho {r:+.2}"));
            let _ = writeln!(
                s,
                "    {:<width$}  {} -> {}  {rho}",
                OUTCOME_COLUMNS[k],
                opt(se.low_mean),
                opt(se.high_mean)
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_numbers_have_three_significant_figures() {
        assert_eq!(num(5.604710956036176), "5.6");
        assert_eq!(num(0.27999999999999936), "0.28");
        assert_eq!(num(17.82), "17.8");
        assert_eq!(num(123.456), "123");
        assert_eq!(num(0.00085), "8.50e-4");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(-2.5), "-2.5");
    }
}
