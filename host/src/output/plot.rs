//! Time-series plots (PNG or SVG by file extension) drawn with plotters and the
//! DejaVu Sans font embedded at build time, so no system fonts are needed.
//!
//! Every line of every figure is cut into runs by [`line_runs`], the one rule for
//! what is drawn as connected: a missing value (NaN, infinite) is a gap, time going
//! backwards starts a new line, and an angle ([`Series::angle`]) is broken where it
//! wraps (a step of more than half its period between samples) rather than unwrapped,
//! so the axis keeps the true values; the broken line is carried to the wrap edge on
//! both sides. PNG and SVG are drawn by the same code. Legends go into the corner of
//! the plot that covers fewest data points ([`legend_corner`]).

use super::OutputError;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;
use std::sync::Once;

/// One line of a panel.
pub struct Series<'a> {
    pub label: &'a str,
    pub t_s: &'a [f64],
    pub y: &'a [f64],
    pub color: RGBColor,
    /// An angle with this period (360 for degrees in [-180, 180]): broken where it
    /// wraps. `None`: any value is continuous.
    pub wrap_period: Option<f64>,
}

impl<'a> Series<'a> {
    /// A line of `y` against `t_s`.
    pub fn line(label: &'a str, t_s: &'a [f64], y: &'a [f64], color: RGBColor) -> Self {
        Self {
            label,
            t_s,
            y,
            color,
            wrap_period: None,
        }
    }

    /// The same line, read as an angle in degrees in [-180, 180] that wraps.
    pub fn angle_deg(mut self) -> Self {
        self.wrap_period = Some(360.0);
        self
    }
}

/// A horizontal band of y values shaded behind the lines and named beside the plot
/// (an intensity class between its cut points).
pub struct Band<'a> {
    pub name: &'a str,
    /// Lower edge, in y units.
    pub y0: f64,
    /// Upper edge; `f64::INFINITY` runs to the top of the panel.
    pub y1: f64,
    pub color: RGBColor,
}

/// Time intervals shaded over the whole panel height, behind the lines, with one
/// legend entry (non-wear).
pub struct Shade<'a> {
    pub label: &'a str,
    /// `(start, end)` in the time axis' units.
    pub spans: Vec<(f64, f64)>,
    pub color: RGBColor,
}

/// One panel: a y-axis label and its lines, optionally bands and shaded intervals.
pub struct Panel<'a> {
    pub y_label: &'a str,
    pub series: Vec<Series<'a>>,
    pub bands: Vec<Band<'a>>,
    pub shade: Option<Shade<'a>>,
}

impl<'a> Panel<'a> {
    /// A panel of lines only.
    pub fn new(y_label: &'a str, series: Vec<Series<'a>>) -> Self {
        Self {
            y_label,
            series,
            bands: Vec::new(),
            shade: None,
        }
    }
}

/// The shared time axis of a figure's panels.
pub enum TimeAxis {
    /// Seconds, numbered ticks.
    Seconds,
    /// Ticks at the given times with the given labels (dates), under `desc`.
    Labelled {
        desc: String,
        ticks: Vec<(f64, String)>,
    },
}

pub const BLUE_: RGBColor = RGBColor(31, 119, 180);
pub const ORANGE_: RGBColor = RGBColor(255, 127, 14);
pub const GREEN_: RGBColor = RGBColor(44, 160, 44);
pub const RED_: RGBColor = RGBColor(214, 39, 40);
pub const GREY_: RGBColor = RGBColor(150, 150, 150);

/// The figure title naming its inputs: `first` alone, or `first and N more files`,
/// then what the figure shows.
pub fn figure_title(inputs: &[&Path], what: &str) -> String {
    let name = |p: &Path| {
        p.file_name()
            .and_then(|s| s.to_str())
            .map_or_else(|| p.display().to_string(), str::to_string)
    };
    let files = match inputs {
        [] => String::new(),
        [one] => name(one),
        [first, rest @ ..] => format!(
            "{} and {} more file{}",
            name(first),
            rest.len(),
            if rest.len() == 1 { "" } else { "s" }
        ),
    };
    match (files.is_empty(), what.is_empty()) {
        (true, _) => what.to_string(),
        (false, true) => files,
        (false, false) => format!("{files}: {what}"),
    }
}

