//! Modal solver and FEM checks against closed forms (spring chain, Euler-Bernoulli
//! cantilever), a dense generalized solve, scikit-fem, and the cupula models.
//! Run with `-- --nocapture` to see the frequency tables.

use super::eigen::{dense_modes, lowest_modes, EigenError, EigenOptions, Modes};
use super::fem::{Fem, QuadIntegration};
use super::geometry::*;
use super::material::Material;
use super::mesh::{box_mesh, rectangle, Mesh2};
use super::sparse::SparseMat;
use super::*;
use std::f64::consts::PI;

const CANT_L: f64 = 1.0;
const CANT_H: f64 = 0.1;

fn cantilever_material(nu: f64) -> Material {
    Material {
        youngs_pa: 1000.0,
        poisson: nu,
        density_kg_m3: 1.0,
    }
}

fn cantilever(nx: usize, ny: usize, nu: f64, fem: Fem, n: usize) -> Modes {
    let mesh = rectangle(CANT_L, CANT_H, nx, ny);
    modes_2d(
        &fem,
        &mesh,
        &[cantilever_material(nu)],
        n,
        EigenOptions::default(),
    )
    .unwrap()
    .1
}

fn check_m_orthonormal(m: &SparseMat, modes: &Modes) {
    for (i, a) in modes.vectors.iter().enumerate() {
        for (j, b) in modes.vectors.iter().enumerate() {
            let d = if i == j { 1.0 } else { 0.0 };
            let p = m.inner(a, b);
            assert!((p - d).abs() < 1e-10, "phi_{i}^T M phi_{j} = {p}");
        }
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn spring_mass_chain_matches_closed_form() {
    // Fixed-free chain of n masses m and springs k: w_j^2 = 4 k/m sin^2((2j-1) pi / (4n+2)).
    let (n, kk, mm) = (200usize, 3.0, 0.5);
    let mut kt = Vec::new();
    let mut mt = Vec::new();
    for i in 0..n {
        kt.push((i, i, if i == n - 1 { kk } else { 2.0 * kk }));
        if i + 1 < n {
            kt.push((i, i + 1, -kk));
            kt.push((i + 1, i, -kk));
        }
        mt.push((i, i, mm));
    }
    let k = SparseMat::from_triplets(n, &kt).unwrap();
    let m = SparseMat::from_triplets(n, &mt).unwrap();
    let modes = lowest_modes(&k, &m, 10, EigenOptions::default()).unwrap();
    for (j, &w2) in modes.omega2.iter().enumerate() {
        let s = ((2 * j + 1) as f64 * PI / (4 * n + 2) as f64).sin();
        let exact = 4.0 * kk / mm * s * s;
        assert!(rel(w2, exact) < 1e-10, "mode {j}: {w2} vs {exact}");
    }
    assert!(
        modes.residuals.iter().all(|&r| r < 1e-10),
        "{:?}",
        modes.residuals
    );
    check_m_orthonormal(&m, &modes);
}

#[test]
fn triplets_sum_duplicates() {
    let a =
        SparseMat::from_triplets(2, &[(0, 0, 1.0), (0, 0, 2.0), (1, 0, 4.0), (1, 1, 1.0)]).unwrap();
    assert_eq!(a.nnz(), 3);
    assert_eq!(a.mul_vec(&[1.0, 1.0]), vec![3.0, 5.0]);
    assert!(matches!(
        SparseMat::from_triplets(2, &[(2, 0, 1.0)]),
        Err(ModalError::IndexOutOfRange { .. })
    ));
}

#[test]
fn lanczos_matches_dense_2d_and_3d() {
    let fem = Fem::default();
    let mesh2 = rectangle(CANT_L, CANT_H, 12, 3);
    let sys2 = free_system_2d(&fem, &mesh2, &[cantilever_material(0.3)]).unwrap();
    let mesh3 = box_mesh(1.0, 0.3, 0.2, 4, 2, 2);
    let sys3 = free_system_3d(&fem, &mesh3, &[cantilever_material(0.3)]).unwrap();
    for sys in [sys2, sys3] {
        let sparse = lowest_modes(&sys.k, &sys.m, 8, EigenOptions::default()).unwrap();
        let dense = dense_modes(&sys.k, &sys.m, 8).unwrap();
        for (a, b) in sparse.omega2.iter().zip(&dense.omega2) {
            assert!(rel(*a, *b) < 1e-9, "{a} vs {b}");
        }
        assert!(
            sparse.residuals.iter().all(|&r| r < 1e-10),
            "{:?}",
            sparse.residuals
        );
        assert!(
            dense.residuals.iter().all(|&r| r < 1e-9),
            "{:?}",
            dense.residuals
        );
        check_m_orthonormal(&sys.m, &sparse);
        check_m_orthonormal(&sys.m, &dense);
    }
}

#[test]
fn shifted_solve_finds_modes_near_the_shift() {
    let mesh = rectangle(CANT_L, CANT_H, 12, 3);
    let sys = free_system_2d(&Fem::default(), &mesh, &[cantilever_material(0.3)]).unwrap();
    let dense = dense_modes(&sys.k, &sys.m, 10).unwrap();
    // Shift between modes 4 and 5 (indefinite K - sigma M: LU path).
    let sigma = 0.5 * (dense.omega2[4] + dense.omega2[5]);
    let opts = EigenOptions {
        shift_rad2_s2: sigma,
        ..EigenOptions::default()
    };
    let near = lowest_modes(&sys.k, &sys.m, 2, opts).unwrap();
    assert!(rel(near.omega2[0], dense.omega2[4]) < 1e-9);
    assert!(rel(near.omega2[1], dense.omega2[5]) < 1e-9);
}

#[test]
fn unclamped_stiffness_is_reported() {
    let mut mesh = rectangle(CANT_L, CANT_H, 4, 1);
    mesh.clamped.iter_mut().for_each(|c| *c = false);
    let err = modes_2d(
        &Fem::default(),
        &mesh,
        &[cantilever_material(0.3)],
        3,
        EigenOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            ModalError::Eigen(EigenError::NotPositiveDefinite { .. })
        ),
        "{err}"
    );
    assert!(err.to_string().contains("clamp enough DOFs"));
}

#[test]
fn zero_area_element_is_an_error() {
    let mut mesh = rectangle(CANT_L, CANT_H, 4, 1);
    // Move the top edge of element 1 onto its bottom edge: zero area.
    let top = |i: usize| 5 + i;
    mesh.nodes[top(1)] = mesh.nodes[1];
    mesh.nodes[top(2)] = mesh.nodes[2];
    let err = Fem::default()
        .assemble_2d(&mesh, &[cantilever_material(0.3)])
        .unwrap_err();
    assert!(matches!(err, ModalError::DegenerateElement { .. }), "{err}");
    let bad = Mesh2 {
        nodes: vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]],
        quads: vec![[0, 1, 2, 3]],
        region: vec![0],
        clamped: vec![false; 4],
    };
    let err = Fem::default()
        .assemble_2d(&bad, &[cantilever_material(0.3)])
        .unwrap_err();
    assert!(err.to_string().contains("degenerate"), "{err}");
    let mut flat = box_mesh(1.0, 1.0, 1.0, 1, 1, 1);
    flat.nodes.iter_mut().for_each(|p| p[2] = 0.0);
    assert!(matches!(
        Fem::default().assemble_3d(&flat, &[cantilever_material(0.3)]),
        Err(ModalError::DegenerateElement { .. })
    ));
}

