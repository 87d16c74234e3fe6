//! Weakly compressible SPH (REFERENCE section 6): continuity equation with optional
//! delta-SPH density diffusion (Molteni & Colagrossi 2009, Comput. Phys. Commun.
//! 180:861), linear equation of state `p = c0^2 (rho - rho0) + p_b`, symmetric pressure
//! gradient, Morris et al. (1997, J. Comput. Phys. 136:214) laminar viscosity, Adami, Hu
//! & Adams (2012, J. Comput. Phys. 231:7057) dummy-particle walls (pressure extrapolated
//! from the fluid with the body force, no-slip ghost velocity), a body force that may
//! depend on time, position and velocity (rotating-frame Euler, centrifugal and Coriolis
//! terms), kick-drift-kick time stepping with the adaptive step
//! `dt = min(cfl h / (c0 + |v|max), 0.125 h^2 / nu, 0.25 sqrt(h / |a|max))`.
//!
//! One step, as [`Sph::step`] reads: half kick and drift with the current rates, then
//! `Sph::rates` (bin particles, extrapolate walls, sum fluid interactions, check the
//! density error), then the closing half kick.
//!
//! Every particle's sums run over its neighbours in the cell list's fixed order and
//! write only that particle's rates, so the parallel (rayon) and serial modes give
//! bit-identical results.
//!
//! A range of the wall particles may be one moving `RigidBody` (an otoconium): it
//! receives the exact reaction of the pressure and viscous forces its particles exert
//! on the fluid, summed per fluid particle and then in index order (also
//! bit-identical), and translates with the fluid's kick-drift-kick step. Without one,
//! every result is bit-identical to the solver without this feature.

//! Vectors here are `[f64; D]` arrays, not the 3-D [`crate::math`] vocabulary: the
//! solver is generic over the dimension (the 2D channel and the 3D canal share it),
//! its particle storage is shared with the cell lists, the kernel and the VTK writers,
//! and its hot loop's bit-for-bit serial = rayon results are tested; moving it to
//! `nalgebra::SVector<f64, D>` was not attempted in the nalgebra change (issue 14, see
//! BENCHMARKS.md) because that is a rewrite of the hot loop for no change in result.

// Index loops over small fixed-size arrays read more clearly than iterator chains here.
#![allow(clippy::needless_range_loop)]

use super::cells::{CellError, CellList};
use super::kernel::WendlandC2;
use crate::geometry::CanalDimensions;
use rayon::prelude::*;
use std::ops::Range;

/// SPH parameters. `Copy`; see each field for its unit and default.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphParams {
    /// Initial particle spacing `dx`, m.
    pub dx_m: f64,
    /// Smoothing length over spacing `h / dx`. Default 1.5: on a lattice the kernel
    /// sums behind the viscous Laplacian are off by about 2 % at 1.3 (a bias that does
    /// not shrink with refinement; measured on the Poiseuille start-up), 0.3 % at 1.5.
    pub h_over_dx: f64,
    /// Reference density `rho0`, kg/m^3. Default 1000 (endolymph).
    pub rho0_kg_m3: f64,
    /// Kinematic viscosity `nu`, m^2/s.
    pub nu_m2_s: f64,
    /// Artificial sound speed `c0`, m/s (about 10x the largest flow speed).
    pub c0_m_s: f64,
    /// Background pressure `p_b`, Pa. Default 0.
    pub background_pressure_pa: f64,
    /// delta-SPH density diffusion coefficient. Default 0.1; 0 switches it off.
    pub density_diffusion: f64,
    /// Regularisation `eta^2 / h^2` of the viscous and diffusive terms' `1 / (r^2 +
    /// eta^2)`. Default 0.01 (Morris et al. 1997); it lowers the effective viscosity
    /// by about `eta^2 / r^2` (1 % at `r = h`), so smaller values are more accurate as
    /// long as no two particles meet.
    pub eta2_over_h2: f64,
    /// Acoustic CFL number. Default 0.25.
    pub cfl: f64,
    /// Largest relative density error `|rho / rho0 - 1|` before the run stops. Default
    /// 0.01.
    pub max_density_error: f64,
    /// Rayon over particles (true) or one thread; results are identical. Default true.
    pub parallel: bool,
    /// Diffuse only the density not in balance with the body force: the delta-SPH term
    /// uses `rho_j - rho_i - rho0 f . (x_j - x_i) / c0^2` with `f` the mean body force of
    /// the pair (the hydrostatic correction of Antuono et al. 2012, Comput. Phys.
    /// Commun. 183:2570, for any body force). Without it, diffusion carries mass down
    /// every pressure gradient a body force holds up, which short-circuits a pressure
    /// jump such as the sealing cupula's. Default false (the analytic validation cases
    /// have no such gradient).
    pub hydrostatic_diffusion: bool,
}

