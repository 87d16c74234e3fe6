//! The simulation loop: a head motion drives the declared canals' cupulae and the
//! declared otoconia, step by step.
//!
//! One step from t to t + dt reads as the algorithm:
//! 1. sample the head at t, t + dt/2 and t + dt (and its angular acceleration just
//!    inside both ends, so that jumps at step boundaries are resolved);
//! 2. move each loose otoconium along its duct under the effective gravity of the
//!    midpoint and the endolymph flow of its canal (records events);
//! 3. for each canal, advance the cupula-endolymph system with the integrator over the
//!    step, driven by the head's angular acceleration about the canal's arc normal and
//!    by the pressure of the otoconia in it; a non-finite or impossible state (more
//!    volume displaced than the canal holds) stops the run with
//!    [`SimError::Unstable`];
//! 4. record the outputs every `output_every_s`.

use crate::cupula::{CupulaParamError, CupulaParams};
use crate::geometry::{CanalDimensions, CanalId, Labyrinth};
use crate::integrate::{Integrator, IntegratorKind, SecondOrderSystem, State2};
use crate::limits;
use crate::math::Vector;
use crate::motion::{HeadMotion, HeadState};
use crate::otoconia::{
    CupulaFace, Event, Fluid, Location, Otoconium, OtoconiumParams, Surroundings, Transport,
    Utricle,
};
use std::f64::consts::PI;
use std::fmt;

/// One declared otoconium.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OtoconiumSpec {
    /// Its radius and density.
    pub params: OtoconiumParams,
    /// Where it is at t = 0 (for an attached one: its canal, whose cupula it loads).
    pub start: Location,
    /// Attached to the cupula of its canal (cupulolithiasis).
    pub attached: bool,
    /// The face of the cupula it is attached to (attached ones).
    pub face: CupulaFace,
}

/// Everything a run needs besides the head motion: only what is declared is built.
#[derive(Clone, Debug)]
pub struct SimulationSetup {
    /// Canals whose cupula dynamics are simulated.
    pub canals: Vec<CanalId>,
    /// Cupula-endolymph parameters, the same for every simulated canal.
    pub cupula: CupulaParams,
    /// Canal, duct and ampulla dimensions of the labyrinth: where the otoconia move,
    /// and each canal's lumen volume (the bound of a sane cupula state).
    pub dims: CanalDimensions,
    /// The endolymph as the otoconia see it (density, viscosity).
    pub fluid: Fluid,
    /// How loose otoconia move across the lumen (default on the axis).
    pub transport: Transport,
    /// What the utricles do with otoconia (default: keep them).
    pub utricle: Utricle,
    /// The otoconia; their index here is their id in outputs and events.
    pub otoconia: Vec<OtoconiumSpec>,
    /// The time integrator of the cupula systems.
    pub integrator: IntegratorKind,
    /// Time step, s.
    pub dt_s: f64,
    /// End time, s.
    pub duration_s: f64,
    /// Output interval, s (rounded to a whole number of steps).
    pub output_every_s: f64,
}

/// What a canal's cupula did.
#[derive(Clone, Debug)]
pub struct CanalTrace {
    /// Which canal. The vectors below hold one value per output time
    /// ([`SimOutput::t_s`]).
    pub canal: CanalId,
    /// Endolymph volume displaced past the cupula, m^3 (positive: ampullofugal).
    pub volume_m3: Vec<f64>,
    /// Afferent drive: volume times the canal's excitation sign (positive excites), m^3.
    pub excitation_m3: Vec<f64>,
    /// The otoconia's share of the excitation, m^3: the run minus the same motion
    /// without otoconia (the system is linear in its drive, so the two add exactly).
    /// This is what positional nystagmus in BPPV comes from.
    pub otoconia_excitation_m3: Vec<f64>,
    /// Head angular velocity that the cupula's displacement is equivalent to in the
    /// canal's mid-band (`V R_duct / (rho 2 pi R^2)`), deg/s, signed like the
    /// excitation: a nystagmus-strength proxy (Squires et al. 2004: ~30 pL ~ 2 deg/s).
    pub equivalent_velocity_dps: Vec<f64>,
}

