//! Resource limits: how much one scene, run or file may ask for, checked before anything
//! is allocated or computed (issue 18). Each limit has a normal value, which no study
//! in the thesis or the literature comes near, and a large value that `--allow-large`
//! switches to for the rare run that truly needs it. A request beyond the limit in
//! force is an error that names the setting, the estimate and how to raise it.
//!
//! The host's limits (decompression, time-gap fills, permutations, cohort size) live in
//! `vestib::limits`, which re-exports these; ARCHITECTURE.md lists them all.

use core::sync::atomic::{AtomicBool, Ordering};

static ALLOW_LARGE: AtomicBool = AtomicBool::new(false);

/// Switches every [`Limit`] to its large value (`--allow-large`); set once, at start-up.
pub fn set_allow_large(on: bool) {
    ALLOW_LARGE.store(on, Ordering::Relaxed);
}

/// Whether `--allow-large` is in force.
pub fn allow_large() -> bool {
    ALLOW_LARGE.load(Ordering::Relaxed)
}

/// One resource limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limit {
    /// What is counted, as an error names it ("integrator steps per run").
    pub what: &'static str,
    /// The limit without `--allow-large`.
    pub normal: f64,
    /// The limit with `--allow-large`.
    pub large: f64,
}

impl Limit {
    /// The limit in force.
    pub fn get(&self) -> f64 {
        if allow_large() {
            self.large
        } else {
            self.normal
        }
    }

    /// Whether `value` is within the limit in force (false for NaN).
    pub fn allows(&self, value: f64) -> bool {
        value <= self.get()
    }

    /// The normal and large values as errors and the documentation print them.
    pub fn values(&self) -> (String, String) {
        (number(self.normal), number(self.large))
    }

    /// What an error appends: the limit in force and how to raise it.
    pub fn hint(&self) -> String {
        if allow_large() {
            format!(
                "at most {} {} even with --allow-large",
                number(self.large),
                self.what
            )
        } else {
            format!(
                "at most {} {} (--allow-large raises it to {})",
                number(self.normal),
                self.what,
                number(self.large)
            )
        }
    }
}

/// A limit as an error prints it: `1e8` for a round power of ten, else the number.
fn number(x: f64) -> String {
    if x >= 1e5 && (x / 10f64.powf(x.log10().floor())).fract() == 0.0 {
        format!("{x:.0e}")
    } else {
        format!("{x}")
    }
}

/// Integrator steps of one canal run (`duration_s / dt_s`): 1e8 is a day of head motion
/// at the default 1 ms step, a few minutes of wall time for the six canals; beyond it is
/// a typo in `duration_s` or `dt_s` (or a recording's time stamps), not a study.
pub const STEPS: Limit = Limit {
    what: "integrator steps per run",
    normal: 1e8,
    large: 1e10,
};

/// Output rows one canal run records: 1e7 is that day at the default 10 ms interval;
/// each row holds every canal's and otoconium's state (a few hundred bytes for the six
/// canals), so 1e7 rows are already gigabytes in memory.
pub const OUTPUT_ROWS: Limit = Limit {
    what: "output rows per run",
    normal: 1e7,
    large: 1e9,
};

/// `[scene] duration_s`, s: a day (the step limit at the default 1 ms step).
pub const DURATION_S: Limit = Limit {
    what: "seconds of simulated time",
    normal: 86_400.0,
    large: 31_622_400.0,
};

/// Otoconia in one scene, summed over every `[[otoconia]]` table (`count` x
/// `population`): 10 000 is a few times what a BPPV canal plausibly holds (a clot of
/// hundreds to thousands) and keeps a run's traces under a gigabyte at the output limit.
pub const OTOCONIA: Limit = Limit {
    what: "otoconia per scene",
    normal: 1e4,
    large: 1e6,
};

/// Particles (fluid and wall) of one SPH run, estimated from the case's geometry and
/// resolution before any is placed: 4e6 is some 1.5 GB of particle state and neighbour
/// lists, and 290 times the thesis' finest canal (13 637 fluid particles).
pub const SPH_PARTICLES: Limit = Limit {
    what: "SPH particles per run",
    normal: 4e6,
    large: 1e8,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_limit_names_itself_and_its_large_value() {
        assert!(STEPS.allows(1e8) && !STEPS.allows(1e8 + 1.0) && !STEPS.allows(f64::NAN));
        assert_eq!(
            STEPS.hint(),
            "at most 1e8 integrator steps per run (--allow-large raises it to 1e10)"
        );
        assert_eq!(
            DURATION_S.hint(),
            "at most 86400 seconds of simulated time (--allow-large raises it to 31622400)"
        );
    }
}