impl SphParams {
    /// Defaults for spacing `dx_m`, viscosity `nu_m2_s` and sound speed `c0_m_s`.
    pub(crate) fn new(dx_m: f64, nu_m2_s: f64, c0_m_s: f64) -> Self {
        SphParams {
            dx_m,
            h_over_dx: 1.5,
            rho0_kg_m3: 1000.0,
            nu_m2_s,
            c0_m_s,
            background_pressure_pa: 0.0,
            density_diffusion: 0.1,
            eta2_over_h2: 1e-4,
            cfl: 0.25,
            max_density_error: 0.01,
            parallel: true,
            hydrostatic_diffusion: false,
        }
    }

    /// Smoothing length `h`, m.
    pub(crate) fn h_m(&self) -> f64 {
        self.h_over_dx * self.dx_m
    }
}

/// Distance from a fluid position to the nearest wall surface, m (for
/// [`NoSlip::Morris`]).
pub(crate) type WallDistance<const D: usize> = dyn Fn(&[f64; D]) -> f64 + Sync + Send;

/// How walls impose no-slip in the viscous term.
pub enum NoSlip<const D: usize> {
    /// Adami et al. (2012): ghost velocity `2 v_w - v~` with `v~` the Shepard-weighted
    /// fluid velocity at the wall particle.
    Adami,
    /// Morris et al. (1997): for a fluid particle at distance `d_i` from the wall surface
    /// and a wall particle at depth `d_w` behind it, the relative velocity is
    /// `beta (v_i - v_w)`, `beta = min(1.5, 1 + d_w / d_i)`: the fluid velocity
    /// extrapolated linearly through the surface.
    Morris {
        /// Depth of each wall particle behind the wall surface, m.
        depth_m: Vec<f64>,
        /// Distance of a fluid position to the wall surface, m.
        distance: Box<WallDistance<D>>,
    },
}

/// The body force per unit mass, m/s^2, at time `t_s`, position `x` and velocity `v`.
pub(crate) type BodyForce<'a, const D: usize> =
    dyn Fn(f64, &[f64; D], &[f64; D]) -> [f64; D] + Sync + 'a;

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum SphError {
    /// The density error exceeded the limit.
    DensityError {
        /// Time at the end of the step, s.
        t_s: f64,
        /// Steps taken, this one included.
        step: usize,
        /// Largest relative density error `|rho / rho0 - 1|` of the step.
        error: f64,
        /// The limit, [`SphParams::max_density_error`].
        limit: f64,
    },
    /// A non-finite value appeared.
    NonFinite {
        /// Time at the end of the failing step, s.
        t_s: f64,
        /// Steps completed before it.
        step: usize,
        /// The particle: a fluid index, or the number of fluid particles plus the wall
        /// index for a rigid body's particle.
        particle: usize,
    },
    /// The time step fell below 1e-12 of the initial one.
    StepCollapsed {
        /// Time when it collapsed, s.
        t_s: f64,
        /// The collapsed step, s.
        dt_s: f64,
    },
    /// The neighbour grid could not be built.
    Cells(CellError),
    /// The set-up cannot run.
    Setup(SetupError),
}