/// Where an otoconium went.
#[derive(Clone, Debug)]
pub struct OtoconiumTrace {
    /// Its index in [`SimulationSetup::otoconia`].
    pub id: usize,
    /// Its radius and density.
    pub params: OtoconiumParams,
    /// Attached to the cupula (cupulolithiasis): it does not move.
    pub attached: bool,
    /// The face of the cupula it is attached to (attached ones).
    pub face: CupulaFace,
    /// Where it is at each output time ([`SimOutput::t_s`]).
    pub location: Vec<Location>,
    /// Head-frame position relative to its ear's vestibule, m.
    pub position_m: Vec<Vector>,
    /// Distance from its duct's axis over the lumen radius (0 on the axis).
    pub radial_fraction: Vec<f64>,
}

/// The result of a run.
#[derive(Clone, Debug)]
pub struct SimOutput {
    /// Output times, s: 0, then every `output_every_s` (rounded to whole steps), and
    /// the end.
    pub t_s: Vec<f64>,
    /// One trace per simulated canal, in [`SimulationSetup::canals`] order.
    pub canals: Vec<CanalTrace>,
    /// One trace per otoconium, in [`SimulationSetup::otoconia`] order.
    pub otoconia: Vec<OtoconiumTrace>,
    /// What happened to the otoconia, step by step as it happened.
    pub events: Vec<Event>,
    /// Head angular speed at each output time, deg/s.
    pub head_speed_dps: Vec<f64>,
    /// The effective gravity the otoconia feel (minus the specific force), head
    /// frame, m/s^2, at each output time: where "down" is for the figures.
    pub gravity_head_mps2: Vec<Vector>,
    /// The head's orientation (head -> earth) at each output time.
    pub head_orientation: Vec<crate::math::UnitQuat>,
    /// Integrator steps taken.
    pub steps: usize,
    /// Time step, s.
    pub dt_s: f64,
    /// The integrator's name (`exponential`, `tr-bdf2`, `rk4`).
    pub integrator: &'static str,
    /// Wall-clock time of the run, s.
    pub wall_time_s: f64,
    /// Apex deflection per m^3 of volume displacement, 1/m^2 (`2 / (pi r_c^2)`).
    pub apex_per_volume_m_per_m3: f64,
    /// Equivalent head velocity per m^3 of excitation, deg/s (see
    /// [`CanalTrace::equivalent_velocity_dps`]).
    pub equivalent_dps_per_m3: f64,
}

/// Why a run stopped early or could not start.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// The integrator produced a non-finite or impossible state (more volume displaced
    /// than the canal's lumen holds).
    Unstable {
        /// End of the step that failed, s.
        t_s: f64,
        /// The canal whose cupula state failed.
        canal: CanalId,
        /// The run's time step, s.
        dt_s: f64,
        /// The integrator's name.
        integrator: &'static str,
        /// The integrator's largest stable step for this cupula, s (`None` for the
        /// L-stable methods).
        stable_limit_s: Option<f64>,
    },
    /// The cupula parameters cannot describe a canal.
    Cupula(CupulaParamError),
    /// A duration (`dt_s`, `duration_s`) is not a positive number of seconds.
    NotPositiveSeconds {
        /// The field's name.
        name: &'static str,
        /// Its value, s.
        value_s: f64,
    },
    /// An otoconium's radius is not positive.
    OtoconiumRadius {
        /// The radius, m.
        radius_m: f64,
    },
    /// An otoconium does not fit the lumen where it starts (its radius must stay below
    /// 0.9 of the lumen's).
    OtoconiumTooLarge {
        /// The otoconium's radius, m.
        radius_m: f64,
        /// The lumen's radius at its start, m.
        lumen_radius_m: f64,
    },
    /// An otoconium is attached to the cupula of a canal that is not simulated.
    AttachedToUnsimulatedCanal {
        /// The otoconium's canal.
        canal: CanalId,
    },
    /// The run would take more than [`limits::STEPS`] steps or record more than
    /// [`limits::OUTPUT_ROWS`] outputs (refused before anything is allocated).
    TooLarge {
        /// Integrator steps the run would take (`duration_s / dt_s`).
        steps: f64,
        /// Outputs it would record (`steps / (output_every_s / dt_s)`).
        rows: f64,
        /// End time, s.
        duration_s: f64,
        /// Time step, s.
        dt_s: f64,
        /// Output interval, s.
        output_every_s: f64,
    },
}