/// Euler-Bernoulli cantilever, plane strain: w_i = (b_i L)^2 / L^2 sqrt(E' I / (rho A)).
fn euler_bernoulli_hz(i: usize, nu: f64) -> f64 {
    const BL: [f64; 4] = [1.875104, 4.694091, 7.854757, 10.99554];
    let mat = cantilever_material(nu);
    let e_prime = mat.youngs_pa / (1.0 - nu * nu);
    let (i_m4, a_m2) = (CANT_H.powi(3) / 12.0, CANT_H);
    BL[i].powi(2) / (CANT_L * CANT_L) * (e_prime * i_m4 / (mat.density_kg_m3 * a_m2)).sqrt()
        / (2.0 * PI)
}

#[test]
fn cantilever_converges_and_lies_below_euler_bernoulli() {
    let levels = [(20, 2), (40, 4), (80, 8), (160, 16)];
    let fine = cantilever(320, 32, 0.3, Fem::default(), 4);
    println!(
        "fine 320x32: {:?} Hz (solve {:.2} s)",
        fine.freqs_hz, fine.wall_s
    );
    let mut prev_err: Option<Vec<f64>> = None;
    for (nx, ny) in levels {
        let m = cantilever(nx, ny, 0.3, Fem::default(), 4);
        let err: Vec<f64> = (0..4)
            .map(|i| rel(m.freqs_hz[i], fine.freqs_hz[i]))
            .collect();
        println!("{nx}x{ny}: {:?} Hz, rel err vs fine {:?}", m.freqs_hz, err);
        if let Some(p) = &prev_err {
            for i in 0..4 {
                let rate = (p[i] / err[i]).log2();
                println!("  mode {i}: observed order {rate:.2}");
                assert!(rate > 1.3, "mode {i} converges at order {rate}");
            }
        }
        prev_err = Some(err);
    }
    let eb: Vec<f64> = (0..4).map(|i| euler_bernoulli_hz(i, 0.3)).collect();
    println!("Euler-Bernoulli: {eb:?} Hz");
    let below = 1.0 - fine.freqs_hz[0] / eb[0];
    println!("fine f1 below EB by {:.3} %", 100.0 * below);
    assert!(
        below > 0.0 && below < 0.03,
        "f1 {} vs EB {}",
        fine.freqs_hz[0],
        eb[0]
    );
}

