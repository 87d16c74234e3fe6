//! Epoch streams: aggregation of short epochs into minutes, intensity classes,
//! non-wear detection (Troiano/NCI 2008 and Choi 2011) and MVPA bouts, as streaming
//! state machines with fixed memory. The detectors emit run-length [`Segment`]s rather
//! than per-minute flags, so a non-wear period of any length needs no buffer.

/// Counts of one epoch: ActiLife's axis 1, 2, 3, and optional steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Epoch {
    /// Activity counts on ActiLife's axis 1, 2 and 3.
    pub counts: [u32; 3],
    /// Steps the device counted in the epoch (0 when it counts none).
    pub steps: u32,
    /// Raw samples of this epoch that the reader filled in (idle sleep), not measured.
    pub filled_samples: u32,
}

impl Epoch {
    /// Vector magnitude `sqrt(a1^2 + a2^2 + a3^2)` of the epoch's counts
    /// ([`crate::activity::vector_magnitude`]).
    pub fn vector_magnitude(&self) -> f64 {
        crate::activity::vector_magnitude(self.counts)
    }
}

/// A minute (or any longer epoch) built from consecutive shorter ones.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Aggregated {
    /// Counts, steps and filled samples summed over the input epochs.
    pub epoch: Epoch,
    /// How many input epochs it holds (fewer than `per_output` for a partial last one).
    pub inputs: u32,
}

/// Sums `per_output` consecutive input epochs into one (e.g. 12 five-second epochs into
/// a minute), counting from the first epoch of the stream, as ActiLife's
/// re-integration does; the vector magnitude is then recomputed from the summed axes
/// ([`Epoch::vector_magnitude`]), not summed. The incomplete last group is kept
/// (ActiLife keeps it): [`finish`](Self::finish) returns it. Memory: 28 bytes.
///
/// # Examples
///
/// Twelve 5 s epochs make one minute.
///
/// ```
/// use vestib_firmware::epochs::{Epoch, EpochAggregator};
///
/// let mut to_minutes = EpochAggregator::new(5, 60).unwrap();
/// let five_s = Epoch { counts: [10, 20, 30], steps: 1, filled_samples: 0 };
/// for _ in 0..11 {
///     assert_eq!(to_minutes.push(five_s), None);
/// }
/// let minute = to_minutes.push(five_s).unwrap();
/// assert_eq!((minute.epoch.counts, minute.epoch.steps), ([120, 240, 360], 12));
/// assert_eq!(minute.inputs, 12);
/// ```
#[derive(Clone, Debug)]
pub struct EpochAggregator {
    per_output: u32,
    acc: Aggregated,
}

/// Why epochs cannot be aggregated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AggregateError {
    /// The output epoch must be a whole multiple of the input epoch.
    NotAMultiple {
        /// Length of the input epochs, s.
        input_s: u32,
        /// Length asked for the output epochs, s.
        output_s: u32,
    },
}

impl core::fmt::Display for AggregateError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NotAMultiple { input_s, output_s } => write!(
                f,
                "{output_s} s epochs cannot be made of {input_s} s epochs: the output must be a whole multiple of the input"
            ),
        }
    }
}

impl core::error::Error for AggregateError {}

impl EpochAggregator {
    /// An aggregator of `input_s` epochs into `output_s` epochs (both in s), or an error
    /// unless `output_s` is a whole multiple of `input_s`.
    pub fn new(input_s: u32, output_s: u32) -> Result<Self, AggregateError> {
        if input_s == 0 || output_s < input_s || output_s % input_s != 0 {
            return Err(AggregateError::NotAMultiple { input_s, output_s });
        }
        Ok(Self {
            per_output: output_s / input_s,
            acc: Aggregated::default(),
        })
    }