/// The steps and outputs a run of `duration_s` at `dt_s`, recording every
/// `output_every_s`, takes, in floating point (no overflow): an error if either is not
/// finite or above [`limits::STEPS`] / [`limits::OUTPUT_ROWS`].
pub fn run_size(duration_s: f64, dt_s: f64, output_every_s: f64) -> Result<(f64, f64), SimError> {
    let steps = (duration_s / dt_s).ceil().max(1.0);
    let every = (output_every_s / dt_s).round().max(1.0);
    let rows = (steps / every).ceil() + 1.0;
    if !(limits::STEPS.allows(steps) && limits::OUTPUT_ROWS.allows(rows)) {
        return Err(SimError::TooLarge {
            steps,
            rows,
            duration_s,
            dt_s,
            output_every_s,
        });
    }
    Ok((steps, every))
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Unstable {
                t_s,
                canal,
                dt_s,
                integrator,
                stable_limit_s,
            } => {
                write!(f, "{integrator} integrator went unstable at t = {t_s:.4} s in the {canal} canal (dt = {dt_s} s")?;
                if let Some(lim) = stable_limit_s {
                    write!(f, "; its stability limit for this cupula is {lim:.3e} s")?;
                }
                write!(
                    f,
                    "): use a smaller dt or integrator = \"exponential\" (L-stable)"
                )
            }
            SimError::Cupula(e) => write!(f, "cupula: {e}"),
            SimError::NotPositiveSeconds { name, value_s } => {
                write!(f, "{name} = {value_s} must be a positive number of seconds")
            }
            SimError::OtoconiumRadius { radius_m } => {
                write!(f, "otoconium radius {radius_m} m must be positive")
            }
            SimError::OtoconiumTooLarge {
                radius_m,
                lumen_radius_m,
            } => write!(
                f,
                "an otoconium of radius {:.1} um does not fit a lumen of radius {:.1} um; use radius_um below {:.1}",
                radius_m * 1e6,
                lumen_radius_m * 1e6,
                0.9 * lumen_radius_m * 1e6
            ),
            SimError::AttachedToUnsimulatedCanal { canal } => write!(
                f,
                "an otoconium is attached to the {canal} cupula, but that canal is not simulated; add \"{canal}\" to the canals"
            ),
            SimError::TooLarge {
                steps,
                rows,
                duration_s,
                dt_s,
                output_every_s,
            } => write!(
                f,
                "duration_s = {} s at dt_s = {} s is {steps:.3e} steps and \
                 {rows:.3e} outputs (output_every_s = {} s): {} and {}; shorten the \
                 duration or use a larger dt_s / output_every_s",
                crate::scene::num(*duration_s),
                crate::scene::num(*dt_s),
                crate::scene::num(*output_every_s),
                limits::STEPS.hint(),
                limits::OUTPUT_ROWS.hint()
            ),
        }
    }
}

impl std::error::Error for SimError {}

pub(crate) struct CanalModel {
    pub(crate) id: CanalId,
    system: SecondOrderSystem,
    arc_normal: Vector,
    pub(crate) x: State2,
    /// The same cupula driven by the head alone (no otoconia).
    pub(crate) x_head_only: State2,
    /// Volume of the canal's lumen: no state can displace more.
    lumen_volume_m3: f64,
}

