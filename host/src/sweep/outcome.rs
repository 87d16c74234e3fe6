//! What each run of a sweep is judged by ([`Outcome`], from the run's clinical
//! summary), and how each parameter moves each outcome over the sweep
//! ([`sensitivity`]).

use vestib_sim::eye::Nystagmus;
use vestib_sim::scene::Scene;
use vestib_sim::summary::Summary;

/// The outcome measures of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Mass fraction of the loose otoconia that ended repositioned (in the utricle):
    /// sum of rho r^3 over the repositioned / over all loose ones; `None` without loose
    /// otoconia.
    pub clearance: Option<f64>,
    /// Largest peak slow-phase velocity over the positional nystagmus episodes, deg/s
    /// (0 without an episode).
    pub peak_spv_deg_s: f64,
    /// Latency of that strongest episode, s (`None` without an episode).
    pub latency_s: Option<f64>,
    /// Duration of that strongest episode, s.
    pub duration_s: Option<f64>,
    /// Positional nystagmus episodes.
    pub episodes: usize,
}

/// The outcome columns of `sweep.csv`, in [`Outcome::values`]' order.
pub const OUTCOME_COLUMNS: [&str; 5] = [
    "clearance",
    "peak_spv_deg_s",
    "latency_s",
    "duration_s",
    "episodes",
];

impl Outcome {
    /// The outcome of a run of `scene` that `summary` sums up (the otoconia's densities
    /// come from the scene, in the summary's id order).
    pub fn of(scene: &Scene, summary: &Summary) -> Self {
        let (mut cleared, mut loose) = (0.0, 0.0);
        for o in summary.otoconia.iter().filter(|o| !o.attached) {
            let density = scene
                .otoconia
                .get(o.id)
                .map_or(vestib_sim::constants::OTOCONIA_DENSITY_KG_M3, |d| {
                    d.params.density_kg_m3
                });
            let mass = density * o.radius_um.powi(3);
            loose += mass;
            if o.repositioned {
                cleared += mass;
            }
        }
        // The first of equally strong episodes.
        let strongest =
            summary
                .nystagmus
                .iter()
                .fold(None, |best: Option<&Nystagmus>, n| match best {
                    Some(b) if n.peak_spv_deg_s <= b.peak_spv_deg_s => Some(b),
                    _ => Some(n),
                });
        Outcome {
            clearance: (loose > 0.0).then(|| cleared / loose),
            peak_spv_deg_s: strongest.map_or(0.0, |n| n.peak_spv_deg_s),
            latency_s: strongest.map(|n| n.latency_s),
            duration_s: strongest.map(|n| n.duration_s),
            episodes: summary.nystagmus.len(),
        }
    }

    /// The measures in [`OUTCOME_COLUMNS`]' order; `None` where a measure is empty.
    pub fn values(&self) -> [Option<f64>; 5] {
        [
            self.clearance,
            Some(self.peak_spv_deg_s),
            self.latency_s,
            self.duration_s,
            Some(self.episodes as f64),
        ]
    }
}

/// How one outcome moves with one parameter over a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Sensitivity {
    /// Mean of the outcome over the runs whose parameter value is in the lowest fifth
    /// of its range (`None` if the outcome is empty there).
    pub low_mean: Option<f64>,
    /// The same over the highest fifth.
    pub high_mean: Option<f64>,
    /// Spearman's rank correlation of parameter and outcome over the runs where the
    /// outcome is not empty (`None` with fewer than 3, or either constant).
    pub spearman_rho: Option<f64>,
}

/// Smallest and largest non-empty value of each outcome, `None` where all are empty.
pub fn ranges(outcomes: &[Outcome]) -> [Option<(f64, f64)>; 5] {
    let mut out = [None; 5];
    for o in outcomes {
        for (r, v) in out.iter_mut().zip(o.values()) {
            if let Some(v) = v {
                *r = Some(r.map_or((v, v), |(a, b): (f64, f64)| (a.min(v), b.max(v))));
            }
        }
    }
    out
}

