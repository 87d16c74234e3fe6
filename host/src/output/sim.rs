//! Files and plots of a canal simulation: `canals.csv`, `otoconia.csv`, `events.csv`,
//! `summary.json`, `cupula.png` and `otoconia.png`, and the text summary a
//! physiotherapist reads.

use super::plot::{self, Panel, Series};
use super::OutputError;
use plotters::prelude::*;
use std::io::Write;
use std::path::Path;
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
    dims: CanalDimensions,
) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(OutputError::write(dir))?;
    let p = dir.join("canals.csv");
    write_canals(&p, out).map_err(OutputError::write(&p))?;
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

/// One row per otoconium and output time: `t_s, otoconium, where, s_mm, x_mm, y_mm, z_mm`.
pub fn write_otoconia(path: &Path, out: &SimOutput) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "t_s,otoconium,where,s_mm,x_mm,y_mm,z_mm")?;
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
                "{t:.5},{},{place},{:.5},{:.5},{:.5},{:.5}",
                o.id,
                s * 1e3,
                p[0] * 1e3,
                p[1] * 1e3,
                p[2] * 1e3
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
        .map(|(i, (c, y))| Series {
            label: c.canal.name(),
            t_s: &out.t_s,
            y,
            color: COLORS[i % 6],
        })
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
    let mut panels = vec![Panel {
        y_label: "cupula volume displacement (pL, + excites)",
        series: canal_lines(out, &pl),
    }];
    if !out.otoconia.is_empty() {
        panels.push(Panel {
            y_label: "of which from otoconia (pL)",
            series: canal_lines(out, &oto),
        });
    }
    panels.push(Panel {
        y_label: "head angular speed (deg/s)",
        series: vec![Series {
            label: "|omega|",
            t_s: &out.t_s,
            y: &out.head_speed_dps,
            color: plot::BLUE_,
        }],
    });
    plot::plot_panels(path, title, &panels)
}

/// Each otoconium's path drawn on the canal it started in, in that canal's plane
/// (mm), coloured from start (blue) to end (red).
pub fn plot_otoconia(
    path: &Path,
    title: &str,
    out: &SimOutput,
    dims: CanalDimensions,
) -> Result<(), OutputError> {
    plot::register_font();
    let lab = Labyrinth::new(dims);
    let n = out.otoconia.len().max(1);
    let root = BitMapBackend::new(path, (520 * n as u32, 560)).into_drawing_area();
    let err = |e: DrawingAreaErrorKind<_>| OutputError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(err)?;
    for (area, o) in root.split_evenly((1, n)).iter().zip(&out.otoconia) {
        let Some(Location::Canal { canal, .. }) = o
            .location
            .iter()
            .find(|l| matches!(l, Location::Canal { .. }))
            .copied()
        else {
            continue;
        };
        let c = lab.canal(canal);
        let r = dims.major_radius_m * 1e3 * 1.35;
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
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(-r..r, -r..r)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("mm")
            .y_desc("mm")
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(err)?;
        let canal_line: Vec<(f64, f64)> = (0..=200)
            .map(|i| {
                let (u, v) = c.plane_coordinates(c.position(c.length_m() * i as f64 / 200.0));
                (u * 1e3, v * 1e3)
            })
            .collect();
        chart
            .draw_series(LineSeries::new(
                canal_line,
                BLACK.stroke_width(6).color.mix(0.25).stroke_width(10),
            ))
            .map_err(err)?;
        let (u0, v0) = c.plane_coordinates(c.position(0.0));
        chart
            .draw_series(std::iter::once(Circle::new(
                (u0 * 1e3, v0 * 1e3),
                8,
                RED.mix(0.5).filled(),
            )))
            .map_err(err)?
            .label("cupula (ampulla)")
            .legend(|(x, y)| Circle::new((x, y), 5, RED.mix(0.5).filled()));
        let k = o.position_m.len().max(2) as f64;
        chart
            .draw_series(o.position_m.iter().zip(&o.location).enumerate().filter_map(
                |(i, (p, l))| {
                    if matches!(l, Location::Utricle { .. }) {
                        return None;
                    }
                    let (u, v) = c.plane_coordinates(*p);
                    let f = i as f64 / (k - 1.0);
                    let col = RGBColor((40.0 + 215.0 * f) as u8, 60, (255.0 * (1.0 - f)) as u8);
                    Some(Circle::new((u * 1e3, v * 1e3), 2, col.filled()))
                },
            ))
            .map_err(err)?;
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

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
    for o in &summary.otoconia {
        s += &format!("otoconium {}: {}\n", o.id, o.verdict);
        s += &format!(
            "  ({:.1} um{}): {} -> {}{}\n",
            o.radius_um,
            if o.attached {
                ", attached to the cupula"
            } else {
                ""
            },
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