/// Why an SPH set-up cannot run: the solver's particles, parameters or rigid body, or a
/// validation case's geometry. Each message names the values and what to change.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SetupError {
    /// Positions and velocities differ in number.
    #[error("{positions} positions but {velocities} velocities")]
    ParticleCount {
        /// The number of positions.
        positions: usize,
        /// The number of velocities.
        velocities: usize,
    },
    /// A spacing, `h/dx`, density, viscosity or sound speed is not positive.
    #[error("spacing, h/dx, density, viscosity and sound speed must be positive: {0:?}")]
    Params(SphParams),
    /// A rigid body's wall range is empty or outside the wall particles.
    #[error(
        "the rigid body's wall particles {walls:?} must be a non-empty range inside the \
         {n_walls} wall particles; append the body's particles to the walls and pass \
         their range"
    )]
    RigidBodyWalls {
        /// The body's range of wall particles.
        walls: Range<usize>,
        /// The number of wall particles.
        n_walls: usize,
    },
    /// A rigid body's mass is not positive.
    #[error("the rigid body's mass {mass_kg} kg must be positive and finite")]
    RigidBodyMass {
        /// The mass, kg.
        mass_kg: f64,
    },
    /// A rigid body's force, centre or velocity is not finite.
    #[error(
        "the rigid body's force, centre and velocity must be finite: force {force_n:?} N, \
         centre {centre_m:?} m, velocity {v_m_s:?} m/s"
    )]
    RigidBodyNotFinite {
        /// The external force, N (N/m in 2D), one value per axis.
        force_n: Vec<f64>,
        /// The centre, m, one value per axis.
        centre_m: Vec<f64>,
        /// The velocity, m/s, one value per axis.
        v_m_s: Vec<f64>,
    },
    /// The canal's dimensions do not describe a canal with an ampulla.
    #[error(
        "canal dimensions {0:?}: need major radius > ampulla radius >= duct radius > \
         0 and 0 < ampulla length < pi x major radius"
    )]
    CanalDimensions(CanalDimensions),
    /// The particle spacing leaves fewer than 2.5 particles across the canal's duct.
    #[error(
        "spacing {:.4} mm leaves fewer than 2.5 particles across the {:.3} mm duct; \
         use more particles",
        .dx_m * 1e3,
        2e3 * .duct_radius_m
    )]
    CanalTooCoarse {
        /// The spacing, m.
        dx_m: f64,
        /// The duct's radius, m.
        duct_radius_m: f64,
    },
    /// A periodic channel's length is not a whole number of particle spacings.
    #[error("the periodic length {length_m} m is not a multiple of the spacing {dx_m} m")]
    PeriodicLength {
        /// The channel's periodic length, m.
        length_m: f64,
        /// The spacing, m.
        dx_m: f64,
    },
    /// Fewer than 2 particles across the settling sphere's diameter.
    #[error(
        "{n_across} particles across the sphere's diameter: use at least 2 (6 or more \
         for a few per cent)"
    )]
    SphereTooCoarse {
        /// The particles across the diameter.
        n_across: usize,
    },
    /// A settling set-up's sphere radius, tube radius or cap gap is not positive.
    #[error(
        "sphere radius {sphere_radius_m} m, tube radius {tube_radius_m} m and cap gap \
         {cap_gap_m} m must be positive"
    )]
    SettlingSizes {
        /// The sphere's radius, m.
        sphere_radius_m: f64,
        /// The tube's radius, m.
        tube_radius_m: f64,
        /// The gap to the tube's end caps, m.
        cap_gap_m: f64,
    },
    /// The settling sphere is too wide for its tube for Bohlin's wall factor.
    #[error(
        "sphere radius / tube radius = {ratio:.3}: Bohlin's wall factor holds below 0.6; \
         widen the tube"
    )]
    SphereTooWide {
        /// Sphere radius over tube radius.
        ratio: f64,
    },
    /// A settling set-up's densities, viscosity or gravity are not positive, or the
    /// sphere is not denser than the fluid.
    #[error(
        "densities {sphere_density_kg_m3} (sphere) and {fluid_density_kg_m3} (fluid) kg/m^3, \
         viscosity {viscosity_pa_s} Pa s and gravity {gravity_mps2} m/s^2 must be positive, \
         with the sphere denser than the fluid so that it settles"
    )]
    SettlingPhysics {
        /// The sphere's density, kg/m^3.
        sphere_density_kg_m3: f64,
        /// The fluid's density, kg/m^3.
        fluid_density_kg_m3: f64,
        /// The fluid's dynamic viscosity, Pa s.
        viscosity_pa_s: f64,
        /// Gravity, m/s^2.
        gravity_mps2: f64,
    },
    /// A settling set-up's compressibility time or duration is not positive.
    #[error(
        "compressibility time {compressibility} and duration {duration} (viscous times) \
         must be positive"
    )]
    SettlingTimes {
        /// The compressibility time, in viscous times.
        compressibility: f64,
        /// The run's duration, in viscous times.
        duration: f64,
    },
    /// A settling set-up's averaging fraction is outside (0, 0.5].
    #[error(
        "averaging fraction {0} must be in (0, 0.5] (the drift compares the last two \
         windows)"
    )]
    AveragingFraction(f64),
    /// A run length is not positive.
    #[error("run length {0} s must be positive and finite")]
    RunLength(f64),
    /// The settling sphere's rigid body is missing from the solver.
    #[error("the settling sphere is missing")]
    SphereMissing,
}

impl std::fmt::Display for SphError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SphError::DensityError {
                t_s,
                step,
                error,
                limit,
            } => write!(
                f,
                "SPH stopped at t = {t_s:.6} s (step {step}): density error {:.3} % exceeds \
                 {:.3} %; raise the sound speed c0 (compressibility ~ (v/c0)^2), lower the \
                 driving, or refine",
                100.0 * error,
                100.0 * limit
            ),
            SphError::NonFinite {
                t_s,
                step,
                particle,
            } => write!(
                f,
                "SPH stopped at t = {t_s:.6} s (step {step}): particle {particle} has a \
                 non-finite position, velocity or density; the run is unstable (lower the \
                 CFL number or the driving)"
            ),
            SphError::StepCollapsed { t_s, dt_s } => write!(
                f,
                "SPH stopped at t = {t_s:.6} s: the time step collapsed to {dt_s:e} s (an \
                 acceleration blew up)"
            ),
            SphError::Cells(e) => write!(f, "SPH neighbour grid: {e}"),
            SphError::Setup(m) => write!(f, "SPH set-up: {m}"),
        }
    }
}

impl std::error::Error for SphError {}

impl From<CellError> for SphError {
    fn from(e: CellError) -> Self {
        SphError::Cells(e)
    }
}

/// The hydrodynamic load on a [`RigidBody`] at one rate evaluation: the exact negative
/// of what its wall particles exert on the fluid through the pressure and viscous terms
/// (so fluid plus body momentum changes only by the external force).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BodyLoad<const D: usize> {
    /// Force on the body, N (N/m in 2D).
    pub force_n: [f64; D],
    /// Torque about the body's centre, N m (2D: only the `z` component, N m/m). The
    /// pair forces are applied at the body particles' positions.
    pub torque_nm: [f64; 3],
}

