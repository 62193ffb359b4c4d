//! The one error type of the crate: what was wrong, where, and the valid range.

use entrain_base::check::{self, BadVector, OutOfRange};
use entrain_base::search::SearchError;
use glam::DVec3;
use thiserror::Error;

/// Why a pocket, a forcing or a request was refused, or why no answer exists.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PivotError {
    /// A parameter is NaN, infinite or outside its domain.
    #[error("{parameter} = {value}: must be {valid}")]
    OutOfRange {
        /// Name of the parameter.
        parameter: &'static str,
        /// The value that was given.
        value: f64,
        /// The valid range, in words.
        valid: &'static str,
    },
    /// A vector that must be finite and non-zero was not.
    #[error("{parameter} = {value:?}: must be {valid}")]
    BadVector {
        /// Name of the vector.
        parameter: &'static str,
        /// The vector given.
        value: [f64; 3],
        /// What it must be.
        valid: &'static str,
    },
    /// The grain does not touch a support (gap > 0) or overlaps it (gap < 0) beyond the tolerance.
    #[error(
        "the grain does not rest on support {support}: gap {gap:e} m (tolerance {tolerance:e} m)"
    )]
    NotTouching {
        /// Index of the support.
        support: usize,
        /// Distance between surfaces; negative is overlap (m).
        gap: f64,
        /// The tolerance that was applied (m).
        tolerance: f64,
    },
    /// Under gravity alone the grain would leave the pocket (a support pulls instead of pushing).
    #[error(
        "the grain is not stable in its pocket: support {support} would have to pull ({force:e} N)"
    )]
    Unstable {
        /// Index of the support that would pull.
        support: usize,
        /// The support force it would need (N, negative).
        force: f64,
    },
    /// The supports and the grain centre are degenerate (coplanar, coincident): no pocket.
    #[error("the pocket is degenerate: {what}")]
    Degenerate {
        /// What is degenerate.
        what: &'static str,
    },
    /// A force in this direction pushes the grain deeper into the pocket: it cannot dislodge it.
    #[error("a force along {flow:?} cannot dislodge the grain: it only loads the supports")]
    CannotDislodge {
        /// The flow direction.
        flow: [f64; 3],
    },
    /// The force is at or below the static threshold: no duration, however long, moves the grain.
    #[error(
        "F/W = {f_over_w} is at or below the static threshold F/W = {threshold}: no finite duration"
    )]
    BelowStaticThreshold {
        /// The force asked about, over the weight.
        f_over_w: f64,
        /// The static threshold, over the weight.
        threshold: f64,
    },
    /// The requested mobility needs more travel than the rolling path to the next pocket offers.
    #[error(
        "λ = {lambda} is not reached on the rolling path: the grain lands in the next pocket first (at most λ = {max} for this force)"
    )]
    BeyondPath {
        /// The requested mobility.
        lambda: f64,
        /// The largest mobility this force reaches before the grain lands.
        max: f64,
    },
    /// A root search found no bracket within its limits.
    #[error("no {what} in [{lo:e}, {hi:e}] reaches the target")]
    NoBracket {
        /// What was searched for ("duration", "force").
        what: &'static str,
        /// Lower end of the search (SI).
        lo: f64,
        /// Upper end of the search (SI).
        hi: f64,
    },
    /// A tabulated series is not usable at the given index.
    #[error("tabulated series, sample {index}: {what}")]
    BadSeries {
        /// 0-based index of the offending sample.
        index: usize,
        /// What is wrong with it.
        what: &'static str,
    },
    /// An input list is too short or inconsistent.
    #[error("{what}")]
    BadInput {
        /// What is wrong.
        what: &'static str,
    },
}

/// Result alias of this crate.
pub type Result<T, E = PivotError> = std::result::Result<T, E>;

impl PivotError {
    /// A value refused by `entrain_base::check`, named.
    fn out_of_range(parameter: &'static str, e: OutOfRange) -> Self {
        PivotError::OutOfRange {
            parameter,
            value: e.value,
            valid: e.valid,
        }
    }

    /// A vector refused by `entrain_base::check`, named.
    fn bad_vector(parameter: &'static str, e: BadVector) -> Self {
        PivotError::BadVector {
            parameter,
            value: e.value,
            valid: e.valid,
        }
    }

    /// The error of a failed search for `what`: the function's own error as it was, a missing
    /// bracket as [`PivotError::NoBracket`].
    pub(crate) fn searching(what: &'static str) -> impl Fn(SearchError<PivotError>) -> Self {
        move |e| match e {
            SearchError::Eval(e) => e,
            SearchError::NoBracket { lo, hi } => PivotError::NoBracket { what, lo, hi },
        }
    }
}

// The checks themselves live in `entrain_base::check`; these only name the parameter.

/// `value` must be finite and strictly positive.
pub(crate) fn positive(parameter: &'static str, value: f64) -> Result<f64> {
    check::positive(value).map_err(|e| PivotError::out_of_range(parameter, e))
}

/// `value` must be finite and not negative.
pub(crate) fn non_negative(parameter: &'static str, value: f64) -> Result<f64> {
    check::non_negative(value).map_err(|e| PivotError::out_of_range(parameter, e))
}

/// `value` must be finite.
pub(crate) fn finite(parameter: &'static str, value: f64) -> Result<f64> {
    check::finite(value).map_err(|e| PivotError::out_of_range(parameter, e))
}

/// `value` must be finite and in `[lo, hi]`, an end excluded where open (see
/// `entrain_base::check::within`); `valid` names the range.
pub(crate) fn within(
    parameter: &'static str,
    value: f64,
    range: (f64, f64),
    open: (bool, bool),
    valid: &'static str,
) -> Result<f64> {
    check::within(value, range, open, valid).map_err(|e| PivotError::out_of_range(parameter, e))
}

/// A vector must be finite and non-zero; returns it normalised.
pub(crate) fn direction(parameter: &'static str, v: DVec3) -> Result<DVec3> {
    check::direction(v).map_err(|e| PivotError::bad_vector(parameter, e))
}

/// A vector must be finite.
pub(crate) fn finite_vec(parameter: &'static str, v: DVec3) -> Result<DVec3> {
    check::finite_vec(v).map_err(|e| PivotError::bad_vector(parameter, e))
}
