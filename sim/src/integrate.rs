//! Time integrators for a linear second-order system `m x'' + r x' + k x = u(t)`, the
//! form of the lumped cupula-endolymph model ([`crate::cupula`]).
//!
//! As a first-order system the state is `[x, x']` and
//!
//! ```text
//! [x, x']' = A [x, x'] + [0, u(t) / m],   A = [[0, 1], [-k/m, -r/m]].
//! ```
//!
//! The cupula's two eigenvalues differ by a factor `T_l / T_s ~ 1e3` (1e5 and more for
//! extreme parameters): the system is stiff, and an explicit method at the 200 Hz input
//! rate sits near its stability limit. Three methods, chosen with [`IntegratorKind`]:
//!
//! | method | order | stability | cost per step |
//! |---|---|---|---|
//! | `Exponential` (default) | 2 (exact for input linear over the step) | L-stable | a few `exp` |
//! | `TrBdf2` | 2 | L-stable | two 2x2 solves |
//! | `Rk4` | 4 | explicit: `dt <= 2.785 / abs(lambda_fast)` | four derivatives |
//!
//! Every method sees the input only through `u(t)` inside `[t, t + dt]`: put the
//! breakpoints of a piecewise input (a ramp's end, a step) on step boundaries and pass
//! the one-sided closure, as `integrate` does for one segment.
//!
//! A step that leaves a state which is not finite, or larger than anything the physics
//! allows, is caught by `check_step`; `integrate` turns that into an
//! `InstabilityError` that names the time, the step and the method's stability limit.

use std::fmt;

/// `m x'' + r x' + k x = u(t)`: inertance `m`, damping `r`, stiffness `k` (for the
/// cupula: Pa s^2/m^3, Pa s/m^3, Pa/m^3 with `x` a volume in m^3 and `u` a pressure in
/// Pa; any consistent units work).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrderSystem {
    /// Inertance `m`, multiplying `x''` (cupula: Pa s^2/m^3).
    pub m: f64,
    /// Damping `r`, multiplying `x'` (cupula: Pa s/m^3).
    pub r: f64,
    /// Stiffness `k`, multiplying `x` (cupula: Pa/m^3).
    pub k: f64,
}

/// `[x, x']`.
pub(crate) type State2 = [f64; 2];

/// The eigenvalues of `A` (roots of `m lambda^2 + r lambda + k = 0`), 1/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Eigenvalues {
    /// Two real eigenvalues; `slow` has the smaller magnitude.
    Real { slow: f64, fast: f64 },
    /// A complex-conjugate pair `re +- i im`, `im > 0` (underdamped).
    Complex { re: f64, im: f64 },
}

impl SecondOrderSystem {
    /// `r / m`, 1/s (for the cupula `1 / T_s`).
    pub(crate) fn damping_rate(&self) -> f64 {
        self.r / self.m
    }

    /// `k / m`, 1/s^2 (for the cupula `1 / (T_s T_l)`).
    pub(crate) fn stiffness_rate(&self) -> f64 {
        self.k / self.m
    }

    /// `d/dt [x, x']` for input `u`.
    pub(crate) fn derivative(&self, x: State2, u: f64) -> State2 {
        [x[1], (u - self.r * x[1] - self.k * x[0]) / self.m]
    }

    /// The eigenvalues, computed without cancellation: the larger root from the
    /// quadratic formula with the sign that adds, the smaller one as `(k/m) / fast`.
    pub(crate) fn eigenvalues(&self) -> Eigenvalues {
        let (b, c) = (self.damping_rate(), self.stiffness_rate());
        let s = -0.5 * b;
        let disc = s * s - c;
        if disc >= 0.0 {
            let fast = s + disc.sqrt().copysign(if s == 0.0 { 1.0 } else { s });
            let slow = if fast == 0.0 { 0.0 } else { c / fast };
            Eigenvalues::Real { slow, fast }
        } else {
            Eigenvalues::Complex {
                re: s,
                im: (-disc).sqrt(),
            }
        }
    }
}

/// A one-step method for [`SecondOrderSystem`].
pub(crate) trait Integrator: Send + Sync {
    fn name(&self) -> &'static str;
    /// Order of accuracy for smooth inputs (what the convergence tests measure).
    #[cfg(test)]
    fn order(&self) -> u32;
    /// Advance from t to t + dt; u(t) is the input as a function of time.
    fn step(
        &self,
        sys: &SecondOrderSystem,
        x: State2,
        t: f64,
        dt: f64,
        u: &dyn Fn(f64) -> f64,
    ) -> State2;
    /// Largest stable step for this system for explicit methods (None for L-stable
    /// ones, and when no eigenvalue decays).
    fn max_stable_dt(&self, sys: &SecondOrderSystem) -> Option<f64>;
}

/// Which integrator a run uses (`integrator = "exponential" | "tr-bdf2" | "rk4"`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// `Exponential` (the default): exact over each step for input linear in time;
    /// L-stable.
    #[default]
    Exponential,
    /// `TrBdf2`: second order, L-stable.
    TrBdf2,
    /// `Rk4`: classical fourth order, explicit.
    Rk4,
}

impl IntegratorKind {
    /// Every method, default first.
    pub const ALL: [IntegratorKind; 3] = [
        IntegratorKind::Exponential,
        IntegratorKind::TrBdf2,
        IntegratorKind::Rk4,
    ];

    pub(crate) fn build(self) -> Box<dyn Integrator> {
        match self {
            IntegratorKind::Exponential => Box::new(Exponential),
            IntegratorKind::TrBdf2 => Box::new(TrBdf2),
            IntegratorKind::Rk4 => Box::new(Rk4),
        }
    }

    /// The name used in files and on the command line (as serde spells it).
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::Exponential => "exponential",
            IntegratorKind::TrBdf2 => "tr-bdf2",
            IntegratorKind::Rk4 => "rk4",
        }
    }
}

impl fmt::Display for IntegratorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An integrator name that is not one of [`IntegratorKind::ALL`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown integrator \"{0}\": use one of exponential (default, L-stable), tr-bdf2 (L-stable) or rk4 (explicit)")]
pub struct UnknownIntegrator(pub String);

impl std::str::FromStr for IntegratorKind {
    type Err = UnknownIntegrator;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        IntegratorKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownIntegrator(s.to_string()))
    }
}

// ---------------------------------------------------------------------------------
// Classical Runge-Kutta
// ---------------------------------------------------------------------------------