/// A rigid body made of a contiguous range of the wall particles, two-way coupled to the
/// fluid: it translates with one velocity (rotation is not integrated; the torque is
/// reported), driven by `external_force_n` and the fluid's [`BodyLoad`]. Its particles
/// are dummy wall particles as in Adami et al. (2012) whose prescribed velocity is the
/// body's; their extrapolated pressure uses the body force minus the body's
/// acceleration, taken from the previous rate evaluation (the pressures are needed to
/// get the load, so the acceleration lags by one evaluation, half a step).
///
/// Time stepping (in [`Sph::step`]) is kick-drift-kick like the fluid's: half kick with
/// the last acceleration, drift of the centre and of every body particle, rates (which
/// set the new load and acceleration), closing half kick.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct RigidBody<const D: usize> {
    /// Its particles, indices into [`Sph::wall_x`].
    pub walls: Range<usize>,
    /// Mass, kg (per metre in 2D). In a reduced-gravity set-up (no gravity on the
    /// fluid) this is still the full mass `rho_p V`: the fluid's inertia is in the fluid.
    pub mass_kg: f64,
    /// External force, N (N/m in 2D), e.g. the submerged weight `(rho_p - rho_f) V g`.
    pub external_force_n: [f64; D],
    /// Centre (reference point of the torque), m; moves with the body.
    pub centre_m: [f64; D],
    /// Velocity, m/s.
    pub v_m_s: [f64; D],
    /// Acceleration at the last rate evaluation, m/s^2.
    pub a_mps2: [f64; D],
    /// Hydrodynamic load at the last rate evaluation.
    pub load: BodyLoad<D>,
}

impl<const D: usize> RigidBody<D> {
    /// A body of wall particles `walls` at rest, centre `centre_m`, mass `mass_kg`,
    /// external force `external_force_n`.
    pub(crate) fn at_rest(
        walls: Range<usize>,
        mass_kg: f64,
        external_force_n: [f64; D],
        centre_m: [f64; D],
    ) -> Self {
        RigidBody {
            walls,
            mass_kg,
            external_force_n,
            centre_m,
            v_m_s: [0.0; D],
            a_mps2: [0.0; D],
            load: BodyLoad {
                force_n: [0.0; D],
                torque_nm: [0.0; 3],
            },
        }
    }
}

/// Run counters.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SphStats {
    /// Time steps taken.
    pub steps: usize,
    /// Largest relative density error seen, `|rho / rho0 - 1|`.
    pub max_density_error: f64,
    /// Last time step, s.
    pub dt_s: f64,
}

/// A weakly compressible SPH fluid with dummy-particle walls, fixed or moving at
/// prescribed velocities, and optionally one rigid body made of some of them.
pub struct Sph<const D: usize> {
    /// Spacing, smoothing length, fluid, sound speed and limits of the run.
    pub params: SphParams,
    kernel: WendlandC2<D>,
    /// Fluid positions, m.
    pub x: Vec<[f64; D]>,
    /// Fluid velocities, m/s.
    pub v: Vec<[f64; D]>,
    /// Fluid densities, kg/m^3.
    pub rho: Vec<f64>,
    /// Wall particle positions, m (fixed).
    pub wall_x: Vec<[f64; D]>,
    /// Prescribed wall velocities, m/s (zero for walls at rest in the frame).
    pub wall_v: Vec<[f64; D]>,
    /// No-slip treatment in the viscous term. Default [`NoSlip::Adami`].
    pub no_slip: NoSlip<D>,
    wall_p: Vec<f64>,
    wall_rho: Vec<f64>,
    wall_ghost_v: Vec<[f64; D]>,
    a: Vec<[f64; D]>,
    drho: Vec<f64>,
    all_x: Vec<[f64; D]>,
    cells: CellList<D>,
    /// The fluid particles alone, for the walls' sums (a wall needs only its fluid
    /// neighbours; near a wall two thirds of the neighbours are walls).
    fluid_cells: CellList<D>,
    /// Particle mass `rho0 dx^D`, kg (per metre in 2D).
    pub mass: f64,
    /// Time, s.
    pub t_s: f64,
    /// Counters of the run so far.
    pub stats: SphStats,
    rates_fresh: bool,
    rigid: Option<RigidBody<D>>,
}

/// `r x f` with `D = 2` vectors embedded in the `x-y` plane.
#[inline]
fn cross<const D: usize>(r: &[f64; D], f: &[f64; D]) -> [f64; 3] {
    let g = |v: &[f64; D], k: usize| if k < D { v[k] } else { 0.0 };
    let (r0, r1, r2) = (g(r, 0), g(r, 1), g(r, 2));
    let (f0, f1, f2) = (g(f, 0), g(f, 1), g(f, 2));
    [r1 * f2 - r2 * f1, r2 * f0 - r0 * f2, r0 * f1 - r1 * f0]
}

/// The linear equation of state `p = c0^2 (rho - rho0) + p_b`, Pa.
#[inline]
fn eos(p: &SphParams, rho: f64) -> f64 {
    p.c0_m_s * p.c0_m_s * (rho - p.rho0_kg_m3) + p.background_pressure_pa
}

