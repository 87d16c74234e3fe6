//! The one error type of [`crate::study::stats`].

use thiserror::Error;

/// Why an analysis could not be computed.
///
/// Every message names the variable (column) it is about and says what to do, so a
/// CLI can print it as is. None of the functions in [`crate::study::stats`] panics on user
/// data: everything a data set can get wrong comes back as one of these.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StatsError {
    /// No values at all where some are needed (an empty column or table).
    #[error("`{what}` is empty: there is nothing to analyse")]
    Empty {
        /// The variable, column or table.
        what: String,
    },

    /// Fewer (complete) observations than the analysis needs.
    #[error("{what}: {n} complete observation(s), at least {min} are needed")]
    TooFewObservations {
        /// The analysis and its variables, e.g. "Spearman correlation of `x` and `y`".
        what: String,
        /// Complete observations found.
        n: usize,
        /// Minimum needed.
        min: usize,
    },

    /// An infinite value (NaN counts as missing, but +-inf is an error).
    #[error("`{variable}` row {index} (0-based) is {value}: only finite numbers (or NaN for missing) are allowed")]
    NonFinite {
        /// The variable.
        variable: String,
        /// 0-based row index in the input slice.
        index: usize,
        /// The offending value.
        value: f64,
    },

    /// Two inputs that must have the same length do not.
    #[error("length mismatch: `{what}` has {found} values, expected {expected}")]
    LengthMismatch {
        /// The input that has the wrong length.
        what: String,
        /// The length it should have.
        expected: usize,
        /// The length it has.
        found: usize,
    },

    /// A regression predictor that takes one value only.
    #[error("predictor `{name}` is constant (all {value:?}): it cannot be estimated; drop it")]
    ConstantPredictor {
        /// The predictor.
        name: String,
        /// Its only value.
        value: f64,
    },

    /// A variable that takes one value only where variation is needed (correlation).
    #[error("variable `{name}` is constant (all {value:?}): {consequence}")]
    ConstantVariable {
        /// The variable.
        name: String,
        /// Its only value.
        value: f64,
        /// What cannot be computed because of it.
        consequence: String,
    },

    /// Exactly (or numerically exactly) collinear predictors.
    #[error("predictors {} are exactly collinear: {detail}; drop one of them", names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", "))]
    Collinear {
        /// The predictors involved.
        names: Vec<String>,
        /// Which one is a combination of which others, and how close.
        detail: String,
    },

    /// A binary outcome with a value other than 0 or 1.
    #[error("outcome `{name}` row {index} (0-based) is {value}: a binary outcome must be 0 or 1 (NaN for missing)")]
    OutcomeNotBinary {
        /// The outcome variable.
        name: String,
        /// 0-based row index.
        index: usize,
        /// The offending value.
        value: f64,
    },

    /// The model has no (finite) maximum-likelihood estimate.
    #[error("not estimable: {reason}")]
    NotEstimable {
        /// Why (separation, a constant outcome, a singular information matrix, ...).
        reason: String,
    },

    /// A contingency table with an all-zero row or column.
    #[error("{kind} {index} (0-based{label}) of the table has only zero counts: expected counts would be 0; drop that category")]
    ZeroMargin {
        /// "row" or "column".
        kind: &'static str,
        /// 0-based index of the row or column.
        index: usize,
        /// ", label `x`" when known, else empty.
        label: String,
    },

    /// A caller error in the arguments (not in the data).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
}

/// Shorthand for `Result<T, StatsError>`.
pub type Result<T> = std::result::Result<T, StatsError>;
