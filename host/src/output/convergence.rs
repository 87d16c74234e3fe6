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

/// Error against run time, log-log, one line per integrator, into `path` (PNG or
/// SVG), under `title` (the scene file and name).
pub fn plot_work_precision(path: &Path, title: &str, runs: &[DtRun]) -> Result<(), OutputError> {
    let rows: Vec<(&'static str, f64, f64)> = runs
        .iter()
        .map(|r| (r.integrator.name(), r.rel_error, r.wall_s))
        .filter(|r| r.1.is_finite() && r.1 > 0.0 && r.2 > 0.0)
        .collect();
    if rows.is_empty() {
        return Ok(());
    }
    plot::render(path, (900, 600), &WorkPrecision { title, rows })
}

/// The finite runs: integrator, relative error, wall time (s).
struct WorkPrecision<'a> {
    title: &'a str,
    rows: Vec<(&'static str, f64, f64)>,
}

impl plot::Figure for WorkPrecision<'_> {
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plot: {e}");
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
        for r in &self.rows {
            x0 = x0.min(r.2);
            x1 = x1.max(r.2);
            y0 = y0.min(r.1);
            y1 = y1.max(r.1);
        }
        // The time axis starts just below a decade, so it has a labelled tick left of
        // the data (plotters labels a log axis from the first decade inside it, and
        // ln(1e-3) / ln(10) rounds to just above -3).
        let x_start = 0.999 * 10f64.powf((x0 * 0.7).log10().floor());
        let (x, y) = (x_start..x1 * 1.4, y0 * 0.5..y1 * 2.0);
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{}: work-precision", self.title),
                ("sans-serif", 20),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x.clone().log_scale(), y.clone().log_scale())
            .map_err(err)?;
        // Decades as 1e-7, not as plotters' long decimals (which the label area cuts).
        let decade = |v: &f64| format!("{v:.0e}");
        chart
            .configure_mesh()
            .x_desc("wall time (s)")
            .y_desc("relative error")
            .x_labels(4)
            .x_label_formatter(&decade)
            .y_label_formatter(&decade)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        let mut labels = Vec::new();
        for (i, name) in ["exponential", "tr-bdf2", "rk4"].iter().enumerate() {
            let pts: Vec<(f64, f64)> = self
                .rows
                .iter()
                .filter(|r| r.0 == *name)
                .map(|r| (r.2, r.1))
                .collect();
            if pts.is_empty() {
                continue;
            }
            let col = [plot::BLUE_, plot::ORANGE_, plot::GREEN_][i];
            chart
                // Every point is finite (filtered above): one line in dt order.
                .draw_series(std::iter::once(PathElement::new(
                    pts.clone(),
                    col.stroke_width(2),
                )))
                .map_err(err)?
                .label(*name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2))
                });
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 4, col.filled())))
                .map_err(err)?;
            labels.push(*name);
        }
        // The legend's corner, judged on the log axes the reader sees.
        let log = |r: &std::ops::Range<f64>| r.start.log10()..r.end.log10();
        let (px, py) = chart.plotting_area().dim_in_pixel();
        let size = (
            170.0 / f64::from(px.max(1)),
            (20.0 * labels.len() as f64 + 16.0) / f64::from(py.max(1)),
        );
        let points = self.rows.iter().map(|r| (r.2.log10(), r.1.log10()));
        chart
            .configure_series_labels()
            .position(plot::legend_corner(points, log(&x), log(&y), size))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
        Ok(())
    }
}