/// `(nx, ny, freqs_hz)` cases of the scikit-fem fixture (a tiny reader: the crate has no
/// JSON dependency).
fn skfem_cases() -> Vec<(usize, usize, Vec<f64>)> {
    let text = include_str!("../../../tests/fixtures/modal/skfem_cantilever.json");
    let num_after = |s: &str, key: &str| -> usize {
        let at = s.find(key).expect("key in fixture") + key.len();
        s[at..]
            .trim_start()
            .split(|c: char| !c.is_ascii_digit())
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    text.split("\"nx\":")
        .skip(1)
        .map(|case| {
            let case = format!("\"nx\":{case}");
            let nx = num_after(&case, "\"nx\":");
            let ny = num_after(&case, "\"ny\":");
            let start = case.find('[').unwrap() + 1;
            let end = case.find(']').unwrap();
            let freqs = case[start..end]
                .split(',')
                .map(|x| x.trim().parse().unwrap())
                .collect();
            (nx, ny, freqs)
        })
        .collect()
}

#[test]
fn cantilever_matches_scikit_fem() {
    let cases = skfem_cases();
    assert_eq!(cases.len(), 3);
    let mut worst = 0.0f64;
    for (nx, ny, peer) in cases {
        let ours = cantilever(nx, ny, 0.3, Fem::default(), 4);
        for (a, b) in ours.freqs_hz.iter().zip(&peer) {
            worst = worst.max(rel(*a, *b));
        }
    }
    println!("max relative difference vs scikit-fem: {worst:.2e}");
    assert!(worst < 1e-8, "{worst}");
}

#[test]
fn selective_reduced_integration_removes_volumetric_locking() {
    // Nearly incompressible plane strain (nu = 0.4999): fully integrated Q4 locks;
    // the reference is the SRI solution on a fine mesh and EB with E' = E / (1 - nu^2).
    let nu = 0.4999;
    let eb = euler_bernoulli_hz(0, nu);
    let full = cantilever(40, 4, nu, Fem::default(), 1).freqs_hz[0];
    let sri = cantilever(
        40,
        4,
        nu,
        Fem {
            quad_integration: QuadIntegration::SelectiveReduced,
            ..Fem::default()
        },
        1,
    )
    .freqs_hz[0];
    println!("nu = {nu}: EB {eb:.5} Hz, Q4 full {full:.5} Hz, Q4 SRI {sri:.5} Hz");
    assert!(
        full / eb > 1.3,
        "full integration should lock: {full} vs {eb}"
    );
    assert!(rel(sri, eb) < 0.03, "SRI {sri} vs EB {eb}");
    // At nu = 0.49 (the cupula) full integration works but is stiffer than SRI.
    let full49 = cantilever(40, 4, 0.49, Fem::default(), 1).freqs_hz[0];
    let sri49 = cantilever(
        40,
        4,
        0.49,
        Fem {
            quad_integration: QuadIntegration::SelectiveReduced,
            ..Fem::default()
        },
        1,
    )
    .freqs_hz[0];
    println!(
        "nu = 0.49: EB {:.5} Hz, Q4 full {full49:.5} Hz, Q4 SRI {sri49:.5} Hz",
        euler_bernoulli_hz(0, 0.49)
    );
    assert!(full49 > sri49);
}

fn cupula_mats() -> [Material; 3] {
    [
        Material::cupula(),
        Material::endolymph_soft_solid(),
        Material::otoconia(),
    ]
}

#[test]
fn cupula_2d_levels_converge() {
    let g = CupulaGeometry::default();
    let mut f1 = Vec::new();
    for (nx, ny) in CUPULA_2D_LEVELS {
        let mesh = cupula_2d(&g, nx, ny);
        let (_, modes) = modes_2d(
            &Fem::default(),
            &mesh,
            &cupula_mats(),
            4,
            EigenOptions::default(),
        )
        .unwrap();
        println!(
            "2D cupula {nx}x{ny} ({} nodes, {} quads): {:?} Hz",
            mesh.n_nodes(),
            mesh.quads.len(),
            modes.freqs_hz
        );
        assert!(modes.residuals.iter().all(|&r| r < 1e-10));
        f1.push(modes.freqs_hz[0]);
    }
    let d: Vec<f64> = f1.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    println!("successive differences of f1: {d:?} Hz");
    assert!(d[1] < d[0] && d[2] < d[1], "{d:?}");
    let s = scale_for_frequency(f1[3], 52.0);
    println!(
        "scale for a 52 Hz first mode (M4): {s:.4} (height {:.3} mm)",
        s * g.height_m * 1e3
    );
}

#[test]
fn frequencies_scale_inversely_with_size() {
    let g = CupulaGeometry::default();
    let (nx, ny) = CUPULA_2D_LEVELS[1];
    let f = |geom: &CupulaGeometry| {
        modes_2d(
            &Fem::default(),
            &cupula_2d(geom, nx, ny),
            &cupula_mats(),
            1,
            EigenOptions::default(),
        )
        .unwrap()
        .1
        .freqs_hz[0]
    };
    let f1 = f(&g);
    let s = scale_for_frequency(f1, 52.0);
    let fs = f(&g.scaled(s));
    println!("M2: f1 = {f1:.4} Hz; scaled by {s:.4}: {fs:.6} Hz");
    assert!(rel(fs, 52.0) < 1e-9, "{fs}");
}

#[test]
fn cupula_with_endolymph_and_otoconia() {
    let g = CupulaGeometry::default();
    let (nx, ny, ns) = CUPULA_2D_ENDOLYMPH_LEVEL;
    let mesh = cupula_2d_with_endolymph(&g, 2.4e-3, nx, ny, ns);
    let (_, with) = modes_2d(
        &Fem::default(),
        &mesh,
        &cupula_mats(),
        4,
        EigenOptions::default(),
    )
    .unwrap();
    let (_, alone) = modes_2d(
        &Fem::default(),
        &cupula_2d(&g, nx, ny),
        &cupula_mats(),
        4,
        EigenOptions::default(),
    )
    .unwrap();
    println!(
        "2D with endolymph ({} nodes, {} quads): {:?} Hz; alone {:?} Hz",
        mesh.n_nodes(),
        mesh.quads.len(),
        with.freqs_hz,
        alone.freqs_hz
    );
    assert!(with.residuals.iter().all(|&r| r < 1e-10));
    assert!(with.freqs_hz[0] > 0.0);
    let (nx, ny) = CUPULA_2D_LEVELS[2];
    let base = modes_2d(
        &Fem::default(),
        &cupula_2d(&g, nx, ny),
        &cupula_mats(),
        2,
        EigenOptions::default(),
    )
    .unwrap()
    .1;
    for count in 1..=3 {
        let mut mesh = cupula_2d(&g, nx, ny);
        let changed = add_inclusions(&mut mesh, &otoconia_on_cupula(&g, count, 0.06e-3), 2);
        assert!(changed >= count, "{changed}");
        let (_, m) = modes_2d(
            &Fem::default(),
            &mesh,
            &cupula_mats(),
            2,
            EigenOptions::default(),
        )
        .unwrap();
        println!(
            "M3 with {count} otoconia ({changed} elements): {:?} Hz (none: {:?})",
            m.freqs_hz, base.freqs_hz
        );
        // The 1e6 stiffness contrast lifts the relative residual's floor above 1e-10; the
        // backward error is the meaningful check.
        assert!(
            m.backward_errors.iter().all(|&r| r < 1e-12),
            "{:?}",
            m.backward_errors
        );
    }
}

#[test]
fn cupula_3d_levels() {
    let g = CupulaGeometry::default();
    let mut f = Vec::new();
    for (nx, ny, nz) in CUPULA_3D_LEVELS {
        let mesh = cupula_3d(&g, nx, ny, nz);
        let (sys, modes) = modes_3d(
            &Fem::default(),
            &mesh,
            &cupula_mats(),
            4,
            EigenOptions::default(),
        )
        .unwrap();
        println!(
            "3D cupula {nx}x{ny}x{nz} ({} nodes, {} tets, {} free DOFs): {:?} Hz, solve {:.3} s (debug build), Krylov {}",
            mesh.n_nodes(), mesh.tets.len(), sys.dofs.n_free(), modes.freqs_hz, modes.wall_s, modes.krylov_dim
        );
        assert!(
            modes.residuals.iter().all(|&r| r < 1e-10),
            "{:?}",
            modes.residuals
        );
        check_m_orthonormal(&sys.m, &modes);
        f.push(modes.freqs_hz[0]);
    }
    // Tet4 converges from above.
    assert!(f.windows(2).all(|w| w[1] < w[0] * 1.001), "{f:?}");
}

#[test]
fn expand_puts_zeros_at_clamped_nodes() {
    let mesh = rectangle(CANT_L, CANT_H, 6, 2);
    let (sys, modes) = modes_2d(
        &Fem::default(),
        &mesh,
        &[cantilever_material(0.3)],
        1,
        EigenOptions::default(),
    )
    .unwrap();
    let full = sys.dofs.expand(&modes.vectors[0]);
    assert_eq!(full.len(), 2 * mesh.n_nodes());
    for (n, &c) in mesh.clamped.iter().enumerate() {
        if c {
            assert_eq!((full[2 * n], full[2 * n + 1]), (0.0, 0.0));
        }
    }
    assert!(full.iter().any(|&v| v != 0.0));
}

#[test]
fn cupula_2d_coarse_levels_converge() {
    let g = CupulaGeometry::default();
    let f1: Vec<f64> = CUPULA_2D_LEVELS[..3]
        .iter()
        .map(|&(nx, ny)| {
            modes_2d(
                &Fem::default(),
                &cupula_2d(&g, nx, ny),
                &cupula_mats(),
                1,
                EigenOptions::default(),
            )
            .unwrap()
            .1
            .freqs_hz[0]
        })
        .collect();
    assert!((f1[2] - f1[1]).abs() < (f1[1] - f1[0]).abs(), "{f1:?}");
}

#[test]
fn cupula_3d_coarse_level_is_accurate() {
    let g = CupulaGeometry::default();
    let (nx, ny, nz) = CUPULA_3D_LEVELS[0];
    let mesh = cupula_3d(&g, nx, ny, nz);
    assert_eq!(mesh.n_nodes(), 350);
    let (sys, modes) = modes_3d(
        &Fem::default(),
        &mesh,
        &cupula_mats(),
        4,
        EigenOptions::default(),
    )
    .unwrap();
    assert!(
        modes.residuals.iter().all(|&r| r < 1e-10),
        "{:?}",
        modes.residuals
    );
    check_m_orthonormal(&sys.m, &modes);
}

// ---------------------------------------------------------------------------------
// Average nodal pressure tetrahedron (Bonet & Burton 1998).

use super::fem::TetFormulation;
use super::mesh::{mapped_tets, Mesh3};
use super::sparse::norm;

fn anp() -> Fem {
    Fem {
        tet_formulation: TetFormulation::AverageNodalPressure,
        ..Fem::default()
    }
}

fn box_modes(fem: &Fem, l: [f64; 3], n: [usize; 3], mat: Material, k: usize) -> Modes {
    let mesh = box_mesh(l[0], l[1], l[2], n[0], n[1], n[2]);
    modes_3d(fem, &mesh, &[mat], k, EigenOptions::default())
        .unwrap()
        .1
}

/// Timoshenko cantilever (clamped-free), first bending mode, Hz: the root `b` of Huang's
/// frequency equation (T. C. Huang 1961, "The effect of rotatory inertia and of shear
/// deformation on the frequency and normal mode equations of uniform beams with simple
/// end conditions", J. Appl. Mech. 28:579-584)
/// `2 + [b^2 (r^2 - s^2)^2 + 2] cosh(b a) cos(b c) - b (r^2 + s^2) / sqrt(1 - b^2 r^2 s^2)
/// sinh(b a) sin(b c) = 0`, `a, c = sqrt((-+(r^2 + s^2) + sqrt((r^2 - s^2)^2 + 4 / b^2)) /
/// 2)`, `b^2 = rho A w^2 L^4 / (E I)`, `r^2 = I / (A L^2)`, `s^2 = E I / (k A G L^2)`;
/// square section `h x h`, Cowper's shear coefficient `k = 10 (1 + nu) / (12 + 11 nu)`.
/// (Checked against a 2000-element 1D Timoshenko FE model: agreement to 2e-7; with `r =
/// s = 0` the equation is Euler-Bernoulli's `1 + cosh cos = 0`.)
fn timoshenko_cantilever_hz(mat: &Material, l: f64, h: f64) -> f64 {
    let nu = mat.poisson;
    let (a, i) = (h * h, h.powi(4) / 12.0);
    let kc = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu);
    let r2 = i / (a * l * l);
    let s2 = mat.youngs_pa * i / (kc * a * mat.shear_modulus_pa() * l * l);
    let f = |b: f64| {
        let q = ((r2 - s2).powi(2) + 4.0 / (b * b)).sqrt();
        let (al, be) = ((0.5 * (q - r2 - s2)).sqrt(), (0.5 * (q + r2 + s2)).sqrt());
        2.0 + (b * b * (r2 - s2).powi(2) + 2.0) * (b * al).cosh() * (b * be).cos()
            - b * (r2 + s2) / (1.0 - b * b * r2 * s2).sqrt() * (b * al).sinh() * (b * be).sin()
    };
    // Bisection on [2, 3.6] (Euler-Bernoulli: b = 1.875104^2 = 3.516).
    let (mut lo, mut hi) = (2.0, 3.6);
    assert!(f(lo) > 0.0 && f(hi) < 0.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let w = lo * (mat.youngs_pa * i / (mat.density_kg_m3 * a * l.powi(4))).sqrt();
    w / (2.0 * PI)
}

/// Euler-Bernoulli cantilever in 3D (modulus E), square section `h x h`, Hz.
fn euler_bernoulli_3d_hz(mat: &Material, l: f64, h: f64) -> f64 {
    let (a, i) = (h * h, h.powi(4) / 12.0);
    1.875104f64.powi(2) / (l * l) * (mat.youngs_pa * i / (mat.density_kg_m3 * a)).sqrt()
        / (2.0 * PI)
}

#[test]
fn anp_removes_volumetric_locking_of_a_3d_cantilever() {
    // 10 x 1 x 1 mm of cupula gel clamped at x = 0, 80 x 8 x 8 hexes of 6 tets (6561
    // nodes). Reference: Timoshenko (Huang's equation), which is 0.8 % below
    // Euler-Bernoulli at H/L = 0.1.
    let (l, h) = (10e-3, 1e-3);
    let n = [80, 8, 8];
    let mut anp_f = Vec::new();
    for nu in [0.49, 0.4999] {
        let mat = Material {
            poisson: nu,
            ..Material::cupula()
        };
        let eb = euler_bernoulli_3d_hz(&mat, l, h);
        let timo = timoshenko_cantilever_hz(&mat, l, h);
        let std = box_modes(&Fem::default(), [l, h, h], n, mat, 1).freqs_hz[0];
        let a = box_modes(&anp(), [l, h, h], n, mat, 1).freqs_hz[0];
        println!(
            "nu = {nu}: EB {eb:.5} Hz, Timoshenko {timo:.5} Hz ({:+.2} % vs EB); Tet4 {std:.5} Hz ({:+.1} % vs Timoshenko), ANP {a:.5} Hz ({:+.2} %)",
            100.0 * (timo / eb - 1.0),
            100.0 * (std / timo - 1.0),
            100.0 * (a / timo - 1.0)
        );
        assert!(timo < eb && timo > 0.98 * eb, "{timo} vs {eb}");
        // Tet4 converges from above (bending is still stiff on 8 layers): ANP within 4 %.
        assert!(a > timo && a < 1.04 * timo, "ANP {a} vs Timoshenko {timo}");
        // Standard Tet4 locks: measured +20 % at nu = 0.49, +380 % at nu = 0.4999.
        let lock = if nu == 0.49 { 1.15 } else { 3.0 };
        assert!(std > lock * timo, "Tet4 {std} vs Timoshenko {timo}");
        anp_f.push(a);
    }
    // Locking-free: ANP hardly notices nu -> 0.5.
    assert!(rel(anp_f[1], anp_f[0]) < 0.01, "{anp_f:?}");
}

#[test]
fn anp_and_standard_tet4_converge_to_the_same_frequency_at_nu_0_3() {
    // A stubby cantilever box 1 x 0.5 x 0.4 m, E = 1000 Pa, nu = 0.3: no locking, so
    // both formulations must converge to the same first two frequencies. The reference
    // is each formulation's Richardson extrapolation (observed order) from 3 levels.
    let mat = cantilever_material(0.3);
    let l = [1.0, 0.5, 0.4];
    let levels = [[4, 2, 2], [8, 4, 4], [16, 8, 8], [32, 16, 16]];
    let mut fs: Vec<[Vec<f64>; 2]> = Vec::new();
    for n in levels {
        let s = box_modes(&Fem::default(), l, n, mat, 2).freqs_hz;
        let a = box_modes(&anp(), l, n, mat, 2).freqs_hz;
        println!("{n:?}: Tet4 {s:?} Hz, ANP {a:?} Hz");
        fs.push([s, a]);
    }
    for mode in 0..2 {
        let mut ext = [0.0; 2];
        for (k, e) in ext.iter_mut().enumerate() {
            let (f0, f1, f2) = (fs[1][k][mode], fs[2][k][mode], fs[3][k][mode]);
            let ratio = (f0 - f1) / (f1 - f2);
            assert!(
                ratio > 1.5,
                "mode {mode} form {k}: not converging {f0} {f1} {f2}"
            );
            *e = f2 - (f1 - f2) / (ratio - 1.0);
        }
        let gaps: Vec<f64> = fs.iter().map(|f| rel(f[1][mode], f[0][mode])).collect();
        println!(
            "mode {}: extrapolated Tet4 {:.5} Hz, ANP {:.5} Hz (differ {:.2e}); Tet4-ANP gap per level {gaps:?}",
            mode + 1,
            ext[0],
            ext[1],
            rel(ext[1], ext[0])
        );
        assert!(rel(ext[1], ext[0]) < 3e-3, "{ext:?}");
        assert!(gaps.windows(2).all(|g| g[1] < 0.6 * g[0]), "{gaps:?}");
    }
}

/// A distorted 3 x 3 x 3-hex cube with two regions (x < 0.5: region 0).
fn distorted_two_region_cube() -> Mesh3 {
    let mut mesh = mapped_tets(3, 3, 3, |u, v, w| {
        let bump = |t: f64| t * (1.0 - t);
        [
            u + 0.3 * bump(v) * bump(w) + 0.1 * v,
            0.8 * v + 0.25 * bump(u) * bump(w),
            1.2 * w + 0.2 * bump(u) * bump(v) - 0.1 * u,
        ]
    });
    for (e, tet) in mesh.tets.iter().enumerate() {
        let cx: f64 = tet.iter().map(|&n| mesh.nodes[n][0]).sum::<f64>() / 4.0;
        mesh.region[e] = u8::from(cx >= 0.55);
    }
    mesh
}

fn tet_volume(mesh: &Mesh3, e: usize) -> f64 {
    let x = |a: usize| mesh.nodes[mesh.tets[e][a]];
    let d = |a: usize| [x(a)[0] - x(0)[0], x(a)[1] - x(0)[1], x(a)[2] - x(0)[2]];
    let (a, b, c) = (d(1), d(2), d(3));
    (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
        + a[2] * (b[0] * c[1] - b[1] * c[0]))
        .abs()
        / 6.0
}

#[test]
fn anp_passes_the_patch_test() {
    let mesh = distorted_two_region_cube();
    let mats = [cantilever_material(0.3), cantilever_material(0.4999)];
    let n = mesh.n_nodes();
    let (kt, _) = anp().assemble_3d(&mesh, &mats).unwrap();
    let k = SparseMat::from_triplets(3 * n, &kt).unwrap();
    let field = |f: &dyn Fn([f64; 3]) -> [f64; 3]| -> Vec<f64> {
        mesh.nodes.iter().flat_map(|&p| f(p)).collect()
    };
    let scale = k.norm_inf();
    // Rigid motions: K u = 0.
    let rigid: [&dyn Fn([f64; 3]) -> [f64; 3]; 4] = [
        &|_| [1.0, -2.0, 0.5],
        &|p| [-p[1], p[0], 0.0],
        &|p| [p[2], 0.0, -p[0]],
        &|p| [0.0, -p[2], p[1]],
    ];
    for (i, f) in rigid.iter().enumerate() {
        let u = field(f);
        let ku = k.mul_vec(&u);
        let r = norm(&ku) / (scale * norm(&u));
        println!("rigid motion {i}: |K u| / (|K| |u|) = {r:.2e}");
        assert!(r < 1e-13, "rigid motion {i}: {r}");
    }
    // Linear field u = A x: constant strain eps = sym(A); strain energy per region
    // 1/2 V (lambda tr(eps)^2 + 2 mu eps:eps).
    let a = [
        [1e-3, 2e-4, -5e-4],
        [3e-4, -7e-4, 1e-4],
        [-2e-4, 6e-4, 4e-4],
    ];
    let u = field(&|p| {
        let mut r = [0.0; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i] += a[i][j] * p[j];
            }
        }
        r
    });
    let eps = |i: usize, j: usize| 0.5 * (a[i][j] + a[j][i]);
    let tr = eps(0, 0) + eps(1, 1) + eps(2, 2);
    let eps2: f64 = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| eps(i, j).powi(2))
        .sum();
    let mut vol = [0.0; 2];
    for e in 0..mesh.tets.len() {
        vol[mesh.region[e] as usize] += tet_volume(&mesh, e);
    }
    assert!(vol[0] > 0.1 && vol[1] > 0.1, "{vol:?}");
    let exact: f64 = (0..2)
        .map(|r| {
            let (lam, mu) = (mats[r].lame_lambda_pa(), mats[r].shear_modulus_pa());
            0.5 * vol[r] * (lam * tr * tr + 2.0 * mu * eps2)
        })
        .sum();
    let energy = 0.5 * k.inner(&u, &u);
    println!(
        "linear field: energy {energy:.12e}, analytic {exact:.12e}, rel {:.2e}",
        rel(energy, exact)
    );
    assert!(rel(energy, exact) < 1e-12, "{energy} vs {exact}");
    // Constant stress in one material: no force at interior nodes (single region).
    let one = [cantilever_material(0.4999); 2];
    let (kt1, _) = anp().assemble_3d(&mesh, &one).unwrap();
    let k1 = SparseMat::from_triplets(3 * n, &kt1).unwrap();
    let f = k1.mul_vec(&u);
    let fmax = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst = 0.0f64;
    for node in 0..n {
        // Interior grid points (4 x 4 x 4 nodes, x fastest): off the cube's faces.
        let (i, j, kk) = (node % 4, (node / 4) % 4, node / 16);
        if [i, j, kk].iter().all(|&c| c != 0 && c != 3) {
            for c in 0..3 {
                worst = worst.max(f[3 * node + c].abs());
            }
        }
    }
    println!("constant stress: max interior force {worst:.2e} (max boundary {fmax:.2e})");
    assert!(worst < 1e-12 * fmax, "{worst} vs {fmax}");
}
