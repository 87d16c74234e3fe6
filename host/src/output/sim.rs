//! Files and plots of a canal simulation: `canals.csv`, `otoconia.csv`, `events.csv`,
//! `summary.json`, `cupula.png` and `otoconia.png`, and the text summary a
//! physiotherapist reads.

use super::modal_plot::viridis;
use super::plot::{self, Figure, Panel, Series};
use super::OutputError;
use plotters::prelude::*;
use std::io::Write;
use std::path::Path;
use vestib_sim::eye::EyeTrace;
use vestib_sim::geometry::{CanalDimensions, CanalId, Labyrinth};
use vestib_sim::otoconia::Location;
use vestib_sim::simulation::SimOutput;
use vestib_sim::summary::Summary;

/// Writes every output file into `dir` (created if missing).
pub fn write_all(
    dir: &Path,
    title: &str,
    out: &SimOutput,
    summary: &Summary,
    eye: &EyeTrace,
    dims: CanalDimensions,
) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(OutputError::write(dir))?;
    let p = dir.join("canals.csv");
    write_canals(&p, out).map_err(OutputError::write(&p))?;
    let p = dir.join("eye.csv");
    write_eye(&p, out, eye).map_err(OutputError::write(&p))?;
    plot_eye(&dir.join("eye.png"), title, eye)?;
    if !out.otoconia.is_empty() {
        let p = dir.join("otoconia.csv");
        write_otoconia(&p, out).map_err(OutputError::write(&p))?;
    }
    let p = dir.join("events.csv");
    write_events(&p, out).map_err(OutputError::write(&p))?;
    let p = dir.join("summary.json");
    let text = serde_json::to_string_pretty(summary).unwrap_or_default() + "\n";
    std::fs::write(&p, text).map_err(OutputError::write(&p))?;
    plot_cupulae(&dir.join("cupula.png"), title, out)?;
    if !out.otoconia.is_empty() {
        plot_otoconia(&dir.join("otoconia.png"), title, out, dims)?;
    }
    Ok(())
}

/// `t_s, head_speed_dps`, then per canal `<canal>_volume_pl, <canal>_apex_um,
/// <canal>_equiv_dps` (excitation-signed: positive excites the canal; the one
/// convention, `vestib_sim::simulation::CanalReading`).
pub fn write_canals(path: &Path, out: &SimOutput) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    write_canals_header(&mut w, out.canals.iter().map(|c| c.canal))?;
    for (i, t) in out.t_s.iter().enumerate() {
        let row = out
            .canals
            .iter()
            .map(|c| (c.excitation_m3[i], c.equivalent_velocity_dps[i]));
        write_canals_row(
            &mut w,
            *t,
            out.head_speed_dps[i],
            row,
            out.apex_per_volume_m_per_m3,
        )?;
    }
    w.flush()
}

/// The header line of `canals.csv` (also `vestib stream --canals-out`).
pub fn write_canals_header(
    w: &mut impl Write,
    canals: impl Iterator<Item = CanalId>,
) -> std::io::Result<()> {
    write!(w, "t_s,head_speed_dps")?;
    for c in canals {
        let n = c.name();
        write!(w, ",{n}_volume_pl,{n}_apex_um,{n}_equiv_dps")?;
    }
    writeln!(w)
}

/// One row of `canals.csv`: per canal (excitation m^3, equivalent deg/s), in the
/// header's order; `apex_per_volume` in m per m^3.
pub fn write_canals_row(
    w: &mut impl Write,
    t_s: f64,
    head_speed_dps: f64,
    canals: impl Iterator<Item = (f64, f64)>,
    apex_per_volume: f64,
) -> std::io::Result<()> {
    write!(w, "{t_s:.5},{head_speed_dps:.4}")?;
    for (e, dps) in canals {
        write!(
            w,
            ",{:.6},{:.6},{dps:.5}",
            e * 1e15,
            e * apex_per_volume * 1e6
        )?;
    }
    writeln!(w)
}