    /// Adds one input epoch; returns the output epoch when it is complete.
    pub fn push(&mut self, e: Epoch) -> Option<Aggregated> {
        let a = &mut self.acc;
        for i in 0..3 {
            a.epoch.counts[i] = a.epoch.counts[i].saturating_add(e.counts[i]);
        }
        a.epoch.steps = a.epoch.steps.saturating_add(e.steps);
        a.epoch.filled_samples = a.epoch.filled_samples.saturating_add(e.filled_samples);
        a.inputs += 1;
        if a.inputs == self.per_output {
            Some(core::mem::take(&mut self.acc))
        } else {
            None
        }
    }

    /// The incomplete last output epoch, if any.
    pub fn finish(&mut self) -> Option<Aggregated> {
        (self.acc.inputs > 0).then(|| core::mem::take(&mut self.acc))
    }
}

/// Physical-activity intensity of a minute.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Intensity {
    /// Below [`CutPoints::light_min`] (Troiano 2008: 0-99 counts/min).
    Sedentary,
    /// From [`CutPoints::light_min`] to below [`CutPoints::moderate_min`] (100-2019).
    Light,
    /// From [`CutPoints::moderate_min`] to below [`CutPoints::vigorous_min`]
    /// (2020-5998).
    Moderate,
    /// At or above [`CutPoints::vigorous_min`] (5999 and more).
    Vigorous,
}

impl Intensity {
    /// Lower-case name (`sedentary`, `light`, `moderate`, `vigorous`) for tables and
    /// logs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sedentary => "sedentary",
            Self::Light => "light",
            Self::Moderate => "moderate",
            Self::Vigorous => "vigorous",
        }
    }
    /// Moderate or vigorous.
    pub fn is_mvpa(self) -> bool {
        self >= Self::Moderate
    }
}

/// Cut points on counts per minute. `Copy + Default`: Troiano et al. 2008 (Med Sci
/// Sports Exerc 40:181), axis 1: sedentary 0-99, light 100-2019, moderate 2020-5998,
/// vigorous >= 5999.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CutPoints {
    /// Lowest counts/min that is light. Default 100.
    pub light_min: u32,
    /// Lowest counts/min that is moderate (and MVPA). Default 2020.
    pub moderate_min: u32,
    /// Lowest counts/min that is vigorous. Default 5999.
    pub vigorous_min: u32,
}

impl Default for CutPoints {
    fn default() -> Self {
        Self::TROIANO_2008
    }
}

impl CutPoints {
    /// Troiano et al. 2008 (NHANES adults, axis 1): light from 100, moderate from 2020,
    /// vigorous from 5999 counts/min.
    pub const TROIANO_2008: Self = Self {
        light_min: 100,
        moderate_min: 2020,
        vigorous_min: 5999,
    };

    /// The intensity of a minute of `counts_per_min` counts/min.
    pub fn classify(&self, counts_per_min: u32) -> Intensity {
        if counts_per_min >= self.vigorous_min {
            Intensity::Vigorous
        } else if counts_per_min >= self.moderate_min {
            Intensity::Moderate
        } else if counts_per_min >= self.light_min {
            Intensity::Light
        } else {
            Intensity::Sedentary
        }
    }
}

/// A run of minutes with one verdict: minutes `start .. start + len` (indices in the
/// stream pushed), `flag` true for non-wear (detectors) or in-bout (bouts).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Segment {
    /// Index of the first minute, counting from 0 at the first minute pushed.
    pub start: u32,
    /// Number of minutes, at least 1.
    pub len: u32,
    /// Non-wear (detectors) or in a bout ([`MvpaBouts`]).
    pub flag: bool,
}

/// A non-wear rule. Minutes are pushed in order; segments are emitted in order and
/// cover every minute exactly once once `finish` has been called.
pub trait NonWearDetector {
    /// The rule's short name (`troiano`, `choi`).
    fn name(&self) -> &'static str;
    /// Consumes the next minute's counts (counts/min) and calls `emit` for every segment
    /// that became final.
    fn push(&mut self, counts_per_min: u32, emit: &mut dyn FnMut(Segment));
    /// End of data: decides the open candidate and emits the remaining segments.
    fn finish(&mut self, emit: &mut dyn FnMut(Segment));
}