/// What one fluid particle's neighbour sums give: `dv/dt`, `drho/dt`, and the force and
/// torque it exerts on the rigid body.
type FluidRates<const D: usize> = ([f64; D], f64, [f64; D], [f64; 3]);

#[inline]
fn dot<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    (0..D).map(|k| a[k] * b[k]).sum()
}

impl<const D: usize> Sph<D> {
    /// A fluid of particles `x` (velocities `v`) in the box `[lo, hi]` (periodic axes
    /// as given), with walls `wall_x` at rest.
    pub(crate) fn new(
        params: SphParams,
        x: Vec<[f64; D]>,
        v: Vec<[f64; D]>,
        wall_x: Vec<[f64; D]>,
        lo: [f64; D],
        hi: [f64; D],
        periodic: [bool; D],
    ) -> Result<Self, SphError> {
        if x.len() != v.len() {
            return Err(SphError::Setup(SetupError::ParticleCount {
                positions: x.len(),
                velocities: v.len(),
            }));
        }
        let p = &params;
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !(ok(p.dx_m) && ok(p.h_over_dx) && ok(p.rho0_kg_m3) && ok(p.nu_m2_s) && ok(p.c0_m_s)) {
            return Err(SphError::Setup(SetupError::Params(*p)));
        }
        let kernel = WendlandC2::<D>::new(p.h_m());
        let cells = CellList::new(lo, hi, kernel.support(), periodic)?;
        let n = x.len();
        let nw = wall_x.len();
        Ok(Sph {
            mass: p.rho0_kg_m3 * p.dx_m.powi(D as i32),
            params,
            kernel,
            rho: vec![p.rho0_kg_m3; n],
            x,
            v,
            wall_v: vec![[0.0; D]; nw],
            no_slip: NoSlip::Adami,
            wall_p: vec![0.0; nw],
            wall_rho: vec![p.rho0_kg_m3; nw],
            wall_ghost_v: vec![[0.0; D]; nw],
            wall_x,
            a: vec![[0.0; D]; n],
            drho: vec![0.0; n],
            all_x: Vec::new(),
            fluid_cells: cells.clone(),
            cells,
            t_s: 0.0,
            stats: SphStats::default(),
            rates_fresh: false,
            rigid: None,
        })
    }

    /// Makes wall particles `body.walls` a moving rigid body (replacing any earlier one):
    /// their prescribed velocity becomes the body's. Errors if the range is empty or
    /// outside the walls, or the mass is not positive and finite.
    pub(crate) fn set_rigid_body(&mut self, body: RigidBody<D>) -> Result<(), SphError> {
        let nw = self.wall_x.len();
        if body.walls.is_empty() || body.walls.end > nw {
            return Err(SphError::Setup(SetupError::RigidBodyWalls {
                walls: body.walls,
                n_walls: nw,
            }));
        }
        if !(body.mass_kg.is_finite() && body.mass_kg > 0.0) {
            return Err(SphError::Setup(SetupError::RigidBodyMass {
                mass_kg: body.mass_kg,
            }));
        }
        let finite = |v: &[f64; D]| v.iter().all(|c| c.is_finite());
        if !(finite(&body.external_force_n) && finite(&body.centre_m) && finite(&body.v_m_s)) {
            return Err(SphError::Setup(SetupError::RigidBodyNotFinite {
                force_n: body.external_force_n.to_vec(),
                centre_m: body.centre_m.to_vec(),
                v_m_s: body.v_m_s.to_vec(),
            }));
        }
        for w in body.walls.clone() {
            self.wall_v[w] = body.v_m_s;
        }
        self.rigid = Some(body);
        self.rates_fresh = false;
        Ok(())
    }

    /// The rigid body, if any.
    pub(crate) fn rigid_body(&self) -> Option<&RigidBody<D>> {
        self.rigid.as_ref()
    }

    /// Number of fluid particles.
    pub fn n_fluid(&self) -> usize {
        self.x.len()
    }

    /// Fluid pressure of particle `i`, Pa.
    pub fn pressure(&self, i: usize) -> f64 {
        self.eos(self.rho[i])
    }

    /// Extrapolated pressure of wall particle `w` at the last rate evaluation, Pa.
    pub fn wall_pressure(&self, w: usize) -> f64 {
        self.wall_p[w]
    }

    #[inline]
    fn eos(&self, rho: f64) -> f64 {
        eos(&self.params, rho)
    }

    /// Rates `dv/dt`, `drho/dt` at the current state and time `t_s`, and the load on the
    /// rigid body (zero without one), which also sets the body's load and acceleration.
    /// The load is summed per fluid particle (its interactions with the body's particles,
    /// in neighbour order) and then over the fluid particles in index order, so it is the
    /// same in the parallel and serial modes.
    pub(crate) fn rates(&mut self, body: &BodyForce<'_, D>) -> Result<BodyLoad<D>, SphError> {
        self.bin_particles();
        self.extrapolate_walls(body);
        let per_fluid = self.fluid_interactions(body);
        let load = self.store_rates(per_fluid);
        self.rates_fresh = true;
        Ok(load)
    }

