//! Live canal simulation: a scene's canals and otoconia advanced sample by sample as
//! head-motion samples arrive (`vestib stream`), with the same step as
//! [`crate::simulation::simulate`].
//!
//! Between two samples the head's angular velocity is taken as linear in time (the
//! angular acceleration constant), which the default exponential integrator solves
//! exactly for the lumped cupula model; the orientation is interpolated by normalised
//! quaternion lerp. The specific force follows from the orientation alone (gravity,
//! `R^T [0, 0, g]` in the head frame): streamed accelerometers mix linear
//! acceleration in, which for canal dynamics only matters through the otoconia's
//! effective gravity. A gap longer than the scene's `dt_s` is split into steps of at
//! most `dt_s`, so otoconia move as in a scripted run; a sample that does not advance
//! time is ignored (and counted).

use crate::constants::STANDARD_GRAVITY_MPS2;
use crate::math::{nlerp, UnitQuat, Vector};
use crate::motion::kinematics::up_in_head;
use crate::motion::{HeadMotion, HeadState};
use crate::otoconia::Event;
use crate::scene::{Scene, SceneError};
use crate::simulation::{SimError, StepDrive, Stepper};
use std::path::Path;

/// One canal's cupula now.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveCanal {
    /// `right-posterior`, ...
    pub name: String,
    /// Endolymph volume displaced past the cupula, pL (positive: ampullofugal).
    pub volume_pl: f64,
    /// Equivalent head velocity of the displacement, deg/s, signed like the
    /// excitation (see `CanalTrace::equivalent_velocity_dps`).
    pub equiv_dps: f64,
}

/// A scene's canals, stepped as samples arrive.
pub struct LiveCanals {
    scene: Scene,
    stepper: Option<Stepper>,
    prev: Option<(HeadState, UnitQuat)>,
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

fn head_state(t_s: f64, q: &UnitQuat, omega: Vector, alpha: Vector) -> HeadState {
    let r = q.to_rotation_matrix();
    // Specific force of a head at rest: R^T (0, 0, g), R head -> earth (NWU).
    HeadState {
        t_s,
        rotation: r,
        omega_rad_s: omega,
        alpha_rad_s2: alpha,
        specific_force_mps2: up_in_head(&r) * STANDARD_GRAVITY_MPS2,
    }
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

    /// The head at `t_s` (device time, s): orientation head -> earth, angular velocity
    /// in the head frame, rad/s. The first sample places the otoconia (as a scene's
    /// initial posture does).
    pub fn step(
        &mut self,
        t_s: f64,
        q: UnitQuat,
        omega_head_rad_s: Vector,
    ) -> Result<(), SimError> {
        if !(t_s.is_finite()
            && q.coords.iter().all(|c| c.is_finite())
            && omega_head_rad_s.iter().all(|c| c.is_finite()))
        {
            self.ignored_samples += 1;
            return Ok(());
        }
        let Some((prev, q0)) = self.prev else {
            let s = head_state(t_s, &q, omega_head_rad_s, Vector::zeros());
            let mut setup = self.scene.setup(&Still(s));
            setup.duration_s = f64::MAX;
            self.stepper = Some(Stepper::new(&setup)?);
            self.prev = Some((s, q));
            return Ok(());
        };
        let h = t_s - prev.t_s;
        if h <= 0.0 {
            self.ignored_samples += 1;
            return Ok(());
        }
        let stepper = self.stepper.as_mut().expect("built with the first sample");
        let alpha = (omega_head_rad_s - prev.omega_rad_s) / h;
        let n = (h / self.scene.dt_s).ceil().max(1.0) as usize;
        let at = |x: f64| {
            let w = prev.omega_rad_s + (omega_head_rad_s - prev.omega_rad_s) * x;
            head_state(prev.t_s + h * x, &nlerp(&q0, &q, x), w, alpha)
        };
        let mut start = prev;
        start.alpha_rad_s2 = alpha;
        for k in 0..n {
            let (x0, x1) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
            let mid = at(0.5 * (x0 + x1));
            let end = if k + 1 == n {
                head_state(t_s, &q, omega_head_rad_s, alpha)
            } else {
                at(x1)
            };
            let drive = StepDrive {
                t0_s: start.t_s,
                t1_s: end.t_s,
                start: &start,
                mid: &mid,
                end: &end,
                alpha_in0: alpha,
                alpha_in1: alpha,
            };
            stepper.step(&drive, &mut self.events)?;
            self.steps += 1;
            start = end;
        }
        self.prev = Some((start, q));
        Ok(())
    }

    /// Every simulated canal now (empty before the first sample).
    pub fn canals(&self) -> Vec<LiveCanal> {
        let Some(s) = &self.stepper else {
            return Vec::new();
        };
        let vpv = s.velocity_per_volume();
        s.canals
            .iter()
            .map(|c| {
                let v = c.x[0];
                LiveCanal {
                    name: c.id.name().to_string(),
                    volume_pl: v * 1e15,
                    equiv_dps: (c.id.excitation_sign() * v * vpv).to_degrees(),
                }
            })
            .collect()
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
        for k in 0..=n {
            let t = k as f64 * 0.005;
            let s = motion.state(t);
            let q = UnitQuat::from_rotation_matrix(&s.rotation);
            live.step(t, q, s.omega_rad_s).unwrap();
        }
        let got = live.canals();
        let last = scripted.t_s.len() - 1;
        for (c, trace) in got.iter().zip(&scripted.canals) {
            let want = trace.volume_m3[last] * 1e15;
            assert!(
                (c.volume_pl - want).abs() <= 1e-6 * want.abs().max(1.0),
                "{}: live {} pL, scripted {} pL",
                c.name,
                c.volume_pl,
                want
            );
            assert!(want.abs() > 10.0, "{}: {want} pL", c.name);
        }
        assert_eq!(live.ignored_samples, 0);
        // Repeated and non-finite samples are ignored, not fatal.
        let s = motion.state(4.0);
        let q = UnitQuat::from_rotation_matrix(&s.rotation);
        live.step(4.0, q, s.omega_rad_s).unwrap();
        live.step(f64::NAN, q, s.omega_rad_s).unwrap();
        assert_eq!(live.ignored_samples, 2);
    }
}