/// Run-length emitter shared by the detectors: merges adjacent segments with the same
/// flag.
#[derive(Clone, Copy, Debug, Default)]
struct Runs {
    open: Option<Segment>,
}

impl Runs {
    fn add(&mut self, start: u32, len: u32, flag: bool, emit: &mut dyn FnMut(Segment)) {
        if len == 0 {
            return;
        }
        match &mut self.open {
            Some(s) if s.flag == flag && s.start + s.len == start => s.len += len,
            open => {
                if let Some(s) = open.take() {
                    emit(s);
                }
                *open = Some(Segment { start, len, flag });
            }
        }
    }
    fn flush(&mut self, emit: &mut dyn FnMut(Segment)) {
        if let Some(s) = self.open.take() {
            emit(s);
        }
    }

    /// Decides a candidate run `first..=last`: flagged if it lasts at least `min_len`;
    /// the minutes after it up to (not including) `upto` are unflagged.
    fn close(
        &mut self,
        candidate: Option<(u32, u32)>,
        upto: u32,
        min_len: u32,
        emit: &mut dyn FnMut(Segment),
    ) {
        if let Some((first, last)) = candidate {
            let len = last + 1 - first;
            self.add(first, len, len >= min_len, emit);
            self.add(last + 1, upto - (last + 1), false, emit);
        }
    }
}

/// Parameters of [`Troiano2008`]. `Copy + Default`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TroianoParams {
    /// Shortest non-wear period, min. Default 60.
    pub min_minutes: u32,
    /// Longest interruption of nonzero minutes tolerated inside it, min. Default 2.
    pub spike_tolerance_min: u32,
    /// Interruption minutes must have counts at or below this. Default 100.
    pub spike_max_counts: u32,
}

impl Default for TroianoParams {
    fn default() -> Self {
        Self {
            min_minutes: 60,
            spike_tolerance_min: 2,
            spike_max_counts: 100,
        }
    }
}

/// Non-wear as in the NCI SAS programs for NHANES 2003-04 (Troiano et al. 2008): a
/// period of at least `min_minutes` of zero counts, tolerating up to
/// `spike_tolerance_min` consecutive minutes with counts in 1..=`spike_max_counts`;
/// the period ends at its last zero minute, before a minute above the spike limit or
/// one interruption minute too many. Memory: 44 bytes.
///
/// # Examples
///
/// An hour of zero minutes is non-wear; the active minutes after it are not.
///
/// ```
/// use vestib_firmware::epochs::{NonWearDetector, Segment, Troiano2008};
///
/// let mut troiano = Troiano2008::default();
/// let mut segments = Vec::new();
/// for c in [0; 60].into_iter().chain([500; 5]) {
///     troiano.push(c, &mut |s| segments.push(s));
/// }
/// troiano.finish(&mut |s| segments.push(s));
/// assert_eq!(
///     segments,
///     [
///         Segment { start: 0, len: 60, flag: true },
///         Segment { start: 60, len: 5, flag: false },
///     ]
/// );
/// ```
#[derive(Clone, Debug, Default)]
pub struct Troiano2008 {
    params: TroianoParams,
    index: u32,
    /// Candidate period: first zero minute and last zero minute.
    candidate: Option<(u32, u32)>,
    /// Nonzero minutes since the candidate's last zero.
    spikes: u32,
    runs: Runs,
}

impl Troiano2008 {
    /// A detector before its first minute.
    pub fn new(params: TroianoParams) -> Self {
        Self {
            params,
            ..Default::default()
        }
    }

    /// Ends the candidate; minutes up to (not including) `upto` are decided.
    fn close(&mut self, upto: u32, emit: &mut dyn FnMut(Segment)) {
        self.runs
            .close(self.candidate.take(), upto, self.params.min_minutes, emit);
        self.spikes = 0;
    }
}

