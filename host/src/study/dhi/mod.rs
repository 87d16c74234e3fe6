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

use serde::Serialize;
use std::collections::HashMap;
use std::fmt;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;

// ---------------------------------------------------------------------------------
// Items and subscales.

/// Number of DHI items.
pub const N_ITEMS: usize = 25;
/// Points of the strongest answer of one item (both scales).
pub const MAX_ITEM_POINTS: u8 = 4;
/// Highest possible total.
pub const MAX_TOTAL: u32 = 100;

/// Physical subscale items (Jacobson & Newman 1990, Table 1; the same items in the
/// Portuguese version of Vaz Garcia et al. 2006 appended to the thesis). Max 28.
pub const PHYSICAL_ITEMS: [u8; 7] = [1, 4, 8, 11, 13, 17, 25];
/// Functional subscale items (same sources). Max 36.
pub const FUNCTIONAL_ITEMS: [u8; 9] = [3, 5, 6, 7, 12, 14, 16, 19, 24];
/// Emotional subscale items (same sources). Max 36.
pub const EMOTIONAL_ITEMS: [u8; 9] = [2, 9, 10, 15, 18, 20, 21, 22, 23];

/// A DHI subscale.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Subscale {
    /// P: items 1, 4, 8, 11, 13, 17, 25.
    Physical,
    /// F: items 3, 5, 6, 7, 12, 14, 16, 19, 24.
    Functional,
    /// E: items 2, 9, 10, 15, 18, 20, 21, 22, 23.
    Emotional,
}

/// The subscale of each item, item 1 first: the tables above, item by item.
pub const ITEM_SUBSCALE: [Subscale; N_ITEMS] = {
    use Subscale::{Emotional as E, Functional as F, Physical as P};
    [
        P, E, F, P, F, F, F, P, E, E, // items 1-10
        P, F, P, F, E, F, P, E, F, E, // items 11-20
        E, E, E, F, P, // items 21-25
    ]
};

impl Subscale {
    /// The three subscales in the usual order.
    pub const ALL: [Subscale; 3] = [Self::Physical, Self::Functional, Self::Emotional];

    /// The subscale's items (1-based).
    pub fn items(self) -> &'static [u8] {
        match self {
            Self::Physical => &PHYSICAL_ITEMS,
            Self::Functional => &FUNCTIONAL_ITEMS,
            Self::Emotional => &EMOTIONAL_ITEMS,
        }
    }

    /// Highest possible subscale score: 28, 36, 36.
    pub fn max_score(self) -> u32 {
        self.items().len() as u32 * u32::from(MAX_ITEM_POINTS)
    }

    /// The letter used in item names such as `P1`, `E2`, `F3`.
    pub fn letter(self) -> char {
        match self {
            Self::Physical => 'P',
            Self::Functional => 'F',
            Self::Emotional => 'E',
        }
    }

    /// `physical`, `functional`, `emotional`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Physical => "physical",
            Self::Functional => "functional",
            Self::Emotional => "emotional",
        }
    }
}

impl fmt::Display for Subscale {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The subscale of a 1-based item, `None` outside 1..=25.
pub fn subscale_of(item: u8) -> Option<Subscale> {
    let i = usize::from(item);
    (1..=N_ITEMS).contains(&i).then(|| ITEM_SUBSCALE[i - 1])
}

// ---------------------------------------------------------------------------------
// Answer scales.

/// The choices of [`Scale`]'s `FromStr`.
pub const SCALE_CHOICES: &str = "original|pt5";

/// How the answers were given.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// Jacobson & Newman 1990: yes = 4, sometimes = 2, no = 0. Accepts the numbers
    /// 0, 2, 4 and the words yes / sometimes / no, sim / às vezes (as vezes, por
    /// vezes) / não (nao), case- and accent-insensitive.
    Original,
    /// The thesis' Portuguese version: 0 "Não, nunca", 1 "Raramente", 2 "Por vezes",
    /// 3 "Frequentemente", 4 "Sim, permanentemente". Accepts 0-4, those labels (case,
    /// accents and punctuation ignored; also "nunca", "permanentemente", "às vezes")
    /// and never / rarely / sometimes / often / always.
    Pt5,
}

impl Scale {
    /// `original` or `pt5`, as `FromStr` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Original => "original",
            Self::Pt5 => "pt5",
        }
    }

    /// The points an answer can have.
    pub fn points(self) -> &'static [u8] {
        match self {
            Self::Original => &[0, 2, 4],
            Self::Pt5 => &[0, 1, 2, 3, 4],
        }
    }

    /// The points as the messages give them: `0, 2 or 4`, `0-4`.
    fn points_text(self) -> &'static str {
        match self {
            Self::Original => "0, 2 or 4",
            Self::Pt5 => "0-4",
        }
    }

    /// Everything the scale accepts, for messages.
    fn accepted_text(self) -> &'static str {
        match self {
            Self::Original => "0, 2 or 4, yes/sometimes/no or sim/às vezes/não",
            Self::Pt5 => {
                "0-4, never/rarely/sometimes/often/always or \
                 Não, nunca/Raramente/Por vezes/Frequentemente/Sim, permanentemente"
            }
        }
    }

    /// Points of one answer as written in a file: `Ok(Some(points))`, `Ok(None)` for a
    /// missing answer (empty, `NA`, `N/A`, `NaN`, `.`, `-`), or `Err(why)` where `why`
    /// completes "answer `x` ..." (e.g. `is out of range for the pt5 scale (0-4)`).
    ///
    /// Numbers may be written as decimals when whole (`2.0`, `2,0`).
    pub fn parse_answer(self, text: &str) -> Result<Option<u8>, String> {
        let t = text.trim();
        if is_missing_token(t) {
            return Ok(None);
        }
        if let Some(v) = parse_decimal(t) {
            return self.points_from_number(v).map(Some);
        }
        let word = fold(t);
        if let Some(p) = self.points_from_word(&word) {
            return Ok(Some(p));
        }
        let other = match self {
            Self::Original => Self::Pt5,
            Self::Pt5 => Self::Original,
        };
        if other.points_from_word(&word).is_some() {
            return Err(match self {
                Self::Original => "is an answer of the 5-point pt5 scale, not of the \
                                   original yes/sometimes/no scale; score the file with \
                                   the pt5 scale"
                    .to_string(),
                Self::Pt5 => "is an answer of the original yes/sometimes/no scale, not of \
                              the 5-point pt5 scale; score the file with the original \
                              scale or recode the answers as 0-4"
                    .to_string(),
            });
        }
        Err(format!(
            "is not an answer on the {} scale (expected {})",
            self.name(),
            self.accepted_text()
        ))
    }

    fn points_from_number(self, v: f64) -> Result<u8, String> {
        if v.fract() != 0.0 {
            return Err(format!(
                "is not a whole number; the {} scale has the answers {}",
                self.name(),
                self.points_text()
            ));
        }
        if (0.0..=f64::from(MAX_ITEM_POINTS)).contains(&v) {
            let p = v as u8;
            if self.points().contains(&p) {
                return Ok(p);
            }
            // 1 or 3 on the original scale.
            return Err(format!(
                "is not an answer on the original scale (0, 2 or 4); {p} occurs only on \
                 the 5-point pt5 scale"
            ));
        }
        Err(format!(
            "is out of range for the {} scale ({})",
            self.name(),
            self.points_text()
        ))
    }

    /// Points of a [`fold`]ed word answer.
    fn points_from_word(self, word: &str) -> Option<u8> {
        let table: &[(&str, u8)] = match self {
            Self::Original => &[
                ("yes", 4),
                ("sim", 4),
                ("sometimes", 2),
                ("as vezes", 2),
                ("por vezes", 2),
                ("no", 0),
                ("nao", 0),
            ],
            Self::Pt5 => &[
                ("nao nunca", 0),
                ("nunca", 0),
                ("never", 0),
                ("raramente", 1),
                ("rarely", 1),
                ("por vezes", 2),
                ("as vezes", 2),
                ("sometimes", 2),
                ("frequentemente", 3),
                ("often", 3),
                ("sim permanentemente", 4),
                ("permanentemente", 4),
                ("always", 4),
            ],
        };
        table.iter().find(|(w, _)| *w == word).map(|&(_, p)| p)
    }
}

impl fmt::Display for Scale {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Scale {
    type Err = DhiError;
    fn from_str(s: &str) -> Result<Self, DhiError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "original" => Ok(Self::Original),
            "pt5" => Ok(Self::Pt5),
            _ => Err(DhiError::UnknownScale {
                found: s.to_string(),
            }),
        }
    }
}

/// Empty, `NA`, `N/A`, `NaN`, `.` or `-` (case-insensitive): no answer.
fn is_missing_token(t: &str) -> bool {
    t.is_empty()
        || t == "."
        || t == "-"
        || ["na", "n/a", "nan"]
            .iter()
            .any(|m| t.eq_ignore_ascii_case(m))
}

/// A finite number, with `.` or a single `,` as the decimal mark.
fn parse_decimal(t: &str) -> Option<f64> {
    let owned;
    let t = if !t.contains('.') && t.matches(',').count() == 1 {
        owned = t.replace(',', ".");
        owned.as_str()
    } else {
        t
    };
    // Only digits, signs, a point and an exponent: keeps `inf` and `nan` out.
    if !t
        .bytes()
        .all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'e' | b'E'))
    {
        return None;
    }
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// Lower case, accents removed (Portuguese letters and combining marks), anything but
/// letters and digits turned into single spaces: `Não, nunca` -> `nao nunca`.
fn fold(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut space = false;
    for c in s.chars().flat_map(char::to_lowercase) {
        let c = match c {
            'á' | 'à' | 'â' | 'ã' | 'ä' => 'a',
            'é' | 'è' | 'ê' | 'ë' => 'e',
            'í' | 'ì' | 'î' | 'ï' => 'i',
            'ó' | 'ò' | 'ô' | 'õ' | 'ö' => 'o',
            'ú' | 'ù' | 'û' | 'ü' => 'u',
            'ç' => 'c',
            '\u{300}'..='\u{36f}' => continue, // combining accents (decomposed text)
            c => c,
        };
        if c.is_alphanumeric() {
            if space && !out.is_empty() {
                out.push(' ');
            }
            space = false;
            out.push(c);
        } else {
            space = true;
        }
    }
    out
}

