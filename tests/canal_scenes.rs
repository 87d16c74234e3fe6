//! The canal simulator on its shipped scenes and on stiff and extreme variants.
//!
//! Physics checked: the lumped cupula against its long time constant; Ewald's laws and
//! the clinical signs of BPPV (Dix-Hallpike excites the affected posterior canal after
//! a latency; geotropic canalithiasis vs apogeotropic cupulolithiasis in the supine roll
//! test; repositioning by Epley and BBQ roll, not by a sham); Stokes settling with the
//! wall correction; bounded, finite results on stiff and extreme inputs with the
//! L-stable integrator and a reported instability with the explicit one.

use crate::util::workspace_root;
use std::path::{Path, PathBuf};
use vestib_sim::geometry::{CanalId, Labyrinth};
use vestib_sim::math::{quat_wxyz, rot_y_deg, rot_z_deg, Rotation, Vector};
use vestib_sim::motion::{HeadMotion, KeyframeMotion, MotionSample, SampledMotion};
use vestib_sim::otoconia::{wall_factor, Location};
use vestib_sim::scene::Scene;
use vestib_sim::simulation::{simulate, SimError, SimOutput};
use vestib_sim::summary::{summarize, Summary};

fn scene_path(name: &str) -> PathBuf {
    workspace_root()
        .join("sim/scenes")
        .join(format!("{name}.toml"))
}

fn run_file(name: &str) -> (SimOutput, Summary) {
    let scene = Scene::from_file(&scene_path(name)).unwrap();
    run_scene(&scene)
}

fn run_scene(scene: &Scene) -> (SimOutput, Summary) {
    let motion = scene.build_motion().unwrap();
    let setup = scene.setup(motion.as_ref());
    let out = simulate(&setup, motion.as_ref()).unwrap();
    let summary = summarize(&out, scene.threshold_pl);
    (out, summary)
}

fn scene_text(text: &str) -> Result<Scene, vestib_sim::scene::SceneError> {
    Scene::from_toml(text, Path::new("test.toml"))
}

fn canal<'a>(s: &'a Summary, name: &str) -> &'a vestib_sim::summary::CanalSummary {
    s.canals.iter().find(|c| c.canal == name).unwrap()
}