/// The connected pieces of a line: `y` against `t` cut at every non-finite value, at
/// every step back in time and, with `wrap_period` (an angle in
/// [-period/2, period/2]), wherever consecutive samples differ by more than half the
/// period. A wrap is carried to its edge: the run before it ends on the edge value
/// (+-period/2) and the run after it starts on the opposite edge, at the time
/// interpolated on the unwrapped angle.
pub fn line_runs(t: &[f64], y: &[f64], wrap_period: Option<f64>) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    for (&ti, &yi) in t.iter().zip(y) {
        if !(ti.is_finite() && yi.is_finite()) {
            runs.push(std::mem::take(&mut run));
            continue;
        }
        if let Some(&(tp, yp)) = run.last() {
            if ti < tp {
                runs.push(std::mem::take(&mut run));
            } else if let Some(p) = wrap_period.filter(|p| *p > 0.0) {
                if (yi - yp).abs() > 0.5 * p {
                    // The same angle, unwrapped next to the previous sample.
                    let yu = yi - p * ((yi - yp) / p).round();
                    let edge = if yu > yp { 0.5 * p } else { -0.5 * p };
                    let crosses = (yp - edge) * (yu - edge) <= 0.0 && yu != yp;
                    if crosses {
                        let tc = tp + (ti - tp) * (edge - yp) / (yu - yp);
                        run.push((tc, edge));
                        runs.push(std::mem::take(&mut run));
                        run.push((tc, edge - p * edge.signum()));
                    } else {
                        runs.push(std::mem::take(&mut run));
                    }
                }
            }
        }
        run.push((ti, yi));
    }
    runs.push(run);
    runs.retain(|r| !r.is_empty());
    runs
}

/// The corner of a plot spanning `x` by `y` where a legend of `size` (its fraction of
/// the plot's width and height) covers fewest of `points`; ties go to the upper
/// right, then upper left, lower right, lower left.
pub fn legend_corner(
    points: impl Iterator<Item = (f64, f64)>,
    x: Range<f64>,
    y: Range<f64>,
    size: (f64, f64),
) -> SeriesLabelPosition {
    legend_corner_count(points, x, y, size).0
}

/// [`legend_corner`] and how many points the legend covers there.
fn legend_corner_count(
    points: impl Iterator<Item = (f64, f64)>,
    x: Range<f64>,
    y: Range<f64>,
    size: (f64, f64),
) -> (SeriesLabelPosition, usize) {
    use SeriesLabelPosition::*;
    let (w, h) = (
        (x.end - x.start) * size.0.clamp(0.0, 1.0),
        (y.end - y.start) * size.1.clamp(0.0, 1.0),
    );
    // Upper right, upper left, lower right, lower left.
    let mut counts = [0usize; 4];
    for (px, py) in points {
        let (right, left) = (px >= x.end - w, px <= x.start + w);
        let (top, bottom) = (py >= y.end - h, py <= y.start + h);
        counts[0] += usize::from(right && top);
        counts[1] += usize::from(left && top);
        counts[2] += usize::from(right && bottom);
        counts[3] += usize::from(left && bottom);
    }
    let best = (0..4).min_by_key(|&i| (counts[i], i)).unwrap_or(0);
    let corner = match best {
        0 => UpperRight,
        1 => UpperLeft,
        2 => LowerRight,
        _ => LowerLeft,
    };
    (corner, counts[best])
}

/// Where a panel's legend goes: the emptiest corner of `y`; when every corner holds
/// data, the upper right of `y` raised by the legend's height, so it covers none.
fn legend_place(
    points: impl Iterator<Item = (f64, f64)> + Clone,
    x: Range<f64>,
    y: Range<f64>,
    size: (f64, f64),
) -> (SeriesLabelPosition, Range<f64>) {
    match legend_corner_count(points, x, y.clone(), size) {
        (corner, 0) => (corner, y),
        _ => {
            // The legend's share of the raised range is its share of the plot.
            let h = size.1.clamp(0.0, 0.8);
            let top = y.start + (y.end - y.start) / (1.0 - h);
            (SeriesLabelPosition::UpperRight, y.start..top)
        }
    }
}