// ---------------------------------------------------------------------------------
// Severity bands.

/// One severity band: totals `min..=max` get `label`.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize)]
pub struct Band {
    pub label: String,
    pub min: u32,
    pub max: u32,
}

impl Band {
    pub fn new(label: &str, min: u32, max: u32) -> Self {
        Self {
            label: label.to_string(),
            min,
            max,
        }
    }
}

impl fmt::Display for Band {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}-{}", self.label, self.min, self.max)
    }
}

/// Severity bands over the total: in increasing order, covering every total 0-100
/// exactly once (checked by [`SeverityBands::new`] and `FromStr`).
///
/// `FromStr` takes `thesis`, `jacobson` or `LABEL:MIN-MAX,...`
/// (e.g. `none:0-0,light:1-15,mild:16-35,moderate:36-53,severe:54-100`; `LABEL:N` is a
/// one-score band). `Display` gives the `LABEL:MIN-MAX,...` form back.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize)]
pub struct SeverityBands {
    bands: Vec<Band>,
}

/// Example for the band messages.
const BANDS_HINT: &str = "give LABEL:MIN-MAX bands separated by commas, from the lowest \
                          total to the highest, covering every total 0-100 exactly once, \
                          e.g. `none:0-15,mild:16-34,moderate:35-53,severe:54-100`, or \
                          the presets `thesis` or `jacobson`";

impl SeverityBands {
    /// Checks and wraps `bands`; see the type's docs for the rules.
    pub fn new(bands: Vec<Band>) -> Result<Self, DhiError> {
        let spec = bands
            .iter()
            .map(Band::to_string)
            .collect::<Vec<_>>()
            .join(",");
        check_bands(&bands).map_err(|message| DhiError::Bands {
            spec,
            message,
            hint: BANDS_HINT.to_string(),
        })?;
        Ok(Self { bands })
    }

    /// The thesis' bands: light 1-15, mild 16-35, moderate 36-53, severe > 54, which
    /// leave 0 and 54 without a band. Closed here as: 0 -> `none` (no handicap: no
    /// item answered above "never"), 54 -> `severe`, following Jacobson's ">= 54
    /// severe" and so that "moderate" keeps the thesis' upper limit 53.
    ///
    /// `none:0-0,light:1-15,mild:16-35,moderate:36-53,severe:54-100`.
    pub fn thesis() -> Self {
        Self {
            bands: vec![
                Band::new("none", 0, 0),
                Band::new("light", 1, 15),
                Band::new("mild", 16, 35),
                Band::new("moderate", 36, 53),
                Band::new("severe", 54, 100),
            ],
        }
    }

    /// The common Jacobson bands: mild 16-34, moderate 36-52, severe >= 54, under 16 no
    /// handicap. On the original scale every total is even and these cover all of
    /// them; the pt5 scale also gives odd totals, and 35 and 53 fall between bands.
    /// Closed here by giving both to `moderate`: mild keeps its published upper limit
    /// (<= 34) and severe its published lower limit (>= 54), so the bands are the
    /// published ones for every even total.
    ///
    /// `none:0-15,mild:16-34,moderate:35-53,severe:54-100`.
    pub fn jacobson() -> Self {
        Self {
            bands: vec![
                Band::new("none", 0, 15),
                Band::new("mild", 16, 34),
                Band::new("moderate", 35, 53),
                Band::new("severe", 54, 100),
            ],
        }
    }

    /// The bands, lowest first.
    pub fn bands(&self) -> &[Band] {
        &self.bands
    }

    /// The label of the band holding `total`. Totals above 100 (which no scoring
    /// gives) are taken as 100.
    pub fn classify(&self, total: u32) -> &str {
        let t = total.min(MAX_TOTAL);
        let band = self
            .bands
            .iter()
            .find(|b| b.min <= t && t <= b.max)
            // Unreachable: the bands cover 0-100.
            .unwrap_or(&self.bands[self.bands.len() - 1]);
        &band.label
    }
}

impl Default for SeverityBands {
    /// [`SeverityBands::thesis`].
    fn default() -> Self {
        Self::thesis()
    }
}

impl fmt::Display for SeverityBands {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, b) in self.bands.iter().enumerate() {
            if i > 0 {
                f.write_str(",")?;
            }
            write!(f, "{b}")?;
        }
        Ok(())
    }
}

impl FromStr for SeverityBands {
    type Err = DhiError;
    fn from_str(s: &str) -> Result<Self, DhiError> {
        let err = |message: String| DhiError::Bands {
            spec: s.to_string(),
            message,
            hint: BANDS_HINT.to_string(),
        };
        match s.trim().to_ascii_lowercase().as_str() {
            "thesis" => return Ok(Self::thesis()),
            "jacobson" => return Ok(Self::jacobson()),
            _ => {}
        }
        let mut bands = Vec::new();
        for piece in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let Some((label, range)) = piece.rsplit_once(':') else {
                return Err(err(format!(
                    "band `{piece}` has no `:`; expected LABEL:MIN-MAX such as `mild:16-34`"
                )));
            };
            let number = |t: &str| {
                t.trim().parse::<u32>().map_err(|_| {
                    err(format!(
                        "band `{piece}`: `{}` is not a whole number 0-100",
                        t.trim()
                    ))
                })
            };
            let (min, max) = match range.split_once('-') {
                Some((a, b)) => (number(a)?, number(b)?),
                None => {
                    let v = number(range)?;
                    (v, v)
                }
            };
            bands.push(Band::new(label.trim(), min, max));
        }
        check_bands(&bands).map_err(err)?;
        Ok(Self { bands })
    }
}

/// `a-b`, or `a` when a single score.
fn score_range(a: u32, b: u32) -> String {
    if a == b {
        format!("score {a}")
    } else {
        format!("scores {a}-{b}")
    }
}

/// Why `bands` is not a valid set of bands, if it is not.
fn check_bands(bands: &[Band]) -> Result<(), String> {
    if bands.is_empty() {
        return Err("no bands given".to_string());
    }
    for b in bands {
        if b.label.trim().is_empty() {
            return Err(format!("band `{b}` has an empty label"));
        }
        if b.label.contains([',', ':']) || b.label.trim() != b.label {
            return Err(format!(
                "band label `{}` may not contain `,` or `:` or start or end with a space",
                b.label
            ));
        }
        if b.min > b.max {
            return Err(format!("band `{b}` starts above its end"));
        }
        if b.max > MAX_TOTAL {
            return Err(format!(
                "band `{b}` ends at {}, above {MAX_TOTAL}, the highest DHI total",
                b.max
            ));
        }
    }
    for (i, b) in bands.iter().enumerate() {
        if let Some(a) = bands[..i].iter().find(|a| a.label == b.label) {
            return Err(format!(
                "the label `{}` is used twice: `{a}` and `{b}`",
                b.label
            ));
        }
    }
    // Every score once, the first problem in score order.
    let mut score = 0;
    while score <= MAX_TOTAL {
        let covering: Vec<&Band> = bands
            .iter()
            .filter(|b| b.min <= score && score <= b.max)
            .collect();
        match covering.as_slice() {
            [] => {
                let mut end = score;
                while end < MAX_TOTAL && !bands.iter().any(|b| b.min <= end + 1 && end < b.max) {
                    end += 1;
                }
                return Err(format!(
                    "{} not covered by any band",
                    with_verb(&score_range(score, end), "is", "are")
                ));
            }
            [_] => score += 1,
            [a, b, ..] => {
                let (lo, hi) = (a.min.max(b.min), a.max.min(b.max));
                return Err(format!(
                    "{} covered by two bands, `{a}` and `{b}`",
                    with_verb(&score_range(lo, hi), "is", "are")
                ));
            }
        }
    }
    if let Some(w) = bands.windows(2).find(|w| w[1].min < w[0].min) {
        return Err(format!(
            "the bands are not in increasing order: `{}` comes after `{}`",
            w[1], w[0]
        ));
    }
    Ok(())
}

/// `"score 3 is"` / `"scores 3-4 are"`.
fn with_verb(subject: &str, one: &str, many: &str) -> String {
    let verb = if subject.starts_with("scores ") {
        many
    } else {
        one
    };
    format!("{subject} {verb}")
}

// ---------------------------------------------------------------------------------
// Scores.

/// One participant's DHI.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct DhiScore {
    pub id: String,
    /// 0-100; `None` when any item is missing or invalid.
    pub total: Option<u32>,
    /// 0-28.
    pub physical: Option<u32>,
    /// 0-36.
    pub functional: Option<u32>,
    /// 0-36.
    pub emotional: Option<u32>,
    /// The severity band's label; `None` with the total.
    pub severity: Option<String>,
    /// Items with a valid answer, 0-25.
    pub answered: u32,
    /// Why the scores are missing: the items, values and lines.
    pub missing_reason: Option<String>,
}

/// The columns of [`write_scores_csv`].
pub const SCORE_COLUMNS: [&str; 8] = [
    "id",
    "total",
    "physical",
    "functional",
    "emotional",
    "severity",
    "answered",
    "missing_reason",
];

/// One item as read.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Item {
    Points(u8),
    /// No answer (empty, `NA`, ...), on this line if known.
    NoAnswer(Option<u64>),
    /// Long layout: no row for the item.
    NoRow,
    /// Not an answer on the scale; the full reason.
    Invalid(String),
}

