//! The error of sim's name parsers: the `FromStr` impls of small vocabularies (a side,
//! a unit) share one error that says what was expected and lists the spellings.

/// Text that is none of a vocabulary's spellings, e.g. `up` for a side: "`up` is not a
/// side: use left or right".
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("`{given}` is not {what}: use {choices}")]
pub struct UnknownName {
    /// What the text should have named, with its article ("a side").
    pub what: &'static str,
    /// The text as given.
    pub given: String,
    /// The accepted spellings, as they read in a sentence ("left or right").
    pub choices: &'static str,
}

#[cfg(test)]
mod tests {
    use crate::motion::{AngularUnit, Side};

    #[test]
    fn unknown_names_say_what_was_expected_and_list_the_spellings() {
        let e = "up".parse::<Side>().unwrap_err();
        assert_eq!(e.given, "up");
        assert_eq!(e.to_string(), "`up` is not a side: use left or right");
        let e = " rpm".parse::<AngularUnit>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "` rpm` is not an angular-velocity unit: use deg/s or rad/s"
        );
        assert_eq!(" L ".parse::<Side>(), Ok(Side::Left));
        assert_eq!("DPS".parse::<AngularUnit>(), Ok(AngularUnit::DegPerS));
    }
}
