//! Frame sequence numbers: which frames to keep, and how many were lost.
//!
//! A frame carries a `u32` counter that the device increments per frame, wrapping. The
//! next kept frame must be ahead of the last kept one (modulo 2^32): a frame at or
//! behind it, within `REORDER_WINDOW`, is a repeat or arrived out of order and is
//! dropped; a frame far ahead leaves a gap of `gap` missing frames. A counter that
//! jumps back by more than the window, or is behind on the first frame after a
//! reconnect, is a device restart (it began counting again): the frame is kept and a
//! new run starts.

use vestib_firmware::wire::frame::seq_gap;

/// How far behind the last kept frame a frame still counts as repeated or reordered
/// rather than a restart of the device's counter: 1024 frames (5 s at 200 Hz).
pub(crate) const REORDER_WINDOW: u32 = 1024;

/// A forward jump this large is a restart too, not loss: 2^24 frames (23 h at 200 Hz).
pub(crate) const MAX_GAP: u32 = 1 << 24;

/// What to do with a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeqVerdict {
    /// Keep it; `missing` frames were lost just before it.
    Keep { missing: u32 },
    /// A repeat or reordered frame: drop it.
    Drop,
    /// The device restarted its counter: keep it, start a new run.
    Restart,
}

/// Tracks the last kept sequence number.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct SeqTracker {
    #[serde(skip)]
    last: Option<u32>,
    /// Set by [`SeqTracker::reconnected`]: the next frame may restart the counter.
    #[serde(skip)]
    after_reconnect: bool,
    /// Gaps seen (runs of missing frames).
    pub seq_gaps: u64,
    /// Frames missing in those gaps.
    pub missing_by_seq: u64,
    /// Repeated or out-of-order frames dropped.
    pub duplicates: u64,
    /// Restarts of the device's counter.
    pub restarts: u64,
}

impl SeqTracker {
    /// Judges the frame numbered `seq` and updates the counts.
    pub fn check(&mut self, seq: u32) -> SeqVerdict {
        let after_reconnect = std::mem::take(&mut self.after_reconnect);
        let Some(last) = self.last else {
            self.last = Some(seq);
            return SeqVerdict::Keep { missing: 0 };
        };
        let ahead = seq.wrapping_sub(last);
        let verdict = if ahead != 0 && ahead < MAX_GAP {
            let missing = seq_gap(last, seq);
            if missing > 0 {
                self.seq_gaps += 1;
                self.missing_by_seq += missing as u64;
            }
            SeqVerdict::Keep { missing }
        } else if ahead == 0 || (last.wrapping_sub(seq) <= REORDER_WINDOW && !after_reconnect) {
            self.duplicates += 1;
            return SeqVerdict::Drop;
        } else {
            self.restarts += 1;
            SeqVerdict::Restart
        };
        self.last = Some(seq);
        verdict
    }

    /// The port was reopened: a counter that went back is now a restart.
    pub fn reconnected(&mut self) {
        self.after_reconnect = self.last.is_some();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_repeats_wrap_and_restarts() {
        let mut t = SeqTracker::default();
        assert_eq!(t.check(u32::MAX - 1), SeqVerdict::Keep { missing: 0 });
        assert_eq!(t.check(u32::MAX), SeqVerdict::Keep { missing: 0 });
        assert_eq!(t.check(2), SeqVerdict::Keep { missing: 2 });
        assert_eq!(t.check(2), SeqVerdict::Drop);
        assert_eq!(t.check(1), SeqVerdict::Drop);
        assert_eq!(t.check(3), SeqVerdict::Keep { missing: 0 });
        assert_eq!((t.seq_gaps, t.missing_by_seq, t.duplicates), (1, 2, 2));
        // Far behind: the device restarted.
        assert_eq!(t.check(3u32.wrapping_sub(5000)), SeqVerdict::Restart);
        assert_eq!(t.restarts, 1);
        // Just behind, but the first frame after a reconnect: a restart too.
        let mut t = SeqTracker::default();
        t.check(500);
        t.reconnected();
        assert_eq!(t.check(0), SeqVerdict::Restart);
        assert_eq!(t.check(1), SeqVerdict::Keep { missing: 0 });
        // A reconnect that continues the count is an ordinary gap.
        t.reconnected();
        assert_eq!(t.check(10), SeqVerdict::Keep { missing: 8 });
    }
}