/// Classical fourth-order Runge-Kutta (Kutta 1901; Hairer, Norsett & Wanner, Solving
/// ODEs I, 2nd ed., 1993, sec. II.1). Explicit: stable for `dt lambda` inside the RK4
/// region, `|lambda dt| <= 2.785` on the negative real axis, so for the cupula
/// `dt <= 2.785 T_s` (10.5 ms at T_s = 3.76 ms).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Rk4;

impl Integrator for Rk4 {
    fn name(&self) -> &'static str {
        "rk4"
    }
    #[cfg(test)]
    fn order(&self) -> u32 {
        4
    }
    fn step(
        &self,
        sys: &SecondOrderSystem,
        x: State2,
        t: f64,
        dt: f64,
        u: &dyn Fn(f64) -> f64,
    ) -> State2 {
        let (u0, um, u1) = (u(t), u(t + 0.5 * dt), u(t + dt));
        let k1 = sys.derivative(x, u0);
        let k2 = sys.derivative(axpy(x, 0.5 * dt, k1), um);
        let k3 = sys.derivative(axpy(x, 0.5 * dt, k2), um);
        let k4 = sys.derivative(axpy(x, dt, k3), u1);
        let w = dt / 6.0;
        [
            x[0] + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            x[1] + w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
        ]
    }
    fn max_stable_dt(&self, sys: &SecondOrderSystem) -> Option<f64> {
        let lambdas: Vec<C> = match sys.eigenvalues() {
            Eigenvalues::Real { slow, fast } => vec![C::new(slow, 0.0), C::new(fast, 0.0)],
            Eigenvalues::Complex { re, im } => vec![C::new(re, im)],
        };
        lambdas
            .into_iter()
            .filter(|l| l.re <= 0.0 && l.abs() > 0.0)
            .map(|l| rk4_stability_radius(l.im.atan2(l.re)) / l.abs())
            .reduce(f64::min)
    }
}

/// Distance from 0 to the edge of the RK4 stability region along the ray at angle
/// `theta` (rad, measured from the positive real axis; pi = negative real axis), by
/// bisection of `|R(r e^{i theta})| = 1` on (0, 4).
fn rk4_stability_radius(theta: f64) -> f64 {
    let amplification = |r: f64| {
        let z = C::new(r * theta.cos(), r * theta.sin());
        // 1 + z (1 + z/2 (1 + z/3 (1 + z/4)))
        let mut p = C::new(1.0, 0.0);
        for n in [4.0, 3.0, 2.0, 1.0] {
            p = C::new(1.0, 0.0).add(z.mul(p).scale(1.0 / n));
        }
        p.abs()
    };
    let (mut lo, mut hi) = (0.0, 4.0);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if amplification(mid) <= 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

// ---------------------------------------------------------------------------------
// Exponential integrator
// ---------------------------------------------------------------------------------

/// Exponential integrator of second order (exponential time differencing, ETD2;
/// Cox & Matthews 2002, J Comput Phys 176:430; Hochbruck & Ostermann 2010, Acta
/// Numerica 19:209, sec. 2): with `Z = A dt`, `b = [0, 1/m]`,
///
/// ```text
/// x1 = e^Z x0 + dt phi1(Z) b u0 + dt phi2(Z) b (u1 - u0),
/// phi1(z) = (e^z - 1) / z,  phi2(z) = (e^z - 1 - z) / z^2,
/// ```
///
/// the exact solution over the step for an input linear in time between `u0 = u(t)`
/// and `u1 = u(t + dt)`: exact for piecewise-linear input with breakpoints on step
/// boundaries, second order for smooth input, L-stable, and exact for the free
/// response at any `dt`.
///
/// The 2x2 matrix functions come from the two eigenvalues `mu1, mu2` of `Z`
/// (Sylvester/Lagrange interpolation in Newton form, Higham 2008, Functions of
/// Matrices, sec. 1.2): by Cayley-Hamilton `f(Z) = (f(mu1) + f(mu2))/2 I +
/// f[mu1, mu2] (Z - tr(Z)/2 I)`, with `f[., .]` the divided difference. Each entry is
/// evaluated without cancellation in every regime:
/// - spectral radius < 1 (small steps, near-repeated or complex eigenvalues there):
///   power series in the trace and determinant of `Z` only (complete homogeneous and
///   power-sum symmetric polynomials), so repeated eigenvalues need no special case;
/// - otherwise, real eigenvalues (however close or far apart; ratios of 1e5 and more
///   are routine): `exp[mu_s, mu_l] = e^{max} phi1(min - max)` and the recursions
///   `phi_k[mu_s, mu_l] = (phi_{k-1}[mu_s, mu_l] - phi_k(mu_s)) / mu_l` over the
///   node sets `{0.., mu_s, mu_l}` whose outer nodes are `0` and the larger-magnitude
///   eigenvalue `mu_l` (no division by `mu1 - mu2`: this is the formula for
///   (near-)repeated eigenvalues);
/// - otherwise, a complex pair: the same recursions in complex arithmetic.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Exponential;

impl Integrator for Exponential {
    fn name(&self) -> &'static str {
        "exponential"
    }
    #[cfg(test)]
    fn order(&self) -> u32 {
        2
    }
    fn step(
        &self,
        sys: &SecondOrderSystem,
        x: State2,
        t: f64,
        dt: f64,
        u: &dyn Fn(f64) -> f64,
    ) -> State2 {
        let p = PhiStep::new(sys, dt);
        let g0 = u(t) / sys.m;
        let dg = u(t + dt) / sys.m - g0;
        p.apply(x, g0, dg)
    }
    fn max_stable_dt(&self, _sys: &SecondOrderSystem) -> Option<f64> {
        None
    }
}

/// The matrices of one exponential step, `e^Z` and the second columns of
/// `dt phi1(Z)`, `dt phi2(Z)` (the input enters through `b = [0, 1/m]`).
#[derive(Clone, Copy, Debug)]
struct PhiStep {
    e: [[f64; 2]; 2],
    phi1_b: [f64; 2],
    phi2_b: [f64; 2],
}