/// `eye.csv`: per output time the slow-phase eye velocity about the head's x
/// (torsion), y (vertical) and z (horizontal) axes, deg/s, and its otoconia's part
/// (`positional_*`: the positional nystagmus), in `vestib_sim::eye`'s
/// sign convention (right-hand rule about x forward, y left, z up: + torsion = upper
/// pole toward the right ear, + vertical = down, + horizontal = left), the head's
/// angular speed, its orientation (head -> earth quaternion w, x, y, z) and gravity's
/// unit vector in head coordinates.
pub fn write_eye(path: &Path, out: &SimOutput, eye: &EyeTrace) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        w,
        "t_s,torsion_dps,vertical_dps,horizontal_dps,positional_torsion_dps,positional_vertical_dps,positional_horizontal_dps,head_speed_dps,head_qw,head_qx,head_qy,head_qz,gravity_x,gravity_y,gravity_z"
    )?;
    for (i, t) in eye.t_s.iter().enumerate() {
        let (e, p) = (eye.slow_phase_dps[i], eye.positional_dps[i]);
        write!(w, "{t:.5},{:.5},{:.5},{:.5}", e[0], e[1], e[2])?;
        write!(w, ",{:.5},{:.5},{:.5}", p[0], p[1], p[2])?;
        write!(
            w,
            ",{:.4}",
            out.head_speed_dps.get(i).copied().unwrap_or(f64::NAN)
        )?;
        match out.head_orientation.get(i) {
            Some(q) => write!(w, ",{:.6},{:.6},{:.6},{:.6}", q.w, q.i, q.j, q.k)?,
            None => write!(w, ",,,,")?,
        }
        match out.gravity_head_mps2.get(i) {
            Some(g) if g.norm() > 0.0 => {
                let u = g / g.norm();
                writeln!(w, ",{:.5},{:.5},{:.5}", u[0], u[1], u[2])?
            }
            _ => writeln!(w, ",,,")?,
        }
    }
    w.flush()
}

/// The slow phase as clinicians plot nystagmus: horizontal, vertical and torsional
/// slow-phase velocity against time, one panel each.
pub fn plot_eye(path: &Path, title: &str, eye: &EyeTrace) -> Result<(), OutputError> {
    let of =
        |v: &[vestib_sim::math::Vector], k: usize| -> Vec<f64> { v.iter().map(|v| v[k]).collect() };
    let all: Vec<Vec<f64>> = (0..3).map(|k| of(&eye.slow_phase_dps, k)).collect();
    let pos: Vec<Vec<f64>> = (0..3).map(|k| of(&eye.positional_dps, k)).collect();
    let panel = |label, k: usize| {
        Panel::new(
            label,
            vec![
                Series::line("VOR + otoconia", &eye.t_s, &all[k], plot::BLUE_),
                Series::line(
                    "of which otoconia (positional)",
                    &eye.t_s,
                    &pos[k],
                    plot::RED_,
                ),
            ],
        )
    };
    let panels = vec![
        panel("horizontal (deg/s, + leftward)", 2),
        panel("vertical (deg/s, + downward)", 1),
        panel("torsional (deg/s, + upper pole to right ear)", 0),
    ];
    plot::plot_panels(path, title, &plot::TimeAxis::Seconds, &panels)
}

/// One row per otoconium and output time: `t_s, otoconium, where, s_mm, x_mm, y_mm,
/// z_mm, radial_fraction` (distance from the duct's axis over the lumen radius: 0 on the
/// axis, always 0 with the on-axis transport).
pub fn write_otoconia(path: &Path, out: &SimOutput) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "t_s,otoconium,where,s_mm,x_mm,y_mm,z_mm,radial_fraction")?;
    for o in &out.otoconia {
        for (i, t) in out.t_s.iter().enumerate() {
            let (place, s) = match o.location[i] {
                Location::Canal { canal, s_m } => (canal.name().to_string(), s_m),
                Location::Crus { ear, s_m } => {
                    (format!("{}-crus", vestib_sim::otoconia::ear_name(ear)), s_m)
                }
                Location::Utricle { ear } => (
                    format!("{}-utricle", vestib_sim::otoconia::ear_name(ear)),
                    0.0,
                ),
            };
            let p = o.position_m[i];
            writeln!(
                w,
                "{t:.5},{},{place},{:.5},{:.5},{:.5},{:.5},{:.4}",
                o.id,
                s * 1e3,
                p[0] * 1e3,
                p[1] * 1e3,
                p[2] * 1e3,
                o.radial_fraction[i]
            )?;
        }
    }
    w.flush()
}

pub fn write_events(path: &Path, out: &SimOutput) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "t_s,otoconium,event")?;
    for e in &out.events {
        let text = e.describe();
        let what = text
            .split_once(": otoconium")
            .map(|(_, r)| r.split_once(' ').map_or(r, |x| x.1))
            .unwrap_or(&text);
        writeln!(
            w,
            "{:.4},{},\"{}\"",
            e.t_s,
            e.otoconium,
            what.replace('"', "'")
        )?;
    }
    w.flush()
}

