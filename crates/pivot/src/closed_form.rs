//! The closed-form force–duration thresholds of the paper (Eqs. 2–6), for every mobility λ > 0.
//!
//! Linearising the rolling equation about θ0 (φ = θ − θ0) gives
//! m_mod L_arm φ'' = ΣF_θ + (−ΣF_ξ) φ, so φ = (ΣF_θ/−ΣF_ξ)(cosh kt − 1), k = √(−ΣF_ξ/(m_mod L_arm)).
//! Asking the kinetic energy at the end of a rectangular pulse to lift the grain by λ times the
//! climb gives Eq. 5:
//!
//! T = √(L_arm m_mod/(−ΣF_ξ)) · asinh(√(2 W ρ_θ λ) √(−ΣF_ξ) / ΣF_θ)
//!
//! with ΣF_θ = F sin θ0 − W cos θ0 (Eq. 2a) and −ΣF_ξ = F cos θ0 + W sin θ0 (Eq. 2b) on a level
//! bed (the general forms use the pivot's force and gravity components). Physics notes §2 explain
//! the two conventions below.

use entrain_base::search::{Bisection, bisect, grow_up};

use crate::error::{PivotError, Result, non_negative, positive};
use crate::geometry::Pivot;

/// Which arm sets the time scale of Eq. 5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum LeverArm {
    /// L_arm = R, the radius of the centre's path: what the equation of motion gives (default).
    #[default]
    PathRadius,
    /// L_arm = L, the distance to the contact axis (a hinge at the contacts, as Valyrakis'
    /// sketch suggests): shortens the time scale by √(L/R).
    ContactAxis,
}

/// Which geometric factor ρ_θ enters Eq. 5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ClimbFactor {
    /// ρ_θ = 1 − sin θ0 (on a sloping bed: the climb over R), what the energy balance gives (default).
    #[default]
    Consistent,
    /// ρ_θ = cos θ0, Eq. 4 as printed (it reduces to cos θ0: a transcription error; kept for comparison).
    PrintedEq4,
}

/// The two conventions of the closed form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Conventions {
    /// L_arm of Eq. 5.
    pub lever_arm: LeverArm,
    /// ρ_θ of Eq. 5.
    pub climb: ClimbFactor,
}

/// A force and a duration in the paper's normalisation (physics notes §3).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Normalized {
    /// F/W.
    pub force: f64,
    /// T/t_ff, t_ff = √(2d/g).
    pub duration: f64,
    /// I_norm = F_norm T_norm.
    pub impulse: f64,
}

impl Pivot {
    /// F/W, T/t_ff and their product for a force F (N) and duration T (s).
    pub fn normalize(&self, force: f64, duration: f64) -> Normalized {
        let f = force / self.weight;
        let t = duration / self.free_fall_time();
        Normalized {
            force: f,
            duration: t,
            impulse: f * t,
        }
    }
}

/// The closed form of one pocket under chosen conventions.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ClosedForm {
    /// The rolling geometry.
    pub pivot: Pivot,
    /// The conventions used.
    pub conventions: Conventions,
}

fn check_lambda(lambda: f64) -> Result<f64> {
    positive("lambda", lambda)
}

impl ClosedForm {
    /// The closed form with the default (consistent) conventions.
    pub fn new(pivot: Pivot) -> Self {
        Self {
            pivot,
            conventions: Conventions::default(),
        }
    }

    /// The closed form with chosen conventions.
    pub fn with_conventions(pivot: Pivot, conventions: Conventions) -> Self {
        Self { pivot, conventions }
    }

    /// ΣF_θ (Eq. 2a): the net force along the path at rest (N).
    pub fn sum_f_theta(&self, force: f64) -> f64 {
        self.pivot.tangential_force(force, self.pivot.theta0)
    }

    /// −ΣF_ξ (Eq. 2b): the radial load at rest, which is also dΣF_θ/dθ at θ0 (N).
    pub fn minus_sum_f_xi(&self, force: f64) -> f64 {
        let p = &self.pivot;
        let (s, c) = p.theta0.sin_cos();
        let d = |comp: (f64, f64)| comp.0 * c - comp.1 * s;
        force * d(p.force_components) + p.weight * d(p.gravity_components)
    }

    /// L_arm (m).
    pub fn lever_arm(&self) -> f64 {
        match self.conventions.lever_arm {
            LeverArm::PathRadius => self.pivot.path_radius,
            LeverArm::ContactAxis => self.pivot.contact_axis_distance,
        }
    }

    /// ρ_θ.
    pub fn rho_theta(&self) -> f64 {
        match self.conventions.climb {
            ClimbFactor::Consistent => self.pivot.climb() / self.pivot.path_radius,
            ClimbFactor::PrintedEq4 => self.pivot.theta0.cos(),
        }
    }

    /// Critical duration T (s) of a rectangular pulse of force F (N) for mobility λ (Eq. 5).
    pub fn duration(&self, force: f64, lambda: f64) -> Result<f64> {
        let lambda = check_lambda(lambda)?;
        let force = positive("force", force)?;
        let drive = self.sum_f_theta(force);
        if drive <= 0.0 {
            return Err(PivotError::BelowStaticThreshold {
                f_over_w: force / self.pivot.weight,
                threshold: self.pivot.static_threshold(),
            });
        }
        let stiff = self.minus_sum_f_xi(force);
        let time_scale = (self.lever_arm() * self.pivot.modified_mass / stiff).sqrt();
        let arg = (2.0 * self.pivot.weight * self.rho_theta() * lambda * stiff).sqrt() / drive;
        Ok(time_scale * arg.asinh())
    }

