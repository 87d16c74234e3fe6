//! Dizziness Handicap Inventory (DHI): answers -> total, subscales and severity.
//!
//! The DHI (Jacobson & Newman 1990, Arch Otolaryngol Head Neck Surg 116:424-427) has
//! 25 items in three subscales: physical (7 items), functional (9) and emotional (9).
//! Each item scores 0-4 points, so the total is 0-100, physical 0-28, functional 0-36
//! and emotional 0-36.
//!
//! Two answer scales ([`Scale`]):
//!
//! * **original** (Jacobson & Newman 1990): yes = 4, sometimes = 2, no = 0. Every total
//!   is even.
//! * **pt5**, the Portuguese version appended to the thesis (Vaz Garcia et al. 2006):
//!   five answers, 0 "Não, nunca", 1 "Raramente", 2 "Por vezes", 3 "Frequentemente",
//!   4 "Sim, permanentemente". Totals can be odd.
//!
//! Severity is given by explicit, configurable bands ([`SeverityBands`]); the presets
//! are [`SeverityBands::thesis`] and [`SeverityBands::jacobson`], and
//! `LABEL:MIN-MAX,...` text gives custom ones.
//!
//! Files ([`score_file`]): a CSV (comma, semicolon or tab, detected from the header;
//! UTF-8 with or without a byte-order mark; `\n` or `\r\n`) in one of two layouts:
//!
//! * **wide**: one row per participant, an id column (`id`, `participant`,
//!   `participant_id`, `subject`, `subject_id`; case-insensitive) and 25 item columns
//!   (`dhi1`..`dhi25`, `DHI_1`, `q1`, `item1`, `item_01`, `P1`/`E2`/`F3`, or `1`..`25`).
//!   Other columns are ignored and listed in the warnings.
//! * **long**: one row per answer, with an id column, an item column (`item`,
//!   `item_number`, `question`) holding the item number (`7`, `dhi7`, `q7`, `F7`, ...)
//!   and an answer column (`answer`, `response`, `value`, `score`).
//!
//! A missing answer (an empty cell, `NA`, `N/A`, `NaN`, `.`, `-`, or in the long layout
//! no row for the item) or an answer that is not on the scale leaves that participant's
//! scores empty (`None`) with a reason naming the items, the values and the lines. No
//! answer is ever taken as 0 and no score is prorated: all four scores are missing
//! when any one item is. The other participants are still scored. Problems with the
//! file itself (layout, duplicated participants, wrong number of fields, item numbers
//! outside 1-25) are errors ([`DhiError`]).

mod bands;
mod file;
mod items;
mod scale;
mod score;
#[cfg(test)]
mod testutil;

pub use bands::{Band, SeverityBands};
pub use file::{score_file, score_reader, score_str, Layout, ScoredFile};
pub use items::{
    subscale_of, Subscale, EMOTIONAL_ITEMS, FUNCTIONAL_ITEMS, ITEM_SUBSCALE, MAX_ITEM_POINTS,
    MAX_TOTAL, N_ITEMS, PHYSICAL_ITEMS,
};
pub use scale::{AnswerError, Scale, SCALE_CHOICES};
pub use score::{score_answers, summary, DhiScore, DhiSummary, SCORE_COLUMNS};

use std::path::PathBuf;

/// Why a DHI file, scale or set of bands could not be used.
#[derive(Debug, thiserror::Error)]
pub enum DhiError {
    #[error(
        "{}: cannot read the file: {source}\n  hint: check the path and that you may read it",
        path.display()
    )]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The table reader's error (not UTF-8, broken quoting, a wrong number of fields).
    #[error(transparent)]
    Table(#[from] crate::table::TableError),
    /// A problem with the content of an input file.
    #[error("{file}{}: {message}\n  hint: {hint}", line_suffix(*line))]
    Input {
        /// The file (or the name given to [`score_str`]).
        file: String,
        /// 1-based line, when the problem is on one.
        line: Option<usize>,
        /// What was wrong and what was expected.
        message: String,
        /// What to do about it.
        hint: String,
    },
    #[error(
        "unknown DHI answer scale `{found}`: expected one of {SCALE_CHOICES} (original: \
         yes = 4, sometimes = 2, no = 0; pt5: the Portuguese 0-4 scale)"
    )]
    UnknownScale { found: String },
    #[error("severity bands `{spec}`: {message}\n  hint: {hint}")]
    Bands {
        spec: String,
        message: String,
        hint: String,
    },
}

fn line_suffix(line: Option<usize>) -> String {
    line.map(|l| format!(", line {l}")).unwrap_or_default()
}

fn input_err(
    file: &str,
    line: Option<usize>,
    message: impl Into<String>,
    hint: impl Into<String>,
) -> DhiError {
    DhiError::Input {
        file: file.to_string(),
        line,
        message: message.into(),
        hint: hint.into(),
    }
}
