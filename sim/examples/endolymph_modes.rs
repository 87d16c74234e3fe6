//! Which modes of the 2D cupula-in-endolymph model move the cupula?
//!
//! `cargo run --release -p vestib-sim --example endolymph_modes -- [level] [chamber/thickness]
//! [endolymph nu] [fem|fem-sri|rpim] [modes] [shift Hz]` (defaults 4, 4, 0.49, fem-sri, 12, 0: the
//! lowest modes; a shift gives the modes nearest it) builds the
//! mesh as `vestib simulate` does for `endolymph = true` and prints per mode the
//! frequency and the share of kinetic energy `phi^T M_r phi / phi^T M phi` in the cupula
//! (region 0) and the endolymph (region 1), with `M_r` the consistent FEM mass of the
//! region's elements. It also prints the cupula alone on the same cupula mesh.

use vestib_sim::modal::eigen::EigenOptions;
use vestib_sim::modal::fem::{Discretization, Fem, QuadIntegration};
use vestib_sim::modal::geometry::{self, CupulaGeometry};
use vestib_sim::modal::material::Material;
use vestib_sim::modal::mesh::Mesh2;
use vestib_sim::modal::rpim::Rpim;

fn quad_form(t: &[(usize, usize, f64)], u: &[f64]) -> f64 {
    t.iter().map(|&(i, j, v)| u[i] * v * u[j]).sum()
}

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: &str| a.get(i).cloned().unwrap_or_else(|| d.to_string());
    let level: usize = arg(0, "4").parse().unwrap();
    let chamber: f64 = arg(1, "4").parse().unwrap();
    let nu: f64 = arg(2, "0.49").parse().unwrap();
    let method = arg(3, "fem-sri");
    let n_modes: usize = arg(4, "12").parse().unwrap();
    let shift_hz: f64 = arg(5, "0").parse().unwrap();
    let opts = EigenOptions {
        shift_rad2_s2: (2.0 * std::f64::consts::PI * shift_hz).powi(2),
        ..EigenOptions::default()
    };
    let g = CupulaGeometry::default();
    let (ex, ey, side) = geometry::CUPULA_2D_ENDOLYMPH_LEVEL;
    let f = level as f64 / 2.0;
    let scale = |n: usize| ((n as f64 * f).round() as usize).max(2);
    // Keep the endolymph element size: more side columns for a longer chamber.
    let side_n = ((scale(side) as f64) * (chamber - 1.0) / 3.0)
        .round()
        .max(2.0) as usize;
    let mesh = geometry::cupula_2d_with_endolymph(
        &g,
        chamber * g.thickness_m,
        scale(ex),
        scale(ey),
        side_n,
    );
    let endo = Material {
        poisson: nu,
        ..Material::endolymph_soft_solid()
    };
    let mats = [Material::cupula(), endo];
    let disc: Box<dyn Discretization> = match method.as_str() {
        "fem" => Box::new(Fem::default()),
        "fem-sri" => Box::new(Fem {
            quad_integration: QuadIntegration::SelectiveReduced,
            ..Fem::default()
        }),
        "rpim" => Box::new(Rpim::default()),
        other => panic!("method {other}"),
    };
    let (sys, modes) =
        vestib_sim::modal::modes_2d(disc.as_ref(), &mesh, &mats, n_modes, opts).expect("solve");
    // Consistent FEM mass per region.
    let region_mass = |r: u8| {
        let sub = Mesh2 {
            quads: mesh
                .quads
                .iter()
                .zip(&mesh.region)
                .filter(|(_, &g)| g == r)
                .map(|(q, _)| *q)
                .collect(),
            region: mesh.region.iter().copied().filter(|&g| g == r).collect(),
            ..mesh.clone()
        };
        Fem::default().assemble_2d(&sub, &mats).unwrap().1
    };
    let (m0, m1) = (region_mass(0), region_mass(1));
    println!(
        "{} | level {level} | chamber {chamber} x thickness = {:.2} mm | endolymph nu {nu} | {} nodes, {} quads, {} side columns",
        disc.name(),
        chamber * g.thickness_m * 1e3,
        mesh.n_nodes(),
        mesh.quads.len(),
        side_n
    );
    // The cupula alone on the same cupula grid (its nodes are the combined mesh's
    // columns side_n ..= side_n + nx), for a MAC over the cupula in the M_0 metric.
    let (nx, ny) = (scale(ex), scale(ey));
    let (asys, amodes) = vestib_sim::modal::modes_2d(
        disc.as_ref(),
        &geometry::cupula_2d(&g, nx, ny),
        &mats,
        1,
        EigenOptions::default(),
    )
    .unwrap();
    let alone = amodes.freqs_hz[0];
    let psi_a = asys.dofs.expand(&amodes.vectors[0]);
    let ncols = nx + 2 * side_n;
    let mut psi = vec![0.0; 2 * mesh.n_nodes()];
    for j in 0..=ny {
        for i in 0..=nx {
            let (a, b) = (j * (nx + 1) + i, j * (ncols + 1) + i + side_n);
            psi[2 * b] = psi_a[2 * a];
            psi[2 * b + 1] = psi_a[2 * a + 1];
        }
    }
    let m0psi: Vec<f64> = {
        let mut y = vec![0.0; psi.len()];
        for &(i, j, v) in &m0 {
            y[i] += v * psi[j];
        }
        y
    };
    let psi_n = quad_form(&m0, &psi);
    let mut first = None;
    let mut best_mac = (0.0, 0);
    let (mut w_sum, mut wf2_sum) = (0.0, 0.0);
    for (k, v) in modes.vectors.iter().enumerate() {
        let u = sys.dofs.expand(v);
        let (e0, e1) = (quad_form(&m0, &u), quad_form(&m1, &u));
        let share = e0 / (e0 + e1);
        if share >= 0.5 && first.is_none() {
            first = Some(k);
        }
        let proj: f64 = u.iter().zip(&m0psi).map(|(a, b)| a * b).sum();
        let mac = proj * proj / (e0 * psi_n);
        // Fraction of the whole mode's kinetic energy carried by the cupula-alone shape.
        let part = proj * proj / (psi_n * (e0 + e1));
        w_sum += part;
        wf2_sum += part * modes.freqs_hz[k].powi(2);
        if part > best_mac.0 {
            best_mac = (part, k);
        }
        println!(
            "  mode {:2}: {:8.4} Hz  cupula share {share:.3}  endolymph share {:.3}  MAC(cupula, alone mode 1) {mac:.3}  alone-shape share {part:.3}",
            k + 1,
            modes.freqs_hz[k],
            e1 / (e0 + e1)
        );
    }
    println!(
        "  largest alone-shape share: mode {} at {:.4} Hz ({:.3}); sum over these modes {w_sum:.3}, share-weighted rms frequency {:.4} Hz",
        best_mac.1 + 1,
        modes.freqs_hz[best_mac.1],
        best_mac.0,
        (wf2_sum / w_sum).sqrt()
    );
    match first {
        Some(k) => println!(
            "  cupula mode: {} at {:.4} Hz; cupula alone ({}x{}): {alone:.4} Hz; change {:+.1} %",
            k + 1,
            modes.freqs_hz[k],
            scale(ex),
            scale(ey),
            100.0 * (modes.freqs_hz[k] / alone - 1.0)
        ),
        None => println!("  no mode with cupula share >= 0.5 among the lowest {n_modes}; cupula alone {alone:.4} Hz"),
    }
}