impl PhiStep {
    fn new(sys: &SecondOrderSystem, dt: f64) -> Self {
        let (b, c) = (sys.damping_rate(), sys.stiffness_rate());
        let co = phi_coefficients(-b * dt, c * dt * dt);
        // Z - tr(Z)/2 I = [[-sigma, dt], [-c dt, sigma]], sigma = tr(Z)/2 = -b dt / 2.
        // Entries on the (1, 1) diagonal use (z f)[mu1, mu2] instead of
        // alpha + sigma beta: (z e^z)[.] = gamma0, (z phi1)[.] = exp[.] = beta0 and
        // (z phi2)[.] = phi1[.] = beta1 (from z phi_k = phi_{k-1} - 1/(k-1)!).
        let sigma = -0.5 * b * dt;
        let [b0, b1, b2] = co.beta;
        PhiStep {
            e: [[co.alpha0 - sigma * b0, dt * b0], [-c * dt * b0, co.gamma0]],
            phi1_b: [dt * dt * b1, dt * b0],
            phi2_b: [dt * dt * b2, dt * b1],
        }
    }

    /// `x1` for input (divided by m) `g0` at the start and `g0 + dg` at the end.
    fn apply(&self, x: State2, g0: f64, dg: f64) -> State2 {
        let e = &self.e;
        [
            e[0][0] * x[0] + e[0][1] * x[1] + self.phi1_b[0] * g0 + self.phi2_b[0] * dg,
            e[1][0] * x[0] + e[1][1] * x[1] + self.phi1_b[1] * g0 + self.phi2_b[1] * dg,
        ]
    }
}

/// Scalar coefficients of the matrix functions of a 2x2 matrix `Z` with eigenvalues
/// `mu1, mu2`, given only `tr Z = mu1 + mu2` and `det Z = mu1 mu2`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PhiCoefficients {
    /// `(e^mu1 + e^mu2) / 2`.
    alpha0: f64,
    /// `(z e^z)[mu1, mu2]`.
    gamma0: f64,
    /// `phi_k[mu1, mu2]` for k = 0, 1, 2 (`phi_0 = exp`).
    beta: [f64; 3],
}

/// Number of series terms; for spectral radius < 1 the remainder is below 1e-22.
const SERIES_TERMS: usize = 26;

const fn inverse_factorials() -> [f64; SERIES_TERMS + 3] {
    let mut f = [1.0; SERIES_TERMS + 3];
    let mut n = 1;
    while n < SERIES_TERMS + 3 {
        f[n] = f[n - 1] / n as f64;
        n += 1;
    }
    f
}

const INV_FACT: [f64; SERIES_TERMS + 3] = inverse_factorials();

fn phi_coefficients(trace: f64, det: f64) -> PhiCoefficients {
    let sigma = 0.5 * trace;
    let disc = sigma * sigma - det;
    let radius = if disc >= 0.0 {
        sigma.abs() + disc.sqrt()
    } else {
        det.sqrt()
    };
    if radius < 1.0 {
        phi_coefficients_series(trace, det)
    } else if disc >= 0.0 {
        // Real eigenvalues: mu_l has the larger magnitude (|mu_l| >= 1), mu_s = det / mu_l.
        let mu_l = sigma + disc.sqrt().copysign(if sigma == 0.0 { 1.0 } else { sigma });
        let mu_s = det / mu_l;
        let (hi, lo) = if mu_s >= mu_l {
            (mu_s, mu_l)
        } else {
            (mu_l, mu_s)
        };
        let beta0 = hi.exp() * phi1(lo - hi);
        let beta1 = (beta0 - phi1(mu_s)) / mu_l;
        let beta2 = (beta1 - phi2(mu_s)) / mu_l;
        PhiCoefficients {
            alpha0: 0.5 * (mu_s.exp() + mu_l.exp()),
            // Leibniz: (z e^z)[mu_s, mu_l] = mu_s exp[mu_s, mu_l] + e^{mu_l}.
            gamma0: mu_s * beta0 + mu_l.exp(),
            beta: [beta0, beta1, beta2],
        }
    } else {
        let omega = (-disc).sqrt();
        let mu = C::new(sigma, omega);
        let mu_bar = C::new(sigma, -omega);
        let es = sigma.exp();
        let beta0 = es * sinc(omega);
        let beta1 = C::new(beta0, 0.0).sub(phi1_c(mu_bar)).div(mu).re;
        let beta2 = C::new(beta1, 0.0).sub(phi2_c(mu_bar)).div(mu).re;
        PhiCoefficients {
            alpha0: es * omega.cos(),
            gamma0: sigma * beta0 + es * omega.cos(),
            beta: [beta0, beta1, beta2],
        }
    }
}

/// Series for spectral radius < 1: with `h_j` the complete homogeneous and `p_j` the
/// power-sum symmetric polynomials of the eigenvalues (both real, from the recurrences
/// `q_j = tr q_{j-1} - det q_{j-2}`), `phi_k[mu1, mu2] = sum_j h_j / (j + k + 1)!`,
/// `(e^mu1 + e^mu2)/2 = sum_j p_j / (2 j!)`, `(z e^z)[mu1, mu2] = sum_j h_j / j!`.
fn phi_coefficients_series(trace: f64, det: f64) -> PhiCoefficients {
    let (mut h_prev, mut h) = (0.0, 1.0); // h_{-1}, h_0
    let (mut p_prev, mut p) = (2.0, trace); // p_0, p_1
    let mut alpha0 = 0.5 * (p_prev * INV_FACT[0] + p * INV_FACT[1]);
    let (mut gamma0, mut beta) = (0.0, [0.0; 3]);
    for j in 0..SERIES_TERMS {
        gamma0 += h * INV_FACT[j];
        for (k, b) in beta.iter_mut().enumerate() {
            *b += h * INV_FACT[j + k + 1];
        }
        (h_prev, h) = (h, trace * h - det * h_prev);
        if j + 2 < SERIES_TERMS {
            (p_prev, p) = (p, trace * p - det * p_prev);
            alpha0 += 0.5 * p * INV_FACT[j + 2];
        }
    }
    PhiCoefficients {
        alpha0,
        gamma0,
        beta,
    }
}

/// `(e^x - 1) / x`, 1 at 0.
fn phi1(x: f64) -> f64 {
    if x == 0.0 {
        1.0
    } else {
        x.exp_m1() / x
    }
}

/// `(e^x - 1 - x) / x^2`: series for |x| < 1, `(phi1(x) - 1) / x` beyond (no
/// cancellation worse than a factor 3 there).
fn phi2(x: f64) -> f64 {
    if x.abs() < 1.0 {
        let (mut sum, mut pow) = (0.0, 1.0);
        for j in 0..22 {
            sum += pow * INV_FACT[j + 2];
            pow *= x;
        }
        sum
    } else {
        (phi1(x) - 1.0) / x
    }
}

