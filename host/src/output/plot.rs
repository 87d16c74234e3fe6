//! Time-series plots (PNG or SVG by file extension) drawn with plotters and the
//! DejaVu Sans font embedded at build time, so no system fonts are needed.

use super::OutputError;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// One line of a panel.
pub struct Series<'a> {
    pub label: &'a str,
    pub t_s: &'a [f64],
    pub y: &'a [f64],
    pub color: RGBColor,
}

/// One panel: a y-axis label and its lines.
pub struct Panel<'a> {
    pub y_label: &'a str,
    pub series: Vec<Series<'a>>,
}

pub const BLUE_: RGBColor = RGBColor(31, 119, 180);
pub const ORANGE_: RGBColor = RGBColor(255, 127, 14);
pub const GREEN_: RGBColor = RGBColor(44, 160, 44);
pub const RED_: RGBColor = RGBColor(214, 39, 40);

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

/// Draws stacked panels sharing the time axis into `path` (`.png` or `.svg`).
pub fn plot_panels(path: &Path, title: &str, panels: &[Panel]) -> Result<(), OutputError> {
    register_font();
    let size = (1000, 300 * panels.len() as u32 + 60);
    let drawn = match plot_format(path)? {
        PlotFormat::Png => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            draw(root, title, panels)
        }
        PlotFormat::Svg => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            draw(root, title, panels)
        }
    };
    drawn.map_err(|message| OutputError::Plot {
        path: path.to_path_buf(),
        message,
    })
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    panels: &[Panel],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plot: {e}");
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
    let areas = root.split_evenly((panels.len(), 1));
    for (area, panel) in areas.iter().zip(panels) {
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
        if t1 <= t0 {
            t1 = t0 + 1.0;
        }
        let pad = ((y1 - y0) * 0.05).max(1e-6);
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, (y0 - pad)..(y1 + pad))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc(panel.y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        for s in &panel.series {
            let color = s.color;
            chart
                .draw_series(LineSeries::new(
                    s.t_s
                        .iter()
                        .zip(s.y)
                        .filter(|(_, y)| y.is_finite())
                        .map(|(&t, &y)| (t, y)),
                    color.stroke_width(2),
                ))
                .map_err(err)?
                .label(s.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// One scatter panel: points and labels (a figure of side-by-side panels, such as the
/// thesis' Fig. 1 of DHI score against light and vigorous minutes).
pub struct ScatterPanel<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub points: &'a [(f64, f64)],
}

/// Draws scatter panels side by side into `path` (`.png` or `.svg`).
pub fn plot_scatter(path: &Path, title: &str, panels: &[ScatterPanel]) -> Result<(), OutputError> {
    register_font();
    let size = (520 * panels.len().max(1) as u32, 480);
    let drawn = match plot_format(path)? {
        PlotFormat::Png => draw_scatter(
            BitMapBackend::new(path, size).into_drawing_area(),
            title,
            panels,
        ),
        PlotFormat::Svg => draw_scatter(
            SVGBackend::new(path, size).into_drawing_area(),
            title,
            panels,
        ),
    };
    drawn.map_err(|message| OutputError::Plot {
        path: path.to_path_buf(),
        message,
    })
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
        let (x0, x1) = finite().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (x, _)| {
            (a.min(*x), b.max(*x))
        });
        let (y0, y1) = finite().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (_, y)| {
            (a.min(*y), b.max(*y))
        });
        let (x0, x1) = if x0.is_finite() {
            (x0, x1.max(x0 + 1.0))
        } else {
            (0.0, 1.0)
        };
        let (y0, y1) = if y0.is_finite() {
            (y0, y1.max(y0 + 1.0))
        } else {
            (0.0, 1.0)
        };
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
