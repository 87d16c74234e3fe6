//! Live canal simulation: a scene's canals and otoconia advanced sample by sample as
//! head-motion samples arrive (`vestib stream`), with the same step as
//! [`crate::simulation::simulate`] and the same interpolation between samples as a
//! replayed recording ([`crate::motion::sampled::between`]: orientation along the
//! geodesic, angular velocity and specific force linear in time), so a streamed
//! recording gives the canals a replay of the same recording gives.
//!
//! The default exponential integrator solves the lumped cupula model exactly for an
//! angular velocity linear between samples. A gap longer than the scene's `dt_s` is
//! split into steps of at most `dt_s`, so otoconia move as in a scripted run; a sample
//! that does not advance time, or holds a non-finite value, is ignored (and counted).

use crate::motion::sampled::{between, phi_between, MotionSample};
use crate::motion::{HeadMotion, HeadState};
use crate::otoconia::Event;
use crate::scene::{Scene, SceneError};
use crate::simulation::{CanalReading, SimError, StepDrive, Stepper};
use std::path::Path;

/// A scene's canals, stepped as samples arrive.
pub struct LiveCanals {
    scene: Scene,
    stepper: Option<Stepper>,
    prev: Option<MotionSample>,
    events: Vec<Event>,
    /// Samples that did not advance time.
    pub ignored_samples: u64,
    /// Steps taken.
    pub steps: u64,
}

/// A head held still in one state: the initial posture for placing otoconia.
struct Still(HeadState);

impl HeadMotion for Still {
    fn state(&self, _t_s: f64) -> HeadState {
        self.0
    }
    fn duration_s(&self) -> f64 {
        1.0
    }
    fn describe(&self) -> String {
        "still".into()
    }
}

/// Steps of at most `dt_s` over `h_s` (a step within 1e-9 of `dt_s` is one step, so a
/// stream sampled at the scene's `dt_s` is stepped on the same grid as a replay).
fn steps_over(h_s: f64, dt_s: f64) -> usize {
    ((h_s / dt_s) * (1.0 - 1e-9)).ceil().max(1.0) as usize
}

impl LiveCanals {
    /// The canals, cupula, fluid, otoconia and integrator of a scene file (its motion,
    /// if any, is not used).
    pub fn from_scene_file(path: &Path) -> Result<Self, SceneError> {
        let scene = Scene::from_file(path)?;
        Ok(Self::from_scene(scene))
    }

    /// The canals of a parsed scene (its motion, if any, is not used).
    pub(crate) fn from_scene(scene: Scene) -> Self {
        Self {
            scene,
            stepper: None,
            prev: None,
            events: Vec::new(),
            ignored_samples: 0,
            steps: 0,
        }
    }

    /// The head at `sample.t_s` (device time, s): orientation head -> earth, angular
    /// velocity in the head frame (rad/s), specific force in the head frame (m/s^2).
    /// The first sample places the otoconia (as a scene's initial posture does).
    pub fn step(&mut self, sample: MotionSample) -> Result<(), SimError> {
        let finite = sample.t_s.is_finite()
            && sample.rotation.matrix().iter().all(|c| c.is_finite())
            && sample
                .omega_rad_s
                .iter()
                .chain(&sample.specific_force_mps2)
                .all(|c| c.is_finite());
        if !finite {
            self.ignored_samples += 1;
            return Ok(());
        }
        let Some(prev) = self.prev else {
            let s = HeadState {
                t_s: sample.t_s,
                rotation: sample.rotation,
                omega_rad_s: sample.omega_rad_s,
                alpha_rad_s2: crate::math::Vector::zeros(),
                specific_force_mps2: sample.specific_force_mps2,
            };
            let mut setup = self.scene.setup(&Still(s));
            setup.duration_s = f64::MAX;
            self.stepper = Some(Stepper::new(&setup)?);
            self.prev = Some(sample);
            return Ok(());
        };
        let h = sample.t_s - prev.t_s;
        if h <= 0.0 {
            self.ignored_samples += 1;
            return Ok(());
        }
        let stepper = self.stepper.as_mut().expect("built with the first sample");
        let phi = phi_between(&prev, &sample);
        let n = steps_over(h, self.scene.dt_s);
        let at = |x: f64| between(&prev, &sample, &phi, prev.t_s + h * x);
        let mut start = at(0.0);
        for k in 0..n {
            let (x0, x1) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
            let mid = at(0.5 * (x0 + x1));
            let end = if k + 1 == n {
                HeadState {
                    t_s: sample.t_s,
                    ..at(1.0)
                }
            } else {
                at(x1)
            };
            let drive = StepDrive {
                t0_s: start.t_s,
                t1_s: end.t_s,
                start: &start,
                mid: &mid,
                end: &end,
                alpha_in0: mid.alpha_rad_s2,
                alpha_in1: mid.alpha_rad_s2,
            };
            stepper.step(&drive, &mut self.events)?;
            self.steps += 1;
            start = end;
        }
        self.prev = Some(sample);
        Ok(())
    }