/// Line width of a series, px: 2, or 1 for a dense, jagged line (more samples than
/// pixels across, and many reversals of more than 1 % of its range), which a 2 px
/// bitmap line would draw with spikes at its sharp corners (miter joins) that the
/// SVG does not have.
fn stroke_px(y: &[f64], plot_width_px: u32) -> u32 {
    let (lo, hi) = y
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
            (a.0.min(v), a.1.max(v))
        });
    let step = 0.01 * (hi - lo);
    let reversals = y
        .windows(3)
        .filter(|w| {
            let (a, b) = (w[1] - w[0], w[2] - w[1]);
            a * b < 0.0 && a.abs() > step && b.abs() > step
        })
        .count();
    let dense = y.len() > plot_width_px as usize;
    if dense && reversals * 20 > y.len() {
        1
    } else {
        2
    }
}

/// The legend's share of a plot of `plot_px` pixels: its widest label in characters
/// and its number of entries, at the 14 px legend font.
fn legend_size(labels: &[&str], plot_px: (u32, u32)) -> (f64, f64) {
    let chars = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    let w_px = 8.0 * chars as f64 + 50.0;
    let h_px = 20.0 * labels.len() as f64 + 16.0;
    (
        w_px / f64::from(plot_px.0.max(1)),
        h_px / f64::from(plot_px.1.max(1)),
    )
}

/// Registers the embedded DejaVu Sans as `sans-serif` (once per process).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is embedded, so registration cannot fail for a missing file; a
        // failure would be a corrupt crate, and text would then be missing, not wrong.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// The image format of a plot file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotFormat {
    Png,
    Svg,
}

/// The format of `path` by its extension (`.png` or `.svg`, any case).
pub fn plot_format(path: &Path) -> Result<PlotFormat, OutputError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "png" => Ok(PlotFormat::Png),
        "svg" => Ok(PlotFormat::Svg),
        _ => Err(OutputError::Plot {
            path: path.to_path_buf(),
            message: format!("unknown plot format `{ext}`; use a .png or .svg file name"),
        }),
    }
}

/// A figure that can be drawn on any plotters backend.
pub trait Figure {
    /// Draws the figure on `root`; the message of a failure.
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static;
}

/// Draws `figure` on a `size` canvas into `path`, PNG or SVG by its extension: the
/// one place a figure meets a backend, so both formats are drawn by the same code.
pub fn render(path: &Path, size: (u32, u32), figure: &impl Figure) -> Result<(), OutputError> {
    register_font();
    let drawn = match plot_format(path)? {
        PlotFormat::Png => figure.draw_on(BitMapBackend::new(path, size).into_drawing_area()),
        PlotFormat::Svg => figure.draw_on(SVGBackend::new(path, size).into_drawing_area()),
    };
    drawn.map_err(|message| OutputError::Plot {
        path: path.to_path_buf(),
        message,
    })
}

/// Stacked panels sharing a time axis.
struct Panels<'a, 'b> {
    title: &'a str,
    axis: &'a TimeAxis,
    panels: &'a [Panel<'b>],
}

impl Figure for Panels<'_, '_> {
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        draw(root, self.title, self.axis, self.panels)
    }
}

/// Draws stacked panels sharing the time axis into `path` (`.png` or `.svg`).
pub fn plot_panels(
    path: &Path,
    title: &str,
    axis: &TimeAxis,
    panels: &[Panel],
) -> Result<(), OutputError> {
    let size = (1000, 300 * panels.len().max(1) as u32 + 60);
    render(
        path,
        size,
        &Panels {
            title,
            axis,
            panels,
        },
    )
}

/// The time axis of a panel: plotters' linear f64 axis with the figure's own ticks
/// and their labels.
struct TimeRange {
    inner: RangedCoordf64,
    ticks: Vec<(f64, String)>,
}

impl Ranged for TimeRange {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.iter().map(|t| t.0).collect()
        }
    }

    fn range(&self) -> Range<f64> {
        self.inner.range()
    }
}

impl ValueFormatter<f64> for TimeRange {
    fn format(value: &f64) -> String {
        tick_number(*value)
    }

