//! The 25 items and their subscales (Jacobson & Newman 1990, Table 1).

use serde::Serialize;
use std::fmt;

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
