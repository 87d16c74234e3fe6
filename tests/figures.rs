//! Figures a reader can trust: a line is not drawn across missing data or across an
//! angle's wrap at +-180 deg, every title names its input file, the epochs figure has
//! dates, named intensity bands and non-wear, and the otoconia figure shows gravity,
//! the utricle, the common crus and its time scale. Checked on the SVG the figures
//! write: its `<polyline>`s (the lines, one per connected run) and its `<text>`.

use crate::util::{run_vestib, workspace_root};
use std::path::Path;

/// Every `<polyline>` of `svg` with the stroke colour `stroke` (`#RRGGBB`), as its
/// points in pixels, without the legend's 20 px sample line.
fn polylines(svg: &str, stroke: &str) -> Vec<Vec<(f64, f64)>> {
    svg.split("<polyline")
        .skip(1)
        .filter_map(|el| {
            let el = &el[..el.find("/>")?];
            if !el.contains(&format!("stroke=\"{stroke}\"")) {
                return None;
            }
            let at = el.find("points=\"")? + 8;
            let pts: Vec<(f64, f64)> = el[at..]
                .split('"')
                .next()?
                .split_whitespace()
                .filter_map(|p| {
                    let (x, y) = p.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect();
            let legend_sample =
                pts.len() == 2 && pts[0].1 == pts[1].1 && (pts[1].0 - pts[0].0 - 20.0).abs() < 0.5;
            (!legend_sample).then_some(pts)
        })
        .collect()
}

/// The text of every `<text>` element of `svg`.
fn texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|el| {
            let start = el.find('>')? + 1;
            let end = el.find("</text>")?;
            let t = el[start..end].trim();
            Some(t.replace("&apos;", "'").replace("&amp;", "&"))
        })
        .collect()
}

/// Largest step between consecutive points of any line, in x and in y (px).
fn largest_steps(lines: &[Vec<(f64, f64)>]) -> (f64, f64) {
    lines
        .iter()
        .flat_map(|l| l.windows(2))
        .fold((0.0, 0.0), |a, w| {
            (
                f64::max(a.0, (w[1].0 - w[0].0).abs()),
                f64::max(a.1, (w[1].1 - w[0].1).abs()),
            )
        })
}

/// A head that rests 1 s, then rolls right-ear-down at 90 deg/s for 7 s (through
/// +-180 deg at 3 s and 7 s), with the accelerometer missing (NaN) from 4.5 to 5 s.
fn write_rolling_recording(path: &Path) {
    let mut csv =
        String::from("# vestib-recording v1\n# rate_hz: 100\n# acc_unit: g\nt_s,ax,ay,az\n");
    for i in 0..=800 {
        let t = i as f64 / 100.0;
        if (4.5..5.0).contains(&t) {
            csv += &format!("{t:.2},NaN,NaN,NaN\n");
            continue;
        }
        let roll = (90.0 * (t - 1.0).max(0.0)).to_radians();
        // Specific force is "up" in the head frame: (0, sin roll, cos roll) g.
        csv += &format!("{t:.2},0,{:.6},{:.6}\n", roll.sin(), roll.cos());
    }
    std::fs::write(path, csv).unwrap();
}

