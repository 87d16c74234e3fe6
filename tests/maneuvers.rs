//! Scripted head motions: keyframed maneuvers, analytic profiles and sampled motion.
//!
//! A head motion is a rigid rotation, so its kinematics are self-consistent: the
//! head-frame angular velocity integrated with the exponential map must give back the
//! orientation, the angular acceleration must be the derivative of the angular
//! velocity, and a still head feels only gravity. Each maneuver must also put the head
//! where the clinical description says, checked with vectors a clinician would look
//! at (which ear points down, where the nose points, the plane of the treated canal),
//! and a synthetic IMU recording of a maneuver must replay through `vestib motion`.

use crate::util::{angle_deg, recording, recording_body, rms, run_vestib};
use vestib_sim::constants::STANDARD_GRAVITY_MPS2;
use vestib_sim::math::{angle_between, exp_map, quat_wxyz, rot_z_deg, Rotation, Vector};
use vestib_sim::motion::kinematics;
use vestib_sim::motion::maneuvers::{
    BbqRollParams, DixHallpikeParams, EpleyParams, GufoniParams, SemontParams, ShamParams,
};
use vestib_sim::motion::profiles::{RampParams, SinusoidParams, StepParams, ThesisStepParams};
use vestib_sim::motion::{
    AngularUnit, HeadMotion, KeyframeMotion, ManeuverKind, Profile, ProfileMotion, SampledMotion,
    Side,
};

const NOSE: [f64; 3] = [1.0, 0.0, 0.0];
const LEFT_EAR: [f64; 3] = [0.0, 1.0, 0.0];
const RIGHT_EAR: [f64; 3] = [0.0, -1.0, 0.0];
const TOP: [f64; 3] = [0.0, 0.0, 1.0];

/// Right and left posterior canal plane normals, head frame (Della Santina et al. 2005,
/// JARO 6:191, Table 1; REFERENCE section 2).
const RP: [f64; 3] = [-0.69248, 0.66561, -0.27826];
const LP: [f64; 3] = [-0.69611, -0.66820, -0.26257];

/// Earth-frame direction of a head-frame vector in the orientation `r`.
fn earth(r: &Rotation, v: [f64; 3]) -> Vector {
    r * Vector::from(v)
}

/// Elevation of a head-frame vector above the horizontal, deg.
fn elevation_deg(r: &Rotation, v: [f64; 3]) -> f64 {
    let e = earth(r, v);
    (e[2] / e.norm()).clamp(-1.0, 1.0).asin().to_degrees()
}

/// Orientation of a hold, by label.
fn hold(m: &KeyframeMotion, label: &str) -> Rotation {
    let s = m
        .step(label)
        .unwrap_or_else(|| panic!("{}: no step `{label}`", m.name()));
    assert!(s.is_hold(), "{label} is a hold");
    s.start
}

/// Integrates the head-frame angular velocity of `m` over [t0, t1] from `start` with
/// the exponential map of the midpoint rate, step `dt`.
fn integrate(m: &dyn HeadMotion, start: Rotation, t0: f64, t1: f64, dt: f64) -> Rotation {
    let n = ((t1 - t0) / dt).ceil() as usize;
    let h = (t1 - t0) / n as f64;
    let mut r = start;
    for k in 0..n {
        let w = m.state(t0 + (k as f64 + 0.5) * h).omega_rad_s;
        r *= exp_map(&(w * h));
    }
    r
}

fn all_maneuvers() -> Vec<KeyframeMotion> {
    let mut out = Vec::new();
    for kind in ManeuverKind::ALL {
        for side in [Side::Left, Side::Right] {
            out.push(kind.default_params().build(side).unwrap());
        }
    }
    out.push(EpleyParams::thesis_19s().build(Side::Right).unwrap());
    out
}

#[test]
fn angular_velocity_integrates_back_to_every_keyframe() {
    let mut worst: f64 = 0.0;
    for m in all_maneuvers() {
        let mut r = m.state(0.0).rotation;
        for s in m.steps() {
            r = if s.is_hold() {
                r
            } else {
                integrate(&m, r, s.start_s, s.end_s, 1e-3)
            };
            let e = angle_between(&r, &s.end).to_degrees();
            worst = worst.max(e);
            assert!(e < 0.01, "{}: step `{}`: {e} deg", m.name(), s.label);
        }
        let end = angle_between(&r, &m.state(m.duration_s()).rotation).to_degrees();
        assert!(end < 0.01, "{}: {end} deg at the end", m.name());
    }
    println!("omega integrated over each step vs its keyframe: {worst:.2e} deg at worst");
}

