//! The tension mode of a dashpot.
//!
//! A module of its own because two layers need it: the normal laws carry it, and the closed-form
//! impact formulas of [`crate::params`], which the normal laws use to turn a restitution into a
//! damping, branch on it. Kept here, below both, `params` never reaches up into `normal`.

/// Whether a dashpot may pull the bodies together (PFC's `dp_mode` normal bit).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Tension {
    /// The dashpot force is added as it is, so the total may be attractive near separation.
    #[default]
    Allowed,
    /// The total normal force is cut at zero: the contact never pulls.
    CutOff,
}
