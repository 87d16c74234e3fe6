//! Severity bands over the total: presets and custom `LABEL:MIN-MAX` bands.

use super::items::MAX_TOTAL;
use super::DhiError;
use crate::table::cells::LIST_SEPARATOR;
use serde::Serialize;
use std::fmt;
use std::str::FromStr;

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
        for piece in s
            .split(LIST_SEPARATOR)
            .map(str::trim)
            .filter(|p| !p.is_empty())
        {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::dhi::*;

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
}