#[test]
fn angular_acceleration_is_the_derivative_of_angular_velocity() {
    let h = 1e-5;
    let mut worst: f64 = 0.0;
    // Where the central difference straddles a keyframe, the jerk jumps by at most
    // twice 60 |phi| / T^3 (the minimum-jerk profile's jerk at both of its ends, of the
    // moves on either side) and the difference is off by at most the jump times h / 4.
    let mut jump: f64 = 0.0;
    for m in all_maneuvers() {
        for st in m.steps().iter().filter(|st| !st.is_hold()) {
            jump = jump.max(60.0 * st.phi_rad.norm() / st.duration_s().powi(3));
        }
        let n = 2000;
        for k in 1..n {
            let t = m.duration_s() * k as f64 / n as f64;
            let a = m.state(t).alpha_rad_s2;
            let (wp, wm) = (m.state(t + h).omega_rad_s, m.state(t - h).omega_rad_s);
            for i in 0..3 {
                let d = (wp[i] - wm[i]) / (2.0 * h);
                worst = worst.max((a[i] - d).abs());
            }
        }
    }
    // The analytic alpha is exact; the central difference (h = 1e-5 s) is not where it
    // straddles a keyframe.
    let bound = 2.0 * jump * h / 4.0 + 1e-6;
    println!("alpha vs central difference of omega: {worst:.2e} rad/s^2 at worst (bound {bound:.2e}: jerk jump {jump:.0} rad/s^3)");
    assert!(worst < bound, "{worst} vs {bound}");
}

#[test]
fn a_still_head_feels_only_gravity_and_a_pivot_adds_the_rigid_body_terms() {
    let g = STANDARD_GRAVITY_MPS2;
    for m in all_maneuvers() {
        for s in m.holds() {
            let st = m.state(0.5 * (s.start_s + s.end_s));
            assert_eq!(st.omega_rad_s, Vector::zeros());
            assert_eq!(
                st.specific_force_mps2,
                st.rotation.inverse() * Vector::new(0.0, 0.0, g)
            );
            let f = st.specific_force_mps2;
            assert!((f.norm() - g).abs() < 1e-12);
        }
    }
    assert_eq!(
        DixHallpikeParams::default()
            .build(Side::Right)
            .unwrap()
            .state(0.0)
            .specific_force_mps2,
        Vector::new(0.0, 0.0, g)
    );
    // About a neck pivot 0.2 m below the labyrinth, the analytic specific force matches
    // second differences of the labyrinth's position.
    let m = EpleyParams::thesis_19s()
        .build(Side::Right)
        .unwrap()
        .with_pivot_offset(Vector::new(0.0, 0.0, 0.2));
    let mut worst: f64 = 0.0;
    for k in 0..1900 {
        let t = k as f64 * 0.01;
        let a = m.state(t).specific_force_mps2;
        let n = kinematics::sample(&m, t).specific_force_mps2;
        for i in 0..3 {
            worst = worst.max((a[i] - n[i]).abs());
        }
    }
    // The second difference (h = 1e-4 s) of `kinematics::sample` is accurate to
    // ~J h / 6 where it straddles a keyframe (J, the jump of the labyrinth's jerk, is up
    // to ~6 m/s^3 here); elsewhere to ~1e-9 m/s^2.
    println!("pivot 0.2 m: analytic vs finite-difference specific force {worst:.1e} m/s^2");
    assert!(worst < 3e-4, "{worst}");
}

#[test]
fn dix_hallpike_puts_the_tested_ear_down_and_the_nose_up_toward_it() {
    for side in [Side::Right, Side::Left] {
        let m = DixHallpikeParams::default().build(side).unwrap();
        let r = hold(&m, "dix-hallpike");
        let (ear, other) = match side {
            Side::Right => (RIGHT_EAR, LEFT_EAR),
            Side::Left => (LEFT_EAR, RIGHT_EAR),
        };
        // Ear down by 45 deg (the head turn), the other ear up.
        assert!(
            (elevation_deg(&r, ear) + 41.6).abs() < 0.1,
            "{}",
            elevation_deg(&r, ear)
        );
        assert!(elevation_deg(&r, other) > 40.0);
        // Nose up and toward the tested side. Supine, the patient's left is earth +y.
        let nose = earth(&r, NOSE);
        assert!(nose[2] > 0.6, "{nose:?}");
        assert!(side.toward() * nose[1] > 0.7, "{side:?}: {nose:?}");
        // The top of the head hangs 20 deg below the horizontal.
        assert!((elevation_deg(&r, TOP) + 20.0).abs() < 1e-9);
        // The tested posterior canal's plane is within 5 deg of vertical, so that
        // gravity moves an otoconium along it.
        let n = match side {
            Side::Right => RP,
            Side::Left => LP,
        };
        let tilt = elevation_deg(&r, n).abs();
        println!("dix-hallpike {side:?}: posterior canal plane {tilt:.2} deg from vertical");
        assert!(tilt < 5.0, "{tilt}");
        // The timing: 1 + 2 + 2 s to the position, the default 30-s hold.
        let s = m.step("dix-hallpike").unwrap();
        assert_eq!((s.start_s, s.end_s), (5.0, 35.0));
    }
}

