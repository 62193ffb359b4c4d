//! Range checks of input values. Each returns the value when it is valid and otherwise says
//! what was given and the valid range in words; the calling crate adds the field's name and
//! turns it into its own error type.

use glam::DVec3;

/// A number outside its valid range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutOfRange {
    /// The value given.
    pub value: f64,
    /// The valid range, in words (e.g. "finite and > 0").
    pub valid: &'static str,
}

/// A vector that is not what it must be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BadVector {
    /// The vector given, as `[x, y, z]`.
    pub value: [f64; 3],
    /// What it must be, in words.
    pub valid: &'static str,
}

/// The words of [`positive`].
pub const POSITIVE: &str = "finite and > 0";
/// The words of [`non_negative`].
pub const NON_NEGATIVE: &str = "finite and >= 0";

fn test(ok: bool, value: f64, valid: &'static str) -> Result<f64, OutOfRange> {
    if ok {
        Ok(value)
    } else {
        Err(OutOfRange { value, valid })
    }
}

/// `value` must be finite and > 0.
#[inline]
pub fn positive(value: f64) -> Result<f64, OutOfRange> {
    test(value.is_finite() && value > 0.0, value, POSITIVE)
}

/// `value` must be finite and ≥ 0.
#[inline]
pub fn non_negative(value: f64) -> Result<f64, OutOfRange> {
    test(value.is_finite() && value >= 0.0, value, NON_NEGATIVE)
}

/// `value` must be finite.
#[inline]
pub fn finite(value: f64) -> Result<f64, OutOfRange> {
    test(value.is_finite(), value, "finite")
}

/// `value` must be finite and lie in `[lo, hi]`, the ends excluded where `lo_open`/`hi_open`;
/// `valid` names the range in words.
pub fn within(
    value: f64,
    (lo, hi): (f64, f64),
    (lo_open, hi_open): (bool, bool),
    valid: &'static str,
) -> Result<f64, OutOfRange> {
    let above = if lo_open { value > lo } else { value >= lo };
    let below = if hi_open { value < hi } else { value <= hi };
    test(value.is_finite() && above && below, value, valid)
}

/// A vector must be finite in every component.
#[inline]
pub fn finite_vec(v: DVec3) -> Result<DVec3, BadVector> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(BadVector {
            value: v.to_array(),
            valid: "finite in every component",
        })
    }
}

/// A vector must be finite and non-zero (a direction); returns it normalised.
#[inline]
pub fn direction(v: DVec3) -> Result<DVec3, BadVector> {
    let len = v.length();
    if v.is_finite() && len > 0.0 && len.is_finite() {
        Ok(v / len)
    } else {
        Err(BadVector {
            value: v.to_array(),
            valid: "finite and non-zero (a direction)",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_check_refuses_what_it_names() {
        assert_eq!(positive(2.0), Ok(2.0));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(positive(bad).unwrap_err().valid, POSITIVE);
        }
        assert_eq!(non_negative(0.0), Ok(0.0));
        assert!(non_negative(-0.1).is_err() && non_negative(f64::NAN).is_err());
        assert!(finite(f64::NEG_INFINITY).is_err() && finite(-3.0).is_ok());
        let r = |x| within(x, (0.0, 1.0), (true, false), "in (0, 1]");
        assert!(r(0.0).is_err() && r(1.0).is_ok() && r(1.5).is_err() && r(f64::NAN).is_err());
        assert!(finite_vec(DVec3::new(0.0, f64::NAN, 0.0)).is_err());
        assert_eq!(
            direction(DVec3::new(0.0, 3.0, 4.0)),
            Ok(DVec3::new(0.0, 0.6, 0.8))
        );
        assert!(direction(DVec3::ZERO).is_err());
        assert!(
            direction(DVec3::splat(1e308)).is_err(),
            "the length overflows"
        );
    }
}