const COLORS: [RGBColor; 6] = [
    plot::BLUE_,
    plot::ORANGE_,
    plot::GREEN_,
    plot::RED_,
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn canal_lines<'a>(out: &'a SimOutput, data: &'a [Vec<f64>]) -> Vec<Series<'a>> {
    out.canals
        .iter()
        .zip(data)
        .enumerate()
        .map(|(i, (c, y))| Series::line(c.canal.name(), &out.t_s, y, COLORS[i % 6]))
        .collect()
}

/// Cupula excitation per canal (pL), the otoconia's share of it (with otoconia), and
/// head speed over time.
pub fn plot_cupulae(path: &Path, title: &str, out: &SimOutput) -> Result<(), OutputError> {
    let pl: Vec<Vec<f64>> = out
        .canals
        .iter()
        .map(|c| c.excitation_m3.iter().map(|v| v * 1e15).collect())
        .collect();
    let oto: Vec<Vec<f64>> = out
        .canals
        .iter()
        .map(|c| c.otoconia_excitation_m3.iter().map(|v| v * 1e15).collect())
        .collect();
    let mut panels = vec![Panel::new(
        "cupula volume displacement (pL, + excites)",
        canal_lines(out, &pl),
    )];
    if !out.otoconia.is_empty() {
        panels.push(Panel::new(
            "of which from otoconia (pL)",
            canal_lines(out, &oto),
        ));
    }
    panels.push(Panel::new(
        "head angular speed (deg/s)",
        vec![Series::line(
            "|omega|",
            &out.t_s,
            &out.head_speed_dps,
            plot::BLUE_,
        )],
    ));
    plot::plot_panels(path, title, &plot::TimeAxis::Seconds, &panels)
}

/// Each otoconium's path drawn on the canal it started in, in that canal's plane
/// (mm, from the canal's centre), into `path` (PNG or SVG): the canal, its cupula,
/// the utricle (the vestibule) and the common crus (projected onto the plane), the
/// in-plane part of gravity at the start and at the end of the run as arrows from the
/// canal's centre, and the otoconium at every output time coloured by time, with the
/// colour bar in s.
pub fn plot_otoconia(
    path: &Path,
    title: &str,
    out: &SimOutput,
    dims: CanalDimensions,
) -> Result<(), OutputError> {
    let n = out.otoconia.len().max(1) as u32;
    let fig = OtoconiaFigure {
        title,
        out,
        lab: Labyrinth::new(dims),
        dims,
    };
    plot::render(path, (560 * n + COLOUR_BAR_PX, 600), &fig)
}

/// Width of the otoconia figure's colour-bar strip, px.
const COLOUR_BAR_PX: u32 = 150;

/// The time colour of the otoconia figure at fraction `f` of the run: viridis, short
/// of its palest yellow so the last points stay visible on white.
fn time_colour(f: f64) -> RGBColor {
    viridis(0.9 * f)
}

struct OtoconiaFigure<'a> {
    title: &'a str,
    out: &'a SimOutput,
    lab: Labyrinth,
    dims: CanalDimensions,
}

impl Figure for OtoconiaFigure<'_> {
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plot: {e}");
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(self.title, ("sans-serif", 20)).map_err(err)?;
        let (w, _) = root.dim_in_pixel();
        let (panels, bar) = root.split_horizontally(w.saturating_sub(COLOUR_BAR_PX));
        let n = self.out.otoconia.len().max(1);
        for (area, o) in panels.split_evenly((1, n)).iter().zip(&self.out.otoconia) {
            self.draw_otoconium(area, o).map_err(err)?;
        }
        let t0 = self.out.t_s.first().copied().unwrap_or(0.0);
        let t1 = self.out.t_s.last().copied().unwrap_or(1.0);
        colour_bar(&bar, t0, t1.max(t0 + 1e-9)).map_err(err)?;
        root.present().map_err(err)?;
        Ok(())
    }
}

