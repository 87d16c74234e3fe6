//! The two answer scales and how a written answer becomes points.

use super::items::MAX_ITEM_POINTS;
use super::DhiError;
use crate::table::{is_missing, parse_decimal};
use serde::Serialize;
use std::fmt;
use std::str::FromStr;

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
    pub(super) fn points_text(self) -> &'static str {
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
    pub fn parse_answer(self, text: &str) -> Result<Option<u8>, AnswerError> {
        let t = text.trim();
        if is_missing(t) {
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
            return Err(AnswerError::OtherScale { scale: self });
        }
        Err(AnswerError::NotAnAnswer { scale: self })
    }

    fn points_from_number(self, v: f64) -> Result<u8, AnswerError> {
        if v.fract() != 0.0 {
            return Err(AnswerError::NotWhole { scale: self });
        }
        if (0.0..=f64::from(MAX_ITEM_POINTS)).contains(&v) {
            let p = v as u8;
            if self.points().contains(&p) {
                return Ok(p);
            }
            // 1 or 3 on the original scale.
            return Err(AnswerError::OnlyPt5 { points: p });
        }
        Err(AnswerError::OutOfRange { scale: self })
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

/// Why a written answer has no points on a scale. The message completes "answer `x`
/// ..." (the DHI reader puts the item, the answer and the line before it), e.g. `is out
/// of range for the pt5 scale (0-4)`, and says what to do where there is a choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum AnswerError {
    /// A word of the other scale: the file was scored with the wrong one.
    #[error("{}", other_scale_text(*scale))]
    OtherScale {
        /// The scale the file is scored with.
        scale: Scale,
    },
    /// Neither a number nor a word of either scale.
    #[error("is not an answer on the {scale} scale (expected {})", scale.accepted_text())]
    NotAnAnswer {
        /// The scale the file is scored with.
        scale: Scale,
    },
    /// A number with a fraction.
    #[error(
        "is not a whole number; the {scale} scale has the answers {}",
        scale.points_text()
    )]
    NotWhole {
        /// The scale the file is scored with.
        scale: Scale,
    },
    /// 1 or 3 on the original scale (0, 2 or 4): points only the pt5 scale has.
    #[error(
        "is not an answer on the original scale (0, 2 or 4); {points} occurs only on the \
         5-point pt5 scale"
    )]
    OnlyPt5 {
        /// The points written.
        points: u8,
    },
    /// A number below 0 or above the scale's top.
    #[error("is out of range for the {scale} scale ({})", scale.points_text())]
    OutOfRange {
        /// The scale the file is scored with.
        scale: Scale,
    },
}

/// [`AnswerError::OtherScale`]'s message: which scale the word is of, and what to do.
fn other_scale_text(scale: Scale) -> &'static str {
    match scale {
        Scale::Original => {
            "is an answer of the 5-point pt5 scale, not of the original yes/sometimes/no \
             scale; score the file with the pt5 scale"
        }
        Scale::Pt5 => {
            "is an answer of the original yes/sometimes/no scale, not of the 5-point pt5 \
             scale; score the file with the original scale or recode the answers as 0-4"
        }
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

#[cfg(test)]
mod tests {
    use super::*;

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
        let why = |text: &str| s.parse_answer(text).map_err(|e| e.to_string());
        assert_eq!(
            why("3"),
            Err(
                "is not an answer on the original scale (0, 2 or 4); 3 occurs only on \
                 the 5-point pt5 scale"
                    .to_string()
            )
        );
        assert_eq!(
            why("6"),
            Err("is out of range for the original scale (0, 2 or 4)".to_string())
        );
        assert_eq!(
            why("-2"),
            Err("is out of range for the original scale (0, 2 or 4)".to_string())
        );
        assert!(why("Raramente")
            .unwrap_err()
            .contains("score the file with the pt5 scale"));
        assert!(why("maybe")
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
        let why = |text: &str| s.parse_answer(text).map_err(|e| e.to_string());
        assert_eq!(
            why("5"),
            Err("is out of range for the pt5 scale (0-4)".to_string())
        );
        assert_eq!(
            why("2.5"),
            Err("is not a whole number; the pt5 scale has the answers 0-4".to_string())
        );
        assert!(why("yes")
            .unwrap_err()
            .contains("original yes/sometimes/no scale"));
        assert!(s.parse_answer("inf").is_err());
    }
}