impl NonWearDetector for Troiano2008 {
    fn name(&self) -> &'static str {
        "troiano"
    }

    fn push(&mut self, c: u32, emit: &mut dyn FnMut(Segment)) {
        let i = self.index;
        self.index += 1;
        match self.candidate {
            None if c == 0 => self.candidate = Some((i, i)),
            None => self.runs.add(i, 1, false, emit),
            Some((first, _)) if c == 0 => {
                self.candidate = Some((first, i));
                self.spikes = 0;
            }
            Some(_)
                if c <= self.params.spike_max_counts
                    && self.spikes < self.params.spike_tolerance_min =>
            {
                self.spikes += 1;
            }
            Some(_) => {
                self.close(i, emit);
                self.runs.add(i, 1, false, emit);
            }
        }
    }

    fn finish(&mut self, emit: &mut dyn FnMut(Segment)) {
        let end = self.index;
        self.close(end, emit);
        self.runs.flush(emit);
    }
}

/// Parameters of [`Choi2011`]. `Copy + Default`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChoiParams {
    /// Shortest non-wear period, min. Default 90.
    pub min_minutes: u32,
    /// Longest artefactual interruption (nonzero minutes) allowed inside, min.
    /// Default 2.
    pub spike_tolerance_min: u32,
    /// Zero minutes required both before and after an interruption, min. Default 30.
    pub window_minutes: u32,
}

impl Default for ChoiParams {
    fn default() -> Self {
        Self {
            min_minutes: 90,
            spike_tolerance_min: 2,
            window_minutes: 30,
        }
    }
}

/// Non-wear of Choi et al. 2011 (Med Sci Sports Exerc 43:357): at least `min_minutes`
/// of consecutive zero counts (vector magnitude in the original), allowing an
/// interruption of up to `spike_tolerance_min` nonzero minutes when the
/// `window_minutes` before and after it are all zero. The period ends at its last zero
/// minute. Memory: 60 bytes.
///
/// # Examples
///
/// 90 zero minutes with a 2 min spike after the first 30 are one non-wear period of 92
/// minutes; the active minutes around it are not.
///
/// ```
/// use vestib_firmware::epochs::{Choi2011, NonWearDetector, Segment};
///
/// let minutes = [(500, 5), (0, 30), (900, 2), (0, 60), (500, 5)]
///     .into_iter()
///     .flat_map(|(c, n)| std::iter::repeat_n(c, n));
/// let mut choi = Choi2011::default();
/// let mut nonwear = 0;
/// let mut add = |s: Segment| nonwear += if s.flag { s.len } else { 0 };
/// for c in minutes {
///     choi.push(c, &mut add);
/// }
/// choi.finish(&mut add);
/// assert_eq!(nonwear, 92);
/// ```
#[derive(Clone, Debug, Default)]
pub struct Choi2011 {
    params: ChoiParams,
    index: u32,
    /// First and last zero minute of the candidate.
    candidate: Option<(u32, u32)>,
    /// Zero minutes since the candidate's last accepted interruption (or its start).
    zeros_since_spike: u32,
    /// An interruption being tested: its first minute and length.
    pending: Option<(u32, u32)>,
    /// Zero minutes after the pending interruption.
    zeros_after: u32,
    runs: Runs,
}

impl Choi2011 {
    /// A detector before its first minute.
    pub fn new(params: ChoiParams) -> Self {
        Self {
            params,
            ..Default::default()
        }
    }

    /// Ends the candidate at its last confirmed zero minute; minutes before `upto` are
    /// decided.
    fn close(&mut self, upto: u32, emit: &mut dyn FnMut(Segment)) {
        if let Some((first, last)) = self.candidate.take() {
            let len = last + 1 - first;
            self.runs
                .add(first, len, len >= self.params.min_minutes, emit);
            self.runs.add(last + 1, upto - (last + 1), false, emit);
        }
        self.pending = None;
        self.zeros_since_spike = 0;
        self.zeros_after = 0;
    }
}