/// Scores 25 item points (item 1 first; `None` = no answer) given on `scale`.
///
/// Points not possible on the scale (above 4, or 1 and 3 on the original scale) and
/// missing items leave the scores `None`, with the reason.
pub fn score_answers(
    id: &str,
    points: &[Option<u8>; N_ITEMS],
    scale: Scale,
    bands: &SeverityBands,
) -> DhiScore {
    let items: Vec<Item> = points
        .iter()
        .enumerate()
        .map(|(i, p)| match *p {
            None => Item::NoAnswer(None),
            Some(p) if scale.points().contains(&p) => Item::Points(p),
            Some(p) => Item::Invalid(format!(
                "item {} answer {p} is not possible on the {} scale ({})",
                i + 1,
                scale.name(),
                scale.points_text()
            )),
        })
        .collect();
    score_items(id, &items, bands)
}

fn score_items(id: &str, items: &[Item], bands: &SeverityBands) -> DhiScore {
    debug_assert_eq!(items.len(), N_ITEMS);
    let points: Vec<Option<u32>> = items
        .iter()
        .map(|it| match it {
            Item::Points(p) => Some(u32::from(*p)),
            _ => None,
        })
        .collect();
    let answered = points.iter().flatten().count() as u32;
    if answered as usize == N_ITEMS {
        let sub = |s: Subscale| {
            s.items()
                .iter()
                .map(|&i| points[usize::from(i) - 1].unwrap_or(0))
                .sum::<u32>()
        };
        let (p, f, e) = (
            sub(Subscale::Physical),
            sub(Subscale::Functional),
            sub(Subscale::Emotional),
        );
        let total = p + f + e;
        return DhiScore {
            id: id.to_string(),
            total: Some(total),
            physical: Some(p),
            functional: Some(f),
            emotional: Some(e),
            severity: Some(bands.classify(total).to_string()),
            answered,
            missing_reason: None,
        };
    }
    DhiScore {
        id: id.to_string(),
        total: None,
        physical: None,
        functional: None,
        emotional: None,
        severity: None,
        answered,
        missing_reason: Some(missing_reason(items)),
    }
}

/// The reasons of the items without points, in item order; items without an answer
/// grouped by line ("items 3, 7 have no answer on line 12"), invalid ones each.
fn missing_reason(items: &[Item]) -> String {
    enum Part<'a> {
        Group(&'a Item, Vec<usize>),
        Text(&'a str),
    }
    let mut parts: Vec<Part> = Vec::new();
    for (i, it) in items.iter().enumerate() {
        match it {
            Item::Points(_) => {}
            Item::Invalid(why) => parts.push(Part::Text(why)),
            Item::NoAnswer(_) | Item::NoRow => {
                let group = parts.iter_mut().find_map(|p| match p {
                    Part::Group(k, v) if *k == it => Some(v),
                    _ => None,
                });
                match group {
                    Some(v) => v.push(i + 1),
                    None => parts.push(Part::Group(it, vec![i + 1])),
                }
            }
        }
    }
    parts
        .iter()
        .map(|p| match p {
            Part::Text(t) => t.to_string(),
            Part::Group(kind, items) => {
                let many = items.len() > 1;
                let subject = format!("item{} {}", if many { "s" } else { "" }, ranges(items));
                let verb = if many { "have" } else { "has" };
                match kind {
                    Item::NoAnswer(Some(line)) => {
                        format!("{subject} {verb} no answer on line {line}")
                    }
                    Item::NoRow => format!("{subject} {verb} no row"),
                    _ => format!("{subject} {verb} no answer"),
                }
            }
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// `1-3, 7, 9, 10` for sorted numbers; runs of three or more as ranges.
fn ranges(v: &[usize]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let mut j = i;
        while j + 1 < v.len() && v[j + 1] == v[j] + 1 {
            j += 1;
        }
        if j >= i + 2 {
            out.push(format!("{}-{}", v[i], v[j]));
        } else {
            out.extend(v[i..=j].iter().map(usize::to_string));
        }
        i = j + 1;
    }
    out.join(", ")
}

// ---------------------------------------------------------------------------------
// Errors.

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
    #[error(
        "{}: cannot write the file: {source}\n  hint: check that the folder exists and \
         that you may write there",
        path.display()
    )]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A problem with the content of an input file.
    #[error("{file}{}: {message}\n  hint: {hint}", line_suffix(*line))]
    Input {
        /// The file (or the name given to [`score_str`]).
        file: String,
        /// 1-based line, when the problem is on one.
        line: Option<u64>,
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

fn line_suffix(line: Option<u64>) -> String {
    line.map(|l| format!(", line {l}")).unwrap_or_default()
}

fn input_err(
    file: &str,
    line: Option<u64>,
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

// ---------------------------------------------------------------------------------
// Files.

/// Which layout a file had.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Layout {
    /// One row per participant, one column per item.
    Wide,
    /// One row per (participant, item) answer.
    Long,
}

impl fmt::Display for Layout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Wide => "wide",
            Self::Long => "long",
        })
    }
}

/// The scores of a file.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScoredFile {
    /// One per participant, in file order (long layout: order of first appearance).
    pub scores: Vec<DhiScore>,
    pub layout: Layout,
    /// Ignored columns, participants left unscored, an empty file.
    pub warnings: Vec<String>,
}

/// Header names of the id column (compared after [`header_key`]).
const ID_NAMES: [&str; 5] = ["id", "participant", "participantid", "subject", "subjectid"];
/// Header names of the long layout's item column.
const ITEM_NAMES: [&str; 4] = ["item", "itemnumber", "itemno", "question"];
/// Header names of the long layout's answer column.
const ANSWER_NAMES: [&str; 4] = ["answer", "response", "value", "score"];

const EXPECTED_HEADER: &str = "expected an id column (id, participant, participant_id, \
    subject) and either, wide, 25 item columns (dhi1..dhi25, DHI_1, q1, item_01, P1/E2/F3 \
    or 1..25) or, long, an item column (item) and an answer column (answer, response, \
    value or score)";

/// Reads and scores a DHI file; see the module docs for the layouts.
pub fn score_file(
    path: &Path,
    scale: Scale,
    bands: &SeverityBands,
) -> Result<ScoredFile, DhiError> {
    let bytes = std::fs::read(path).map_err(|source| DhiError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    score_bytes(bytes, &path.display().to_string(), scale, bands)
}

/// [`score_file`] from any reader; `name` names it in messages.
pub fn score_reader<R: Read>(
    mut reader: R,
    name: &str,
    scale: Scale,
    bands: &SeverityBands,
) -> Result<ScoredFile, DhiError> {
    let mut bytes = Vec::new();
    reader
        .read_to_end(&mut bytes)
        .map_err(|source| DhiError::Read {
            path: PathBuf::from(name),
            source,
        })?;
    score_bytes(bytes, name, scale, bands)
}

fn score_bytes(
    bytes: Vec<u8>,
    name: &str,
    scale: Scale,
    bands: &SeverityBands,
) -> Result<ScoredFile, DhiError> {
    let text = String::from_utf8(bytes).map_err(|e| {
        let upto = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = upto.iter().filter(|b| **b == b'\n').count() as u64 + 1;
        input_err(
            name,
            Some(line),
            "the file is not UTF-8 text",
            "save it as UTF-8 (in Excel: \"CSV UTF-8\"); Latin-1 / Windows-1252 exports \
             with accented answers must be converted first",
        )
    })?;
    score_str(&text, name, scale, bands)
}

/// [`score_file`] on text; `name` names it in messages.
pub fn score_str(
    text: &str,
    name: &str,
    scale: Scale,
    bands: &SeverityBands,
) -> Result<ScoredFile, DhiError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let Some(header_text) = text.lines().find(|l| !l.trim().is_empty()) else {
        return Err(input_err(
            name,
            None,
            format!("the file is empty: {EXPECTED_HEADER}"),
            "check that the right file was given and saved completely",
        ));
    };
    let delimiter = detect_delimiter(header_text);
    let (header, rows) = read_rows(text, name, delimiter)?;
    let cols = analyse_header(&header, name)?;
    let mut warnings = Vec::new();
    if !cols.ignored.is_empty() {
        let list: Vec<String> = cols
            .ignored
            .iter()
            .map(|&c| format!("`{}` (column {})", header.fields[c], c + 1))
            .collect();
        warnings.push(format!(
            "{name}: ignored columns not used for the DHI: {}",
            list.join(", ")
        ));
    }
    let scores = match cols.layout {
        HeaderLayout::Wide(items) => score_wide(&rows, name, cols.id, &items, scale, bands)?,
        HeaderLayout::Long { item, answer } => {
            score_long(&rows, name, cols.id, item, answer, scale, bands)?
        }
    };
    if scores.is_empty() {
        warnings.push(format!(
            "{name}: the file has a header but no participant rows"
        ));
    }
    let unscored: Vec<&str> = scores
        .iter()
        .filter(|s| s.total.is_none())
        .map(|s| s.id.as_str())
        .collect();
    if !unscored.is_empty() {
        const SHOWN: usize = 20;
        let mut list = unscored[..unscored.len().min(SHOWN)].join(", ");
        if unscored.len() > SHOWN {
            list.push_str(&format!(", ... ({} more)", unscored.len() - SHOWN));
        }
        warnings.push(format!(
            "{name}: {} of {} participants have no DHI score because of missing or \
             invalid answers (see missing_reason): {list}",
            unscored.len(),
            scores.len()
        ));
    }
    let layout = match cols.layout {
        HeaderLayout::Wide(_) => Layout::Wide,
        HeaderLayout::Long { .. } => Layout::Long,
    };
    Ok(ScoredFile {
        scores,
        layout,
        warnings,
    })
}

/// Comma, semicolon or tab: whichever occurs most often outside quotes in the header
/// (ties in that order; comma if none does).
fn detect_delimiter(header: &str) -> u8 {
    let mut counts = [0usize; 3];
    let mut quoted = false;
    for b in header.bytes() {
        match b {
            b'"' => quoted = !quoted,
            b',' if !quoted => counts[0] += 1,
            b';' if !quoted => counts[1] += 1,
            b'\t' if !quoted => counts[2] += 1,
            _ => {}
        }
    }
    let delims = [b',', b';', b'\t'];
    let mut best = 0;
    for i in 1..3 {
        if counts[i] > counts[best] {
            best = i;
        }
    }
    delims[best]
}