    fn format_ext(&self, value: &f64) -> String {
        self.ticks
            .iter()
            .find(|t| t.0 == *value)
            .map_or_else(|| tick_number(*value), |t| t.1.clone())
    }
}

/// A number as a tick label: at most three decimals, no trailing zeros.
fn tick_number(x: f64) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// The x and y ranges of a panel: its finite data, its finite band edges, its shaded
/// spans; `(0..1, -1..1)` when it has none.
fn panel_ranges(panel: &Panel) -> (Range<f64>, Range<f64>) {
    let (mut t0, mut t1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for s in &panel.series {
        for (&t, &y) in s.t_s.iter().zip(s.y) {
            if t.is_finite() && y.is_finite() {
                t0 = t0.min(t);
                t1 = t1.max(t);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if !t0.is_finite() {
        (t0, t1, y0, y1) = (0.0, 1.0, -1.0, 1.0);
    }
    for b in &panel.bands {
        for e in [b.y0, b.y1] {
            if e.is_finite() {
                y0 = y0.min(e);
                // Room above the highest named edge, so every band shows.
                y1 = y1.max(e * 1.15);
            }
        }
    }
    if let Some(sh) = &panel.shade {
        for &(a, b) in &sh.spans {
            t0 = t0.min(a);
            t1 = t1.max(b);
        }
    }
    if t1 <= t0 {
        t1 = t0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.05).max(1e-6);
    (t0..t1, (y0 - pad)..(y1 + pad))
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    axis: &TimeAxis,
    panels: &[Panel],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plot: {e}");
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    // One time range for every panel: they share the axis.
    let ranges: Vec<_> = panels.iter().map(panel_ranges).collect();
    let (t0, t1) = ranges
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, r| {
            (a.0.min(r.0.start), a.1.max(r.0.end))
        });
    let (t0, t1) = if t0 < t1 { (t0, t1) } else { (0.0, 1.0) };
    let (x_desc, ticks) = match axis {
        TimeAxis::Seconds => {
            let r = RangedCoordf64::from(t0..t1);
            (
                "time (s)".to_string(),
                r.key_points(10usize)
                    .into_iter()
                    .map(|t| (t, tick_number(t)))
                    .collect::<Vec<_>>(),
            )
        }
        TimeAxis::Labelled { desc, ticks } => (
            desc.clone(),
            ticks
                .iter()
                .filter(|(t, _)| (t0..=t1).contains(t))
                .cloned()
                .collect(),
        ),
    };
    for ((area, panel), (_, y)) in areas.iter().zip(panels).zip(&ranges) {
        let mut labels: Vec<&str> = Vec::new();
        labels.extend(panel.shade.as_ref().map(|sh| sh.label));
        labels.extend(panel.series.iter().map(|s| s.label));
        // The plot's size in px: the area less its margins and label areas.
        let right = if panel.bands.is_empty() { 12 } else { 100 };
        let (aw, ah) = area.dim_in_pixel();
        let plot_px = (
            aw.saturating_sub(70 + 12 + right),
            ah.saturating_sub(40 + 24),
        );
        let points = panel.series.iter().flat_map(|s| {
            s.t_s
                .iter()
                .zip(s.y)
                .filter(|(t, y)| t.is_finite() && y.is_finite())
                .map(|(&t, &y)| (t, y))
        });
        let (corner, y) = legend_place(points, t0..t1, y.clone(), legend_size(&labels, plot_px));
        let x = TimeRange {
            inner: (t0..t1).into(),
            ticks: ticks.clone(),
        };
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .margin_right(right)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x, y.clone())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(x_desc.as_str())
            .y_desc(panel.y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        draw_bands(area, &chart, panel, t0..t1, y.clone()).map_err(err)?;
        if let Some(sh) = &panel.shade {
            let color = sh.color.mix(0.35);
            chart
                .draw_series(
                    sh.spans
                        .iter()
                        .map(|&(a, b)| Rectangle::new([(a, y.start), (b, y.end)], color.filled())),
                )
                .map_err(err)?
                .label(sh.label)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 20, y + 6)], color.filled())
                });
        }
        for s in &panel.series {
            let color = s.color;
            let width = stroke_px(s.y, plot_px.0);
            let runs = line_runs(s.t_s, s.y, s.wrap_period);
            // A lone sample between gaps is a dot, not nothing.
            chart
                .draw_series(
                    runs.iter()
                        .filter(|r| r.len() == 1)
                        .map(|r| Circle::new(r[0], 2, color.filled())),
                )
                .map_err(err)?;
            chart
                .draw_series(
                    runs.into_iter()
                        .filter(|r| r.len() > 1)
                        .map(|r| PathElement::new(r, color.stroke_width(width))),
                )
                .map_err(err)?
                .label(s.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(corner)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// A panel's bands: shaded across the plot, each named to the right of it at its
/// middle (names pushed apart so they do not overlap).
fn draw_bands<DB: DrawingBackend, X: Ranged<ValueType = f64>>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    chart: &ChartContext<DB, Cartesian2d<X, RangedCoordf64>>,
    panel: &Panel,
    t: Range<f64>,
    y: Range<f64>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let plot = chart.plotting_area();
    let mut names: Vec<(i32, &str, RGBColor)> = Vec::new();
    for b in &panel.bands {
        let (lo, hi) = (b.y0.max(y.start), b.y1.min(y.end));
        if lo >= hi {
            continue;
        }
        plot.draw(&Rectangle::new(
            [(t.start, lo), (t.end, hi)],
            b.color.mix(0.18).filled(),
        ))?;
        let (_, py) = chart.backend_coord(&(t.end, 0.5 * (lo + hi)));
        names.push((py - area.get_base_pixel().1, b.name, b.color));
    }
    // From the bottom up, each name at least 16 px above the one below it.
    names.sort_by_key(|n| -n.0);
    let mut floor = i32::MAX;
    let (right, _) = chart.backend_coord(&(t.end, y.start));
    let x = right - area.get_base_pixel().0 + 8;
    for (py, name, color) in names {
        let py = py.min(floor - 16);
        floor = py;
        area.draw(&Text::new(
            name.to_string(),
            (x, py - 7),
            ("sans-serif", 14).into_font().color(&color),
        ))?;
    }
    Ok(())
}

/// One scatter panel: points and labels (a figure of side-by-side panels, such as the
/// thesis' Fig. 1 of DHI score against light and vigorous minutes).
pub struct ScatterPanel<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub points: &'a [(f64, f64)],
    /// The x axis' span, `None`: the points' (a sweep's panel spans the parameter's
    /// range even where an outcome is empty).
    pub x_range: Option<(f64, f64)>,
    /// The y axis' span, `None`: the points'.
    pub y_range: Option<(f64, f64)>,
}