    /// Bins fluid and wall particles (and the fluid alone) into the cell lists.
    fn bin_particles(&mut self) {
        self.all_x.clear();
        self.all_x.extend_from_slice(&self.x);
        self.all_x.extend_from_slice(&self.wall_x);
        self.cells.build(&self.all_x);
        self.fluid_cells.build(&self.x);
    }

    /// The walls' pressure, density and ghost velocity from the fluid around them.
    fn extrapolate_walls(&mut self, body: &BodyForce<'_, D>) {
        let t = self.t_s;
        let support = self.kernel.support();
        let kernel = &self.kernel;
        let (x, v, rho) = (&self.x, &self.v, &self.rho);
        let params = self.params;
        let c2 = params.c0_m_s * params.c0_m_s;
        let eos = |r: f64| eos(&params, r);
        // Walls (Adami 2012, eqs. 22-28): Shepard-weighted fluid pressure plus the
        // hydrostatic term of the body force minus the wall's acceleration (zero for the
        // fixed walls; the rigid body's from the last evaluation); no-slip ghost velocity
        // 2 v_w - v~.
        let wall_x = &self.wall_x;
        let wall_v = &self.wall_v;
        let fluid_cells = &self.fluid_cells;
        let (rigid_walls, rigid_a) = match &self.rigid {
            Some(b) => (b.walls.clone(), b.a_mps2),
            None => (0..0, [0.0; D]),
        };
        let wall = |w: usize| -> (f64, f64, [f64; D]) {
            let xw = &wall_x[w];
            let mut g = body(t, xw, &wall_v[w]);
            if rigid_walls.contains(&w) {
                for k in 0..D {
                    g[k] -= rigid_a[k];
                }
            }
            let (mut sw, mut sp, mut sr) = (0.0, 0.0, [0.0; D]);
            let mut sv = [0.0; D];
            // The fluid particles in the same cells and order as in the full list.
            fluid_cells.for_each_neighbour(xw, x, support, |j, d, r| {
                let wgt = kernel.w(r);
                sw += wgt;
                sp += eos(rho[j]) * wgt;
                for k in 0..D {
                    sr[k] += rho[j] * d[k] * wgt;
                    sv[k] += v[j][k] * wgt;
                }
            });
            if sw <= 0.0 {
                return (params.background_pressure_pa, params.rho0_kg_m3, wall_v[w]);
            }
            let p = (sp + dot(&g, &sr)) / sw;
            let rho_w = params.rho0_kg_m3 + (p - params.background_pressure_pa) / c2;
            let mut gv = [0.0; D];
            for k in 0..D {
                gv[k] = 2.0 * wall_v[w][k] - sv[k] / sw;
            }
            (p, rho_w, gv)
        };
        let nw = wall_x.len();
        let wall_state: Vec<(f64, f64, [f64; D])> = if params.parallel {
            (0..nw).into_par_iter().map(wall).collect()
        } else {
            (0..nw).map(wall).collect()
        };
        for (w, (p, r, gv)) in wall_state.into_iter().enumerate() {
            self.wall_p[w] = p;
            self.wall_rho[w] = r;
            self.wall_ghost_v[w] = gv;
        }
    }