fn delimiter_name(d: u8) -> &'static str {
    match d {
        b';' => "`;`",
        b'\t' => "tab",
        _ => "`,`",
    }
}

/// A CSV record and its 1-based line.
struct Row {
    line: u64,
    fields: Vec<String>,
}

/// The header and the non-empty rows, each with the header's number of fields.
fn read_rows(text: &str, name: &str, delimiter: u8) -> Result<(Row, Vec<Row>), DhiError> {
    let mut reader = csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    // The csv crate's line numbers leave out blank lines and `\r\n` confuses them;
    // its byte offset is where the previous record ended, before any blank lines.
    // Lines from the offset of the record's first character instead.
    let line_starts: Vec<usize> = std::iter::once(0)
        .chain(text.match_indices('\n').map(|(i, _)| i + 1))
        .collect();
    let bytes = text.as_bytes();
    let line_of = |p: &csv::Position| -> u64 {
        let mut byte = usize::try_from(p.byte()).unwrap_or(usize::MAX);
        while matches!(bytes.get(byte), Some(b'\r' | b'\n')) {
            byte += 1;
        }
        line_starts.partition_point(|&s| s <= byte) as u64
    };
    let mut header: Option<Row> = None;
    let mut rows = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(|e| {
            input_err(
                name,
                e.position().map(line_of),
                format!("cannot read the CSV: {e}"),
                "check the quoting: a field with the delimiter or a quote in it must be \
                 quoted, and quotes in it doubled",
            )
        })?;
        let line = rec.position().map_or(0, line_of);
        let fields: Vec<String> = rec.iter().map(str::to_string).collect();
        match &header {
            None => header = Some(Row { line, fields }),
            Some(h) => {
                if fields.iter().all(|f| f.is_empty()) {
                    continue; // a row of empty cells, as spreadsheets leave them
                }
                if fields.len() != h.fields.len() {
                    return Err(input_err(
                        name,
                        Some(line),
                        format!(
                            "expected {} fields as in the header (line {}), found {}",
                            h.fields.len(),
                            h.line,
                            fields.len()
                        ),
                        format!(
                            "check for a missing or extra delimiter ({}) on that line; a \
                             field containing the delimiter must be quoted",
                            delimiter_name(delimiter)
                        ),
                    ));
                }
                rows.push(Row { line, fields });
            }
        }
    }
    let header = header.ok_or_else(|| {
        input_err(
            name,
            None,
            format!("the file has no header: {EXPECTED_HEADER}"),
            "check that the right file was given",
        )
    })?;
    Ok((header, rows))
}

/// A header name, lower case, without spaces, `_`, `-` and `.`: `DHI_01` -> `dhi01`.
fn header_key(name: &str) -> String {
    name.chars()
        .filter(|c| !matches!(c, ' ' | '_' | '-' | '.'))
        .flat_map(char::to_lowercase)
        .collect()
}

/// The item number of an item name (`dhi7`, `DHI_07`, `q7`, `item_07`, `F7`, `7`):
/// `None` if it does not look like one, `Err` if it does but is not a DHI item.
fn parse_item_name(name: &str) -> Option<Result<u8, String>> {
    let key = header_key(name);
    let rest = key.strip_prefix("dhi").unwrap_or(&key);
    let (letter, digits) = match rest.strip_prefix("item").or_else(|| rest.strip_prefix('q')) {
        Some(d) => (None, d),
        None => match rest.chars().next() {
            Some(c @ ('p' | 'f' | 'e')) => (Some(c), &rest[1..]),
            _ => (None, rest),
        },
    };
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let n: u32 = digits.parse().unwrap_or(u32::MAX);
    if !(1..=N_ITEMS as u32).contains(&n) {
        return Some(Err(format!(
            "`{name}` is not a DHI item: the items are numbered 1-{N_ITEMS}"
        )));
    }
    let n = n as u8;
    let sub = ITEM_SUBSCALE[usize::from(n) - 1];
    if let Some(l) = letter {
        if l.to_ascii_uppercase() != sub.letter() {
            return Some(Err(format!(
                "`{name}` says item {n} is {}, but item {n} is {} ({}{n}); names with a \
                 P/F/E letter must carry the item's number in the full 1-25 inventory, \
                 not its place in the subscale",
                match l {
                    'p' => "physical",
                    'f' => "functional",
                    _ => "emotional",
                },
                sub.name(),
                sub.letter()
            )));
        }
    }
    Some(Ok(n))
}

enum HeaderLayout {
    /// Column of each item, item 1 first.
    Wide([usize; N_ITEMS]),
    Long {
        item: usize,
        answer: usize,
    },
}

struct Columns {
    id: usize,
    layout: HeaderLayout,
    ignored: Vec<usize>,
}

fn found_columns(header: &Row) -> String {
    const SHOWN: usize = 40;
    let mut s = header
        .fields
        .iter()
        .take(SHOWN)
        .map(|f| format!("`{f}`"))
        .collect::<Vec<_>>()
        .join(", ");
    if header.fields.len() > SHOWN {
        s.push_str(&format!(", ... ({} more)", header.fields.len() - SHOWN));
    }
    s
}

fn analyse_header(header: &Row, name: &str) -> Result<Columns, DhiError> {
    let at = Some(header.line);
    let mut ids = Vec::new();
    let mut item_cols: [Option<usize>; N_ITEMS] = [None; N_ITEMS];
    let mut n_item_cols = 0;
    let mut long_item = Vec::new();
    let mut long_answer = Vec::new();
    let mut others = Vec::new();
    for (c, field) in header.fields.iter().enumerate() {
        let key = header_key(field);
        if ID_NAMES.contains(&key.as_str()) {
            ids.push(c);
        } else if ITEM_NAMES.contains(&key.as_str()) {
            long_item.push(c);
        } else if ANSWER_NAMES.contains(&key.as_str()) {
            long_answer.push(c);
        } else if let Some(item) = parse_item_name(field) {
            let item = item.map_err(|m| {
                input_err(
                    name,
                    at,
                    format!("column {}: {m}", c + 1),
                    "name the item columns dhi1..dhi25 (or q1, item_01, P1/E2/F3 with the \
                     item's own number) and other columns without a number",
                )
            })?;
            let slot = &mut item_cols[usize::from(item) - 1];
            if let Some(prev) = *slot {
                return Err(input_err(
                    name,
                    at,
                    format!(
                        "item {item} has two columns: `{}` (column {}) and `{field}` \
                         (column {})",
                        header.fields[prev],
                        prev + 1,
                        c + 1
                    ),
                    "keep one column per item",
                ));
            }
            *slot = Some(c);
            n_item_cols += 1;
        } else {
            others.push(c);
        }
    }
    let found = found_columns(header);
    let id = match ids.as_slice() {
        [] => {
            return Err(input_err(
                name,
                at,
                format!("no participant id column: found columns {found}; {EXPECTED_HEADER}"),
                "name the participant column `id` (or participant, participant_id, \
                 subject)",
            ))
        }
        [c] => *c,
        [a, b, ..] => {
            return Err(input_err(
                name,
                at,
                format!(
                    "two id columns: `{}` (column {}) and `{}` (column {})",
                    header.fields[*a],
                    a + 1,
                    header.fields[*b],
                    b + 1
                ),
                "rename or remove one of them so that one column identifies the \
                 participant",
            ))
        }
    };
    let long_complete = !long_item.is_empty() && !long_answer.is_empty();
    if n_item_cols > 0 && long_complete {
        return Err(input_err(
            name,
            at,
            format!(
                "the header has both item-number columns (wide layout) and item and \
                 answer columns (long layout): found columns {found}"
            ),
            "use one layout: either one column per item, or the columns id, item, \
             answer",
        ));
    }
    if n_item_cols > 0 {
        let missing: Vec<usize> = (0..N_ITEMS)
            .filter(|&i| item_cols[i].is_none())
            .map(|i| i + 1)
            .collect();
        if !missing.is_empty() {
            return Err(input_err(
                name,
                at,
                format!(
                    "the header has columns for {n_item_cols} of the {N_ITEMS} DHI items; \
                     no column for item{} {}: found columns {found}",
                    if missing.len() > 1 { "s" } else { "" },
                    ranges(&missing)
                ),
                "a wide file needs all 25 item columns (dhi1..dhi25); add the missing \
                 ones (empty cells are allowed and reported as missing answers)",
            ));
        }
        let items = item_cols.map(|c| c.unwrap_or(0));
        let mut ignored = others;
        ignored.extend(long_item);
        ignored.extend(long_answer);
        ignored.sort_unstable();
        return Ok(Columns {
            id,
            layout: HeaderLayout::Wide(items),
            ignored,
        });
    }
    if long_complete {
        let one = |v: &[usize], what: &str| -> Result<usize, DhiError> {
            match v {
                [c] => Ok(*c),
                _ => Err(input_err(
                    name,
                    at,
                    format!(
                        "{} {what} columns: {}",
                        v.len(),
                        v.iter()
                            .map(|&c| format!("`{}` (column {})", header.fields[c], c + 1))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                    format!("a long file needs one {what} column; rename or remove the others"),
                )),
            }
        };
        let item = one(&long_item, "item")?;
        let answer = one(&long_answer, "answer")?;
        return Ok(Columns {
            id,
            layout: HeaderLayout::Long { item, answer },
            ignored: others,
        });
    }
    let what = if !long_item.is_empty() {
        "an item column but no answer column (answer, response, value or score)"
    } else if !long_answer.is_empty() {
        "an answer column but no item column (item)"
    } else {
        "no item columns"
    };
    Err(input_err(
        name,
        at,
        format!(
            "the header is neither the wide nor the long layout, it has {what}: found \
             columns {found}; {EXPECTED_HEADER}"
        ),
        "rename the columns: wide files need id, dhi1..dhi25; long files need id, item, \
         answer",
    ))
}

fn check_id<'a>(row: &'a Row, col: usize, name: &str) -> Result<&'a str, DhiError> {
    let id = row.fields[col].as_str();
    if id.is_empty() {
        return Err(input_err(
            name,
            Some(row.line),
            format!("the participant id (column {}) is empty", col + 1),
            "give every row a participant id",
        ));
    }
    Ok(id)
}

