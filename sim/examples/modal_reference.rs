//! Fine-mesh references for the cupula modal models: which method is closer to
//! converged at the thesis' finest level M4.
//!
//! `cargo run --release -p vestib-sim --example modal_reference -- 3d 2 3` solves the
//! 3D cupula with FEM (standard Tet4), FEM-ANP and (up to `rpim_max` times M4) RPIM on
//! M4 and on meshes `2x` and `3x` finer than M4 in each direction; `-- 2d 2 4` does the
//! 2D cupula with fully integrated Q4, selective reduced Q4 and RPIM. Per mode it prints
//! the frequency and the share of the squared displacement along the canal (x).
//! Optional `--rpim-max K` (default 1) limits RPIM to refinement factors <= K.

use std::time::Instant;
use vestib_sim::modal::eigen::EigenOptions;
use vestib_sim::modal::fem::{Discretization, Fem, QuadIntegration, TetFormulation};
use vestib_sim::modal::geometry::{self, CupulaGeometry};
use vestib_sim::modal::material::Material;
use vestib_sim::modal::rpim::Rpim;

fn x_share(v: &[f64], dim: usize) -> f64 {
    let (x, all) = v.chunks(dim).fold((0.0, 0.0), |(x, a), u| {
        (x + u[0] * u[0], a + u.iter().map(|c| c * c).sum::<f64>())
    });
    x / all
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dim3 = args.first().map(String::as_str) != Some("2d");
    let mut factors: Vec<usize> = Vec::new();
    let mut rpim_max = 1;
    let mut it = args.iter().skip(1);
    while let Some(a) = it.next() {
        if a == "--rpim-max" {
            rpim_max = it.next().and_then(|s| s.parse().ok()).unwrap_or(1);
        } else if let Ok(f) = a.parse() {
            factors.push(f);
        }
    }
    if factors.is_empty() {
        factors = vec![1, 2];
    }
    if !factors.contains(&1) {
        factors.insert(0, 1);
    }
    let g = CupulaGeometry::default();
    let mats = [Material::cupula()];
    let sri = Fem {
        quad_integration: QuadIntegration::SelectiveReduced,
        ..Fem::default()
    };
    let anp = Fem {
        tet_formulation: TetFormulation::AverageNodalPressure,
        ..Fem::default()
    };
    let full = Fem::default();
    let rpim = Rpim::default();
    let n_modes = 6;
    for &f in &factors {
        let methods: Vec<&dyn Discretization> = if dim3 {
            vec![&anp, &full, &rpim]
        } else {
            vec![&sri, &full, &rpim]
        };
        for m in methods {
            if m.name().starts_with("RPIM") && f > rpim_max {
                continue;
            }
            let t = Instant::now();
            let (nodes, sys, modes) = if dim3 {
                let (nx, ny, nz) = geometry::CUPULA_3D_LEVELS[3];
                let mesh = geometry::cupula_3d(&g, f * nx, f * ny, f * nz);
                let (s, md) =
                    vestib_sim::modal::modes_3d(m, &mesh, &mats, n_modes, EigenOptions::default())
                        .expect("solve");
                (mesh.n_nodes(), s, md)
            } else {
                let (nx, ny) = geometry::CUPULA_2D_LEVELS[3];
                let mesh = geometry::cupula_2d(&g, f * nx, f * ny);
                let (s, md) =
                    vestib_sim::modal::modes_2d(m, &mesh, &mats, n_modes, EigenOptions::default())
                        .expect("solve");
                (mesh.n_nodes(), s, md)
            };
            let d = if dim3 { 3 } else { 2 };
            let shares: Vec<String> = modes
                .vectors
                .iter()
                .map(|v| format!("{:.2}", x_share(&sys.dofs.expand(v), d)))
                .collect();
            let freqs: Vec<String> = modes.freqs_hz.iter().map(|f| format!("{f:.4}")).collect();
            println!(
                "{} | M4 x {f} | {nodes} nodes | {} s | f (Hz) {} | x share {}",
                m.name(),
                format_args!("{:.1}", t.elapsed().as_secs_f64()),
                freqs.join(" "),
                shares.join(" ")
            );
        }
    }
}