/// What every output shows of one canal's cupula at one time, with **the one sign
/// convention for the canals**: `excitation = volume x excitation sign`, positive when
/// the canal's afferents are excited (Ewald's first law: ampullopetal endolymph flow
/// excites a horizontal canal, ampullofugal flow a vertical one; [`CanalId`]'s
/// excitation sign). `canals.csv` (`<canal>_volume_pl`, `_apex_um`, `_equiv_dps`),
/// the plots, `summary.json`, and `vestib stream`'s live view and `--canals-out` all
/// show these numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CanalReading {
    /// Which canal.
    pub canal: CanalId,
    /// Endolymph volume displaced past the cupula, m^3 (positive: ampullofugal; the
    /// state, not shown to users).
    pub volume_m3: f64,
    /// Afferent drive: the volume times the excitation sign, m^3 (+ excites).
    pub excitation_m3: f64,
    /// The otoconia's share of the excitation, m^3.
    pub otoconia_excitation_m3: f64,
    /// Head angular velocity the excitation is equivalent to in the mid-band, deg/s,
    /// signed like the excitation.
    pub equivalent_dps: f64,
}

impl CanalModel {
    /// This canal's reading now; `velocity_per_volume` from
    /// [`Stepper::velocity_per_volume`], rad/s per m^3.
    pub(crate) fn reading(&self, velocity_per_volume: f64) -> CanalReading {
        let sign = self.id.excitation_sign();
        let v = self.x[0];
        CanalReading {
            canal: self.id,
            volume_m3: v,
            excitation_m3: sign * v,
            otoconia_excitation_m3: sign * (v - self.x_head_only[0]),
            equivalent_dps: (sign * v * velocity_per_volume).to_degrees(),
        }
    }
}

/// The state of a run between steps: the canals' cupulae and the otoconia. One
/// [`Stepper::step`] advances everything from one head state to the next; [`simulate`]
/// drives it from a scripted motion, [`crate::live::LiveCanals`] from samples as they
/// arrive.
pub(crate) struct Stepper {
    pub(crate) lab: Labyrinth,
    integrator: Box<dyn Integrator>,
    pub(crate) canals: Vec<CanalModel>,
    pub(crate) otoconia: Vec<Otoconium>,
    cupula: CupulaParams,
    fluid: Fluid,
    transport: Transport,
    utricle: Utricle,
    dt_s: f64,
    has_otoconia: bool,
}

/// The head over one step: its state at both ends and the middle, and the angular
/// acceleration just inside both ends (so that a jump at a step boundary is resolved).
pub(crate) struct StepDrive<'a> {
    /// Step start and end times, s.
    pub(crate) t0_s: f64,
    pub(crate) t1_s: f64,
    pub(crate) start: &'a HeadState,
    pub(crate) mid: &'a HeadState,
    pub(crate) end: &'a HeadState,
    pub(crate) alpha_in0: Vector,
    pub(crate) alpha_in1: Vector,
}