/// An answer cell as an [`Item`].
fn read_item(raw: &str, item: usize, line: u64, scale: Scale) -> Item {
    match scale.parse_answer(raw) {
        Ok(Some(p)) => Item::Points(p),
        Ok(None) => Item::NoAnswer(Some(line)),
        Err(why) => Item::Invalid(format!("item {item} answer `{raw}` on line {line} {why}")),
    }
}

fn score_wide(
    rows: &[Row],
    name: &str,
    id_col: usize,
    item_cols: &[usize; N_ITEMS],
    scale: Scale,
    bands: &SeverityBands,
) -> Result<Vec<DhiScore>, DhiError> {
    let mut seen: HashMap<&str, u64> = HashMap::new();
    let mut scores = Vec::with_capacity(rows.len());
    for row in rows {
        let id = check_id(row, id_col, name)?;
        if let Some(prev) = seen.insert(id, row.line) {
            return Err(input_err(
                name,
                Some(row.line),
                format!(
                    "participant `{id}` appears twice: on line {prev} and on line {}",
                    row.line
                ),
                "each participant needs exactly one row in a wide file; remove or rename \
                 the duplicate",
            ));
        }
        let items: Vec<Item> = item_cols
            .iter()
            .enumerate()
            .map(|(i, &c)| read_item(&row.fields[c], i + 1, row.line, scale))
            .collect();
        scores.push(score_items(id, &items, bands));
    }
    Ok(scores)
}

/// Per item, the line and text of its answer in a long file.
type LongAnswers<'a> = [Option<(u64, &'a str)>; N_ITEMS];

fn score_long(
    rows: &[Row],
    name: &str,
    id_col: usize,
    item_col: usize,
    answer_col: usize,
    scale: Scale,
    bands: &SeverityBands,
) -> Result<Vec<DhiScore>, DhiError> {
    // Per participant, in order of first appearance: (line, answer) of each item.
    let mut order: Vec<(&str, LongAnswers)> = Vec::new();
    let mut index: HashMap<&str, usize> = HashMap::new();
    for row in rows {
        let id = check_id(row, id_col, name)?;
        let raw_item = row.fields[item_col].as_str();
        let item_hint = "the item column must hold the DHI item number, 1-25 (also dhi7, q7, \
                         item_07 or P1/E2/F3 style)";
        let item = match parse_item_name(raw_item).or_else(|| {
            // `7.0`, as spreadsheets may write it.
            parse_decimal(raw_item)
                .filter(|v| v.fract() == 0.0 && (1.0..=N_ITEMS as f64).contains(v))
                .map(|v| Ok(v as u8))
        }) {
            Some(Ok(n)) => usize::from(n),
            Some(Err(m)) => {
                return Err(input_err(
                    name,
                    Some(row.line),
                    format!("item column (column {}): {m}", item_col + 1),
                    item_hint,
                ))
            }
            None => {
                return Err(input_err(
                    name,
                    Some(row.line),
                    format!(
                        "item `{raw_item}` (column {}) is not a DHI item number: expected \
                         1-{N_ITEMS}",
                        item_col + 1
                    ),
                    item_hint,
                ))
            }
        };
        let k = *index.entry(id).or_insert_with(|| {
            order.push((id, [None; N_ITEMS]));
            order.len() - 1
        });
        let slot = &mut order[k].1[item - 1];
        if let Some((prev, _)) = *slot {
            return Err(input_err(
                name,
                Some(row.line),
                format!(
                    "participant `{id}` item {item} is given twice: on line {prev} and on \
                     line {}",
                    row.line
                ),
                "each participant needs one row per item in a long file; remove the \
                 duplicate",
            ));
        }
        *slot = Some((row.line, row.fields[answer_col].as_str()));
    }
    Ok(order
        .iter()
        .map(|(id, answers)| {
            let items: Vec<Item> = answers
                .iter()
                .enumerate()
                .map(|(i, a)| match a {
                    None => Item::NoRow,
                    Some((line, raw)) => read_item(raw, i + 1, *line, scale),
                })
                .collect();
            score_items(id, &items, bands)
        })
        .collect())
}

// ---------------------------------------------------------------------------------
// Output.

/// Writes `scores` as CSV with the [`SCORE_COLUMNS`]; missing values are empty cells.
pub fn write_scores_csv(path: &Path, scores: &[DhiScore]) -> Result<(), DhiError> {
    let err = |source| DhiError::Write {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::create(path).map_err(err)?;
    write_scores(std::io::BufWriter::new(file), scores).map_err(err)
}

/// [`write_scores_csv`] to any writer.
pub fn write_scores<W: Write>(writer: W, scores: &[DhiScore]) -> std::io::Result<()> {
    let mut w = csv::Writer::from_writer(writer);
    w.write_record(SCORE_COLUMNS)?;
    let opt = |v: Option<u32>| v.map(|v| v.to_string()).unwrap_or_default();
    for s in scores {
        w.write_record([
            s.id.clone(),
            opt(s.total),
            opt(s.physical),
            opt(s.functional),
            opt(s.emotional),
            s.severity.clone().unwrap_or_default(),
            s.answered.to_string(),
            s.missing_reason.clone().unwrap_or_default(),
        ])?;
    }
    w.flush()
}

/// Counts and means over participants.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DhiSummary {
    /// Participants.
    pub n: usize,
    /// With a total.
    pub scored: usize,
    /// Without one.
    pub missing: usize,
    /// (label, count, percent of the scored participants), in band order; labels not
    /// in the bands (scores classified with other bands) follow. Percent 0 when none
    /// were scored.
    pub severity_counts: Vec<(String, usize, f64)>,
    /// Means over the scored participants; `None` when none were.
    pub mean_total: Option<f64>,
    pub mean_physical: Option<f64>,
    pub mean_functional: Option<f64>,
    pub mean_emotional: Option<f64>,
}

/// Summarises `scores`, counting severities by `bands`' labels.
pub fn summary(scores: &[DhiScore], bands: &SeverityBands) -> DhiSummary {
    let scored: Vec<&DhiScore> = scores.iter().filter(|s| s.total.is_some()).collect();
    let mut counts: Vec<(String, usize)> =
        bands.bands().iter().map(|b| (b.label.clone(), 0)).collect();
    for s in &scored {
        let label = s.severity.as_deref().unwrap_or("");
        match counts.iter_mut().find(|(l, _)| l == label) {
            Some((_, c)) => *c += 1,
            None => counts.push((label.to_string(), 1)),
        }
    }
    let n_scored = scored.len();
    let pct = |c: usize| {
        if n_scored == 0 {
            0.0
        } else {
            100.0 * c as f64 / n_scored as f64
        }
    };
    let mean = |f: fn(&DhiScore) -> Option<u32>| {
        (n_scored > 0).then(|| {
            scored
                .iter()
                .map(|s| f64::from(f(s).unwrap_or(0)))
                .sum::<f64>()
                / n_scored as f64
        })
    };
    DhiSummary {
        n: scores.len(),
        scored: n_scored,
        missing: scores.len() - n_scored,
        severity_counts: counts.into_iter().map(|(l, c)| (l, c, pct(c))).collect(),
        mean_total: mean(|s| s.total),
        mean_physical: mean(|s| s.physical),
        mean_functional: mean(|s| s.functional),
        mean_emotional: mean(|s| s.emotional),
    }
}

