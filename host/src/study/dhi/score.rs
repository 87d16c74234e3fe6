//! Points -> total, subscales and severity; the summary over participants.

use super::bands::SeverityBands;
use super::items::{Subscale, N_ITEMS};
use super::scale::Scale;
use serde::Serialize;
use std::fmt;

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

/// The columns of [`crate::output::dhi::write_scores_csv`].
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
pub(super) enum Item {
    Points(u8),
    /// No answer (empty, `NA`, ...), on this line if known.
    NoAnswer(Option<usize>),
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

pub(super) fn score_items(id: &str, items: &[Item], bands: &SeverityBands) -> DhiScore {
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
pub(super) fn ranges(v: &[usize]) -> String {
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
    /// Descriptives (n, mean, SD with n - 1, median, min, max) of the total and each
    /// subscale over the scored participants, as SPSS's Descriptives prints them.
    pub subscales: Vec<(String, crate::study::stats::Descriptives)>,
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
    let subscales = [
        (
            "total",
            (|s: &DhiScore| s.total) as fn(&DhiScore) -> Option<u32>,
        ),
        ("physical", |s| s.physical),
        ("functional", |s| s.functional),
        ("emotional", |s| s.emotional),
    ]
    .into_iter()
    .filter_map(|(name, f)| {
        let v: Vec<f64> = scored.iter().filter_map(|s| f(s).map(f64::from)).collect();
        crate::study::stats::describe(&v)
            .ok()
            .map(|d| (name.to_string(), d))
    })
    .collect();
    DhiSummary {
        subscales,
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
    use crate::study::dhi::testutil::*;
    use crate::study::dhi::*;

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