impl Stepper {
    pub(crate) fn new(setup: &SimulationSetup) -> Result<Self, SimError> {
        validate(setup)?;
        let system = setup.cupula.system();
        let canals = setup
            .canals
            .iter()
            .map(|&id| CanalModel {
                id,
                system,
                arc_normal: id.arc_normal(),
                x: [0.0, 0.0],
                x_head_only: [0.0, 0.0],
                lumen_volume_m3: PI * setup.dims.duct_radius_m.powi(2) * setup.dims.length_m(),
            })
            .collect();
        let otoconia: Vec<Otoconium> = setup
            .otoconia
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let mut oto = Otoconium::new(i, o.params, o.start, o.attached);
                oto.face = o.face;
                oto
            })
            .collect();
        Ok(Self {
            lab: Labyrinth::new(setup.dims),
            integrator: setup.integrator.build(),
            canals,
            has_otoconia: !otoconia.is_empty(),
            otoconia,
            cupula: setup.cupula,
            fluid: setup.fluid,
            transport: setup.transport,
            utricle: setup.utricle,
            dt_s: setup.dt_s,
        })
    }

    /// Cupula apex deflection per m^3 of displaced volume, m/m^3.
    pub(crate) fn apex_per_volume(&self) -> f64 {
        self.cupula.apex_deflection_m(1.0)
    }

    pub(crate) fn integrator_name(&self) -> &'static str {
        self.integrator.name()
    }

    /// Equivalent head velocity per m^3 of excitation, rad/s: in the mid band
    /// R V' ~ -rho 2 pi R^2 alpha, so V ~ -rho 2 pi R^2 omega / R_v.
    pub(crate) fn velocity_per_volume(&self) -> f64 {
        self.cupula.resistance() / self.cupula.rotation_drive_pa(-1.0)
    }

    /// One step from `d.start` to `d.end`; otoconia events go to `events`.
    pub(crate) fn step(&mut self, d: &StepDrive, events: &mut Vec<Event>) -> Result<(), SimError> {
        let (t0, t1) = (d.t0_s, d.t1_s);
        let h = t1 - t0;
        // Otoconia: effective gravity is minus the specific force.
        let g_mid = -d.mid.specific_force_mps2;
        let p_before = particle_pressures(
            &self.canals,
            &self.otoconia,
            &self.lab,
            &self.fluid,
            -d.start.specific_force_mps2,
            self.transport,
        );
        if self.has_otoconia {
            let flows: Vec<(CanalId, f64)> = self.canals.iter().map(|c| (c.id, c.x[1])).collect();
            let flow = |id: CanalId| flows.iter().find(|(c, _)| *c == id).map_or(0.0, |f| f.1);
            let env = Surroundings {
                lab: &self.lab,
                fluid: &self.fluid,
                g_eff: g_mid,
                transport: self.transport,
                utricle: self.utricle,
                flow_m3_s: &flow,
            };
            for o in self.otoconia.iter_mut() {
                o.advance(t0, h, &env, events);
            }
        }
        let p_after = particle_pressures(
            &self.canals,
            &self.otoconia,
            &self.lab,
            &self.fluid,
            -d.end.specific_force_mps2,
            self.transport,
        );
        // Cupulae. The head's drive: alpha through the three samples (quadratic), plus
        // a constant that makes its integral over the step equal the change in the
        // head's angular velocity, so an acceleration pulse shorter than the step
        // (an ideal velocity step) still delivers its whole impulse.
        let simpson = |a0: f64, am: f64, a1: f64| (a0 + 4.0 * am + a1) / 6.0;
        let cupula = &self.cupula;
        let integrator = &self.integrator;
        for (i, c) in self.canals.iter_mut().enumerate() {
            let (p0, p1) = (p_before[i], p_after[i]);
            let m = c.arc_normal;
            let (a0, am, a1) = (
                d.alpha_in0.dot(&m),
                d.mid.alpha_rad_s2.dot(&m),
                d.alpha_in1.dot(&m),
            );
            let mean = (d.end.omega_rad_s.dot(&m) - d.start.omega_rad_s.dot(&m)) / h;
            let correction = mean - simpson(a0, am, a1);
            let u = |tau: f64| {
                let x = ((tau - t0) / h).clamp(0.0, 1.0);
                let alpha = a0 * 2.0 * (x - 0.5) * (x - 1.0) - am * 4.0 * x * (x - 1.0)
                    + a1 * 2.0 * x * (x - 0.5);
                cupula.rotation_drive_pa(alpha + correction) + p0 + (p1 - p0) * x
            };
            c.x = integrator.step(&c.system, c.x, t0, h, &u);
            if self.has_otoconia {
                let u_head =
                    |tau: f64| u(tau) - (p0 + (p1 - p0) * ((tau - t0) / h).clamp(0.0, 1.0));
                c.x_head_only = integrator.step(&c.system, c.x_head_only, t0, h, &u_head);
            } else {
                c.x_head_only = c.x;
            }
            let bad =
                !(c.x[0].is_finite() && c.x[1].is_finite()) || c.x[0].abs() > c.lumen_volume_m3;
            if bad {
                return Err(SimError::Unstable {
                    t_s: t1,
                    canal: c.id,
                    dt_s: self.dt_s,
                    integrator: integrator.name(),
                    stable_limit_s: integrator.max_stable_dt(&c.system),
                });
            }
        }
        Ok(())
    }
}