/// `sin(x) / x`, 1 at 0.
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

/// `(e^z - 1) / z` for |z| >= 1, with `Re(e^z - 1) = expm1(re) cos(im) - 2 sin^2(im/2)`.
fn phi1_c(z: C) -> C {
    let em1 = C::new(
        z.re.exp_m1() * z.im.cos() - 2.0 * (0.5 * z.im).sin().powi(2),
        z.re.exp() * z.im.sin(),
    );
    em1.div(z)
}

/// `(phi1(z) - 1) / z` for |z| >= 1.
fn phi2_c(z: C) -> C {
    phi1_c(z).sub(C::new(1.0, 0.0)).div(z)
}

/// The few complex operations the matrix functions and the RK4 region need.
#[derive(Clone, Copy, Debug, PartialEq)]
struct C {
    re: f64,
    im: f64,
}

impl C {
    fn new(re: f64, im: f64) -> Self {
        C { re, im }
    }
    fn add(self, o: C) -> C {
        C::new(self.re + o.re, self.im + o.im)
    }
    fn sub(self, o: C) -> C {
        C::new(self.re - o.re, self.im - o.im)
    }
    fn mul(self, o: C) -> C {
        C::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
    fn scale(self, s: f64) -> C {
        C::new(self.re * s, self.im * s)
    }
    fn div(self, o: C) -> C {
        let d = o.re.hypot(o.im);
        let (a, b) = (o.re / d, o.im / d);
        C::new(
            (self.re * a + self.im * b) / d,
            (self.im * a - self.re * b) / d,
        )
    }
    fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }
}

// ---------------------------------------------------------------------------------
// TR-BDF2
// ---------------------------------------------------------------------------------

/// TR-BDF2 (Bank, Coughran, Fichtner, Grosse, Rose & Smith 1985, IEEE Trans. Electron
/// Devices 32:1992; in the one-step ESDIRK form of Hosea & Shampine 1996, Appl. Numer.
/// Math. 20:21): a trapezoidal stage to `t + gamma dt`, then BDF2 to `t + dt`, with
/// `gamma = 2 - sqrt 2` so that both stages share one matrix:
///
/// ```text
/// c = [0, gamma, 1],   d = gamma / 2,   w = sqrt(2) / 4
/// y2 = y0 + dt (d f0 + d f2)
/// y3 = y0 + dt (w f0 + w f2 + d f3)
/// ```
///
/// Second order, L-stable, stiffly accurate. The system is linear, so each implicit
/// stage is one solve with `I - d dt A` (2x2, determinant `1 + d dt r/m + (d dt)^2 k/m`).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct TrBdf2;

const TRBDF2_GAMMA: f64 = 2.0 - std::f64::consts::SQRT_2;
const TRBDF2_D: f64 = 0.5 * TRBDF2_GAMMA;
const TRBDF2_W: f64 = 0.25 * std::f64::consts::SQRT_2;

impl Integrator for TrBdf2 {
    fn name(&self) -> &'static str {
        "tr-bdf2"
    }
    #[cfg(test)]
    fn order(&self) -> u32 {
        2
    }
    fn step(
        &self,
        sys: &SecondOrderSystem,
        x: State2,
        t: f64,
        dt: f64,
        u: &dyn Fn(f64) -> f64,
    ) -> State2 {
        let (b, c) = (sys.damping_rate(), sys.stiffness_rate());
        let dh = TRBDF2_D * dt;
        let det = 1.0 + dh * b + dh * dh * c;
        // (I - dh A)^-1 rhs with I - dh A = [[1, -dh], [dh c, 1 + dh b]].
        let solve = |rhs: State2| {
            [
                ((1.0 + dh * b) * rhs[0] + dh * rhs[1]) / det,
                (rhs[1] - dh * c * rhs[0]) / det,
            ]
        };
        let g2 = u(t + TRBDF2_GAMMA * dt) / sys.m;
        let g3 = u(t + dt) / sys.m;
        let f0 = sys.derivative(x, u(t));
        let y2 = solve([x[0] + dh * f0[0], x[1] + dh * (f0[1] + g2)]);
        let f2 = [y2[1], g2 - b * y2[1] - c * y2[0]];
        let wh = TRBDF2_W * dt;
        solve([
            x[0] + wh * (f0[0] + f2[0]),
            x[1] + wh * (f0[1] + f2[1]) + dh * g3,
        ])
    }
    fn max_stable_dt(&self, _sys: &SecondOrderSystem) -> Option<f64> {
        None
    }
}

// ---------------------------------------------------------------------------------
// Instability checks and a driver
// ---------------------------------------------------------------------------------

/// What is wrong with a state.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub(crate) enum StateError {
    #[error("the state [{0:.3e}, {1:.3e}] is not finite")]
    NonFinite(f64, f64),
    #[error("the state magnitude {magnitude:.3e} exceeds the physical bound {bound:.3e}")]
    Runaway { magnitude: f64, bound: f64 },
}

/// Flags a state that is not finite or whose max-norm `max(|x|, |x'|)` exceeds
/// `bound`, a limit the caller derives from the physics (for the cupula:
/// [`crate::cupula::CupulaParams::state_bound`]). Both components share the bound: an
/// explicit method past its limit grows both together.
pub(crate) fn check_step(x: State2, bound: f64) -> Result<(), StateError> {
    if !(x[0].is_finite() && x[1].is_finite()) {
        return Err(StateError::NonFinite(x[0], x[1]));
    }
    let magnitude = x[0].abs().max(x[1].abs());
    if magnitude > bound {
        return Err(StateError::Runaway { magnitude, bound });
    }
    Ok(())
}

/// An integration that left the physically possible states.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct InstabilityError {
    pub integrator: &'static str,
    /// End time of the step that produced the bad state, s.
    pub t_s: f64,
    /// The step size, s.
    pub dt_s: f64,
    /// The method's stability limit for this system, s (None: L-stable).
    pub stable_dt_s: Option<f64>,
    pub cause: StateError,
}