    /// Every simulated canal now (empty before the first sample), in the one sign
    /// convention of [`CanalReading`].
    pub fn canals(&self) -> Vec<CanalReading> {
        let Some(s) = &self.stepper else {
            return Vec::new();
        };
        let vpv = s.velocity_per_volume();
        s.canals.iter().map(|c| c.reading(vpv)).collect()
    }

    /// Cupula apex deflection per m^3 of displaced volume, m/m^3 (as in `canals.csv`;
    /// `None` before the first sample).
    pub fn apex_per_volume_m_per_m3(&self) -> Option<f64> {
        self.stepper.as_ref().map(Stepper::apex_per_volume)
    }

    /// Otoconia events so far (reached the cupula, entered the utricle, ...).
    pub fn events(&self) -> &[Event] {
        &self.events
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::simulate;

    /// A 60 deg/s yaw step streamed as samples at 200 Hz gives the scripted
    /// simulation's cupula volume: the lumped model is linear, the exponential
    /// integrator exact for linear omega between samples.
    #[test]
    fn streamed_samples_match_the_scripted_run() {
        let text = r#"
[scene]
name = "live-check"
duration_s = 4
dt_s = 0.005
[labyrinth]
canals = ["left-horizontal", "right-horizontal"]
[motion]
kind = "profile"
shape = "step"
axis = [0, 0, 1]
duration_s = 4
rate_deg_s = 60
rise_s = 0.05
"#;
        let scene = Scene::from_toml(text, Path::new("live.toml")).unwrap();
        let motion = scene.build_motion().unwrap();
        let setup = scene.setup(motion.as_ref());
        let scripted = simulate(&setup, motion.as_ref()).unwrap();
        let mut live = LiveCanals::from_scene(scene);
        let n = (motion.duration_s() / 0.005).round() as usize;
        let sample = |t: f64| {
            let s = motion.state(t);
            MotionSample {
                t_s: t,
                rotation: s.rotation,
                omega_rad_s: s.omega_rad_s,
                specific_force_mps2: s.specific_force_mps2,
            }
        };
        for k in 0..=n {
            live.step(sample(k as f64 * 0.005)).unwrap();
        }
        let got = live.canals();
        let last = scripted.t_s.len() - 1;
        for (c, trace) in got.iter().zip(&scripted.canals) {
            let want = trace.excitation_m3[last] * 1e15;
            let got = c.excitation_m3 * 1e15;
            assert!(
                (got - want).abs() <= 1e-6 * want.abs().max(1.0),
                "{}: live {got} pL, scripted {want} pL",
                c.canal.name(),
            );
            assert!(want.abs() > 10.0, "{}: {want} pL", c.canal.name());
        }
        assert_eq!(live.ignored_samples, 0);
        // Repeated and non-finite samples are ignored, not fatal.
        live.step(sample(4.0)).unwrap();
        live.step(MotionSample {
            t_s: f64::NAN,
            ..sample(4.0)
        })
        .unwrap();
        assert_eq!(live.ignored_samples, 2);
    }
}
