//! What each run of a sweep is judged by ([`Outcome`], from the run's clinical
//! summary), and how each parameter moves each outcome over the sweep
//! ([`sensitivity`]).

use vestib_sim::eye::Nystagmus;
use vestib_sim::summary::Summary;

/// The outcome measures of one run.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Outcome {
    /// Mass fraction of the loose otoconia that ended repositioned (in the utricle):
    /// [`Summary::clearance`]; `None` without loose otoconia.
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
    /// The outcome of a run that `summary` sums up (its clearance is the summary's:
    /// [`Summary::clearance`], the repositioned fraction of the loose otoconia's mass).
    pub fn of(summary: &Summary) -> Self {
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
            clearance: summary.clearance,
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

    fn summary(clearance: Option<f64>, nystagmus: Vec<Nystagmus>) -> Summary {
        Summary {
            duration_s: 1.0,
            steps: 1,
            dt_s: 1.0,
            integrator: String::new(),
            wall_time_s: 0.0,
            real_time_factor: 0.0,
            threshold_pl: 30.0,
            canals: Vec::new(),
            otoconia: Vec::new(),
            clearance,
            nystagmus,
            notes: Vec::new(),
        }
    }

    #[test]
    fn the_strongest_episode_gives_latency_and_duration() {
        let s = summary(
            Some(0.25),
            vec![
                episode(2.0, 5.0, 10.0),
                episode(6.0, 1.0, 20.0),
                episode(6.0, 9.0, 1.0),
            ],
        );
        let o = Outcome::of(&s);
        assert_eq!(o.peak_spv_deg_s, 6.0);
        assert_eq!(
            (o.latency_s, o.duration_s, o.episodes),
            (Some(1.0), Some(20.0), 3)
        );
        assert_eq!(
            o.values(),
            [Some(0.25), Some(6.0), Some(1.0), Some(20.0), Some(3.0)]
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