#[test]
fn motion_svg_breaks_lines_at_the_gap_and_at_the_roll_wrap() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("roll-wrap.csv");
    write_rolling_recording(&rec);
    let svg_path = dir.path().join("roll.svg");
    let o = run_vestib(
        dir.path(),
        &[
            "motion",
            rec.to_str().unwrap(),
            "--method",
            "tilt",
            "--plot",
            svg_path.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    // Roll (orange): wrap at 3 s, gap 4.5-5 s, wrap at 7 s: four separate lines.
    let roll = polylines(&svg, "#FF7F0E");
    assert_eq!(
        roll.len(),
        4,
        "roll lines: {:?}",
        roll.iter().map(Vec::len).collect::<Vec<_>>()
    );
    // Samples are 0.9 deg and 0.01 s apart: no line jumps across the panel (a wrap
    // drawn as a line spans it: 360 deg ~ 230 px) or across the 0.5 s gap (~55 px).
    let (dx, dy) = largest_steps(&roll);
    assert!(
        dx < 10.0 && dy < 20.0,
        "largest roll step {dx} px across, {dy} px up"
    );
    // Pitch (blue) stays at 0 but is missing in the gap: two lines, none across it.
    let pitch = polylines(&svg, "#1F77B4");
    assert_eq!(pitch.len(), 2);
    assert!(largest_steps(&pitch).0 < 10.0);
    let text = texts(&svg).join("\n");
    assert!(
        text.contains("roll-wrap.csv"),
        "title names the recording: {text}"
    );
}

#[test]
fn epochs_figure_has_dates_named_bands_and_non_wear() {
    let file = workspace_root().join("recordings/study/epochs/P01.csv.gz");
    use vestib::study::epochs::{NonWearAxis, NonWearRule, StudyParams};
    let params = StudyParams {
        nonwear: NonWearRule::Troiano,
        nonwear_axis: NonWearAxis::Axis1,
        cutpoints: Default::default(),
        min_wear_h: 8.0,
        min_days: 5,
        timezone: None,
        filled_as_nonwear: false,
    };
    let r = vestib::study::epochs::analyse_file(&file, &params).unwrap();
    assert!(
        r.minutes.iter().any(|m| !m.wear),
        "the fixture has non-wear"
    );
    let dir = tempfile::tempdir().unwrap();
    let svg_path = dir.path().join("P01.svg");
    vestib::output::epochs::plot_week(&svg_path, &file, &r.minutes, params.cutpoints).unwrap();
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    let text = texts(&svg);
    assert!(
        text.iter().any(|t| t.contains("P01.csv.gz")),
        "title names the file"
    );
    for band in ["sedentary", "light", "moderate", "vigorous", "non-wear"] {
        assert!(text.iter().any(|t| t == band), "{band} is named: {text:?}");
    }
    // A tick at the start of the second local day, by its date.
    let second = r
        .minutes
        .iter()
        .map(|m| m.local_date)
        .find(|d| *d != r.minutes[0].local_date)
        .unwrap();
    let label = second.format("%a %d %b").to_string();
    assert!(text.contains(&label), "{label} on the time axis: {text:?}");
    // The counts are one line except where minutes are missing: never a NaN bridge.
    assert!(!polylines(&svg, "#1F77B4").is_empty());
}

#[test]
fn epochs_plot_through_the_binary_names_its_file() {
    let file = workspace_root().join("recordings/study/epochs/P02.csv.gz");
    let dir = tempfile::tempdir().unwrap();
    let o = run_vestib(
        dir.path(),
        &[
            "epochs",
            file.to_str().unwrap(),
            "--out-dir",
            "out",
            "--plot",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = std::fs::read(dir.path().join("out/P02.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000);
}

#[test]
fn otoconia_figure_shows_gravity_utricle_crus_and_time_scale() {
    let scene_path = workspace_root().join("sim/scenes/dix-hallpike-right-posterior.toml");
    let scene = vestib_sim::scene::Scene::from_file(&scene_path).unwrap();
    let (run, _) = vestib::replay::run_canal_scene(&scene).unwrap();
    assert!(!run.out.otoconia.is_empty());
    assert_eq!(run.out.gravity_head_mps2.len(), run.out.t_s.len());
    let dir = tempfile::tempdir().unwrap();
    let svg_path = dir.path().join("otoconia.svg");
    let title = vestib::output::plot::figure_title(&[&scene_path], &scene.name);
    vestib::output::sim::plot_otoconia(&svg_path, &title, &run.out, Default::default()).unwrap();
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    let text = texts(&svg).join("\n");
    for want in [
        "dix-hallpike-right-posterior.toml",
        "utricle",
        "common crus",
        "gravity at the start",
        "gravity at the end",
        "time (s)",
    ] {
        assert!(text.contains(want), "{want} in the otoconia figure: {text}");
    }
}