/// Runs the setup against a head motion.
pub fn simulate(setup: &SimulationSetup, motion: &dyn HeadMotion) -> Result<SimOutput, SimError> {
    simulate_observed(setup, motion, &mut |_| {})
}

/// [`simulate`], calling `progress` with the fraction of steps done (0..=1) every
/// half per cent of the run, for a progress display.
pub fn simulate_observed(
    setup: &SimulationSetup,
    motion: &dyn HeadMotion,
    progress: &mut dyn FnMut(f64),
) -> Result<SimOutput, SimError> {
    let start = std::time::Instant::now();
    let mut stepper = Stepper::new(setup)?;
    let (n_steps, every) = run_size(setup.duration_s, setup.dt_s, setup.output_every_s)?;
    // Both are whole numbers below the step limit, exactly representable.
    let (n_steps, every) = (n_steps as usize, every as usize);
    let report_every = (n_steps / 200).max(1);
    let mut out = SimOutput {
        t_s: Vec::with_capacity(n_steps / every + 2),
        canals: stepper
            .canals
            .iter()
            .map(|c| CanalTrace {
                canal: c.id,
                volume_m3: Vec::new(),
                excitation_m3: Vec::new(),
                otoconia_excitation_m3: Vec::new(),
                equivalent_velocity_dps: Vec::new(),
            })
            .collect(),
        otoconia: stepper
            .otoconia
            .iter()
            .map(|o| OtoconiumTrace {
                id: o.id,
                params: o.params,
                attached: o.attached,
                face: o.face,
                location: Vec::new(),
                position_m: Vec::new(),
                radial_fraction: Vec::new(),
            })
            .collect(),
        events: Vec::new(),
        head_speed_dps: Vec::new(),
        gravity_head_mps2: Vec::new(),
        head_orientation: Vec::new(),
        steps: n_steps,
        dt_s: setup.dt_s,
        integrator: stepper.integrator_name(),
        wall_time_s: 0.0,
        apex_per_volume_m_per_m3: setup.cupula.apex_deflection_m(1.0),
        equivalent_dps_per_m3: 0.0,
    };
    let velocity_per_volume = stepper.velocity_per_volume();
    out.equivalent_dps_per_m3 = velocity_per_volume.to_degrees();
    let mut head = motion.state(0.0);
    if let Transport::Wall { gap_ratio, .. } = setup.transport {
        // Loose otoconia start at rest: on the wall, before the first output.
        for o in stepper.otoconia.iter_mut().filter(|o| !o.attached) {
            o.place_at_wall(&stepper.lab, -head.specific_force_mps2, gap_ratio);
        }
    }
    record(
        &mut out,
        &stepper.canals,
        &stepper.otoconia,
        &stepper.lab,
        &head,
        velocity_per_volume,
    );
    for k in 0..n_steps {
        let t0 = k as f64 * setup.dt_s;
        let t1 = ((k + 1) as f64 * setup.dt_s).min(setup.duration_s.max(setup.dt_s));
        let h = t1 - t0;
        let mid = motion.state(t0 + 0.5 * h);
        let end = motion.state(t1);
        // The acceleration just inside the step's ends: a profile whose acceleration
        // jumps at a step boundary (a ramp's start and end) is then represented
        // exactly, and the integrators keep their order.
        let inside = 1e-7 * h;
        let drive = StepDrive {
            t0_s: t0,
            t1_s: t1,
            start: &head,
            mid: &mid,
            end: &end,
            alpha_in0: motion.state(t0 + inside).alpha_rad_s2,
            alpha_in1: motion.state(t1 - inside).alpha_rad_s2,
        };
        stepper.step(&drive, &mut out.events)?;
        head = end;
        if (k + 1) % report_every == 0 {
            progress((k + 1) as f64 / n_steps as f64);
        }
        if (k + 1) % every == 0 || k + 1 == n_steps {
            record(
                &mut out,
                &stepper.canals,
                &stepper.otoconia,
                &stepper.lab,
                &head,
                velocity_per_volume,
            );
        }
    }
    out.wall_time_s = start.elapsed().as_secs_f64();
    Ok(out)
}

