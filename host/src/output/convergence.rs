//! A lumped scene's error against run time over the time steps (`vestib convergence
//! --vary dt`): the table as it is computed, `convergence.csv` and the work-precision
//! figure `convergence.png`.

use super::plot;
use super::OutputError;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;
use vestib_sim::convergence::{DtRun, Reference};

/// The table's first lines: what the runs are compared against, and the columns.
pub fn ladder_header(scene: &str, reference: Reference, out_every_s: f64) -> String {
    format!(
        "{scene}: error against {}; max |V - V_ref| / max |V_ref| over all canals and outputs every {out_every_s} s\n{:<12} {:>10} {:>12} {:>12} {:>8}",
        reference.describe(),
        "integrator",
        "dt_s",
        "rel_error",
        "wall_ms",
        "order"
    )
}

/// One run as a line of the table (a failed run shows NaN and why).
pub fn ladder_row(r: &DtRun) -> String {
    let order = r
        .observed_order
        .map_or("-".to_string(), |o| format!("{o:.2}"));
    let note = r
        .failure
        .as_ref()
        .map_or(String::new(), |e| format!("  {e}"));
    format!(
        "{:<12} {:>10.3e} {:>12.3e} {:>12.3} {:>8}{note}",
        r.integrator.name(),
        r.dt_s,
        r.rel_error,
        r.wall_s * 1e3,
        order
    )
}

/// `integrator,dt_s,rel_error,wall_s`, one row per run.
pub fn write_ladder_csv(path: &Path, runs: &[DtRun]) -> Result<(), OutputError> {
    let mut csv = String::from("integrator,dt_s,rel_error,wall_s\n");
    for r in runs {
        let _ = writeln!(
            csv,
            "{},{},{},{}",
            r.integrator.name(),
            r.dt_s,
            r.rel_error,
            r.wall_s
        );
    }
    std::fs::write(path, csv).map_err(OutputError::write(path))
}

/// Error against run time, log-log, one line per integrator, into `path` (PNG).
pub fn plot_work_precision(path: &Path, title: &str, runs: &[DtRun]) -> Result<(), OutputError> {
    plot::register_font();
    let rows: Vec<(&'static str, f64, f64, f64)> = runs
        .iter()
        .map(|r| (r.integrator.name(), r.dt_s, r.rel_error, r.wall_s))
        .collect();
    let ok: Vec<_> = rows
        .iter()
        .filter(|r| r.2.is_finite() && r.2 > 0.0 && r.3 > 0.0)
        .collect();
    if ok.is_empty() {
        return Ok(());
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for r in &ok {
        x0 = x0.min(r.3);
        x1 = x1.max(r.3);
        y0 = y0.min(r.2);
        y1 = y1.max(r.2);
    }
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    let err = |e: DrawingAreaErrorKind<_>| OutputError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{title}: work-precision"), ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (x0 * 0.7..x1 * 1.4).log_scale(),
            (y0 * 0.5..y1 * 2.0).log_scale(),
        )
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("wall time (s)")
        .y_desc("relative error")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    for (i, name) in ["exponential", "tr-bdf2", "rk4"].iter().enumerate() {
        let pts: Vec<(f64, f64)> = ok
            .iter()
            .filter(|r| r.0 == *name)
            .map(|r| (r.3, r.2))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let col = [plot::BLUE_, plot::ORANGE_, plot::GREEN_][i];
        chart
            .draw_series(LineSeries::new(pts.clone(), col.stroke_width(2)))
            .map_err(err)?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        chart
            .draw_series(pts.iter().map(|p| Circle::new(*p, 4, col.filled())))
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}