impl fmt::Display for DhiSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "DHI: {} participants, {} scored, {} missing",
            self.n, self.scored, self.missing
        )?;
        for (label, count, pct) in &self.severity_counts {
            writeln!(f, "  {label}: {count} ({pct:.1}%)")?;
        }
        let m = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
        writeln!(
            f,
            "  mean total {} (physical {}, functional {}, emotional {})",
            m(self.mean_total),
            m(self.mean_physical),
            m(self.mean_functional),
            m(self.mean_emotional)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn thesis() -> SeverityBands {
        SeverityBands::thesis()
    }

    fn all(p: u8) -> [Option<u8>; N_ITEMS] {
        [Some(p); N_ITEMS]
    }

    /// A wide file: header `id,dhi1..dhi25`, one row per (id, answers).
    fn wide(delim: &str, rows: &[(&str, Vec<String>)]) -> String {
        let mut s = String::from("id");
        for i in 1..=N_ITEMS {
            s.push_str(&format!("{delim}dhi{i}"));
        }
        s.push('\n');
        for (id, answers) in rows {
            s.push_str(id);
            for a in answers {
                s.push_str(delim);
                s.push_str(&quote(a));
            }
            s.push('\n');
        }
        s
    }

    /// Quoted when it holds a delimiter.
    fn quote(a: &str) -> String {
        if a.contains([',', ';', '\t']) {
            format!("\"{a}\"")
        } else {
            a.to_string()
        }
    }

    /// The same answers as a long file `id,item,answer`.
    fn long(rows: &[(&str, Vec<String>)]) -> String {
        let mut s = String::from("id,item,answer\n");
        for (id, answers) in rows {
            for (i, a) in answers.iter().enumerate() {
                s.push_str(&format!("{id},{},{}\n", i + 1, quote(a)));
            }
        }
        s
    }

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    fn numbers(v: &[u8]) -> Vec<String> {
        v.iter().map(u8::to_string).collect()
    }

    fn err_text(r: Result<ScoredFile, DhiError>) -> String {
        match r {
            Ok(f) => panic!("expected an error, got {f:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn item_tables_partition_the_inventory() {
        let mut seen = [0u8; N_ITEMS];
        for s in Subscale::ALL {
            for &i in s.items() {
                seen[usize::from(i) - 1] += 1;
                assert_eq!(ITEM_SUBSCALE[usize::from(i) - 1], s, "item {i}");
                assert_eq!(subscale_of(i), Some(s));
            }
        }
        assert!(seen.iter().all(|&n| n == 1), "{seen:?}");
        assert_eq!(
            Subscale::ALL.map(Subscale::max_score),
            [28, 36, 36],
            "subscale maxima"
        );
        assert_eq!(subscale_of(0), None);
        assert_eq!(subscale_of(26), None);
    }

    #[test]
    fn scale_from_str() {
        assert_eq!("original".parse::<Scale>().unwrap(), Scale::Original);
        assert_eq!(" PT5 ".parse::<Scale>().unwrap(), Scale::Pt5);
        let e = "likert".parse::<Scale>().unwrap_err().to_string();
        assert!(
            e.starts_with("unknown DHI answer scale `likert`: expected one of original|pt5"),
            "{e}"
        );
    }

    #[test]
    fn answers_on_the_original_scale() {
        let s = Scale::Original;
        for (text, p) in [
            ("0", 0),
            ("2", 2),
            ("4", 4),
            ("2.0", 2),
            ("4,0", 4),
            (" Yes ", 4),
            ("SIM", 4),
            ("sometimes", 2),
            ("Às vezes", 2),
            ("as vezes", 2),
            ("A\u{300}s vezes", 2), // decomposed accent
            ("no", 0),
            ("Não", 0),
            ("nao", 0),
        ] {
            assert_eq!(s.parse_answer(text), Ok(Some(p)), "{text}");
        }
        for text in ["", "NA", "n/a", "NaN", ".", "-"] {
            assert_eq!(s.parse_answer(text), Ok(None), "{text:?}");
        }
        assert_eq!(
            s.parse_answer("3"),
            Err(
                "is not an answer on the original scale (0, 2 or 4); 3 occurs only on \
                 the 5-point pt5 scale"
                    .to_string()
            )
        );
        assert_eq!(
            s.parse_answer("6"),
            Err("is out of range for the original scale (0, 2 or 4)".to_string())
        );
        assert_eq!(
            s.parse_answer("-2"),
            Err("is out of range for the original scale (0, 2 or 4)".to_string())
        );
        assert!(s
            .parse_answer("Raramente")
            .unwrap_err()
            .contains("score the file with the pt5 scale"));
        assert!(s
            .parse_answer("maybe")
            .unwrap_err()
            .starts_with("is not an answer on the original scale (expected 0, 2 or 4"));
    }

    #[test]
    fn answers_on_the_pt5_scale() {
        let s = Scale::Pt5;
        for (text, p) in [
            ("0", 0),
            ("1", 1),
            ("3", 3),
            ("4", 4),
            ("3.0", 3),
            ("Não, nunca", 0),
            ("nao, nunca", 0),
            ("NÃO NUNCA", 0),
            ("never", 0),
            ("Raramente", 1),
            ("rarely", 1),
            ("Por vezes", 2),
            ("sometimes", 2),
            ("Frequentemente", 3),
            ("often", 3),
            ("Sim, permanentemente", 4),
            ("sim permanentemente", 4),
            ("ALWAYS", 4),
        ] {
            assert_eq!(s.parse_answer(text), Ok(Some(p)), "{text}");
        }
        assert_eq!(
            s.parse_answer("5"),
            Err("is out of range for the pt5 scale (0-4)".to_string())
        );
        assert_eq!(
            s.parse_answer("2.5"),
            Err("is not a whole number; the pt5 scale has the answers 0-4".to_string())
        );
        assert!(s
            .parse_answer("yes")
            .unwrap_err()
            .contains("original yes/sometimes/no scale"));
        assert!(s.parse_answer("inf").is_err());
    }

    #[test]
    fn all_zeros_and_all_max() {
        for scale in [Scale::Original, Scale::Pt5] {
            let zero = score_answers("z", &all(0), scale, &thesis());
            assert_eq!(
                zero,
                DhiScore {
                    id: "z".into(),
                    total: Some(0),
                    physical: Some(0),
                    functional: Some(0),
                    emotional: Some(0),
                    severity: Some("none".into()),
                    answered: 25,
                    missing_reason: None,
                }
            );
            let max = score_answers("m", &all(4), scale, &thesis());
            assert_eq!(
                (max.total, max.physical, max.functional, max.emotional),
                (Some(100), Some(28), Some(36), Some(36)),
                "{scale}"
            );
            assert_eq!(max.severity.as_deref(), Some("severe"));
        }
    }

    /// Original scale, item i answered by i % 3: 0 -> yes (4), 1 -> no (0),
    /// 2 -> sometimes (2).
    /// Physical 1,4,8,11,13,17,25 -> 0+0+2+2+0+2+0 = 6.
    /// Functional 3,5,6,7,12,14,16,19,24 -> 4+2+4+0+4+2+0+0+4 = 20.
    /// Emotional 2,9,10,15,18,20,21,22,23 -> 2+4+0+4+4+2+4+0+2 = 22.
    /// Total 48 (8 items x 4 + 8 items x 2): moderate in both presets.
    fn original_mixed() -> Vec<String> {
        (1..=N_ITEMS)
            .map(|i| ["yes", "no", "sometimes"][i % 3].to_string())
            .collect()
    }

    /// Pt5 scale, item i answered (i - 1) % 5: 0,1,2,3,4,0,1,...
    /// Physical 1,4,8,11,13,17,25 -> 0+3+2+0+2+1+4 = 12.
    /// Functional 3,5,6,7,12,14,16,19,24 -> 2+4+0+1+1+3+0+3+3 = 17.
    /// Emotional 2,9,10,15,18,20,21,22,23 -> 1+3+4+4+2+4+0+1+2 = 21.
    /// Total 50 (5 x (0+1+2+3+4)): moderate in both presets.
    fn pt5_mixed() -> Vec<u8> {
        (0..N_ITEMS).map(|i| (i % 5) as u8).collect()
    }

    #[test]
    fn mixed_patterns_by_hand() {
        let f = score_str(
            &wide(",", &[("o", original_mixed())]),
            "o.csv",
            Scale::Original,
            &thesis(),
        )
        .unwrap();
        let s = &f.scores[0];
        assert_eq!(
            (s.total, s.physical, s.functional, s.emotional),
            (Some(48), Some(6), Some(20), Some(22))
        );
        assert_eq!(s.severity.as_deref(), Some("moderate"));

        let p: [Option<u8>; N_ITEMS] = std::array::from_fn(|i| Some(pt5_mixed()[i]));
        let s = score_answers("p", &p, Scale::Pt5, &SeverityBands::jacobson());
        assert_eq!(
            (s.total, s.physical, s.functional, s.emotional),
            (Some(50), Some(12), Some(17), Some(21))
        );
        assert_eq!(s.severity.as_deref(), Some("moderate"));
        // The same points are not all possible on the original scale.
        let s = score_answers("p", &p, Scale::Original, &thesis());
        assert_eq!(s.total, None);
        assert_eq!(s.answered, 15);
        assert!(s
            .missing_reason
            .unwrap()
            .starts_with("item 2 answer 1 is not possible on the original scale (0, 2 or 4)"));
    }

    #[test]
    fn severity_edges() {
        let edges = [0, 1, 15, 16, 34, 35, 36, 52, 53, 54, 100];
        let thesis_labels = [
            "none", "light", "light", "mild", "mild", "mild", "moderate", "moderate", "moderate",
            "severe", "severe",
        ];
        let jacobson_labels = [
            "none", "none", "none", "mild", "mild", "moderate", "moderate", "moderate", "moderate",
            "severe", "severe",
        ];
        let (t, j) = (SeverityBands::thesis(), SeverityBands::jacobson());
        for (k, &total) in edges.iter().enumerate() {
            assert_eq!(t.classify(total), thesis_labels[k], "thesis {total}");
            assert_eq!(j.classify(total), jacobson_labels[k], "jacobson {total}");
        }
        assert_eq!(t.classify(250), "severe");
        // Through scoring: pt5 total 35 = 8 x 4 + 3; 53 = 13 x 4 + 1.
        let mut p = [Some(0); N_ITEMS];
        p[..8].fill(Some(4));
        p[8] = Some(3);
        let s = score_answers("a", &p, Scale::Pt5, &j);
        assert_eq!(
            (s.total, s.severity.as_deref()),
            (Some(35), Some("moderate"))
        );
        let s = score_answers("a", &p, Scale::Pt5, &t);
        assert_eq!((s.total, s.severity.as_deref()), (Some(35), Some("mild")));
        let mut p = [Some(0); N_ITEMS];
        p[..13].fill(Some(4));
        p[13] = Some(1);
        let s = score_answers("a", &p, Scale::Pt5, &j);
        assert_eq!(
            (s.total, s.severity.as_deref()),
            (Some(53), Some("moderate"))
        );
    }

    #[test]
    fn presets_are_valid_and_round_trip() {
        for b in [SeverityBands::thesis(), SeverityBands::jacobson()] {
            assert_eq!(SeverityBands::new(b.bands().to_vec()).unwrap(), b);
            assert_eq!(b.to_string().parse::<SeverityBands>().unwrap(), b);
        }
        assert_eq!(
            SeverityBands::thesis().to_string(),
            "none:0-0,light:1-15,mild:16-35,moderate:36-53,severe:54-100"
        );
        assert_eq!(
            SeverityBands::jacobson().to_string(),
            "none:0-15,mild:16-34,moderate:35-53,severe:54-100"
        );
        assert_eq!(
            "Jacobson".parse::<SeverityBands>().unwrap(),
            SeverityBands::jacobson()
        );
        let b: SeverityBands = "low:0-49, high:50-100".parse().unwrap();
        assert_eq!(b.classify(49), "low");
        assert_eq!(b.classify(50), "high");
        let b: SeverityBands = "zero:0,rest:1-100".parse().unwrap();
        assert_eq!(b.bands()[0], Band::new("zero", 0, 0));
    }

    #[test]
    fn custom_band_errors() {
        let e = |s: &str| s.parse::<SeverityBands>().unwrap_err().to_string();
        let gap = e("none:0-15,mild:17-34,moderate:35-53,severe:54-100");
        assert!(
            gap.starts_with(
                "severity bands `none:0-15,mild:17-34,moderate:35-53,severe:54-100`: \
                 score 16 is not covered by any band\n  hint: "
            ),
            "{gap}"
        );
        assert!(e("a:0-10,b:14-100").contains("scores 11-13 are not covered by any band"));
        assert!(e("a:0-10,b:11-99").contains("score 100 is not covered by any band"));
        assert!(e("a:1-100").contains("score 0 is not covered by any band"));
        let overlap = e("none:0-15,mild:15-35,moderate:36-53,severe:54-100");
        assert!(
            overlap.contains("score 15 is covered by two bands, `none:0-15` and `mild:15-35`"),
            "{overlap}"
        );
        assert!(e("a:0-20,b:18-100").contains("scores 18-20 are covered by two bands"));
        assert!(e("b:51-100,a:0-50")
            .contains("the bands are not in increasing order: `a:0-50` comes after `b:51-100`"));
        assert!(e("a:0-50,b:51-120").contains("band `b:51-120` ends at 120, above 100"));
        assert!(e("a:0-50,b:100-51").contains("band `b:100-51` starts above its end"));
        assert!(e("a:0-50,a:51-100").contains("the label `a` is used twice"));
        assert!(e("a:0-50,b51-100").contains("band `b51-100` has no `:`"));
        assert!(e("a:0-5x").contains("band `a:0-5x`: `5x` is not a whole number"));
        assert!(e("").contains("no bands given"));
        assert!(e(":0-100").contains("empty label"));
        let e = SeverityBands::new(vec![Band::new("a", 0, 10)])
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("severity bands `a:0-10`: scores 11-100 are not covered"));
    }

    #[test]
    fn wide_and_long_give_the_same_scores() {
        let mut with_missing = numbers(&pt5_mixed());
        with_missing[6] = "NA".into();
        let rows = vec![
            ("P01", numbers(&pt5_mixed())),
            ("P02", numbers(&[4; N_ITEMS])),
            (
                "P03",
                strings(&["Raramente"; N_ITEMS])
                    .into_iter()
                    .enumerate()
                    .map(|(i, s)| {
                        if i < 5 {
                            "Sim, permanentemente".into()
                        } else {
                            s
                        }
                    })
                    .collect(),
            ),
            ("P04", with_missing),
        ];
        let w = score_str(&wide(",", &rows), "w.csv", Scale::Pt5, &thesis()).unwrap();
        let l = score_str(&long(&rows), "l.csv", Scale::Pt5, &thesis()).unwrap();
        assert_eq!(w.layout, Layout::Wide);
        assert_eq!(l.layout, Layout::Long);
        let strip = |f: &ScoredFile| {
            f.scores
                .iter()
                .map(|s| {
                    (
                        s.id.clone(),
                        s.total,
                        s.physical,
                        s.functional,
                        s.emotional,
                        s.severity.clone(),
                        s.answered,
                    )
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(strip(&w), strip(&l));
        assert_eq!(w.scores[0].total, Some(50));
        assert_eq!(w.scores[1].total, Some(100));
        // P03: 5 x 4 + 20 x 1 = 40.
        assert_eq!(w.scores[2].total, Some(40));
        assert_eq!(w.scores[3].total, None);
        assert_eq!(
            w.scores[3].missing_reason.as_deref(),
            Some("item 7 has no answer on line 5")
        );
        // Long: P04 is on lines 77-101, item 7 on line 83.
        assert_eq!(
            l.scores[3].missing_reason.as_deref(),
            Some("item 7 has no answer on line 83")
        );
        assert!(w.warnings[0].contains("1 of 4 participants have no DHI score"));
    }

    #[test]
    fn missing_and_out_of_range_answers() {
        let mut a = numbers(&[1; N_ITEMS]);
        a[6] = "5".into();
        let mut b = numbers(&[2; N_ITEMS]);
        b[2] = String::new();
        b[3] = "NA".into();
        b[4] = ".".into();
        b[10] = "two".into();
        b[19] = String::new();
        let mut rows = vec![("ok", numbers(&[3; N_ITEMS]))];
        // Lines 2 (ok), 3 (blank, skipped)... keep the numbers simple: pad with rows.
        for k in 0..9 {
            rows.push((
                ["r1", "r2", "r3", "r4", "r5", "r6", "r7", "r8", "r9"][k],
                numbers(&[0; N_ITEMS]),
            ));
        }
        rows.push(("bad", a));
        rows.push(("gaps", b));
        rows.push(("empty", vec![String::new(); N_ITEMS]));
        let f = score_str(&wide(",", &rows), "in.csv", Scale::Pt5, &thesis()).unwrap();
        assert_eq!(f.scores.len(), 13);
        assert_eq!(f.scores[0].total, Some(75));
        let bad = &f.scores[10];
        assert_eq!(bad.id, "bad");
        assert_eq!(
            (bad.total, bad.physical, bad.severity.as_deref()),
            (None, None, None)
        );
        assert_eq!(bad.answered, 24);
        assert_eq!(
            bad.missing_reason.as_deref(),
            Some("item 7 answer `5` on line 12 is out of range for the pt5 scale (0-4)")
        );
        let gaps = &f.scores[11];
        assert_eq!(gaps.answered, 20);
        assert_eq!(
            gaps.missing_reason.as_deref(),
            Some(
                "items 3-5, 20 have no answer on line 13; item 11 answer `two` on line 13 is \
                 not an answer on the pt5 scale (expected 0-4, never/rarely/sometimes/often/\
                 always or Não, nunca/Raramente/Por vezes/Frequentemente/Sim, permanentemente)"
            )
        );
        let empty = &f.scores[12];
        assert_eq!(empty.answered, 0);
        assert_eq!(
            empty.missing_reason.as_deref(),
            Some("items 1-25 have no answer on line 14")
        );
        // Long layout: rows left out and a bad answer.
        let text = "participant;item;response\nX;1;2\nX;2;9\n";
        let f = score_str(text, "l.csv", Scale::Original, &thesis()).unwrap();
        assert_eq!(f.layout, Layout::Long);
        assert_eq!(f.scores[0].answered, 1);
        assert_eq!(
            f.scores[0].missing_reason.as_deref(),
            Some(
                "item 2 answer `9` on line 3 is out of range for the original scale (0, 2 or 4); \
                 items 3-25 have no row"
            )
        );
    }

    #[test]
    fn text_in_a_numeric_field_on_the_original_scale() {
        let mut a = numbers(&[2; N_ITEMS]);
        a[0] = "2a".into();
        let f = score_str(&wide(",", &[("x", a)]), "t.csv", Scale::Original, &thesis()).unwrap();
        assert_eq!(
            f.scores[0].missing_reason.as_deref(),
            Some(
                "item 1 answer `2a` on line 2 is not an answer on the original scale \
                 (expected 0, 2 or 4, yes/sometimes/no or sim/às vezes/não)"
            )
        );
    }

    #[test]
    fn duplicated_ids() {
        let rows = vec![
            ("A", numbers(&[0; N_ITEMS])),
            ("B", numbers(&[0; N_ITEMS])),
            ("A", numbers(&[4; N_ITEMS])),
        ];
        let e = err_text(score_str(&wide(",", &rows), "d.csv", Scale::Pt5, &thesis()));
        assert_eq!(
            e,
            "d.csv, line 4: participant `A` appears twice: on line 2 and on line 4\n  hint: \
             each participant needs exactly one row in a wide file; remove or rename the \
             duplicate"
        );
        let e = err_text(score_str(
            "id,item,answer\nA,1,0\nA,2,0\nA,1,3\n",
            "d.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(
            e.starts_with(
                "d.csv, line 4: participant `A` item 1 is given twice: on line 2 and on line 4\n"
            ),
            "{e}"
        );
    }

    #[test]
    fn header_errors() {
        let no_id = wide(",", &[("A", numbers(&[0; N_ITEMS]))]).replacen("id,", "name,", 1);
        let e = err_text(score_str(&no_id, "h.csv", Scale::Pt5, &thesis()));
        assert!(
            e.starts_with(
                "h.csv, line 1: no participant id column: found columns `name`, `dhi1`, `dhi2`"
            ),
            "{e}"
        );
        assert!(e.contains("expected an id column (id, participant, participant_id, subject)"));
        assert!(e.contains("hint: name the participant column `id`"));

        let e = err_text(score_str(
            "id,age,sex\n1,30,f\n",
            "h.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(
            e.starts_with(
                "h.csv, line 1: the header is neither the wide nor the long layout, it has no \
                 item columns: found columns `id`, `age`, `sex`; expected"
            ),
            "{e}"
        );
        let e = err_text(score_str("id,item\n1,3\n", "h.csv", Scale::Pt5, &thesis()));
        assert!(e.contains("an item column but no answer column"), "{e}");

        let e = err_text(score_str(
            "id,dhi1,dhi2,dhi26\n",
            "h.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(
            e.contains("column 4: `dhi26` is not a DHI item: the items are numbered 1-25"),
            "{e}"
        );
        let e = err_text(score_str("id,dhi1,dhi2\n", "h.csv", Scale::Pt5, &thesis()));
        assert!(
            e.contains(
                "the header has columns for 2 of the 25 DHI items; no column for items 3-25"
            ),
            "{e}"
        );
        let e = err_text(score_str("id,dhi1,q1\n", "h.csv", Scale::Pt5, &thesis()));
        assert!(
            e.contains("item 1 has two columns: `dhi1` (column 2) and `q1` (column 3)"),
            "{e}"
        );
        let e = err_text(score_str("id,P1,P2\n", "h.csv", Scale::Pt5, &thesis()));
        assert!(
            e.contains("`P2` says item 2 is physical, but item 2 is emotional (E2)"),
            "{e}"
        );
        let e = err_text(score_str(
            "id,subject,dhi1\n",
            "h.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(e.contains("two id columns: `id` (column 1) and `subject` (column 2)"));
        let e = err_text(score_str("\n\n", "h.csv", Scale::Pt5, &thesis()));
        assert!(e.starts_with("h.csv: the file is empty"), "{e}");
    }

    #[test]
    fn item_header_spellings() {
        let names: Vec<String> = (1..=N_ITEMS as u8)
            .map(|i| match i % 6 {
                0 => format!("DHI_{i}"),
                1 => format!("q{i}"),
                2 => format!("item_{i:02}"),
                3 => format!("{}{i}", ITEM_SUBSCALE[usize::from(i) - 1].letter()),
                4 => format!("{i}"),
                _ => format!("Dhi {i}"),
            })
            .collect();
        let header = format!("Participant_ID,age,{},dhi_total", names.join(","));
        let row = format!("S1,40,{},999", numbers(&pt5_mixed()).join(","));
        let f = score_str(
            &format!("{header}\n{row}\n"),
            "s.csv",
            Scale::Pt5,
            &thesis(),
        )
        .unwrap();
        assert_eq!(f.layout, Layout::Wide);
        assert_eq!(f.scores[0].id, "S1");
        assert_eq!(f.scores[0].total, Some(50));
        assert_eq!(f.scores[0].physical, Some(12));
        assert_eq!(
            f.warnings,
            vec![
                "s.csv: ignored columns not used for the DHI: `age` (column 2), `dhi_total` \
                  (column 28)"
                    .to_string()
            ]
        );
    }

    #[test]
    fn semicolon_bom_crlf() {
        let text = wide(
            ";",
            &[
                ("A", strings(&["Por vezes"; N_ITEMS])),
                ("B", original_mixed()),
            ],
        );
        let text = format!("\u{feff}{}", text.replace('\n', "\r\n"));
        let f = score_str(&text, "s.csv", Scale::Pt5, &thesis()).unwrap();
        assert_eq!(f.scores[0].id, "A");
        assert_eq!(f.scores[0].total, Some(50));
        // "yes"/"no" are not pt5 answers: reported, with the line.
        assert!(f.scores[1]
            .missing_reason
            .as_deref()
            .unwrap()
            .starts_with("item 1 answer `no` on line 3 is an answer of the original"));
        let f = score_str(&text, "s.csv", Scale::Original, &thesis()).unwrap();
        assert_eq!(f.scores[1].total, Some(48));
        // Decimal commas with the semicolon delimiter, blank lines, tabs.
        let text = wide(";", &[("C", strings(&["4,0"; N_ITEMS]))]).replace('\n', "\r\n\r\n");
        let f = score_str(&text, "s.csv", Scale::Pt5, &thesis()).unwrap();
        assert_eq!(f.scores[0].total, Some(100));
        let text = wide("\t", &[("D", numbers(&[1; N_ITEMS]))]);
        let f = score_str(&text, "s.tsv", Scale::Pt5, &thesis()).unwrap();
        assert_eq!(f.scores[0].total, Some(25));
    }

    #[test]
    fn line_numbers_count_blank_lines_and_crlf() {
        let mut a = numbers(&[0; N_ITEMS]);
        a[24] = "7".into();
        let text = wide(",", &[("A", a)]).replace('\n', "\r\n");
        let text = format!("\r\n{}", text.replacen("\r\n", "\r\n\r\n", 1));
        // Line 1 blank, 2 header, 3 blank, 4 row.
        let f = score_str(&text, "b.csv", Scale::Pt5, &thesis()).unwrap();
        assert_eq!(
            f.scores[0].missing_reason.as_deref(),
            Some("item 25 answer `7` on line 4 is out of range for the pt5 scale (0-4)")
        );
    }

    #[test]
    fn wrong_number_of_fields() {
        let mut text = wide(";", &[("A", numbers(&[0; N_ITEMS]))]);
        text.push_str("B;1;2\n");
        let e = err_text(score_str(&text, "f.csv", Scale::Pt5, &thesis()));
        assert_eq!(
            e,
            "f.csv, line 3: expected 26 fields as in the header (line 1), found 3\n  hint: \
             check for a missing or extra delimiter (`;`) on that line; a field containing \
             the delimiter must be quoted"
        );
        // Rows of empty cells are skipped.
        let text = format!("{},,\n", wide(",", &[("A", numbers(&[0; N_ITEMS]))]));
        assert_eq!(
            score_str(&text, "f.csv", Scale::Pt5, &thesis())
                .unwrap()
                .scores
                .len(),
            1
        );
    }

    #[test]
    fn long_layout_errors_and_item_spellings() {
        let e = err_text(score_str(
            "id,item,answer\nA,26,0\n",
            "l.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(
            e.starts_with(
                "l.csv, line 2: item column (column 2): `26` is not a DHI item: the items are \
                 numbered 1-25"
            ),
            "{e}"
        );
        let e = err_text(score_str(
            "id,item,answer\nA,0,0\n",
            "l.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(e.contains("`0` is not a DHI item"), "{e}");
        let e = err_text(score_str(
            "id,item,answer\nA,dizzy,0\n",
            "l.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(
            e.contains("item `dizzy` (column 2) is not a DHI item number"),
            "{e}"
        );
        let e = err_text(score_str(
            "id,item,answer\n,1,0\n",
            "l.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(
            e.starts_with("l.csv, line 2: the participant id (column 1) is empty"),
            "{e}"
        );
        // Item spellings, quoted Portuguese labels with commas, interleaved participants.
        let mut text = String::from("Subject,Item,Score,visit\n");
        for i in 1..=N_ITEMS {
            text.push_str(&format!("a,dhi{i},\"Não, nunca\",1\n"));
            let sub = ITEM_SUBSCALE[i - 1].letter();
            text.push_str(&format!("b,{sub}{i},\"Sim, permanentemente\",1\n"));
        }
        let f = score_str(&text, "l.csv", Scale::Pt5, &thesis()).unwrap();
        assert_eq!(f.layout, Layout::Long);
        assert_eq!(f.scores.len(), 2);
        assert_eq!((f.scores[0].id.as_str(), f.scores[0].total), ("a", Some(0)));
        assert_eq!(
            (f.scores[1].id.as_str(), f.scores[1].total),
            ("b", Some(100))
        );
        assert!(f.warnings[0].contains("`visit` (column 4)"));
    }

    #[test]
    fn files_and_output() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("dhi.csv");
        let mut bad = numbers(&[2; N_ITEMS]);
        bad[0] = "x".into();
        std::fs::write(
            &input,
            wide(",", &[("P1", numbers(&pt5_mixed())), ("P2", bad)]),
        )
        .unwrap();
        let f = score_file(&input, Scale::Pt5, &thesis()).unwrap();
        let out = dir.path().join("scores.csv");
        write_scores_csv(&out, &f.scores).unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some("id,total,physical,functional,emotional,severity,answered,missing_reason")
        );
        assert_eq!(lines.next(), Some("P1,50,12,17,21,moderate,25,"));
        let p2 = lines.next().unwrap();
        assert!(
            p2.starts_with("P2,,,,,,24,\"item 1 answer `x` on line 3 is not"),
            "{p2}"
        );

        let e = score_file(&dir.path().join("nope.csv"), Scale::Pt5, &thesis())
            .unwrap_err()
            .to_string();
        assert!(e.contains("nope.csv: cannot read the file"), "{e}");
        let e = write_scores_csv(&dir.path().join("no/such/dir.csv"), &f.scores)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot write the file"), "{e}");

        std::fs::write(&input, b"id,dhi1\nA,n\xe3o\n").unwrap();
        let e = score_file(&input, Scale::Pt5, &thesis())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("dhi.csv, line 2: the file is not UTF-8 text"),
            "{e}"
        );

        let f = score_reader(
            "id,item,answer\n".as_bytes(),
            "empty.csv",
            Scale::Pt5,
            &thesis(),
        )
        .unwrap();
        assert!(f.scores.is_empty());
        assert_eq!(
            f.warnings,
            vec!["empty.csv: the file has a header but no participant rows".to_string()]
        );
    }

    #[test]
    fn summary_counts_and_means() {
        let b = SeverityBands::thesis();
        let scores = vec![
            score_answers("a", &all(0), Scale::Pt5, &b),
            score_answers("b", &all(4), Scale::Pt5, &b),
            score_answers("c", &all(2), Scale::Pt5, &b),
            score_answers("d", &all(4), Scale::Pt5, &b),
            score_answers("e", &[None; N_ITEMS], Scale::Pt5, &b),
        ];
        assert_eq!(
            scores[4].missing_reason.as_deref(),
            Some("items 1-25 have no answer")
        );
        let s = summary(&scores, &b);
        assert_eq!((s.n, s.scored, s.missing), (5, 4, 1));
        assert_eq!(
            s.severity_counts,
            vec![
                ("none".to_string(), 1, 25.0),
                ("light".to_string(), 0, 0.0),
                ("mild".to_string(), 0, 0.0),
                ("moderate".to_string(), 1, 25.0),
                ("severe".to_string(), 2, 50.0),
            ]
        );
        assert_eq!(s.mean_total, Some(62.5));
        assert_eq!(s.mean_physical, Some(17.5));
        assert_eq!(s.mean_functional, Some(22.5));
        assert_eq!(s.mean_emotional, Some(22.5));
        assert!(s.to_string().contains("severe: 2 (50.0%)"));
        let json = serde_json::to_string(&s).unwrap();
        assert!(json.contains("[\"severe\",2,50.0]"), "{json}");
        let empty = summary(&[], &b);
        assert_eq!((empty.n, empty.mean_total), (0, None));
    }
}
