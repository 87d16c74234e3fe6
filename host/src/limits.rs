//! Every resource limit vestib enforces, in one place (issue 18): the simulator's (from
//! [`vestib_sim::limits`], re-exported) and the host's, on what a file may inflate to,
//! how long a time gap is filled, how many permutations or synthetic participants are
//! made. `--allow-large` (a global flag) switches each to its large value; a request
//! beyond the limit in force is an error naming the file or option, the estimate and
//! the flag. ARCHITECTURE.md ("Limits") lists them.

pub use vestib_sim::limits::*;

/// A forward time gap in a raw device file (GT3X log records, CWA blocks) that is filled
/// with the last sample, s: a day. Real gaps are a device paused while charging or
/// between wear days' USB downloads (minutes to hours); a jump of days is a damaged or
/// reset clock, so reading stops there, with a warning, and keeps what came before.
pub const GAP_FILL_S: Limit = Limit {
    what: "seconds of time gap filled",
    normal: 86_400.0,
    large: 31.0 * 86_400.0,
};

/// Samples one filled gap may add: a day at 100 Hz.
pub const GAP_FILL_SAMPLES: Limit = Limit {
    what: "samples filled into one gap",
    normal: 8_640_000.0,
    large: 31.0 * 8_640_000.0,
};

/// Bytes one gzip-compressed epoch file (`.csv.gz`) may inflate to: 2 GiB. The text is
/// parsed whole, and a year of 1-s epochs (31.6 million rows of some 60 bytes) is under
/// 2 GB; a week of 60-s epochs, the usual file, is under 1 MB. Deflate reaches 1000:1,
/// so a 2 MB file could otherwise ask for 2 GB and more: the gzip trailer's size is
/// checked before inflating, and inflating stops at this many bytes or at
/// [`GZIP_RATIO`] times the file's size, whichever comes first after 64 MiB.
pub const GZIP_INFLATED_BYTES: Limit = Limit {
    what: "bytes inflated from one .csv.gz",
    normal: 2_147_483_648.0,
    large: 17_179_869_184.0,
};

/// Most a `.csv.gz` may inflate to per byte of the file, once past 64 MiB: text epoch
/// files compress 5-50 times (time stamps change on every row); 200 is far above that
/// and far below deflate's 1032.
pub const GZIP_RATIO: Limit = Limit {
    what: "inflated bytes per compressed byte",
    normal: 200.0,
    large: 1100.0,
};

/// Permutations of `vestib stats spearman --permutations`: 1e7 resolve p to 1e-7.
pub const PERMUTATIONS: Limit = Limit {
    what: "permutations",
    normal: 1e7,
    large: 1e9,
};

/// Participants of `vestib synth cohort --n`: 100 000 is the largest cohort the
/// benchmarks project (BENCHMARKS.md: 100 000 participant-weeks), already ~10^5 epoch
/// files; more is a typo that would fill the disk.
pub const COHORT_PARTICIPANTS: Limit = Limit {
    what: "synthetic participants",
    normal: 1e5,
    large: 1e7,
};

/// Every limit, for the documentation and its test.
pub const ALL: [Limit; 11] = [
    STEPS,
    OUTPUT_ROWS,
    DURATION_S,
    OTOCONIA,
    SPH_PARTICLES,
    GAP_FILL_S,
    GAP_FILL_SAMPLES,
    GZIP_INFLATED_BYTES,
    GZIP_RATIO,
    PERMUTATIONS,
    COHORT_PARTICIPANTS,
];

#[cfg(test)]
mod tests {
    use super::*;

    /// ARCHITECTURE.md's table states every limit with both values.
    #[test]
    fn architecture_states_every_limit() {
        let doc = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../ARCHITECTURE.md"),
        )
        .unwrap();
        for l in ALL {
            assert!(l.normal < l.large, "{}", l.what);
            let row = doc
                .lines()
                .find(|line| line.starts_with('|') && line.contains(l.what))
                .unwrap_or_else(|| panic!("ARCHITECTURE.md has no row for `{}`", l.what));
            let (normal, large) = l.values();
            assert!(row.contains(&normal) && row.contains(&large), "{row}");
        }
    }
}