    /// Per fluid particle: `dv/dt`, `drho/dt`, and the force and torque it exerts on the
    /// rigid body, from its neighbours (fluid and walls) in the cell list's order.
    fn fluid_interactions(&self, body: &BodyForce<'_, D>) -> Vec<FluidRates<D>> {
        let nf = self.x.len();
        let t = self.t_s;
        let support = self.kernel.support();
        let (kernel, cells) = (&self.kernel, &self.cells);
        let (x, v, rho) = (&self.x, &self.v, &self.rho);
        let params = self.params;
        let c2 = params.c0_m_s * params.c0_m_s;
        let eos = |r: f64| eos(&params, r);
        let all_x = &self.all_x;
        let (wall_x, wall_v) = (&self.wall_x, &self.wall_v);
        let (rigid_walls, rigid_c) = match &self.rigid {
            Some(b) => (b.walls.clone(), b.centre_m),
            None => (0..0, [0.0; D]),
        };
        let (wall_p, wall_rho, wall_ghost_v) = (&self.wall_p, &self.wall_rho, &self.wall_ghost_v);
        let m = self.mass;
        let h = kernel.h();
        let eta2 = params.eta2_over_h2 * h * h;
        let nu4 = 4.0 * params.nu_m2_s;
        let diff = params.density_diffusion * h * params.c0_m_s;
        let no_slip = &self.no_slip;
        let force_of = |i: usize| body(t, &x[i], &v[i]);
        let forces: Vec<[f64; D]> = if params.parallel {
            (0..nf).into_par_iter().map(force_of).collect()
        } else {
            (0..nf).map(force_of).collect()
        };
        let forces = &forces;
        let hydro = if params.hydrostatic_diffusion {
            0.5 * params.rho0_kg_m3 / c2
        } else {
            0.0
        };
        // Per fluid particle: dv/dt, drho/dt, and the force and torque it exerts on the
        // rigid body (minus its mass times its acceleration due to the body's particles).
        let fluid = |i: usize| -> ([f64; D], f64, [f64; D], [f64; 3]) {
            let (xi, vi, ri) = (&x[i], &v[i], rho[i]);
            let d_i = match no_slip {
                NoSlip::Morris { distance, .. } => distance(xi),
                NoSlip::Adami => 0.0,
            };
            let pi = eos(ri);
            let mut a = forces[i];
            let mut dr = 0.0;
            let mut on_body = [0.0; D];
            let mut torque = [0.0; 3];
            cells.for_each_neighbour(xi, all_x, support, |j, d, r| {
                if j == i {
                    return;
                }
                let f = kernel.grad_factor(r);
                let (vj_cont, vj_visc, rj, pj) = if j < nf {
                    (v[j], v[j], rho[j], eos(rho[j]))
                } else {
                    let w = j - nf;
                    (wall_v[w], wall_ghost_v[w], wall_rho[w], wall_p[w])
                };
                let mut vij = [0.0; D];
                for k in 0..D {
                    vij[k] = vi[k] - vj_cont[k];
                }
                // grad_i W = f d
                dr += m * f * dot(&vij, &d);
                if j < nf && diff > 0.0 {
                    // delta-SPH: 2 (rho_j - rho_i) (x_j - x_i) . grad_i W / r^2 V_j, less the
                    // hydrostatic part rho0 f . (x_j - x_i) / c0^2 (d = x_i - x_j).
                    let drho_ji = if hydro > 0.0 {
                        let fm: [f64; D] = std::array::from_fn(|k| forces[i][k] + forces[j][k]);
                        rj - ri + hydro * dot(&fm, &d)
                    } else {
                        rj - ri
                    };
                    dr += diff * 2.0 * drho_ji * (-f) * r * r / (r * r + eta2) * m / rj;
                }
                let pterm = -m * (pi + pj) / (ri * rj) * f;
                let vterm = m * nu4 * f * r * r / ((ri + rj) * (r * r + eta2));
                let vrel: [f64; D] = match no_slip {
                    NoSlip::Morris { depth_m, .. } if j >= nf => {
                        let beta = if d_i > 0.0 {
                            (1.0 + depth_m[j - nf] / d_i).min(1.5)
                        } else {
                            1.5
                        };
                        std::array::from_fn(|k| beta * vij[k])
                    }
                    _ => std::array::from_fn(|k| vi[k] - vj_visc[k]),
                };
                let mut da = [0.0; D];
                for k in 0..D {
                    da[k] = pterm * d[k] + vterm * vrel[k];
                    a[k] += da[k];
                }
                if j >= nf && rigid_walls.contains(&(j - nf)) {
                    // Newton's third law: the body particle feels -m da.
                    let f: [f64; D] = std::array::from_fn(|k| -m * da[k]);
                    let arm = cells.delta(&wall_x[j - nf], &rigid_c);
                    let tq = cross(&arm, &f);
                    for k in 0..D {
                        on_body[k] += f[k];
                    }
                    for k in 0..3 {
                        torque[k] += tq[k];
                    }
                }
            });
            (a, dr, on_body, torque)
        };
        if params.parallel {
            (0..nf).into_par_iter().map(fluid).collect()
        } else {
            (0..nf).map(fluid).collect()
        }
    }

    /// Stores the rates and sums the load on the rigid body (in fluid index order),
    /// setting the body's load and acceleration.
    fn store_rates(&mut self, per_fluid: Vec<FluidRates<D>>) -> BodyLoad<D> {
        let mut load = BodyLoad {
            force_n: [0.0; D],
            torque_nm: [0.0; 3],
        };
        for (i, (a, d, f, tq)) in per_fluid.into_iter().enumerate() {
            self.a[i] = a;
            self.drho[i] = d;
            for k in 0..D {
                load.force_n[k] += f[k];
            }
            for k in 0..3 {
                load.torque_nm[k] += tq[k];
            }
        }
        if let Some(b) = &mut self.rigid {
            b.load = load;
            for k in 0..D {
                b.a_mps2[k] = (b.external_force_n[k] + load.force_n[k]) / b.mass_kg;
            }
        }
        load
    }

    /// The adaptive time step for the current state and rates, s.
    pub fn time_step(&self) -> f64 {
        let p = &self.params;
        let h = self.kernel.h();
        let vmax = self.v.iter().map(|v| dot(v, v)).fold(0.0, f64::max).sqrt();
        let amax = self.a.iter().map(|a| dot(a, a)).fold(0.0, f64::max).sqrt();
        let mut dt = p.cfl * h / (p.c0_m_s + vmax);
        dt = dt.min(0.125 * h * h / p.nu_m2_s);
        if amax > 0.0 {
            dt = dt.min(0.25 * (h / amax).sqrt());
        }
        dt
    }