impl OtoconiaFigure<'_> {
    fn draw_otoconium<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        o: &vestib_sim::simulation::OtoconiumTrace,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let Some(Location::Canal { canal, .. }) = o
            .location
            .iter()
            .find(|l| matches!(l, Location::Canal { .. }))
            .copied()
        else {
            return Ok(());
        };
        let c = self.lab.canal(canal);
        let mm = |p: vestib_sim::math::Vector| {
            let (u, v) = c.plane_coordinates(p);
            (u * 1e3, v * 1e3)
        };
        let r = self.dims.major_radius_m * 1e3 * 1.45;
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!(
                    "otoconium {} ({:.1} um) in the {canal} plane",
                    o.id,
                    o.params.radius_m * 1e6
                ),
                ("sans-serif", 15),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(-r..r, -r..r)?;
        chart
            .configure_mesh()
            .x_desc("in-plane position (mm)")
            .y_desc("in-plane position (mm)")
            .label_style(("sans-serif", 12))
            .draw()?;
        let canal_line: Vec<(f64, f64)> = (0..=200)
            .map(|i| mm(c.position(c.length_m() * i as f64 / 200.0)))
            .collect();
        chart.draw_series(std::iter::once(PathElement::new(
            canal_line.clone(),
            BLACK.mix(0.25).stroke_width(10),
        )))?;
        let label = ("sans-serif", 13).into_font();
        // The common crus of this canal's ear, and the utricle it opens into.
        if let Some(crus) = self.lab.crura.iter().find(|k| k.ear == canal.ear) {
            let (a, b) = (mm(crus.start_m), mm(crus.end_m));
            chart.draw_series(std::iter::once(PathElement::new(
                vec![a, b],
                CRUS.mix(0.6).stroke_width(8),
            )))?;
            chart.draw_series(std::iter::once(Text::new(
                "common crus",
                (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1)),
                label.clone().color(&CRUS),
            )))?;
        }
        let utricle = mm(vestib_sim::math::Vector::zeros());
        chart.draw_series(std::iter::once(Circle::new(
            utricle,
            11,
            UTRICLE.mix(0.35).filled(),
        )))?;
        chart.draw_series(std::iter::once(
            EmptyElement::at(utricle)
                + Text::new("utricle", (14, -6), label.clone().color(&UTRICLE)),
        ))?;
        chart
            .draw_series(std::iter::once(Circle::new(
                mm(c.position(0.0)),
                8,
                RED.mix(0.5).filled(),
            )))?
            .label("cupula (ampulla)")
            .legend(|(x, y)| Circle::new((x, y), 5, RED.mix(0.5).filled()));
        // The otoconium at every output time, coloured by time.
        let k = o.position_m.len().max(2) as f64;
        let path: Vec<(f64, f64)> = o.position_m.iter().map(|p| mm(*p)).collect();
        chart.draw_series(
            path.iter()
                .enumerate()
                .map(|(i, &p)| Circle::new(p, 2, time_colour(i as f64 / (k - 1.0)).filled())),
        )?;
        // Gravity's in-plane part at the start and the end, from the canal's centre.
        let g = &self.out.gravity_head_mps2;
        let (t0, t1) = (
            self.out.t_s.first().copied().unwrap_or(0.0),
            self.out.t_s.last().copied().unwrap_or(0.0),
        );
        let mut tips = Vec::new();
        // The start's arrow wider, so the end's drawn over it leaves it visible.
        for (when, gv, t, f, width) in [
            ("start", g.first(), t0, 0.0, 6),
            ("end", g.last(), t1, 1.0, 2),
        ] {
            let Some(gv) = gv.filter(|v| v.norm() > 1e-9) else {
                continue;
            };
            let (gu, gw) = mm(c.center_m + gv.normalize() * 1e-3);
            let len = 0.75 * self.dims.major_radius_m * 1e3;
            let tip = (gu * len, gw * len);
            tips.push(tip);
            let col = time_colour(f);
            chart
                .draw_series(arrow((0.0, 0.0), tip, r * 0.06, col.stroke_width(width)))?
                .label(format!(
                    "gravity at the {when} ({t:.1} s; {:.0} % in plane)",
                    100.0 * (gu * gu + gw * gw).sqrt()
                ))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(width))
                });
        }
        let labels = [
            "cupula (ampulla)",
            "gravity at the start (00.0 s; 100 % in plane)",
            "gravity at the end",
        ];
        let px = chart.plotting_area().dim_in_pixel();
        let size = (
            (8.0 * 44.0 + 50.0) / f64::from(px.0.max(1)),
            (20.0 * labels.len() as f64 + 16.0) / f64::from(px.1.max(1)),
        );
        let points = path.iter().chain(&canal_line).chain(&tips).copied();
        chart
            .configure_series_labels()
            .position(plot::legend_corner(points, -r..r, -r..r, size))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()?;
        Ok(())
    }
}

/// Colours of the common crus and the utricle in the otoconia figure.
const CRUS: RGBColor = RGBColor(120, 80, 30);
const UTRICLE: RGBColor = RGBColor(30, 120, 60);

/// An arrow from `a` to `b` (data units) with a head of length `head`.
fn arrow(
    a: (f64, f64),
    b: (f64, f64),
    head: f64,
    style: ShapeStyle,
) -> Vec<PathElement<(f64, f64)>> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l = (dx * dx + dy * dy).sqrt().max(1e-12);
    let (ux, uy) = (dx / l, dy / l);
    let side = |s: f64| {
        (
            b.0 - head * (ux * 0.9 - s * uy * 0.5),
            b.1 - head * (uy * 0.9 + s * ux * 0.5),
        )
    };
    vec![
        PathElement::new(vec![a, b], style),
        PathElement::new(vec![side(1.0), b, side(-1.0)], style),
    ]
}