#[test]
fn epley_right_goes_through_its_four_positions_and_ends_upright() {
    let m = EpleyParams::default().build(Side::Right).unwrap();
    // 1. Dix-Hallpike right.
    let dh = hold(&m, "dix-hallpike");
    assert!(earth(&dh, RIGHT_EAR)[2] < -0.6 && earth(&dh, NOSE)[2] > 0.6);
    // 2. Head turned 90 deg to the left, still supine and extended: left ear down.
    let turned = hold(&m, "head to healthy side");
    assert!(
        earth(&turned, LEFT_EAR)[2] < -0.6,
        "{:?}",
        earth(&turned, LEFT_EAR)
    );
    assert!(earth(&turned, NOSE)[2] > 0.6 && earth(&turned, NOSE)[1] > 0.6);
    let step = m.step("turn head to healthy side").unwrap();
    let phi = step.phi_rad.map(f64::to_degrees);
    assert!(
        (phi[2] - 90.0).abs() < 1e-9 && phi[0].abs() < 1e-9 && phi[1].abs() < 1e-9,
        "{phi:?}"
    );
    // 3. On the left side, face down-ish: the nose 45 deg below the horizontal.
    let side = hold(&m, "healthy side");
    assert!(
        (elevation_deg(&side, NOSE) + 45.0).abs() < 1e-9,
        "{}",
        elevation_deg(&side, NOSE)
    );
    assert!(earth(&side, LEFT_EAR)[2] < -0.6);
    // 4. Sitting upright, facing forward, still.
    let end = m.state(m.duration_s());
    assert!(angle_between(&end.rotation, &Rotation::identity()) < 1e-12);
    assert_eq!(end.omega_rad_s, Vector::zeros());
    assert_eq!(m.duration_s(), 104.0);
}

#[test]
fn thesis_epley_lasts_19_s_with_the_supine_head_turn_at_5_4_to_11_5_s() {
    let m = EpleyParams::thesis_19s().build(Side::Right).unwrap();
    assert!((m.duration_s() - 19.0).abs() < 1e-12);
    let turn = m.step("turn head to healthy side").unwrap();
    let held = m.step("head to healthy side").unwrap();
    assert!((turn.start_s - 5.4).abs() < 1e-12, "{}", turn.start_s);
    assert!((held.end_s - 11.5).abs() < 1e-12, "{}", held.end_s);
    // Before 5.4 s: the Dix-Hallpike position; after: turned 90 deg about the head's
    // long axis.
    let before = m.state(5.4).rotation;
    let after = m.state(11.5).rotation;
    assert!(angle_between(&before, &hold(&m, "dix-hallpike")) < 1e-12);
    let rel = before.inverse() * after;
    assert!(angle_between(&rel, &rot_z_deg(90.0)) < 1e-9);
    // Still between 3.5 and 5.4 s (the Dix-Hallpike hold) and after 6.9 s.
    for t in [3.6, 5.3, 7.0, 11.4] {
        assert_eq!(m.state(t).omega_rad_s, Vector::zeros(), "t {t}");
    }
    assert!(m.state(6.15).omega_rad_s.norm() > 1.0);
}