    /// Advances by one adaptive step no longer than `max_dt_s`; returns the step taken.
    /// A rigid body moves with the fluid (see `RigidBody`); if its velocity or centre
    /// turns non-finite, the error names particle `n_fluid() + walls.start`.
    pub fn step(&mut self, body: &BodyForce<'_, D>, max_dt_s: f64) -> Result<f64, SphError> {
        if !self.rates_fresh {
            self.rates(body)?;
        }
        let dt = self.time_step().min(max_dt_s);
        if dt.is_nan() || dt <= 0.0 || !dt.is_finite() {
            return Err(SphError::StepCollapsed {
                t_s: self.t_s,
                dt_s: dt,
            });
        }
        let half = 0.5 * dt;
        for i in 0..self.x.len() {
            for k in 0..D {
                self.v[i][k] += half * self.a[i][k];
                self.x[i][k] += dt * self.v[i][k];
            }
            self.cells.wrap(&mut self.x[i]);
            self.rho[i] += half * self.drho[i];
        }
        if let Some(b) = &mut self.rigid {
            let mut shift = [0.0; D];
            for k in 0..D {
                b.v_m_s[k] += half * b.a_mps2[k];
                shift[k] = dt * b.v_m_s[k];
                b.centre_m[k] += shift[k];
            }
            for w in b.walls.clone() {
                for k in 0..D {
                    self.wall_x[w][k] += shift[k];
                }
                self.cells.wrap(&mut self.wall_x[w]);
                self.wall_v[w] = b.v_m_s;
            }
        }
        self.t_s += dt;
        self.rates(body)?;
        if let Some(b) = &mut self.rigid {
            for k in 0..D {
                b.v_m_s[k] += half * b.a_mps2[k];
            }
            if b.v_m_s
                .iter()
                .chain(b.centre_m.iter())
                .any(|c| !c.is_finite())
            {
                return Err(SphError::NonFinite {
                    t_s: self.t_s,
                    step: self.stats.steps,
                    particle: self.x.len() + b.walls.start,
                });
            }
            // The body's particles show the end-of-step velocity; the next step's rates
            // see the next half-step velocity, as the fluid's do.
            for w in b.walls.clone() {
                self.wall_v[w] = b.v_m_s;
            }
        }
        let mut err: f64 = 0.0;
        let rho0 = self.params.rho0_kg_m3;
        for i in 0..self.x.len() {
            for k in 0..D {
                self.v[i][k] += half * self.a[i][k];
            }
            self.rho[i] += half * self.drho[i];
            let bad = !self.rho[i].is_finite()
                || self.v[i]
                    .iter()
                    .chain(self.x[i].iter())
                    .any(|c| !c.is_finite());
            if bad {
                return Err(SphError::NonFinite {
                    t_s: self.t_s,
                    step: self.stats.steps,
                    particle: i,
                });
            }
            err = err.max((self.rho[i] / rho0 - 1.0).abs());
        }
        self.stats.steps += 1;
        self.stats.dt_s = dt;
        self.stats.max_density_error = self.stats.max_density_error.max(err);
        if err > self.params.max_density_error {
            return Err(SphError::DensityError {
                t_s: self.t_s,
                step: self.stats.steps,
                error: err,
                limit: self.params.max_density_error,
            });
        }
        // The rates were evaluated with the half-step velocities; the next step's first
        // half kick uses them (kick-drift-kick with one evaluation per step).
        Ok(dt)
    }

    /// Runs to `t_end_s`, calling `each(&self)` after every step.
    pub fn run_until(
        &mut self,
        body: &BodyForce<'_, D>,
        t_end_s: f64,
        mut each: impl FnMut(&Self),
    ) -> Result<(), SphError> {
        let dt0 = self.time_step().max(1e-300);
        while self.t_s < t_end_s * (1.0 - 1e-12) {
            let dt = self.step(body, t_end_s - self.t_s)?;
            if dt < 1e-12 * dt0 && self.t_s < t_end_s * (1.0 - 1e-9) {
                return Err(SphError::StepCollapsed {
                    t_s: self.t_s,
                    dt_s: dt,
                });
            }
            each(self);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_up_errors_name_the_values() {
        let params = SphParams::new(1e-3, 1e-6, 1.0);
        let new = |x: Vec<[f64; 2]>, v: Vec<[f64; 2]>, p: SphParams| {
            Sph::new(p, x, v, Vec::new(), [0.0; 2], [1e-2; 2], [true; 2])
                .err()
                .unwrap()
        };
        let e = new(vec![[1e-3; 2]; 2], vec![[0.0; 2]], params);
        assert_eq!(
            e,
            SphError::Setup(SetupError::ParticleCount {
                positions: 2,
                velocities: 1
            })
        );
        assert_eq!(e.to_string(), "SPH set-up: 2 positions but 1 velocities");
        let bad = SphParams {
            c0_m_s: 0.0,
            ..params
        };
        let e = new(vec![[1e-3; 2]], vec![[0.0; 2]], bad);
        assert_eq!(
            e.to_string(),
            format!(
                "SPH set-up: spacing, h/dx, density, viscosity and sound speed must be \
                 positive: {bad:?}"
            )
        );
        let e = SphError::Setup(SetupError::CanalTooCoarse {
            dx_m: 0.2e-3,
            duct_radius_m: 0.16e-3,
        });
        assert_eq!(
            e.to_string(),
            "SPH set-up: spacing 0.2000 mm leaves fewer than 2.5 particles across the 0.320 \
             mm duct; use more particles"
        );
    }
}
