//! How far the tangential forces go past the Coulomb limit: the largest |F_t| / (μ |F_n|) of any
//! contact and the time during which some contact is above 1, watched on request.
//!
//! The ratio takes F_n as the whole normal force, spring and dashpot — the force the surfaces
//! press with. Against the spring part alone, a law that caps the spring would read exactly 1 at
//! every slip and hide what its dashpot adds; `docs/contact.md` has the conventions.

/// A ratio counts as above 1 beyond this slack: a law that caps spring and dashpot together at
/// μ |F_n| reads 1 to within a few roundings (~1e-16 relative), and any excess a real
/// convention leaves is many orders above it.
pub const ABOVE_ONE_SLACK: f64 = 1e-9;

/// The friction use of a run: how far the tangential forces went past μ |F_n|.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FrictionUse {
    /// The largest |F_t| / (μ |F_n|) of any contact at the end of any step (∞ for a tangential
    /// force with no normal force; 0 when nothing touched or the law is frictionless).
    pub max_ratio: f64,
    /// Time (s) over which some contact was above 1 (by more than [`ABOVE_ONE_SLACK`]): the
    /// steps that ended with one, times the step.
    pub time_above: f64,
}

/// What the engine keeps while the friction is watched.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct FrictionState {
    pub track: bool,
    /// The largest squared ratio so far.
    max_ratio2: f64,
    time_above: f64,
}

impl FrictionState {
    /// Starts the record afresh.
    pub fn reset(&mut self) {
        self.max_ratio2 = 0.0;
        self.time_above = 0.0;
    }

    /// Notes one step of `dt` that ended with `ratio2`, the largest squared ratio of its
    /// contacts.
    #[inline]
    pub fn note(&mut self, ratio2: f64, dt: f64) {
        self.max_ratio2 = self.max_ratio2.max(ratio2);
        let above = 1.0 + ABOVE_ONE_SLACK;
        if ratio2 > above * above {
            self.time_above += dt;
        }
    }

    /// The record so far.
    pub fn used(&self) -> FrictionUse {
        FrictionUse {
            max_ratio: self.max_ratio2.sqrt(),
            time_above: self.time_above,
        }
    }
}