#[test]
fn semont_drops_onto_the_affected_side_and_swings_through_sitting() {
    let m = SemontParams::default().build(Side::Right).unwrap();
    let a = hold(&m, "affected side");
    assert!((elevation_deg(&a, RIGHT_EAR) + 45.0).abs() < 1e-9);
    assert!((elevation_deg(&a, NOSE) - 45.0).abs() < 1e-9, "nose up");
    let h = hold(&m, "healthy side");
    assert!((elevation_deg(&h, LEFT_EAR) + 45.0).abs() < 1e-9);
    assert!(
        (elevation_deg(&h, NOSE) + 45.0).abs() < 1e-9,
        "nose to the floor"
    );
    let swing = m.step("swing to healthy side").unwrap();
    assert!((swing.phi_rad.norm().to_degrees() - 180.0).abs() < 1e-9);
    assert_eq!(swing.duration_s(), 1.5);
    // Halfway through the swing the patient sits upright.
    let mid = m.state(0.5 * (swing.start_s + swing.end_s)).rotation;
    assert!(
        elevation_deg(&mid, TOP) > 89.999,
        "{}",
        elevation_deg(&mid, TOP)
    );
}

#[test]
fn bbq_roll_turns_270_deg_toward_the_healthy_side() {
    for (side, sign) in [(Side::Right, 1.0), (Side::Left, -1.0)] {
        let m = BbqRollParams::default().build(side).unwrap();
        let supine = m.step("supine").unwrap();
        let last = m.step("position 3").unwrap();
        // Yaw of the head: the integral of its rate about its own long axis.
        let n = 200_000;
        let h = (last.start_s - supine.end_s) / n as f64;
        let yaw: f64 = (0..n)
            .map(|k| m.state(supine.end_s + (k as f64 + 0.5) * h).omega_rad_s[2] * h)
            .sum();
        println!("bbq roll {side:?}: total yaw {:.6} deg", yaw.to_degrees());
        assert!((yaw.to_degrees() - sign * 270.0).abs() < 1e-6);
        // Nose up supine, healthy ear down after the first roll, face down after the
        // second, the affected ear down after the third.
        let (healthy_ear, affected_ear) = match side {
            Side::Right => (LEFT_EAR, RIGHT_EAR),
            Side::Left => (RIGHT_EAR, LEFT_EAR),
        };
        assert!(elevation_deg(&supine.start, NOSE) > 89.999);
        assert!(elevation_deg(&hold(&m, "position 1"), healthy_ear) < -89.999);
        assert!(elevation_deg(&hold(&m, "position 2"), NOSE) < -89.999);
        assert!(elevation_deg(&hold(&m, "position 3"), affected_ear) < -89.999);
    }
    let e = BbqRollParams {
        total_deg: 180.0,
        ..Default::default()
    }
    .build(Side::Right)
    .unwrap_err();
    assert!(e.to_string().contains("total_deg"), "{e}");
}

#[test]
fn gufoni_and_sham() {
    let g = GufoniParams::default().build(Side::Right).unwrap();
    assert!(
        elevation_deg(&hold(&g, "side"), LEFT_EAR) < -89.999,
        "healthy side down"
    );
    assert!((elevation_deg(&hold(&g, "head turned"), NOSE) + 45.0).abs() < 1e-9);
    assert_eq!(g.step("side").unwrap().duration_s(), 120.0);
    // The sham never turns the head about its long axis or tilts it sideways: a
    // pure back-and-forth pitch, no net rotation.
    let s = ShamParams::default().build(Side::Right).unwrap();
    for k in 0..=700 {
        let w = s.state(k as f64 * 0.1).omega_rad_s;
        assert!(w[0].abs() < 1e-12 && w[2].abs() < 1e-12, "{w:?}");
    }
    assert!(elevation_deg(&hold(&s, "supine"), NOSE) > 89.999);
    let end = integrate(&s, Rotation::identity(), 0.0, s.duration_s(), 1e-3);
    assert!(angle_between(&end, &Rotation::identity()).to_degrees() < 1e-6);
}