    /// The smallest force F (N) whose rectangular pulse of duration T (s) reaches λ: Eq. 5
    /// inverted by bisection in log F (to 1e-13 relative).
    pub fn force(&self, duration: f64, lambda: f64) -> Result<f64> {
        let duration = positive("duration", duration)?;
        let lambda = check_lambda(lambda)?;
        let w = self.pivot.weight;
        let threshold = self.pivot.static_threshold() * w;
        // T(F) falls monotonically from ∞ just above the threshold to 0 as F → ∞.
        let lo = threshold * (1.0 + 1e-12);
        let first = threshold.max(w) * 2.0;
        // Give up once a doubled upper end passes 10¹² W (the first one is always tried).
        let limit = (1e12 * w).max(first);
        let too_long = |f: f64| -> Result<bool> {
            if f > limit {
                return Err(PivotError::NoBracket {
                    what: "force",
                    lo,
                    hi: f,
                });
            }
            Ok(self.duration(f, lambda)? > duration)
        };
        // Only the upper end grows: the bisection starts from just above the threshold.
        let (_, hi, _) =
            grow_up(lo, first, 2.0, u32::MAX, too_long).map_err(PivotError::searching("force"))?;
        // Equal steps in log F; the ratio falls below 1e-13 within about 50 halvings.
        let (_, hi) = bisect(lo, hi, &Bisection::ratio(1e-13), |f| -> Result<bool> {
            Ok(self.duration(f, lambda)? > duration)
        })?;
        Ok(hi)
    }

    /// The mobility λ a rectangular pulse of force F (N) and duration T (s) reaches by Eq. 5,
    /// solved for λ: λ = (ΣF_θ sinh(T/τ))² / (2 W ρ_θ (−ΣF_ξ)), τ = √(L_arm m_mod/(−ΣF_ξ)).
    /// 0 at or below the static threshold (the grain does not move).
    pub fn mobility(&self, force: f64, duration: f64) -> Result<f64> {
        let force = non_negative("force", force)?;
        let duration = non_negative("duration", duration)?;
        let drive = self.sum_f_theta(force);
        if drive <= 0.0 {
            return Ok(0.0);
        }
        let stiff = self.minus_sum_f_xi(force);
        let time_scale = (self.lever_arm() * self.pivot.modified_mass / stiff).sqrt();
        let s = drive * (duration / time_scale).sinh();
        Ok(s * s / (2.0 * self.pivot.weight * self.rho_theta() * stiff))
    }

    /// Impulse I = F T (N s) of the critical rectangular pulse of force F for λ.
    pub fn impulse(&self, force: f64, lambda: f64) -> Result<f64> {
        Ok(force * self.duration(force, lambda)?)
    }

    /// The short-pulse limit I∞ = √(2 m_mod L_arm W ρ_θ λ) / sin θ0 (N s): the impulse of Eq. 5
    /// as F → ∞, independent of the duration (general form: the force's drive component replaces
    /// sin θ0).
    pub fn short_pulse_impulse(&self, lambda: f64) -> Result<f64> {
        let lambda = check_lambda(lambda)?;
        let p = &self.pivot;
        let drive = p.force_components.0 * p.theta0.sin() + p.force_components.1 * p.theta0.cos();
        Ok(
            (2.0 * p.modified_mass * self.lever_arm() * p.weight * self.rho_theta() * lambda)
                .sqrt()
                / drive,
        )
    }
}

/// One point of the closed form against the exact rolling model.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ClosedVsExact {
    /// F/W.
    pub f_over_w: f64,
    /// Mobility λ.
    pub lambda: f64,
    /// Closed-form critical duration (s).
    pub closed: f64,
    /// Exact critical duration (s), by quadrature of the rolling equation.
    pub exact: f64,
    /// (closed − exact)/exact.
    pub relative_error: f64,
}

impl ClosedForm {
    /// The closed form against the exact model for each F/W and λ (rectangular pulses); points
    /// the exact model cannot reach (below the threshold, landing first) are left out.
    pub fn compare_with_exact(&self, f_over_w: &[f64], lambdas: &[f64]) -> Vec<ClosedVsExact> {
        let mut out = Vec::with_capacity(f_over_w.len() * lambdas.len());
        for &lambda in lambdas {
            for &fw in f_over_w {
                let force = fw * self.pivot.weight;
                let (Ok(closed), Ok(exact)) = (
                    self.duration(force, lambda),
                    crate::reference::rectangular_duration(&self.pivot, force, lambda),
                ) else {
                    continue;
                };
                out.push(ClosedVsExact {
                    f_over_w: fw,
                    lambda,
                    closed,
                    exact,
                    relative_error: (closed - exact) / exact,
                });
            }
        }
        out
    }
}

/// F/W values from just above the static threshold `threshold` to `max`, log-spaced in the excess
/// F/W − threshold, `n` points.
pub fn force_levels(threshold: f64, max: f64, n: usize) -> Vec<f64> {
    let (lo, hi) = ((1e-3 * threshold).ln(), (max - threshold).ln());
    (0..n)
        .map(|i| threshold + (lo + (hi - lo) * i as f64 / (n.max(2) - 1) as f64).exp())
        .collect()
}
