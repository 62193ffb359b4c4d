//! The one error type of the crate: what was wrong, with the valid range.

use entrain_base::check;
use thiserror::Error;

/// Why a contact parameter or a pair of bodies was refused.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ContactError {
    /// A parameter is NaN, infinite or outside its domain.
    #[error("{parameter} = {value}: must be {valid}")]
    OutOfRange {
        /// Name of the parameter as it appears in the API and in RON specs.
        parameter: &'static str,
        /// The value that was given.
        value: f64,
        /// The valid range, in words (e.g. "finite and > 0").
        valid: &'static str,
    },
    /// Both bodies of a pair are fixed: no mass can respond to the force.
    #[error("both bodies are fixed (infinite mass): a contact needs at least one mobile body")]
    BothFixed,
    /// The two centres coincide, so the contact normal is undefined.
    #[error("the two sphere centres coincide: the contact normal is undefined")]
    CoincidentCentres,
    /// A vector that must be finite (and non-zero where it is a direction) was not.
    #[error("{parameter} = {value:?}: must be {valid}")]
    BadVector {
        /// Name of the vector parameter.
        parameter: &'static str,
        /// The vector that was given, as `[x, y, z]`.
        value: [f64; 3],
        /// What the vector must be.
        valid: &'static str,
    },
    /// The law specification combines axes that no named law offers.
    #[error(
        "no contact law combines normal = {normal}, tangential = {tangential}, rolling = {rolling}; offered: {offered}"
    )]
    UnsupportedCombination {
        /// The normal model named in the spec.
        normal: &'static str,
        /// The tangential model named in the spec.
        tangential: &'static str,
        /// The rolling model named in the spec.
        rolling: &'static str,
        /// The combinations that exist.
        offered: &'static str,
    },
}

/// Result alias of this crate.
pub type Result<T, E = ContactError> = std::result::Result<T, E>;

fn out_of_range(parameter: &'static str, e: check::OutOfRange) -> ContactError {
    ContactError::OutOfRange {
        parameter,
        value: e.value,
        valid: e.valid,
    }
}

/// `value` must be finite and strictly positive.
pub(crate) fn positive(parameter: &'static str, value: f64) -> Result<f64> {
    check::positive(value).map_err(|e| out_of_range(parameter, e))
}

/// `value` must be finite and not negative.
pub(crate) fn non_negative(parameter: &'static str, value: f64) -> Result<f64> {
    check::non_negative(value).map_err(|e| out_of_range(parameter, e))
}

/// `value` must lie in `[lo, hi]` (`lo_open`/`hi_open` exclude the ends); `valid` names the range.
pub(crate) fn within(
    parameter: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    lo_open: bool,
    hi_open: bool,
    valid: &'static str,
) -> Result<f64> {
    check::within(value, (lo, hi), (lo_open, hi_open), valid)
        .map_err(|e| out_of_range(parameter, e))
}

/// A vector must be finite in every component.
pub(crate) fn finite_vec(parameter: &'static str, v: glam::DVec3) -> Result<glam::DVec3> {
    check::finite_vec(v).map_err(|e| ContactError::BadVector {
        parameter,
        value: e.value,
        valid: e.valid,
    })
}