#[test]
fn profiles_take_their_closed_form_values() {
    let deg = f64::to_degrees;
    let step = Profile::Step(StepParams {
        rate_deg_s: 90.0,
        start_s: 0.1,
        rise_s: 0.2,
    });
    assert!((deg(step.rate_rad_s(0.2)) - 45.0).abs() < 1e-9);
    assert!((deg(step.accel_rad_s2(0.2)) - 450.0).abs() < 1e-9);
    assert!((deg(step.rate_rad_s(0.5)) - 90.0).abs() < 1e-9);
    assert!((deg(step.angle_rad(0.5)) - 27.0).abs() < 1e-9);
    let ideal = Profile::Step(StepParams::default());
    assert!((deg(ideal.rate_rad_s(1e-3)) - 90.0).abs() < 1e-9);
    assert!((ideal.accel_rad_s2(0.5e-6) - std::f64::consts::FRAC_PI_2 / 1e-6).abs() < 1e-3);
    let ramp = Profile::Ramp(RampParams {
        accel_deg_s2: 90.0,
        start_s: 0.0,
        ramp_s: Some(0.5),
    });
    assert!((deg(ramp.rate_rad_s(0.25)) - 22.5).abs() < 1e-9);
    assert!((deg(ramp.rate_rad_s(1.0)) - 45.0).abs() < 1e-9);
    assert!((deg(ramp.angle_rad(1.0)) - 33.75).abs() < 1e-9);
    let sine = Profile::Sinusoid(SinusoidParams {
        amplitude_deg_s: 60.0,
        frequency_hz: 0.5,
        phase_deg: 0.0,
    });
    assert!((deg(sine.rate_rad_s(0.5)) - 60.0).abs() < 1e-9);
    assert!((deg(sine.angle_rad(1.0)) - 120.0 / std::f64::consts::PI).abs() < 1e-9);
    let (w1, w2) = (
        Profile::W1(ThesisStepParams::default()),
        Profile::W2(ThesisStepParams::default()),
    );
    // S(0.2) = 0.05792: w2(0.1 s) = 5.2128 deg/s, w1 three times that.
    assert!((deg(w2.rate_rad_s(0.1)) - 5.2128).abs() < 1e-9);
    assert!((deg(w1.rate_rad_s(0.1)) / deg(w2.rate_rad_s(0.1)) - 3.0).abs() < 1e-3);
    assert!((deg(w2.rate_rad_s(0.25)) - 45.0).abs() < 1e-9);
    for w in [w1, w2] {
        assert!((w.rate_rad_s(0.5) - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }
    // The rise covers half its duration at the final rate: 90 * (0.25 + 0.5) deg.
    assert!((deg(w2.angle_rad(1.0)) - 67.5).abs() < 1e-9);
}

#[test]
fn fixed_axis_orientation_is_the_integral_of_the_rate() {
    let axis = Vector::new(0.3, -0.5, 0.8);
    for profile in [
        Profile::Sinusoid(SinusoidParams::default()),
        Profile::W1(ThesisStepParams::default()),
        Profile::Ramp(RampParams::default()),
    ] {
        let m = ProfileMotion::new(axis, profile, 3.0).unwrap();
        let r = integrate(&m, Rotation::identity(), 0.0, 3.0, 1e-4);
        let e = angle_between(&r, &m.state(3.0).rotation).to_degrees();
        assert!(e < 1e-5, "{profile:?}: {e} deg");
        // The axis is fixed: the head turns about it, it does not move.
        let n = m.axis();
        let moved = m.state(1.7).rotation * n;
        assert!(angle_deg(moved.into(), n.into()) < 1e-9);
    }
}

#[test]
fn an_angular_velocity_csv_round_trips_to_the_profile_orientation() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("omega.csv");
    let axis = Vector::new(0.3, -0.5, 0.8) * (1.0 / (0.98f64).sqrt());
    let m = ProfileMotion::new(axis, Profile::Sinusoid(SinusoidParams::default()), 4.0).unwrap();
    let mut text = String::from("t_s,wx,wy,wz\n");
    for k in 0..=4000 {
        let t = k as f64 * 1e-3;
        let w = m.state(t).omega_rad_s.map(f64::to_degrees);
        text += &format!("{t:.3},{:.9},{:.9},{:.9}\n", w[0], w[1], w[2]);
    }
    std::fs::write(&path, text).unwrap();
    let s = SampledMotion::from_omega_csv(&path, AngularUnit::DegPerS).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..=8000 {
        let t = k as f64 * 0.5e-3;
        worst = worst.max(angle_between(&s.state(t).rotation, &m.state(t).rotation).to_degrees());
    }
    println!("angular-velocity CSV (1 kHz) vs the analytic sinusoid: {worst:.2e} deg at worst");
    assert!(worst < 0.01, "{worst}");
    // Gravity only, in the head frame.
    let st = s.state(2.2);
    let g = st.rotation.inverse() * Vector::new(0.0, 0.0, STANDARD_GRAVITY_MPS2);
    for (f, g) in st.specific_force_mps2.iter().zip(g.iter()) {
        assert!((f - g).abs() < 1e-3, "{f} vs {g}");
    }

    std::fs::write(&path, "t_s,wx,wy,wz\n0,0,0,0\n0.01,1,2\n").unwrap();
    let e = SampledMotion::from_omega_csv(&path, AngularUnit::RadPerS)
        .unwrap_err()
        .to_string();
    assert!(e.contains("omega.csv, line 3: expected 4 fields"), "{e}");
    let e = SampledMotion::from_omega_csv(&dir.path().join("missing.csv"), AngularUnit::RadPerS)
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.csv: cannot read"), "{e}");
}

/// The documented command of `recordings/epley-right.csv`, writing to `out`.
fn epley_command(out: &str) -> Vec<&str> {
    vec![
        "synth",
        "maneuver",
        "epley",
        "--side",
        "right",
        "--preset",
        "thesis-19s",
        "--acc-unit",
        "g",
        "--gyro",
        "--noise-g",
        "0.005",
        "--gyro-noise-dps",
        "0.1",
        "--out",
        out,
    ]
}

#[test]
fn synthetic_epley_recording_replays_through_fusion() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("epley.csv");
    let o = run_vestib(dir.path(), &epley_command(rec.to_str().unwrap()));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        recording_body(&rec) == recording_body(&recording("epley-right.csv")),
        "recordings/epley-right.csv is stale"
    );
    assert!(
        std::fs::read(dir.path().join("epley.truth.csv")).unwrap()
            == std::fs::read(recording("epley-right.truth.csv")).unwrap(),
        "recordings/epley-right.truth.csv is stale"
    );
    let out = dir.path().join("motion.csv");
    let o = run_vestib(
        dir.path(),
        &[
            "motion",
            rec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["method"], "fusion");
    let truth = vestib::synth::read_truth(&dir.path().join("epley.truth.csv")).unwrap();
    assert_eq!(truth.len(), 3801);
    let text = std::fs::read_to_string(&out).unwrap();
    let up: Vec<[f64; 3]> = text
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l
                .split(',')
                .skip(3)
                .take(3)
                .map(|x| x.parse().unwrap())
                .collect();
            [f[0], f[1], f[2]]
        })
        .collect();
    assert_eq!(up.len(), truth.len());
    let errs: Vec<f64> = up
        .iter()
        .zip(&truth)
        .map(|(u, t)| angle_deg(*u, t.up))
        .collect();
    let err = rms(errs.iter().copied());
    let max = errs.iter().cloned().fold(0.0, f64::max);
    println!("fusion on the synthetic Epley: up-vector error {err:.3} deg RMS, {max:.3} deg max");
    assert!(err < 1.0 && max < 2.0, "{err} {max}");
    // The truth is the maneuver: at 4.5 s (Dix-Hallpike hold) the right ear is down.
    let dh = truth.iter().find(|t| (t.t_s - 4.5).abs() < 1e-9).unwrap();
    let r = quat_wxyz(dh.q[0], dh.q[1], dh.q[2], dh.q[3]).to_rotation_matrix();
    assert!(earth(&r, RIGHT_EAR)[2] < -0.6, "{:?}", earth(&r, RIGHT_EAR));
}