fn particle_pressures(
    canals: &[CanalModel],
    otoconia: &[Otoconium],
    lab: &Labyrinth,
    fluid: &Fluid,
    g_eff: Vector,
    transport: Transport,
) -> Vec<f64> {
    let mut p = vec![0.0; canals.len()];
    for o in otoconia {
        if let Some((id, pa)) = o.cupula_pressure(lab, fluid, g_eff, transport) {
            if let Some(i) = canals.iter().position(|c| c.id == id) {
                p[i] += pa;
            }
        }
    }
    p
}

fn record(
    out: &mut SimOutput,
    canals: &[CanalModel],
    otoconia: &[Otoconium],
    lab: &Labyrinth,
    head: &HeadState,
    velocity_per_volume: f64,
) {
    out.t_s.push(head.t_s);
    let w = head.omega_rad_s;
    out.head_speed_dps.push(w.norm().to_degrees());
    out.gravity_head_mps2.push(-head.specific_force_mps2);
    out.head_orientation
        .push(crate::math::UnitQuat::from_rotation_matrix(&head.rotation));
    for (trace, c) in out.canals.iter_mut().zip(canals) {
        let r = c.reading(velocity_per_volume);
        trace.volume_m3.push(r.volume_m3);
        trace.excitation_m3.push(r.excitation_m3);
        trace.otoconia_excitation_m3.push(r.otoconia_excitation_m3);
        trace.equivalent_velocity_dps.push(r.equivalent_dps);
    }
    for (trace, o) in out.otoconia.iter_mut().zip(otoconia) {
        trace.location.push(o.location);
        trace.position_m.push(o.position(lab));
        trace.radial_fraction.push(o.radial_fraction(lab));
    }
}