/// A vertical colour bar of time from `t0` to `t1` s in `area`.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    t0: f64,
    t1: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut chart = ChartBuilder::on(area)
        .margin_top(60)
        .margin_bottom(50)
        .margin_left(5)
        .margin_right(50)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..1.0, t0..t1)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_desc("time (s)")
        .label_style(("sans-serif", 12))
        .draw()?;
    let steps = 100;
    chart.draw_series((0..steps).map(|i| {
        let (a, b) = (i as f64 / steps as f64, (i + 1) as f64 / steps as f64);
        Rectangle::new(
            [(0.0, t0 + a * (t1 - t0)), (1.0, t0 + b * (t1 - t0))],
            time_colour(0.5 * (a + b)).filled(),
        )
    }))?;
    Ok(())
}

/// Beyond this many otoconia the text summary gives the verdict only (a population).
const MAX_LISTED_OTOCONIA: usize = 10;

/// The summary in words.
pub fn describe(summary: &Summary) -> String {
    let mut s = String::new();
    for n in &summary.notes {
        s += &format!("note: {n}\n");
    }
    s += &format!(
        "simulated {:.1} s in {:.3} s ({:.0}x real time), {} steps of {:.4} s ({})\n",
        summary.duration_s,
        summary.wall_time_s,
        summary.real_time_factor,
        summary.steps,
        summary.dt_s,
        summary.integrator
    );
    s += "cupula responses (+ excites the canal):\n";
    for c in &summary.canals {
        s += &format!(
            "  {:17} peak {:+8.2} pL at {:6.2} s ({:.3} um apex, {:+.2} deg/s equivalent)\n",
            c.canal, c.peak_pl, c.peak_t_s, c.peak_apex_um, c.peak_equivalent_dps
        );
        match &c.positional_response {
            Some(r) => {
                s += &format!(
                    "  {:17} positional response while still: latency {:.1} s, lasts {:.1} s, peak {:+.2} pL ({:+.2} deg/s) at {:.1} s\n",
                    "", r.latency_s, r.duration_s, r.peak_pl, r.peak_equivalent_dps, r.peak_t_s
                );
            }
            // Every canal says whether the otoconia moved its cupula, not only the one
            // that responded.
            None if !summary.otoconia.is_empty() => {
                s += &format!(
                    "  {:17} no positional response: the otoconia's share peaks at {:+.2} pL (threshold {:.0} pL)\n",
                    "", c.otoconia_peak_pl, summary.threshold_pl
                );
            }
            None => {}
        }
    }
    if !summary.nystagmus.is_empty() {
        s += "predicted nystagmus while the head is held still (fast phase; see eye.csv):\n";
        for n in &summary.nystagmus {
            s += &format!("  from {:6.1} s: {}\n", n.start_s, n.description);
        }
    }
    if let Some(c) = summary.clearance {
        let loose: Vec<_> = summary.otoconia.iter().filter(|o| !o.attached).collect();
        let moved = loose.iter().filter(|o| o.repositioned).count();
        s += &format!(
            "verdict: {} ({:.0}% of the loose otoconia's mass repositioned: {moved} of {})\n",
            if c >= 1.0 {
                "cleared"
            } else if c > 0.0 {
                "partly cleared"
            } else {
                "not cleared"
            },
            100.0 * c,
            loose.len()
        );
    }
    if summary.otoconia.len() > MAX_LISTED_OTOCONIA {
        s += &format!(
            "({} otoconia: each one's verdict and events are in summary.json)\n",
            summary.otoconia.len()
        );
        return s;
    }
    for o in &summary.otoconia {
        s += &format!("otoconium {}: {}\n", o.id, o.verdict);
        let what = if o.members > 1 {
            format!(
                "clump of {}, {:.1} um volume-equivalent, {:.0} ng",
                o.members, o.radius_um, o.mass_ng
            )
        } else {
            format!("{:.1} um", o.radius_um)
        };
        let attached = match (o.attached, o.attachment) {
            (false, _) => String::new(),
            (true, None) => ", attached to the cupula".to_string(),
            (true, Some(face)) => format!(", attached to the cupula's {face}"),
        };
        s += &format!(
            "  ({what}{attached}): {} -> {}{}\n",
            o.start,
            o.final_location,
            if o.repositioned {
                " (repositioned)"
            } else {
                ""
            }
        );
        for e in &o.events {
            s += &format!("    {e}\n");
        }
    }
    s
}