#[test]
fn synth_maneuver_options_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let o = run_vestib(dir.path(), args);
        assert!(!o.status.success(), "{args:?} should fail");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let e = run(&["synth", "maneuver", "postures", "--side", "left"]);
    assert!(
        e.contains("apply to the clinical maneuvers") && e.contains("postures"),
        "{e}"
    );
    let e = run(&["synth", "maneuver", "epley", "--param", "hold=3"]);
    assert!(
        e.contains("unknown field `hold`") && e.contains("hold_s"),
        "{e}"
    );
    let e = run(&["synth", "maneuver", "semont", "--preset", "thesis-19s"]);
    assert!(e.contains("unknown preset `thesis-19s` for semont"), "{e}");
    let e = run(&["synth", "maneuver", "gufoni", "--side", "up"]);
    assert!(e.contains("`up` is not a side"), "{e}");
    let e = run(&["synth", "maneuver", "bbq-roll", "--hold-s=-1"]);
    assert!(e.contains("hold_s") && e.contains("-1"), "{e}");
    // Every clinical maneuver synthesizes, both sides.
    for name in [
        "dix-hallpike",
        "epley",
        "semont",
        "bbq-roll",
        "gufoni",
        "sham",
    ] {
        for side in ["left", "right"] {
            let out = dir.path().join(format!("{name}-{side}.csv"));
            let o = run_vestib(
                dir.path(),
                &[
                    "synth",
                    "maneuver",
                    name,
                    "--side",
                    side,
                    "--hold-s",
                    "1",
                    "--rate-hz",
                    "50",
                    "--acc-unit",
                    "g",
                    "--gyro",
                    "--out",
                    out.to_str().unwrap(),
                ],
            );
            assert!(
                o.status.success(),
                "{name} {side}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
}