impl NonWearDetector for Choi2011 {
    fn name(&self) -> &'static str {
        "choi"
    }

    fn push(&mut self, c: u32, emit: &mut dyn FnMut(Segment)) {
        let i = self.index;
        self.index += 1;
        let p = self.params;
        let Some((first, _)) = self.candidate else {
            if c == 0 {
                self.candidate = Some((i, i));
                self.zeros_since_spike = 1;
            } else {
                self.runs.add(i, 1, false, emit);
            }
            return;
        };
        match (c == 0, self.pending) {
            (true, None) => {
                self.candidate = Some((first, i));
                self.zeros_since_spike += 1;
            }
            (true, Some(_)) => {
                self.zeros_after += 1;
                if self.zeros_after >= p.window_minutes {
                    // The interruption is confirmed: it and the zeros after it belong.
                    self.candidate = Some((first, i));
                    self.pending = None;
                    self.zeros_since_spike = self.zeros_after;
                    self.zeros_after = 0;
                }
            }
            (false, None) => {
                if self.zeros_since_spike >= p.window_minutes && p.spike_tolerance_min > 0 {
                    self.pending = Some((i, 1));
                    self.zeros_after = 0;
                } else {
                    self.close(i, emit);
                    self.runs.add(i, 1, false, emit);
                }
            }
            (false, Some((s_start, s_len))) => {
                if self.zeros_after == 0 && s_len < p.spike_tolerance_min {
                    self.pending = Some((s_start, s_len + 1));
                } else {
                    // Too long an interruption, or a second one before the downstream
                    // window was complete: the period ends at its last zero before the
                    // pending interruption.
                    self.close(i, emit);
                    self.runs.add(i, 1, false, emit);
                }
            }
        }
    }

    fn finish(&mut self, emit: &mut dyn FnMut(Segment)) {
        // A pending interruption without its downstream window does not count.
        let end = self.index;
        self.close(end, emit);
        self.runs.flush(emit);
    }
}

/// Parameters of [`MvpaBouts`]. `Copy + Default`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BoutParams {
    /// Shortest bout, min. Default 10 (Troiano et al. 2008).
    pub min_minutes: u32,
    /// Longest run of minutes below the threshold tolerated inside a bout, min.
    /// Default 2.
    pub tolerance_min: u32,
    /// MVPA threshold, counts/min. Default 2020.
    pub threshold: u32,
}

impl Default for BoutParams {
    fn default() -> Self {
        Self {
            min_minutes: 10,
            tolerance_min: 2,
            threshold: 2020,
        }
    }
}

/// Bouts of moderate-to-vigorous activity: runs of minutes at or above the threshold,
/// from the first to the last such minute, tolerating up to `tolerance_min`
/// consecutive minutes below it, that last at least `min_minutes` (tolerated minutes
/// included). Emits segments with `flag` = in a bout. Memory: 44 bytes.
///
/// # Examples
///
/// Ten minutes at 3000 counts/min with a 2 min dip in the middle are one 12 min bout.
///
/// ```
/// use vestib_firmware::epochs::{MvpaBouts, Segment};
///
/// let minutes = [(100, 2), (3000, 5), (900, 2), (3000, 5), (100, 3)]
///     .into_iter()
///     .flat_map(|(c, n)| std::iter::repeat_n(c, n));
/// let mut bouts = MvpaBouts::default();
/// let mut segments = Vec::new();
/// for c in minutes {
///     bouts.push(c, &mut |s| segments.push(s));
/// }
/// bouts.finish(&mut |s| segments.push(s));
/// assert!(segments.contains(&Segment { start: 2, len: 12, flag: true }));
/// ```
#[derive(Clone, Debug, Default)]
pub struct MvpaBouts {
    params: BoutParams,
    index: u32,
    candidate: Option<(u32, u32)>,
    below: u32,
    runs: Runs,
}

impl MvpaBouts {
    /// A bout finder before its first minute.
    pub fn new(params: BoutParams) -> Self {
        Self {
            params,
            ..Default::default()
        }
    }