/// Per parameter (`values[run][j]` over `lo_hi[j]`), per outcome: its [`Sensitivity`].
pub fn sensitivity(
    values: &[Vec<f64>],
    lo_hi: &[(f64, f64)],
    outcomes: &[Outcome],
) -> Vec<[Sensitivity; 5]> {
    lo_hi
        .iter()
        .enumerate()
        .map(|(j, &(lo, hi))| {
            let fifth = 0.2 * (hi - lo);
            std::array::from_fn(|k| {
                let pairs: Vec<(f64, f64)> = values
                    .iter()
                    .zip(outcomes)
                    .filter_map(|(row, o)| o.values()[k].map(|y| (row[j], y)))
                    .collect();
                let mean_where = |keep: &dyn Fn(f64) -> bool| {
                    let ys: Vec<f64> = pairs
                        .iter()
                        .filter(|(x, _)| keep(*x))
                        .map(|p| p.1)
                        .collect();
                    (!ys.is_empty()).then(|| ys.iter().sum::<f64>() / ys.len() as f64)
                };
                let (xs, ys): (Vec<f64>, Vec<f64>) = pairs.iter().copied().unzip();
                Sensitivity {
                    low_mean: mean_where(&|x| x <= lo + fifth),
                    high_mean: mean_where(&|x| x >= hi - fifth),
                    spearman_rho: (hi > lo)
                        .then(|| crate::study::stats::spearman(&xs, &ys).ok())
                        .flatten()
                        .map(|s| s.r),
                }
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;
    use vestib_sim::summary::OtoconiumSummary;

    fn scene(radii_um: &[(f64, Option<f64>)]) -> Scene {
        let mut text = String::from("[scene]\nname = \"t\"\n[labyrinth]\ncanals = [\"right\"]\n");
        for (r, rho) in radii_um {
            text += &format!("[[otoconia]]\ncanal = \"right-posterior\"\nradius_um = {r}\n");
            if let Some(rho) = rho {
                text += &format!("density_kg_m3 = {rho}\n");
            }
        }
        text += "[motion]\nkind = \"maneuver\"\nname = \"dix-hallpike\"\nside = \"right\"\n";
        Scene::from_toml(&text, Path::new("t.toml")).unwrap()
    }

    fn otoconium(
        id: usize,
        radius_um: f64,
        attached: bool,
        repositioned: bool,
    ) -> OtoconiumSummary {
        OtoconiumSummary {
            id,
            radius_um,
            attached,
            start: String::new(),
            final_location: String::new(),
            repositioned,
            verdict: String::new(),
            events: Vec::new(),
        }
    }

    fn episode(peak: f64, latency_s: f64, duration_s: f64) -> Nystagmus {
        Nystagmus {
            start_s: 0.0,
            end_s: duration_s,
            latency_s,
            duration_s,
            peak_spv_deg_s: peak,
            peak_t_s: 0.0,
            peak_slow_phase_dps: [0.0; 3],
            gravity_in_head: [0.0, 0.0, -1.0],
            fast_phase: Default::default(),
            description: String::new(),
        }
    }

    fn summary(otoconia: Vec<OtoconiumSummary>, nystagmus: Vec<Nystagmus>) -> Summary {
        Summary {
            duration_s: 1.0,
            steps: 1,
            dt_s: 1.0,
            integrator: String::new(),
            wall_time_s: 0.0,
            real_time_factor: 0.0,
            threshold_pl: 30.0,
            canals: Vec::new(),
            otoconia,
            nystagmus,
            notes: Vec::new(),
        }
    }

    #[test]
    fn clearance_is_the_mass_fraction_of_the_loose_otoconia() {
        // 10 um cleared, 20 um not: 10^3 / (10^3 + 20^3) = 1/9; the attached one
        // does not count.
        let sc = scene(&[(10.0, None), (20.0, None), (30.0, None)]);
        let s = summary(
            vec![
                otoconium(0, 10.0, false, true),
                otoconium(1, 20.0, false, false),
                otoconium(2, 30.0, true, true),
            ],
            Vec::new(),
        );
        let o = Outcome::of(&sc, &s);
        assert!((o.clearance.unwrap() - 1.0 / 9.0).abs() < 1e-15);
        assert_eq!(o.peak_spv_deg_s, 0.0);
        assert_eq!((o.latency_s, o.duration_s, o.episodes), (None, None, 0));
        // Densities weigh the mass: 10 um at 2 x the density of 20 um's 1500 kg/m^3.
        let sc = scene(&[(10.0, Some(3000.0)), (20.0, Some(1500.0))]);
        let s = summary(
            vec![
                otoconium(0, 10.0, false, true),
                otoconium(1, 20.0, false, false),
            ],
            Vec::new(),
        );
        let c = Outcome::of(&sc, &s).clearance.unwrap();
        assert!((c - 2000.0 / (2000.0 + 8000.0)).abs() < 1e-15, "{c}");
        // Without loose otoconia there is nothing to clear.
        let s = summary(vec![otoconium(0, 10.0, true, false)], Vec::new());
        assert_eq!(Outcome::of(&sc, &s).clearance, None);
    }

    #[test]
    fn the_strongest_episode_gives_latency_and_duration() {
        let sc = scene(&[(10.0, None)]);
        let s = summary(
            Vec::new(),
            vec![
                episode(2.0, 5.0, 10.0),
                episode(6.0, 1.0, 20.0),
                episode(6.0, 9.0, 1.0),
            ],
        );
        let o = Outcome::of(&sc, &s);
        assert_eq!(o.peak_spv_deg_s, 6.0);
        assert_eq!(
            (o.latency_s, o.duration_s, o.episodes),
            (Some(1.0), Some(20.0), 3)
        );
        assert_eq!(
            o.values(),
            [None, Some(6.0), Some(1.0), Some(20.0), Some(3.0)]
        );
    }

    #[test]
    fn sensitivity_reads_the_ends_of_each_range_and_the_rank_correlation() {
        // y = x^2 over x in 0..10 (11 runs), z constant.
        let values: Vec<Vec<f64>> = (0..=10).map(|i| vec![i as f64, 7.0]).collect();
        let outcomes: Vec<Outcome> = (0..=10)
            .map(|i| Outcome {
                clearance: None,
                peak_spv_deg_s: (i * i) as f64,
                latency_s: (i > 5).then_some(10.0 - i as f64),
                duration_s: Some(1.0),
                episodes: 1,
            })
            .collect();
        let s = sensitivity(&values, &[(0.0, 10.0), (7.0, 7.0)], &outcomes);
        let peak = &s[0][1];
        // Lowest fifth: x = 0, 1, 2 -> (0 + 1 + 4) / 3; highest: 8, 9, 10.
        assert_eq!(peak.low_mean, Some(5.0 / 3.0));
        assert_eq!(peak.high_mean, Some((64.0 + 81.0 + 100.0) / 3.0));
        assert_eq!(peak.spearman_rho, Some(1.0));
        let latency = &s[0][2];
        assert_eq!((latency.low_mean, latency.high_mean), (None, Some(1.0)));
        assert_eq!(latency.spearman_rho, Some(-1.0));
        // Constant outcome or constant parameter: no correlation.
        assert_eq!(s[0][3].spearman_rho, None);
        assert_eq!(s[1][1].spearman_rho, None);
        assert_eq!(
            s[0][0],
            Sensitivity {
                low_mean: None,
                high_mean: None,
                spearman_rho: None
            }
        );
        let r = ranges(&outcomes);
        assert_eq!(r[0], None);
        assert_eq!(r[1], Some((0.0, 100.0)));
        assert_eq!(r[2], Some((0.0, 4.0)));
    }
}