fn validate(s: &SimulationSetup) -> Result<(), SimError> {
    s.cupula.validate().map_err(SimError::Cupula)?;
    for (name, value_s) in [
        ("dt_s", s.dt_s),
        ("duration_s", s.duration_s),
        ("output_every_s", s.output_every_s),
    ] {
        if !(value_s.is_finite() && value_s > 0.0) {
            return Err(SimError::NotPositiveSeconds { name, value_s });
        }
    }
    for o in &s.otoconia {
        let r = o.params.radius_m;
        if !(r.is_finite() && r > 0.0) {
            return Err(SimError::OtoconiumRadius { radius_m: r });
        }
        let lumen = match o.start {
            Location::Canal { s_m, .. } => s.dims.radius_at(s_m),
            Location::Crus { .. } => 0.2e-3,
            Location::Utricle { .. } => f64::INFINITY,
        };
        if r >= 0.9 * lumen {
            return Err(SimError::OtoconiumTooLarge {
                radius_m: r,
                lumen_radius_m: lumen,
            });
        }
        if let Location::Canal { canal, .. } = o.start {
            if o.attached && !s.canals.contains(&canal) {
                return Err(SimError::AttachedToUnsimulatedCanal { canal });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    //! A set-up that cannot run is refused before the first step, with an error that
    //! names the field and the value.

    use super::*;
    use crate::geometry::{CanalKind, Ear};

    fn setup() -> SimulationSetup {
        SimulationSetup {
            canals: vec![CanalId {
                ear: Ear::Right,
                kind: CanalKind::Posterior,
            }],
            cupula: CupulaParams::default(),
            dims: CanalDimensions::default(),
            fluid: Fluid::default(),
            transport: Transport::OnAxis,
            utricle: Utricle::Absorb,
            otoconia: Vec::new(),
            integrator: IntegratorKind::default(),
            dt_s: 1e-3,
            duration_s: 1.0,
            output_every_s: 0.01,
        }
    }

    fn otoconium(radius_m: f64, start: Location, attached: bool) -> OtoconiumSpec {
        OtoconiumSpec {
            params: OtoconiumParams {
                radius_m,
                ..OtoconiumParams::default()
            },
            start,
            attached,
            face: CupulaFace::Midplane,
        }
    }

    #[test]
    fn invalid_setups_name_the_field_and_the_value() {
        let error = |s: SimulationSetup| validate(&s).unwrap_err();
        let mut s = setup();
        s.cupula.viscosity_pa_s = 0.0;
        assert!(matches!(error(s), SimError::Cupula(_)));
        let e = error(SimulationSetup {
            dt_s: -1.0,
            ..setup()
        });
        assert_eq!(
            e.to_string(),
            "dt_s = -1 must be a positive number of seconds"
        );
        let e = error(SimulationSetup {
            duration_s: f64::NAN,
            ..setup()
        });
        assert_eq!(
            e.to_string(),
            "duration_s = NaN must be a positive number of seconds"
        );
        let crus = Location::Crus {
            ear: Ear::Right,
            s_m: 0.0,
        };
        let e = error(SimulationSetup {
            otoconia: vec![otoconium(0.0, crus, false)],
            ..setup()
        });
        assert_eq!(e.to_string(), "otoconium radius 0 m must be positive");
        let e = error(SimulationSetup {
            otoconia: vec![otoconium(190e-6, crus, false)],
            ..setup()
        });
        assert_eq!(
            e,
            SimError::OtoconiumTooLarge {
                radius_m: 190e-6,
                lumen_radius_m: 0.2e-3
            }
        );
        assert_eq!(
            e.to_string(),
            "an otoconium of radius 190.0 um does not fit a lumen of radius 200.0 um; use \
             radius_um below 180.0"
        );
        let canal = CanalId {
            ear: Ear::Left,
            kind: CanalKind::Horizontal,
        };
        let start = Location::Canal { canal, s_m: 1e-3 };
        let e = error(SimulationSetup {
            otoconia: vec![otoconium(7.5e-6, start, true)],
            ..setup()
        });
        assert_eq!(
            e.to_string(),
            "an otoconium is attached to the left-horizontal cupula, but that canal is not \
             simulated; add \"left-horizontal\" to the canals"
        );
        assert!(validate(&setup()).is_ok());
    }

    #[test]
    fn a_run_beyond_the_step_or_output_cap_is_refused_before_allocating() {
        use crate::motion::profiles::{Profile, SinusoidParams};
        let still = |duration_s: f64| {
            let p = Profile::Sinusoid(SinusoidParams {
                amplitude_deg_s: 0.0,
                frequency_hz: 1.0,
                phase_deg: 0.0,
            });
            crate::motion::ProfileMotion::new(Vector::new(0.0, 0.0, 1.0), p, duration_s).unwrap()
        };
        // 1e308 s used to ask Vec::with_capacity for ~1e310 rows: a capacity overflow.
        for (duration_s, dt_s, output_every_s) in [
            (1e308, 1e-3, 0.01),
            (1e302, 1e-3, 1.0),
            (2e5, 1e-3, 1.0),
            (1e8, 1.0, 0.0f64),
        ] {
            let s = SimulationSetup {
                duration_s,
                dt_s,
                output_every_s: output_every_s.max(dt_s),
                ..setup()
            };
            let e = simulate(&s, &still(1.0)).unwrap_err();
            assert!(matches!(e, SimError::TooLarge { .. }), "{e}");
            let m = e.to_string();
            assert!(
                m.contains("at most 1e8 integrator steps per run")
                    && m.contains("at most 1e7 output rows per run")
                    && m.contains("duration_s"),
                "{m}"
            );
        }
        // The caps themselves: 1e8 steps are allowed, one more is not.
        assert!(run_size(1e8, 1.0, 100.0).is_ok());
        assert!(run_size(1e8 + 1.0, 1.0, 100.0).is_err());
        assert!(run_size(5e4, 1e-3, 0.01).is_ok(), "half a day");
        assert!(run_size(5e4, 1e-3, 1e-3).is_err(), "5e7 rows");
        assert!(simulate(&setup(), &still(1.0)).is_ok());
    }
}
