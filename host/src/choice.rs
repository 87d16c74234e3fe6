//! Named choices: the one way an option that takes one of a few names (a method, a
//! rule, a protocol) is spelled, parsed and listed. [`named!`](crate::named) gives an
//! enum its names, `ALL`, `FromStr` (trimmed, ASCII case-insensitive) and `Display`;
//! an unknown name is an [`UnknownChoice`] that lists the known ones.

/// A name that is none of the choices.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("`{given}`: not a {what}; use one of {}", choices.join(", "))]
pub struct UnknownChoice {
    /// What was given.
    pub given: String,
    /// What kind of choice, e.g. `non-wear rule`.
    pub what: &'static str,
    /// The names that are accepted.
    pub choices: &'static [&'static str],
}

/// `named!(Type, "what", { Variant => "name", ... })`: the names of a fieldless enum,
/// its `ALL` (in that order), `name()`, `FromStr` and `Display`.
#[macro_export]
macro_rules! named {
    ($ty:ident, $what:literal, { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// Every choice, in the order of `--help`.
            pub const ALL: &'static [$ty] = &[$($ty::$variant),+];
            /// The names, in the order of [`Self::ALL`].
            pub const NAMES: &'static [&'static str] = &[$($name),+];

            /// The name, as `FromStr` takes it and vestib writes it.
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
        }

        impl ::std::str::FromStr for $ty {
            type Err = $crate::choice::UnknownChoice;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                let t = s.trim();
                Self::ALL
                    .iter()
                    .copied()
                    .find(|v| v.name().eq_ignore_ascii_case(t))
                    .ok_or_else(|| $crate::choice::UnknownChoice {
                        given: s.to_string(),
                        what: $what,
                        choices: Self::NAMES,
                    })
            }
        }

        impl ::std::fmt::Display for $ty {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

#[cfg(test)]
mod tests {
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    enum Fruit {
        Apple,
        Pear,
    }

    crate::named!(Fruit, "fruit", { Apple => "apple", Pear => "pear" });

    #[test]
    fn names_parse_and_list() {
        assert_eq!(" PEAR ".parse(), Ok(Fruit::Pear));
        assert_eq!(Fruit::Apple.to_string(), "apple");
        assert_eq!(Fruit::ALL, [Fruit::Apple, Fruit::Pear]);
        let e = "plum".parse::<Fruit>().unwrap_err();
        assert_eq!(e.to_string(), "`plum`: not a fruit; use one of apple, pear");
    }
}