#[test]
fn step_horizontal_decays_with_the_long_time_constant() {
    let (out, s) = run_file("step-horizontal");
    // Left yaw (+z): excites the left horizontal canal with ampullopetal flow (V < 0),
    // inhibits the right one (Ewald's second law).
    let left = out
        .canals
        .iter()
        .find(|c| c.canal.name() == "left-horizontal")
        .unwrap();
    let right = out
        .canals
        .iter()
        .find(|c| c.canal.name() == "right-horizontal")
        .unwrap();
    assert!(canal(&s, "left-horizontal").peak_pl > 100.0);
    assert!(canal(&s, "right-horizontal").peak_pl < -100.0);
    let i = out.t_s.iter().position(|t| *t >= 1.0).unwrap();
    assert!(left.volume_m3[i] < 0.0 && left.excitation_m3[i] > 0.0);
    assert!(right.volume_m3[i] > 0.0 && right.excitation_m3[i] < 0.0);
    // Fit the decay between 5 and 25 s: log|V| is linear with slope -1/T.
    let (mut sx, mut sy, mut sxx, mut sxy, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (t, v) in out.t_s.iter().zip(&left.volume_m3) {
        if (5.0..=25.0).contains(t) {
            let y = v.abs().ln();
            sx += t;
            sy += y;
            sxx += t * t;
            sxy += t * y;
            n += 1.0;
        }
    }
    let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    let tau = -1.0 / slope;
    // The slow eigenvalue of the overdamped system is 1/T_l (1 + T_s/T_l + ...): the
    // fitted constant is T_l within T_s/T_l ~ 0.1 %.
    println!("step-horizontal: fitted decay time {tau:.4} s (configured T_l = 5 s)");
    assert!((tau - 5.0).abs() / 5.0 < 0.02, "{tau}");
}

#[test]
fn dix_hallpike_excites_the_right_posterior_canal_after_a_latency() {
    let (out, s) = run_file("dix-hallpike-right-posterior");
    let pc = canal(&s, "right-posterior");
    let r = pc
        .positional_response
        .as_ref()
        .expect("a positional response");
    println!(
        "Dix-Hallpike, one 7.5 um otoconium: latency {:.1} s, duration {:.1} s, peak {:.1} pL ({:.2} deg/s)",
        r.latency_s, r.duration_s, r.peak_pl, r.peak_equivalent_dps
    );
    assert!(
        r.peak_pl > 0.0,
        "ampullofugal: excitatory for a vertical canal"
    );
    assert!((1.0..=10.0).contains(&r.latency_s), "{}", r.latency_s);
    assert!(r.duration_s < 60.0);
    assert!(
        (10.0..=300.0).contains(&r.peak_pl),
        "tens of pL: {}",
        r.peak_pl
    );
    // The otoconium moved away from the cupula.
    let Location::Canal { s_m: s0, .. } = out.otoconia[0].location[0] else {
        panic!()
    };
    let Location::Canal { s_m: s1, .. } = *out.otoconia[0].location.last().unwrap() else {
        panic!()
    };
    assert!(s1 > s0 + 1e-3);
    // Bigger or more otoconia give a larger response.
    let text = std::fs::read_to_string(scene_path("dix-hallpike-right-posterior")).unwrap();
    let bigger = scene_text(&text.replace("radius_um = 7.5", "radius_um = 12")).unwrap();
    let more = scene_text(&text.replace("at = \"lowest\"", "at = \"lowest\"\ncount = 3")).unwrap();
    let pb = canal(&run_scene(&bigger).1, "right-posterior").otoconia_peak_pl;
    let pm = canal(&run_scene(&more).1, "right-posterior").otoconia_peak_pl;
    println!("peak with 12 um: {pb:.1} pL; with three 7.5 um: {pm:.1} pL");
    assert!(pb > 1.5 * pc.otoconia_peak_pl && (pm / pc.otoconia_peak_pl - 3.0).abs() < 0.05);
}

#[test]
fn epley_and_bbq_reposition_and_the_sham_does_not() {
    let (_, s) = run_file("epley-right-posterior");
    for o in &s.otoconia {
        println!(
            "Epley: otoconium {} ({} um): {:?}",
            o.id, o.radius_um, o.events
        );
        assert!(o.repositioned, "{o:?}");
    }
    let (_, s) = run_file("bbq-roll-right-horizontal");
    assert!(
        s.otoconia.iter().all(|o| o.repositioned),
        "{:?}",
        s.otoconia
    );
    let (_, s) = run_file("sham-right");
    assert!(
        s.otoconia.iter().all(|o| !o.repositioned),
        "{:?}",
        s.otoconia
    );
}

const STILL: &str = r#"
[scene]
name = "still"
duration_s = 60
dt_s = 0.01

[labyrinth]
canals = ["both"]

[[otoconia]]
canal = "right-posterior"
radius_um = 7.5

[[otoconia]]
canal = "left-horizontal"
radius_um = 10

[motion]
kind = "keyframes"
keys = [ { t_s = 0 }, { t_s = 60 } ]
"#;

#[test]
fn nothing_responds_while_the_head_is_still_and_upright() {
    let (out, s) = run_scene(&scene_text(STILL).unwrap());
    // The otoconia start at their canals' lowest points found on a 6.7 um grid, so
    // they settle by a few micrometres: far below the ~30 pL of a perceptible response.
    for c in &s.canals {
        assert!(c.peak_pl.abs() < 0.1, "{} {}", c.canal, c.peak_pl);
    }
    assert!(out
        .events
        .iter()
        .all(|e| matches!(e.kind, vestib_sim::otoconia::EventKind::CameToRest { .. })));
}

#[test]
fn stokes_settling_in_a_still_canal_matches_the_wall_corrected_speed() {
    // Right horizontal canal, head upright and still, an otoconium half way along the
    // duct where gravity has a component along it.
    let text = STILL
        .replace("radius_um = 7.5", "radius_um = 7.5\ns_mm = 7.0")
        .replace("duration_s = 60", "duration_s = 0.2")
        .replace("dt_s = 0.01", "dt_s = 0.001\noutput_every_s = 0.001");
    let text = text.replace(
        "canal = \"right-posterior\"",
        "canal = \"right-horizontal\"",
    );
    let (out, _) = run_scene(&scene_text(&text).unwrap());
    let o = &out.otoconia[0];
    let s_at = |i: usize| match o.location[i] {
        Location::Canal { s_m, .. } => s_m,
        _ => panic!(),
    };
    let (i0, i1) = (50, 150);
    let v = (s_at(i1) - s_at(i0)) / (out.t_s[i1] - out.t_s[i0]);
    // Independent analytic speed: (rho_p - rho_f) 4/3 pi r^3 g_t / (6 pi mu r lambda).
    let lab = Labyrinth::new(Default::default());
    let c = lab.canal(CanalId::parse("right-horizontal").unwrap());
    let s_mid = 0.5 * (s_at(i0) + s_at(i1));
    let g_t = -9.80665 * c.tangent(s_mid)[2];
    let (r, a, mu): (f64, f64, f64) = (7.5e-6, 0.16e-3, 0.85e-3);
    let k = r / a;
    let lambda = 1.0
        / (1.0 - 2.10444 * k + 2.08877 * k.powi(3) - 0.94813 * k.powi(5) - 1.372 * k.powi(6)
            + 3.87 * k.powi(8)
            - 4.19 * k.powi(10));
    assert!((lambda - wall_factor(k)).abs() < 1e-12);
    let analytic = 1700.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * g_t
        / (6.0 * std::f64::consts::PI * mu * r * lambda);
    println!(
        "settling in a still canal: {:.3} um/s simulated, {:.3} um/s analytic (lambda {lambda:.4})",
        v * 1e6,
        analytic * 1e6
    );
    assert!(((v - analytic) / analytic).abs() < 0.01);
}

/// Supine roll test: supine, then the head turned 90 deg to one side and held.
fn roll_test(turn_right: bool, attached: bool) -> f64 {
    let supine = rot_y_deg(-90.0);
    let turned = supine * rot_z_deg(if turn_right { -90.0 } else { 90.0 });
    let motion = KeyframeMotion::starting_at(Rotation::identity())
        .hold("sit", 1.0)
        .move_to("lie back", supine, 2.0)
        .hold("supine", 30.0)
        .move_to("turn", turned, 2.0)
        .hold("turned", 30.0)
        .build("roll test")
        .unwrap();
    let mut text = STILL.replace(
        "canal = \"right-posterior\"",
        "canal = \"right-horizontal\"",
    );
    if attached {
        text = text.replace("radius_um = 7.5", "radius_um = 7.5\nattached = true");
    }
    let scene = scene_text(&text).unwrap();
    let setup = vestib_sim::simulation::SimulationSetup {
        duration_s: motion.duration_s(),
        ..scene.setup(&motion)
    };
    let out = simulate(&setup, &motion).unwrap();
    let c = out
        .canals
        .iter()
        .find(|c| c.canal.name() == "right-horizontal")
        .unwrap();
    // The otoconia's share while the turned position is held (after 36 s).
    c.otoconia_excitation_m3
        .iter()
        .zip(&out.t_s)
        .filter(|(_, t)| **t > 36.0)
        .map(|(v, _)| v * 1e15)
        .fold(0.0f64, |b, v| if v.abs() > b.abs() { v } else { b })
}

#[test]
fn supine_roll_test_geotropic_canalithiasis_apogeotropic_cupulolithiasis() {
    // Canalithiasis of the right horizontal canal: excitation with the right (affected)
    // ear down, inhibition with the left down -> nystagmus toward the lower ear both
    // times (geotropic).
    let (right_down, left_down) = (roll_test(true, false), roll_test(false, false));
    // Cupulolithiasis: the opposite signs (apogeotropic).
    let (cr, cl) = (roll_test(true, true), roll_test(false, true));
    println!("roll test, canalithiasis: right ear down {right_down:+.1} pL, left down {left_down:+.1}; cupulolithiasis: {cr:+.1}, {cl:+.1}");
    assert!(right_down > 0.0 && left_down < 0.0);
    assert!(cr < 0.0 && cl > 0.0);
}

fn variant(replace: &[(&str, &str)]) -> Scene {
    let mut text = std::fs::read_to_string(scene_path("dix-hallpike-right-posterior")).unwrap();
    for (a, b) in replace {
        text = text.replace(a, b);
    }
    scene_text(&text).unwrap()
}

fn finite(out: &SimOutput) -> bool {
    out.canals
        .iter()
        .all(|c| c.volume_m3.iter().all(|v| v.is_finite() && v.abs() < 1e-9))
}

#[test]
fn stiff_and_extreme_inputs_stay_bounded_and_explicit_instability_is_reported() {
    // T_s / T_l = 1e-5 and dt = 0.1 s with the L-stable default.
    let stiff = variant(&[
        ("dt_s = 0.002", "dt_s = 0.1"),
        (
            "[labyrinth]",
            "[cupula]\nshort_time_constant_s = 0.00005\nlong_time_constant_s = 5\n\n[labyrinth]",
        ),
    ]);
    let motion = stiff.build_motion().unwrap();
    let out = simulate(&stiff.setup(motion.as_ref()), motion.as_ref()).unwrap();
    assert!(finite(&out));
    // The same with RK4: reported, not printed.
    let mut rk4 = stiff.clone();
    rk4.integrator = vestib_sim::integrate::IntegratorKind::Rk4;
    match simulate(&rk4.setup(motion.as_ref()), motion.as_ref()) {
        Err(e @ SimError::Unstable { .. }) => println!("rk4, dt 0.1 s, T_s 50 us: {e}"),
        other => panic!(
            "expected an instability report, got {:?}",
            other.map(|_| ())
        ),
    }
    // Tiny and huge otoconia.
    for r in ["0.5", "50"] {
        let s = variant(&[("radius_um = 7.5", &format!("radius_um = {r}"))]);
        let (out, _) = run_scene(&s);
        assert!(finite(&out), "{r} um");
    }
    // A head impulse (6000 deg/s^2 to 300 deg/s) and a 52 Hz vibration.
    for motion in [
        "kind = \"profile\"\nshape = \"ramp\"\naxis = [0, 0, 1]\nduration_s = 5\naccel_deg_s2 = 6000\nramp_s = 0.05",
        "kind = \"profile\"\nshape = \"sinusoid\"\naxis = [0, 1, 0]\nduration_s = 2\namplitude_deg_s = 10\nfrequency_hz = 52",
    ] {
        let text = format!("[scene]\nname = \"x\"\ndt_s = 0.0002\n[labyrinth]\ncanals = [\"both\"]\n[motion]\n{motion}\n");
        let (out, s) = run_scene(&scene_text(&text).unwrap());
        assert!(finite(&out));
        println!("{}: peak {:.0} pL in {}", motion.lines().nth(1).unwrap(), s.canals.iter().map(|c| c.peak_pl.abs()).fold(0.0, f64::max), s.canals[0].canal);
    }
    // Zero gravity: a still head with no specific force; the otoconium does not move.
    let samples: Vec<MotionSample> = (0..=100)
        .map(|i| {
            MotionSample::from_quat(
                i as f64 * 0.1,
                &quat_wxyz(1.0, 0.0, 0.0, 0.0),
                Vector::zeros(),
                Vector::zeros(),
            )
        })
        .collect();
    let zero_g = SampledMotion::new("zero g", samples).unwrap();
    let s = variant(&[]);
    let out = simulate(&s.setup(&zero_g), &zero_g).unwrap();
    assert!(finite(&out));
    assert_eq!(
        out.otoconia[0].location.first(),
        out.otoconia[0].location.last()
    );
}

#[test]
fn bad_scene_files_get_clear_errors() {
    let base = std::fs::read_to_string(scene_path("dix-hallpike-right-posterior")).unwrap();
    let cases: [(&str, &str, &str); 5] = [
        (
            "dt_s = 0.002",
            "dt_s = 0.002\ntimestep = 3",
            "unknown field `timestep`",
        ),
        (
            "canals = [\"right\"]",
            "canals = [\"right-posterio\"]",
            "`right-posterio` is not a canal",
        ),
        (
            "canals = [\"right\"]",
            "canals = [\"left\"]",
            "add \"right-posterior\"",
        ),
        ("radius_um = 7.5", "radius_um = 300", "does not fit"),
        (
            "name = \"dix-hallpike\"",
            "name = \"dix-hallpik\"",
            "dix-hallpik",
        ),
    ];
    for (from, to, expect) in cases {
        let text = base.replace(from, to);
        let msg = match scene_text(&text) {
            Err(e) => e.to_string(),
            Ok(s) => {
                let m = s.build_motion().unwrap();
                simulate(&s.setup(m.as_ref()), m.as_ref())
                    .err()
                    .map(|e| e.to_string())
                    .unwrap_or_default()
            }
        };
        assert!(msg.contains(expect), "{to}: {msg}");
        assert!(
            msg.contains("test.toml") || msg.contains("does not fit"),
            "{msg}"
        );
    }
}