impl fmt::Display for InstabilityError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (name, t, dt) = (self.integrator, self.t_s, self.dt_s);
        match self.stable_dt_s {
            Some(lim) if dt > lim => write!(
                f,
                "explicit integrator {name} unstable at t = {t:.6} s (dt = {dt:.3e} s exceeds the stability \
                 limit {lim:.3e} s): {}; use dt <= {lim:.3e} s or the L-stable exponential integrator",
                self.cause
            ),
            _ => write!(
                f,
                "integrator {name} left the physical states at t = {t:.6} s (dt = {dt:.3e} s, within its stability \
                 limit): {}; check the drive and the bound",
                self.cause
            ),
        }
    }
}

impl std::error::Error for InstabilityError {}

/// Integrates from `t0` to `t1` in steps of `dt` (the last one shortened to land on
/// `t1`; step times are `t0 + n dt`, not accumulated), checking every state against
/// `bound` with [`check_step`] and calling `on_step(t, x)` after each step. Returns
/// the state at `t1`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate(
    integrator: &dyn Integrator,
    sys: &SecondOrderSystem,
    x0: State2,
    t0: f64,
    t1: f64,
    dt: f64,
    u: &dyn Fn(f64) -> f64,
    bound: f64,
    on_step: &mut dyn FnMut(f64, State2),
) -> Result<State2, InstabilityError> {
    let span = t1 - t0;
    let n = ((span / dt) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
    let mut x = x0;
    let mut t = t0;
    for i in 1..=n {
        let t_next = if i == n { t1 } else { t0 + i as f64 * dt };
        x = integrator.step(sys, x, t, t_next - t, u);
        check_step(x, bound).map_err(|cause| InstabilityError {
            integrator: integrator.name(),
            t_s: t_next,
            dt_s: dt,
            stable_dt_s: integrator.max_stable_dt(sys),
            cause,
        })?;
        on_step(t_next, x);
        t = t_next;
    }
    Ok(x)
}

fn axpy(x: State2, a: f64, y: State2) -> State2 {
    [x[0] + a * y[0], x[1] + a * y[1]]
}

#[cfg(test)]
mod tests {
    //! Every integrator against closed forms: the generic free and linear-input
    //! responses of `m x'' + r x' + k x = u` in all three damping regimes, and the
    //! cupula's closed forms ([`crate::cupula::exact`]) for orders and stiffness.

    use super::*;
    use crate::cupula::{exact, CupulaParams};

    /// Where the RK4 stability region `|1 + z + z^2/2 + z^3/6 + z^4/24| <= 1` ends on the
    /// negative real axis (real root of `z^3 + 4 z^2 + 12 z + 24 = 0`).
    const RK4_REAL_STABILITY_LIMIT: f64 = 2.785_293_563_405_282;

    /// Samples `(t, x)` after every step from `t0` to `t1`.
    fn trajectory(
        integ: &dyn Integrator,
        sys: &SecondOrderSystem,
        x0: State2,
        t0: f64,
        t1: f64,
        dt: f64,
        u: &dyn Fn(f64) -> f64,
    ) -> Result<Vec<(f64, State2)>, InstabilityError> {
        let mut out = Vec::new();
        integrate(integ, sys, x0, t0, t1, dt, u, f64::MAX, &mut |t, x| {
            out.push((t, x))
        })?;
        Ok(out)
    }

    /// `max |x_i - exact_i| / max |exact_i|` for component `i` over the samples.
    fn rel_error(traj: &[(f64, State2)], exact: &dyn Fn(f64) -> State2, i: usize) -> f64 {
        let (mut err, mut scale) = (0.0f64, 0.0f64);
        for &(t, x) in traj {
            let e = exact(t);
            err = err.max((x[i] - e[i]).abs());
            scale = scale.max(e[i].abs());
        }
        err / scale
    }

    /// Exact solution of `m x'' + r x' + k x = a + b t` from `x0` at t = 0, any
    /// damping: affine particular solution plus the free response in closed form.
    fn linear_input_exact(sys: &SecondOrderSystem, x0: State2, a: f64, b: f64, t: f64) -> State2 {
        let q = b / sys.k;
        let p = (a - sys.r * q) / sys.k;
        let (y0, v0) = (x0[0] - p, x0[1] - q);
        let s = -0.5 * sys.damping_rate();
        let disc = s * s - sys.stiffness_rate();
        let free = if disc.abs() < 1e-300 {
            // Critically damped: (A + B t) e^{s t}.
            let bb = v0 - s * y0;
            let e = (s * t).exp();
            [(y0 + bb * t) * e, (bb + s * (y0 + bb * t)) * e]
        } else if disc > 0.0 {
            let (l1, l2) = (s + disc.sqrt(), s - disc.sqrt());
            let (a1, a2) = (v0 - l2 * y0, v0 - l1 * y0);
            let d = l1 - l2;
            let (e1, e2) = ((l1 * t).exp(), (l2 * t).exp());
            [(a1 * e1 - a2 * e2) / d, (l1 * a1 * e1 - l2 * a2 * e2) / d]
        } else {
            let w = (-disc).sqrt();
            let bb = (v0 - s * y0) / w;
            let (sn, cs) = (w * t).sin_cos();
            let e = (s * t).exp();
            [
                e * (y0 * cs + bb * sn),
                e * ((s * y0 + w * bb) * cs + (s * bb - w * y0) * sn),
            ]
        };
        [free[0] + p + q * t, free[1] + q]
    }

    /// `exp(W)` of a 4x4 matrix by scaling and squaring a 30-term Taylor series: an
    /// independent reference for moderate norms.
    fn expm4(w: [[f64; 4]; 4]) -> [[f64; 4]; 4] {
        let mul = |a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]| {
            let mut c = [[0.0; 4]; 4];
            for i in 0..4 {
                for j in 0..4 {
                    c[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
                }
            }
            c
        };
        let norm: f64 = w
            .iter()
            .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let s = (norm / 0.25).log2().ceil().max(0.0) as i32;
        let scale = 0.5f64.powi(s);
        let ws: [[f64; 4]; 4] = w.map(|r| r.map(|v| v * scale));
        let mut sum = [[0.0; 4]; 4];
        let mut term = [[0.0; 4]; 4];
        for i in 0..4 {
            sum[i][i] = 1.0;
            term[i][i] = 1.0;
        }
        for n in 1..30 {
            term = mul(&term, &ws).map(|r| r.map(|v| v / n as f64));
            for i in 0..4 {
                for j in 0..4 {
                    sum[i][j] += term[i][j];
                }
            }
        }
        for _ in 0..s {
            sum = mul(&sum, &sum);
        }
        sum
    }

    /// `(e^Z, dt phi1(Z)[:,1], dt phi2(Z)[:,1])` from the augmented matrix
    /// `[[Z, dt e2, 0], [0, 0, 1], [0, 0, 0]]` (Saad 1992, Sidje 1998).
    fn phi_reference(sys: &SecondOrderSystem, dt: f64) -> PhiStep {
        let (b, c) = (sys.damping_rate(), sys.stiffness_rate());
        let w = [
            [0.0, dt, 0.0, 0.0],
            [-c * dt, -b * dt, dt, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, 0.0],
        ];
        let e = expm4(w);
        PhiStep {
            e: [[e[0][0], e[0][1]], [e[1][0], e[1][1]]],
            phi1_b: [e[0][2], e[1][2]],
            phi2_b: [e[0][3], e[1][3]],
        }
    }

    /// The same by Lagrange interpolation over two well-separated real eigenvalues.
    fn phi_lagrange(sys: &SecondOrderSystem, dt: f64) -> PhiStep {
        let Eigenvalues::Real { slow, fast } = sys.eigenvalues() else {
            panic!("needs real eigenvalues")
        };
        let (l1, l2) = (slow, fast);
        let f = |k: usize, l: f64| {
            let z = l * dt;
            match k {
                0 => z.exp(),
                1 => z.exp_m1() / z,
                // Taylor series where (e^z - 1 - z) / z^2 would cancel.
                _ if z.abs() < 0.5 => (0..20).map(|j| z.powi(j) * INV_FACT[j as usize + 2]).sum(),
                _ => (z.exp_m1() - z) / (z * z),
            }
        };
        // f(A dt) = f(l1) (A - l2)/(l1 - l2) + f(l2) (A - l1)/(l2 - l1); A - l I =
        // [[-l, 1], [-l1 l2, l1 + l2 - l]].
        let mat = |k: usize| {
            let (f1, f2) = (f(k, l1), f(k, l2));
            let d = l1 - l2;
            [
                [(-l2 * f1 + l1 * f2) / d, (f1 - f2) / d],
                [-l1 * l2 * (f1 - f2) / d, (l1 * f1 - l2 * f2) / d],
            ]
        };
        let (e, p1, p2) = (mat(0), mat(1), mat(2));
        PhiStep {
            e,
            phi1_b: [dt * p1[0][1], dt * p1[1][1]],
            phi2_b: [dt * p2[0][1], dt * p2[1][1]],
        }
    }

    /// Largest entrywise relative difference (relative to the entry, floored at 1e-300).
    fn phi_diff(a: &PhiStep, b: &PhiStep) -> f64 {
        let flat = |p: &PhiStep| {
            [
                p.e[0][0],
                p.e[0][1],
                p.e[1][0],
                p.e[1][1],
                p.phi1_b[0],
                p.phi1_b[1],
                p.phi2_b[0],
                p.phi2_b[1],
            ]
        };
        flat(a)
            .iter()
            .zip(flat(b))
            .map(|(x, y)| (x - y).abs() / y.abs().max(1e-300))
            .fold(0.0, f64::max)
    }

    fn sys_from_rates(b: f64, c: f64) -> SecondOrderSystem {
        SecondOrderSystem {
            m: 2.0,
            r: 2.0 * b,
            k: 2.0 * c,
        }
    }

    #[test]
    fn matrix_functions_match_augmented_exponential_in_every_regime() {
        // (b, c, dt): series regime, moderate real, near-repeated and repeated real,
        // complex, near-repeated complex, zero stiffness.
        let crit = |b: f64| 0.25 * b * b;
        let cases = [
            ("small step, overdamped", 265.6, 53.1, 1e-4),
            ("moderate, overdamped", 265.6, 53.1, 0.01),
            ("radius just below 1", 99.0, 1.0, 0.01),
            ("radius just above 1", 101.0, 1.0, 0.01),
            ("repeated, large", 40.0, crit(40.0), 0.5),
            (
                "near-repeated real, large",
                40.0,
                crit(40.0) * (1.0 - 1e-9),
                0.5,
            ),
            (
                "near-repeated complex, large",
                40.0,
                crit(40.0) * (1.0 + 1e-9),
                0.5,
            ),
            ("repeated, small", 4.0, crit(4.0), 0.1),
            ("complex, large", 2.0, 400.0, 0.3),
            ("complex, small", 2.0, 400.0, 0.01),
            ("no stiffness", 50.0, 0.0, 0.2),
        ];
        for (name, b, c, dt) in cases {
            let sys = sys_from_rates(b, c);
            let d = phi_diff(&PhiStep::new(&sys, dt), &phi_reference(&sys, dt));
            println!("{name:32} b = {b:8.3} c = {c:10.4} dt = {dt:6}: max rel diff vs augmented expm {d:.2e}");
            // The squared Taylor reference itself loses ~1e-11 in entries that decay
            // like e^-10 (see the repeated-eigenvalue test for a sharper reference).
            assert!(d < 1e-10, "{name}: {d:e}");
        }
    }

    #[test]
    fn matrix_functions_match_the_repeated_eigenvalue_formula() {
        // Critically damped, Z = mu I + N with N^2 = 0: f(Z) = f(mu) I + f'(mu) N, with
        // phi1' = phi1 - phi2 and phi2' = phi2 - 2 phi3.
        for (b, dt) in [(40.0, 0.5), (40.0, 0.05), (4000.0, 0.1), (2.0, 0.5)] {
            let sys = sys_from_rates(b, 0.25 * b * b);
            let mu = -0.5 * b * dt;
            let phi = |k: i32| -> f64 {
                // phi_k(mu) by the recurrence phi_k = (phi_{k-1} - 1/(k-1)!) / mu, only
                // used for |mu| >= 1 where it is accurate.
                let mut p = mu.exp();
                for j in 1..=k {
                    p = (p - INV_FACT[j as usize - 1]) / mu;
                }
                p
            };
            let (e, p1, p2, p3) = (phi(0), phi(1), phi(2), phi(3));
            let (d0, d1, d2) = (e, p1 - p2, p2 - 2.0 * p3);
            let n = [[-mu, dt], [-0.25 * b * b * dt, mu]];
            // The (1, 1) entries are f + mu f' = (z f)'(mu): (1 + mu) e^mu, e^mu, phi1'.
            let exact = PhiStep {
                e: [
                    [e + d0 * n[0][0], d0 * n[0][1]],
                    [d0 * n[1][0], (1.0 + mu) * e],
                ],
                phi1_b: [dt * d1 * n[0][1], dt * e],
                phi2_b: [dt * d2 * n[0][1], dt * d1],
            };
            let d = phi_diff(&PhiStep::new(&sys, dt), &exact);
            println!(
                "repeated eigenvalue mu = {mu:8.1}: max rel diff vs f(mu) I + f'(mu) N {d:.2e}"
            );
            assert!(d < 1e-11, "mu = {mu}: {d:e}");
        }
    }

    #[test]
    fn matrix_functions_match_lagrange_when_stiff() {
        // Eigenvalue ratios 1e3 .. 1e9, steps up to 0.1 s (|Z| up to 2e8).
        for (ts, tl) in [(3.765e-3, 5.0), (50e-6, 5.0), (0.5e-6, 5.0), (5e-9, 5.0)] {
            for dt in [1e-4, 1e-3, 1e-2, 0.1] {
                let sys = CupulaParams::with_time_constants(ts, tl).system();
                let d = phi_diff(&PhiStep::new(&sys, dt), &phi_lagrange(&sys, dt));
                println!(
                    "T_s = {ts:.1e} T_l = {tl} dt = {dt:.0e}: max rel diff vs Lagrange {d:.2e}"
                );
                assert!(d < 1e-10, "T_s = {ts}, dt = {dt}: {d:e}");
            }
        }
    }

    #[test]
    fn exponential_is_exact_for_linear_input_in_all_damping_regimes() {
        let crit = 0.25 * 40.0 * 40.0;
        for (name, sys) in [
            ("overdamped cupula", CupulaParams::default().system()),
            (
                "overdamped stiff",
                CupulaParams::with_time_constants(50e-6, 5.0).system(),
            ),
            ("critically damped", sys_from_rates(40.0, crit)),
            ("underdamped", sys_from_rates(2.0, 400.0)),
        ] {
            let x0 = [1e-12, -3e-10];
            let (a, b) = (0.05, -0.3);
            let u = move |t: f64| a + b * t;
            for dt in [1e-4, 0.01, 0.1] {
                let traj = trajectory(&Exponential, &sys, x0, 0.0, 2.0, dt, &u).unwrap();
                let exact = |t: f64| linear_input_exact(&sys, x0, a, b, t);
                let (e0, e1) = (rel_error(&traj, &exact, 0), rel_error(&traj, &exact, 1));
                println!("{name:20} dt = {dt:6}: rel error x {e0:.2e}, x' {e1:.2e}");
                assert!(e0 < 1e-11 && e1 < 1e-11, "{name} dt = {dt}: {e0:e} {e1:e}");
            }
        }
    }

    /// Observed order from the last two rungs of a halving ladder.
    fn observed_order(errors: &[f64]) -> f64 {
        let n = errors.len();
        (errors[n - 2] / errors[n - 1]).log2()
    }

    #[test]
    fn observed_orders_on_the_sinusoid() {
        // 2 Hz, 100 deg/s head velocity from rest, T_s = 3.76 ms, T_l = 5 s, over 1 s.
        let p = CupulaParams::default();
        let sys = p.system();
        let (omega, f) = (100f64.to_radians(), 2.0);
        let w = 2.0 * std::f64::consts::PI * f;
        let u = move |t: f64| p.rotation_drive_pa(omega * w * (w * t).cos());
        let exact = move |t: f64| exact::sinusoidal_velocity(&p, omega, f, t);
        let ladders: [(&dyn Integrator, [f64; 4]); 3] = [
            (&Rk4, [1e-3, 5e-4, 2.5e-4, 1.25e-4]),
            (&TrBdf2, [4e-3, 2e-3, 1e-3, 5e-4]),
            (&Exponential, [1e-2, 5e-3, 2.5e-3, 1.25e-3]),
        ];
        for (integ, dts) in ladders {
            let errors: Vec<f64> = dts
                .iter()
                .map(|&dt| {
                    rel_error(
                        &trajectory(integ, &sys, [0.0, 0.0], 0.0, 1.0, dt, &u).unwrap(),
                        &exact,
                        0,
                    )
                })
                .collect();
            let order = observed_order(&errors);
            let shown: Vec<String> = errors.iter().map(|e| format!("{e:.3e}")).collect();
            println!(
                "{:12} dt {:?}: rel errors [{}], observed order {order:.3}",
                integ.name(),
                dts,
                shown.join(", ")
            );
            assert!(
                (order - integ.order() as f64).abs() <= 0.3,
                "{}: order {order}",
                integ.name()
            );
            for pair in errors.windows(2) {
                let o = (pair[0] / pair[1]).log2();
                assert!(
                    (o - integ.order() as f64).abs() <= 0.3,
                    "{}: rung order {o}",
                    integ.name()
                );
            }
        }
    }

    #[test]
    fn rk4_stability_limit() {
        assert!(
            (rk4_stability_radius(std::f64::consts::PI) - RK4_REAL_STABILITY_LIMIT).abs() < 1e-12
        );
        assert!(
            (rk4_stability_radius(0.5 * std::f64::consts::PI) - 2.0 * std::f64::consts::SQRT_2)
                .abs()
                < 1e-9
        );
        let p = CupulaParams::default();
        let sys = p.system();
        let Eigenvalues::Real { fast, .. } = sys.eigenvalues() else {
            panic!()
        };
        let lim = Rk4.max_stable_dt(&sys).unwrap();
        println!(
            "RK4 limit at T_s = {:.4e} s: {lim:.4e} s = {:.4} T_s",
            p.short_time_constant_s(),
            lim / p.short_time_constant_s()
        );
        assert!((lim * fast.abs() - RK4_REAL_STABILITY_LIMIT).abs() < 1e-9);
        assert_eq!(Exponential.max_stable_dt(&sys), None);
        assert_eq!(TrBdf2.max_stable_dt(&sys), None);
        // Free response from the velocity step: bounded just inside, growing just outside.
        let x0 = exact::velocity_step_initial_state(&p, 1.0);
        let peak = |dt: f64| {
            let traj = trajectory(&Rk4, &sys, x0, 0.0, 3.0, dt, &|_| 0.0).unwrap();
            traj.iter().map(|(_, x)| x[1].abs()).fold(0.0, f64::max) / x0[1].abs()
        };
        let (inside, outside) = (peak(0.98 * lim), peak(1.02 * lim));
        println!("RK4 max |V'| / V'(0) over 3 s: {inside:.3e} at 0.98 limit, {outside:.3e} at 1.02 limit");
        assert!(inside <= 1.0);
        assert!(outside > 1e3);
    }

    #[test]
    fn stiff_step_response_stays_accurate_for_l_stable_methods() {
        // T_s / T_l = 1e-5: T_s = 50 us, T_l = 5 s. Velocity step of 100 deg/s.
        let p = CupulaParams::with_time_constants(50e-6, 5.0);
        p.validate().unwrap();
        let sys = p.system();
        let omega = 100f64.to_radians();
        let x0 = exact::velocity_step_initial_state(&p, omega);
        let bound = p.state_bound(omega, 0.0);
        let exact = move |t: f64| exact::velocity_step(&p, omega, t);
        let rk4_limit = Rk4.max_stable_dt(&sys).unwrap();
        println!(
            "stiff: T_s = 50 us, T_l = 5 s, RK4 limit {rk4_limit:.3e} s, state bound {bound:.3e}"
        );
        for dt in [1e-4, 1e-3, 1e-2, 0.1] {
            // (method, tolerance over all samples, tolerance from t = 0.2 s): TR-BDF2
            // cannot resolve the 50 us rise with 100 us steps, but stays bounded.
            for (integ, tol, tol_late) in [
                (&Exponential as &dyn Integrator, 1e-10, 1e-10),
                (&TrBdf2, 0.2, 1e-3),
            ] {
                let mut traj = Vec::new();
                let end = integrate(
                    integ,
                    &sys,
                    x0,
                    0.0,
                    10.0,
                    dt,
                    &|_| 0.0,
                    bound,
                    &mut |t, x| traj.push((t, x)),
                );
                assert!(
                    end.is_ok(),
                    "{} dt = {dt}: {}",
                    integ.name(),
                    end.unwrap_err()
                );
                let e = rel_error(&traj, &exact, 0);
                // Error after the first step (the fast transient is under one step).
                let late: Vec<_> = traj.iter().copied().filter(|(t, _)| *t >= 0.2).collect();
                let e_late = rel_error(&late, &exact, 0);
                println!("  {:12} dt = {dt:6}: rel error in V (peak-relative) {e:.2e}, for t >= 0.2 s {e_late:.2e}", integ.name());
                assert!(
                    e < tol && e_late < tol_late,
                    "{} dt = {dt}: {e:e} {e_late:e}",
                    integ.name()
                );
            }
        }
        // RK4 beyond its limit: the check reports it instead of returning garbage.
        for dt in [1e-3, 1e-2, 0.1] {
            let err = integrate(
                &Rk4,
                &sys,
                x0,
                0.0,
                10.0,
                dt,
                &|_| 0.0,
                bound,
                &mut |_, _| {},
            )
            .unwrap_err();
            println!("  rk4 dt = {dt}: {err}");
            assert!(err.t_s <= 10.0 * dt, "caught late: {err}");
            let msg = err.to_string();
            assert!(
                msg.contains("exceeds the stability limit") && msg.contains("unstable at t ="),
                "{msg}"
            );
        }
        // Inside its limit RK4 is stable; at 0.9 of it (dt = 2.5 T_s) its amplification
        // of the fast mode is 0.65 per step instead of e^-2.5, so the rise is wrong
        // but dies out.
        let dt = 0.9 * rk4_limit;
        let mut traj = Vec::new();
        integrate(
            &Rk4,
            &sys,
            x0,
            0.0,
            0.1,
            dt,
            &|_| 0.0,
            bound,
            &mut |t, x| traj.push((t, x)),
        )
        .unwrap();
        let e = rel_error(&traj, &exact, 0);
        let late: Vec<_> = traj.iter().copied().filter(|(t, _)| *t >= 0.01).collect();
        let e_late = rel_error(&late, &exact, 0);
        println!("  rk4 dt = {dt:.3e} (0.9 limit): rel error over 0.1 s {e:.2e}, for t >= 10 ms {e_late:.2e}");
        assert!(e_late < 1e-6, "{e_late:e}");
    }

    #[test]
    fn extreme_ratio_stays_finite() {
        // T_s / T_l = 1e-9 (T_s = 5 ns) at dt = 0.1 s: |Z| = 2e7.
        let p = CupulaParams::with_time_constants(5e-9, 5.0);
        let sys = p.system();
        let omega = 100f64.to_radians();
        let x0 = exact::velocity_step_initial_state(&p, omega);
        let exact = move |t: f64| exact::velocity_step(&p, omega, t);
        for integ in [&Exponential as &dyn Integrator, &TrBdf2] {
            let traj = trajectory(integ, &sys, x0, 0.0, 10.0, 0.1, &|_| 0.0).unwrap();
            let e = rel_error(&traj, &exact, 0);
            println!(
                "T_s/T_l = 1e-9, dt = 0.1: {:12} rel error {e:.2e}",
                integ.name()
            );
            assert!(traj
                .iter()
                .all(|(_, x)| x[0].is_finite() && x[1].is_finite()));
            assert!(e < 1e-2);
        }
    }

    #[test]
    fn check_step_flags_non_finite_and_runaway() {
        assert_eq!(check_step([1.0, -2.0], 3.0), Ok(()));
        assert!(matches!(
            check_step([f64::NAN, 0.0], 3.0),
            Err(StateError::NonFinite(..))
        ));
        assert!(matches!(
            check_step([0.0, f64::INFINITY], 3.0),
            Err(StateError::NonFinite(..))
        ));
        assert_eq!(
            check_step([0.0, -4.0], 3.0),
            Err(StateError::Runaway {
                magnitude: 4.0,
                bound: 3.0
            })
        );
    }

    #[test]
    fn integrator_kind_names_parse_and_deserialize() {
        #[derive(serde::Deserialize)]
        struct Scene {
            integrator: IntegratorKind,
        }
        assert_eq!(IntegratorKind::default(), IntegratorKind::Exponential);
        for k in IntegratorKind::ALL {
            assert_eq!(k.name().parse::<IntegratorKind>(), Ok(k));
            assert_eq!(k.build().name(), k.name());
            let s: Scene = toml::from_str(&format!("integrator = \"{k}\"")).unwrap();
            assert_eq!(s.integrator, k);
        }
        let e = "rk5".parse::<IntegratorKind>().unwrap_err().to_string();
        assert!(e.contains("rk5") && e.contains("tr-bdf2"), "{e}");
    }
}