    fn close(&mut self, upto: u32, emit: &mut dyn FnMut(Segment)) {
        if let Some((first, last)) = self.candidate.take() {
            let len = last + 1 - first;
            self.runs
                .add(first, len, len >= self.params.min_minutes, emit);
            self.runs.add(last + 1, upto - (last + 1), false, emit);
        }
        self.below = 0;
    }

    /// Consumes the next minute's counts (counts/min) and calls `emit` for every segment
    /// that became final.
    pub fn push(&mut self, c: u32, emit: &mut dyn FnMut(Segment)) {
        let i = self.index;
        self.index += 1;
        let hit = c >= self.params.threshold;
        match self.candidate {
            None if hit => self.candidate = Some((i, i)),
            None => self.runs.add(i, 1, false, emit),
            Some((first, _)) if hit => {
                self.candidate = Some((first, i));
                self.below = 0;
            }
            Some(_) if self.below < self.params.tolerance_min => self.below += 1,
            Some(_) => {
                self.close(i, emit);
                self.runs.add(i, 1, false, emit);
            }
        }
    }

    /// End of data: decides the open candidate and emits the remaining segments.
    pub fn finish(&mut self, emit: &mut dyn FnMut(Segment)) {
        let end = self.index;
        self.close(end, emit);
        self.runs.flush(emit);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::vec::Vec;

    fn flags(d: &mut dyn NonWearDetector, minutes: &[u32]) -> Vec<bool> {
        let mut segs = Vec::new();
        for &m in minutes {
            d.push(m, &mut |s| segs.push(s));
        }
        d.finish(&mut |s| segs.push(s));
        let mut out = Vec::new();
        let mut next = 0;
        for s in segs {
            assert_eq!(s.start, next, "segments cover every minute in order");
            next += s.len;
            out.extend(core::iter::repeat_n(s.flag, s.len as usize));
        }
        assert_eq!(out.len(), minutes.len());
        out
    }

    fn stream(parts: &[(u32, usize)]) -> Vec<u32> {
        parts
            .iter()
            .flat_map(|&(c, n)| core::iter::repeat_n(c, n))
            .collect()
    }

    fn nonwear_minutes(f: &[bool]) -> usize {
        f.iter().filter(|b| **b).count()
    }

    #[test]
    fn troiano_exactly_60_minutes_is_nonwear_59_is_not() {
        let t = |n| {
            nonwear_minutes(&flags(
                &mut Troiano2008::default(),
                &stream(&[(500, 10), (0, n), (500, 10)]),
            ))
        };
        assert_eq!(t(60), 60);
        assert_eq!(t(59), 0);
        // At the file's start and end.
        assert_eq!(
            nonwear_minutes(&flags(
                &mut Troiano2008::default(),
                &stream(&[(0, 60), (500, 5)])
            )),
            60
        );
        assert_eq!(
            nonwear_minutes(&flags(
                &mut Troiano2008::default(),
                &stream(&[(500, 5), (0, 60)])
            )),
            60
        );
    }

    #[test]
    fn troiano_spikes() {
        let run = |spike: &[(u32, usize)]| {
            let mut parts = vec![(500, 5), (0, 40)];
            parts.extend_from_slice(spike);
            parts.extend_from_slice(&[(0, 30), (500, 5)]);
            flags(&mut Troiano2008::default(), &stream(&parts))
        };
        // 1 and 2 minutes of counts <= 100 are tolerated and count as non-wear.
        assert_eq!(nonwear_minutes(&run(&[(100, 1)])), 71);
        assert_eq!(nonwear_minutes(&run(&[(100, 2)])), 72);
        // 3 minutes end the period: 40 zeros (wear) then 30 zeros (wear).
        assert_eq!(nonwear_minutes(&run(&[(100, 3)])), 0);
        // A spike of 101 counts ends it.
        assert_eq!(nonwear_minutes(&run(&[(101, 1)])), 0);
        // A trailing spike is not part of the period.
        let f = flags(
            &mut Troiano2008::default(),
            &stream(&[(0, 60), (50, 2), (500, 1)]),
        );
        assert_eq!(nonwear_minutes(&f), 60);
        assert!(!f[60] && !f[61]);
    }

    #[test]
    fn choi_90_minutes_and_the_spike_windows() {
        let c = |parts: &[(u32, usize)]| {
            nonwear_minutes(&flags(&mut Choi2011::default(), &stream(parts)))
        };
        assert_eq!(c(&[(500, 5), (0, 90), (500, 5)]), 90);
        assert_eq!(c(&[(500, 5), (0, 89), (500, 5)]), 0);
        // A 2-min spike with 30 zero minutes on both sides is allowed (any counts).
        assert_eq!(c(&[(500, 5), (0, 30), (900, 2), (0, 60), (500, 5)]), 92);
        // Upstream window too short: the period is only the zeros after the spike.
        assert_eq!(c(&[(500, 5), (0, 29), (900, 2), (0, 90), (500, 5)]), 90);
        // Downstream window too short: the period ends before the spike.
        assert_eq!(c(&[(500, 5), (0, 90), (900, 1), (0, 29), (500, 5)]), 90);
        // A 3-min spike ends the period.
        assert_eq!(c(&[(500, 5), (0, 60), (900, 3), (0, 60), (500, 5)]), 0);
    }

    #[test]
    fn aggregation_keeps_the_partial_last_minute_and_recomputes_vm() {
        let mut a = EpochAggregator::new(10, 60).unwrap();
        let mut out = Vec::new();
        for i in 0..14u32 {
            let e = Epoch {
                counts: [i, 2 * i, 3],
                steps: 1,
                filled_samples: 0,
            };
            if let Some(m) = a.push(e) {
                out.push(m);
            }
        }
        out.extend(a.finish());
        assert_eq!(out.len(), 3);
        assert_eq!(out[0].epoch.counts, [15, 30, 18]);
        assert_eq!(out[0].epoch.steps, 6);
        assert_eq!(out[2].inputs, 2);
        assert_eq!(out[2].epoch.counts, [12 + 13, 24 + 26, 6]);
        let vm = out[0].epoch.vector_magnitude();
        assert!((vm - libm::sqrt(15.0 * 15.0 + 30.0 * 30.0 + 18.0 * 18.0)).abs() < 1e-12);
        assert!(EpochAggregator::new(5, 62).is_err());
    }

    #[test]
    fn troiano_cut_points() {
        let c = CutPoints::default();
        assert_eq!(c.classify(0), Intensity::Sedentary);
        assert_eq!(c.classify(99), Intensity::Sedentary);
        assert_eq!(c.classify(100), Intensity::Light);
        assert_eq!(c.classify(2019), Intensity::Light);
        assert_eq!(c.classify(2020), Intensity::Moderate);
        assert_eq!(c.classify(5998), Intensity::Moderate);
        assert_eq!(c.classify(5999), Intensity::Vigorous);
        assert!(c.classify(2020).is_mvpa() && !c.classify(2019).is_mvpa());
    }

    #[test]
    fn mvpa_bouts_with_tolerance() {
        let bout = |parts: &[(u32, usize)]| {
            let mut b = MvpaBouts::default();
            let mut n = 0;
            for m in stream(parts) {
                b.push(m, &mut |s| n += if s.flag { s.len } else { 0 });
            }
            b.finish(&mut |s| n += if s.flag { s.len } else { 0 });
            n
        };
        assert_eq!(bout(&[(100, 3), (3000, 10), (100, 3)]), 10);
        assert_eq!(bout(&[(100, 3), (3000, 9), (100, 3)]), 0);
        // Interruptions of 1-2 minutes count inside the bout.
        assert_eq!(bout(&[(3000, 5), (100, 2), (3000, 4)]), 11);
        assert_eq!(bout(&[(3000, 5), (100, 3), (3000, 4)]), 0);
    }
}