/// The span of `values` (finite ones), or `fixed`; widened around a single value so
/// that the axis has a length at any scale (by 5 % of the value, or 0.5 around 0).
fn axis_span(values: impl Iterator<Item = f64>, fixed: Option<(f64, f64)>) -> (f64, f64) {
    let (lo, hi) = fixed.unwrap_or_else(|| {
        values
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi > lo {
        return (lo, hi);
    }
    let half = if lo == 0.0 { 0.5 } else { 0.05 * lo.abs() };
    (lo - half, lo + half)
}

/// Draws scatter panels side by side into `path` (`.png` or `.svg`), 520 px wide each
/// and at least 800 px in all, so that a one-panel figure has room for its title.
pub fn plot_scatter(path: &Path, title: &str, panels: &[ScatterPanel]) -> Result<(), OutputError> {
    let size = ((520 * panels.len().max(1) as u32).max(800), 480);
    render(path, size, &Scatter { title, panels })
}

struct Scatter<'a, 'b> {
    title: &'a str,
    panels: &'a [ScatterPanel<'b>],
}

impl Figure for Scatter<'_, '_> {
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        draw_scatter(root, self.title, self.panels)
    }
}

fn draw_scatter<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    panels: &[ScatterPanel],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plot: {e}");
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(err)?;
    let areas = root.split_evenly((1, panels.len().max(1)));
    for (area, p) in areas.iter().zip(panels) {
        let finite = || {
            p.points
                .iter()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
        };
        let (x0, x1) = axis_span(finite().map(|p| p.0), p.x_range);
        let (y0, y1) = axis_span(finite().map(|p| p.1), p.y_range);
        let (px, py) = (0.05 * (x1 - x0), 0.05 * (y1 - y0));
        let mut chart = ChartBuilder::on(area)
            .caption(p.title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d((x0 - px)..(x1 + px), (y0 - py)..(y1 + py))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(p.x_label)
            .y_desc(p.y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(finite().map(|&(x, y)| Circle::new((x, y), 4, BLUE_.filled())))
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_value_is_a_gap() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let y = [1.0, 2.0, f64::NAN, 4.0, 5.0, f64::INFINITY];
        let runs = line_runs(&t, &y, None);
        assert_eq!(
            runs,
            vec![vec![(0.0, 1.0), (1.0, 2.0)], vec![(3.0, 4.0), (4.0, 5.0)]]
        );
    }

    #[test]
    fn continuous_data_is_one_line_even_with_big_steps() {
        let t = [0.0, 1.0, 2.0];
        let y = [-170.0, 170.0, -170.0];
        assert_eq!(line_runs(&t, &y, None).len(), 1);
    }

    #[test]
    fn an_angle_breaks_at_the_wrap_and_reaches_the_edges() {
        let t = [0.0, 1.0, 2.0, 3.0];
        let y = [170.0, 178.0, -178.0, -170.0];
        let runs = line_runs(&t, &y, Some(360.0));
        assert_eq!(runs.len(), 2);
        let (end, start) = (runs[0].last().unwrap(), runs[1][0]);
        assert_eq!(end.1, 180.0);
        assert_eq!(start.1, -180.0);
        // 178 -> 182 unwrapped crosses 180 halfway through the step.
        assert!((end.0 - 1.5).abs() < 1e-12 && (start.0 - 1.5).abs() < 1e-12);
        for r in &runs {
            for w in r.windows(2) {
                assert!((w[1].1 - w[0].1).abs() <= 180.0);
            }
        }
        // Going back the other way breaks the same way.
        let back: Vec<f64> = y.iter().rev().copied().collect();
        assert_eq!(line_runs(&t, &back, Some(360.0)).len(), 2);
    }

    #[test]
    fn time_going_back_starts_a_new_line() {
        let runs = line_runs(&[0.0, 1.0, 0.5, 2.0], &[0.0; 4], None);
        assert_eq!(runs.len(), 2);
    }

    #[test]
    fn the_legend_goes_where_the_data_are_not() {
        // Points crowd the upper right and the upper left.
        let pts = (0..100).map(|i| (i as f64 / 99.0, 0.95));
        let c = legend_corner(pts, 0.0..1.0, 0.0..1.0, (0.3, 0.2));
        assert!(matches!(c, SeriesLabelPosition::LowerRight));
        let none = legend_corner(std::iter::empty(), 0.0..1.0, 0.0..1.0, (0.3, 0.2));
        assert!(matches!(none, SeriesLabelPosition::UpperRight));
    }

    #[test]
    fn a_scatter_axis_has_a_length_at_any_scale() {
        let v = [8.5e-4, 1e-3, f64::NAN];
        assert_eq!(axis_span(v.iter().copied(), None), (8.5e-4, 1e-3));
        assert_eq!(axis_span(v.iter().copied(), Some((0.0, 1.0))), (0.0, 1.0));
        let (lo, hi) = axis_span([2e-3, 2e-3].into_iter(), None);
        assert!((lo - 1.9e-3).abs() < 1e-15 && (hi - 2.1e-3).abs() < 1e-15);
        assert_eq!(axis_span([0.0].into_iter(), None), (-0.5, 0.5));
        assert_eq!(axis_span(std::iter::empty(), None), (0.0, 1.0));
    }

    #[test]
    fn titles_name_the_first_input_and_count_the_rest() {
        let (a, b, c) = (Path::new("d/a.csv"), Path::new("b.csv"), Path::new("c.csv"));
        assert_eq!(figure_title(&[a], "head motion"), "a.csv: head motion");
        assert_eq!(figure_title(&[a, b], ""), "a.csv and 1 more file");
        assert_eq!(figure_title(&[a, b, c], "x"), "a.csv and 2 more files: x");
    }
}
