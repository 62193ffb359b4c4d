//! Parameters from physical targets, material mixing, and time-step helpers.
//!
//! Users think in contact time and restitution; the laws need stiffness and damping. Everything
//! here is closed form except the Hertz restitution with a tension cut-off, which is solved
//! numerically once per law.

use std::f64::consts::PI;

use entrain_base::search::{Bisection, bisect};

use crate::error::{ContactError, Result, non_negative, positive, within};
use crate::tension::Tension;

/// Young's modulus and Poisson ratio of one material.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Elastic {
    /// Young's modulus E (Pa), > 0.
    pub youngs_modulus: f64,
    /// Poisson ratio ν, in (−1, 0.5).
    pub poisson_ratio: f64,
}

impl Elastic {
    /// Checked constructor.
    pub fn new(youngs_modulus: f64, poisson_ratio: f64) -> Result<Self> {
        let m = Self {
            youngs_modulus,
            poisson_ratio,
        };
        m.validate()?;
        Ok(m)
    }

    /// Checks E > 0 and −1 < ν < 0.5.
    pub fn validate(&self) -> Result<()> {
        positive("youngs_modulus", self.youngs_modulus)?;
        within(
            "poisson_ratio",
            self.poisson_ratio,
            -1.0,
            0.5,
            true,
            true,
            "in (-1, 0.5)",
        )?;
        Ok(())
    }

    /// Shear modulus G = E / (2 (1 + ν)) (Pa).
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }
}

/// E* = [(1 − ν1²)/E1 + (1 − ν2²)/E2]⁻¹ (Johnson 1985, Contact Mechanics, §4.2).
pub fn effective_modulus(a: Elastic, b: Elastic) -> Result<f64> {
    a.validate()?;
    b.validate()?;
    let compliance = (1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus
        + (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus;
    Ok(1.0 / compliance)
}

/// E* of a sphere on a rigid body: E / (1 − ν²).
pub fn effective_modulus_rigid(a: Elastic) -> Result<f64> {
    a.validate()?;
    Ok(a.youngs_modulus / (1.0 - a.poisson_ratio * a.poisson_ratio))
}

/// G* = [(2 − ν1)/G1 + (2 − ν2)/G2]⁻¹ (Mindlin 1949), so that k_t = 8 G* a.
pub fn effective_shear_modulus(a: Elastic, b: Elastic) -> Result<f64> {
    a.validate()?;
    b.validate()?;
    let compliance =
        (2.0 - a.poisson_ratio) / a.shear_modulus() + (2.0 - b.poisson_ratio) / b.shear_modulus();
    Ok(1.0 / compliance)
}

/// G* of a sphere on a rigid body: G / (2 − ν).
pub fn effective_shear_modulus_rigid(a: Elastic) -> Result<f64> {
    a.validate()?;
    Ok(a.shear_modulus() / (2.0 - a.poisson_ratio))
}

/// Phase ω_d t_c at which a linear contact ends: π with tension allowed; with the cut-off the
/// contact ends earlier, when k x + c x' = 0, i.e. at π − atan2(2β√(1−β²), 1 − 2β²).
fn linear_end_phase(beta: f64, tension: Tension) -> f64 {
    match tension {
        Tension::Allowed => PI,
        Tension::CutOff => {
            let s = (1.0 - beta * beta).sqrt();
            PI - (2.0 * beta * s).atan2(1.0 - 2.0 * beta * beta)
        }
    }
}

fn under_critical(beta: f64) -> Result<f64> {
    within(
        "damping ratio",
        beta,
        0.0,
        1.0,
        false,
        true,
        "in [0, 1) for a closed-form impact (the contact never ends at β >= 1)",
    )
}

/// Checks a restitution coefficient against `[lo, 1]`.
fn restitution_in(e: f64, lo: f64, lo_open: bool, valid: &'static str) -> Result<f64> {
    within("restitution", e, lo, 1.0, lo_open, false, valid)
}

/// Restitution of a head-on linear spring–dashpot impact with critical ratio β in [0, 1).
///
/// Tension allowed: e = exp(−πβ/√(1−β²)). Cut-off: x'(t_c) of the damped oscillator at the phase
/// where the total force vanishes (β = 0.5 gives 0.163 and 0.298).
pub fn linear_restitution(beta: f64, tension: Tension) -> Result<f64> {
    let beta = under_critical(beta)?;
    let s = (1.0 - beta * beta).sqrt();
    let phi = linear_end_phase(beta, tension);
    let decay = (-beta * phi / s).exp();
    Ok(match tension {
        Tension::Allowed => decay,
        Tension::CutOff => -decay * (phi.cos() - beta / s * phi.sin()),
    })
}

/// Duration of a head-on linear impact: t_c = φ / (ω0 √(1−β²)), ω0 = √(k/m).
pub fn linear_contact_time(
    stiffness: f64,
    beta: f64,
    contact_mass: f64,
    tension: Tension,
) -> Result<f64> {
    let k = positive("stiffness", stiffness)?;
    let m = positive("contact mass", contact_mass)?;
    let beta = under_critical(beta)?;
    let omega_d = (k / m).sqrt() * (1.0 - beta * beta).sqrt();
    Ok(linear_end_phase(beta, tension) / omega_d)
}

/// Lowest restitution a cut-off linear contact reaches with β < 1: e → exp(−2) as β → 1.
pub const LINEAR_CUTOFF_MIN_RESTITUTION: f64 = 0.135_335_283_236_612_7;

/// Critical damping ratio β that gives restitution e.
///
/// Tension allowed: β = −ln e / √(π² + ln² e), e in (0, 1]. Cut-off: the inverse of
/// [`linear_restitution`] by bisection, e in (exp(−2), 1].
pub fn linear_damping_ratio(e: f64, tension: Tension) -> Result<f64> {
    match tension {
        Tension::Allowed => {
            let e = restitution_in(e, 0.0, true, "in (0, 1]")?;
            let ln = e.ln();
            Ok(-ln / (PI * PI + ln * ln).sqrt())
        }
        Tension::CutOff => {
            let e = restitution_in(
                e,
                LINEAR_CUTOFF_MIN_RESTITUTION,
                true,
                "in (0.1353, 1] with the tension cut-off (exp(-2) is reached only at beta = 1)",
            )?;
            if e == 1.0 {
                return Ok(0.0);
            }
            // e(β) falls monotonically from 1 at β = 0 to exp(−2) at β = 1.
            let (lo, hi) = bisect(0.0, 1.0, &Bisection::halvings(80), |beta| {
                Ok::<_, ContactError>(linear_restitution(beta, tension)? > e)
            })?;
            Ok(0.5 * (lo + hi))
        }
    }
}

/// Stiffness and damping ratio (k, β) that give contact time t_c and restitution e for a contact
/// mass m (MercuryDPM offers the same target-based set-up).
pub fn linear_from_contact_time(
    contact_time: f64,
    restitution: f64,
    contact_mass: f64,
    tension: Tension,
) -> Result<(f64, f64)> {
    let t_c = positive("contact time", contact_time)?;
    let m = positive("contact mass", contact_mass)?;
    let beta = linear_damping_ratio(restitution, tension)?;
    let omega_d = linear_end_phase(beta, tension) / t_c;
    let omega0 = omega_d / (1.0 - beta * beta).sqrt();
    Ok((m * omega0 * omega0, beta))
}

/// The Hertz law's damping coefficient α that gives restitution e.
///
/// Tension allowed: α = √5 β(e) with β(e) the linear formula. This is the LIGGGHTS form
/// 2√(5/6) β √(S_n m*) written in Tsuji's variables, and it is exact for the Tsuji dashpot (the
/// dimensionless impact is integrated in this crate's tests to confirm it to 1e-9). Cut-off: the
/// dimensionless impact is solved and inverted numerically; e in [0.05, 1].
pub fn hertz_damping_coefficient(e: f64, tension: Tension) -> Result<f64> {
    match tension {
        Tension::Allowed => {
            let e = restitution_in(e, 0.0, true, "in (0, 1]")?;
            Ok(5.0_f64.sqrt() * linear_damping_ratio(e, Tension::Allowed)?)
        }
        Tension::CutOff => {
            let e = restitution_in(e, 0.05, false, "in [0.05, 1] with the tension cut-off")?;
            if e == 1.0 {
                return Ok(0.0);
            }
            let mut hi = 1.0;
            while hertz_restitution(hi, tension) > e {
                hi *= 2.0;
                if hi > 1e4 {
                    return Err(ContactError::OutOfRange {
                        parameter: "restitution",
                        value: e,
                        valid: "reachable by the Hertz dashpot",
                    });
                }
            }
            let mut lo = 0.0;
            // 1e-12 in α: below the 1e-10 accuracy of the impact solution itself.
            while hi - lo > 1e-12 * hi {
                let mid = 0.5 * (lo + hi);
                if hertz_restitution(mid, tension) > e {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            Ok(0.5 * (lo + hi))
        }
    }
}

/// Outcome of the dimensionless Hertz impact X'' = −X^{3/2} − α X^{1/4} X', X(0) = 0, X'(0) = 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DimensionlessImpact {
    /// Rebound speed over impact speed.
    pub restitution: f64,
    /// Contact duration in units of (m*² / (K² v))^{1/5}, K = (4/3) E* √R*.
    pub contact_time: f64,
    /// Largest overlap in units of (m* v² / K)^{2/5}.
    pub max_overlap: f64,
}

fn impact_run(alpha: f64, tension: Tension, h: f64) -> DimensionlessImpact {
    let acc = |x: f64, v: f64| {
        let x = x.max(0.0);
        -x * x.sqrt() - alpha * x.sqrt().sqrt() * v
    };
    let force = |x: f64, v: f64| {
        let x = x.max(0.0);
        x * x.sqrt() + alpha * x.sqrt().sqrt() * v
    };
    let (mut x, mut v, mut t, mut x_max) = (0.0_f64, 1.0_f64, 0.0_f64, 0.0_f64);
    // A time guard: with tension allowed and a huge α the rebound creeps for ever.
    while t < 1e4 {
        // X^{1/4} is not smooth at X = 0: grade the step down near both ends of the contact, which
        // takes RK4 from ~1e-5 to ~1e-11 accuracy for a few thousand steps.
        let h = h * (x / 0.1).clamp(1e-5, 1.0);
        let (k1x, k1v) = (v, acc(x, v));
        let (k2x, k2v) = (v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
        let (k3x, k3v) = (v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
        let (k4x, k4v) = (v + h * k3v, acc(x + h * k3x, v + h * k3v));
        let xn = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        let vn = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        x_max = x_max.max(xn);
        let ended_by_force = tension == Tension::CutOff && vn < 0.0 && force(xn, vn) <= 0.0;
        if xn < 0.0 || ended_by_force {
            // Linear interpolation of the end within the (small, graded) last step.
            let (g0, g1) = if ended_by_force {
                (force(x, v), force(xn, vn))
            } else {
                (x, xn)
            };
            let s = if g0 > g1 { g0 / (g0 - g1) } else { 1.0 };
            return DimensionlessImpact {
                restitution: -(v + s * (vn - v)),
                contact_time: t + s * h,
                max_overlap: x_max,
            };
        }
        x = xn;
        v = vn;
        t += h;
    }
    DimensionlessImpact {
        restitution: 0.0,
        contact_time: f64::INFINITY,
        max_overlap: x_max,
    }
}

/// Solves the dimensionless Hertz impact with damping α (RK4 with steps graded near X = 0;
/// accurate to about 1e-10 in restitution and contact time).
pub fn hertz_impact_dimensionless(alpha: f64, tension: Tension) -> DimensionlessImpact {
    impact_run(alpha, tension, 5e-3)
}

/// Restitution of the Hertz–Tsuji dashpot with coefficient α (speed-independent).
pub fn hertz_restitution(alpha: f64, tension: Tension) -> f64 {
    match tension {
        Tension::Allowed => {
            // Inverse of α = √5 β(e): e = exp(−π β / √(1 − β²)), β = α/√5 (β ≥ 1 never rebounds).
            let beta = alpha / 5.0_f64.sqrt();
            if beta >= 1.0 {
                0.0
            } else {
                (-PI * beta / (1.0 - beta * beta).sqrt()).exp()
            }
        }
        Tension::CutOff => hertz_impact_dimensionless(alpha, tension).restitution,
    }
}

/// Peak overlap, peak force and duration of an elastic Hertz impact (Johnson 1985, §11.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzImpact {
    /// δ_max = (15 m* v² / (16 E* √R*))^{2/5} (m).
    pub max_overlap: f64,
    /// F_max = (4/3) E* √R* δ_max^{3/2} (N).
    pub max_force: f64,
    /// t_c = 2.9433 δ_max / v (s).
    pub contact_time: f64,
}

/// The elastic Hertz impact of a pair (E*, R*, m*) at relative normal speed v.
pub fn hertz_impact(
    effective_modulus: f64,
    effective_radius: f64,
    effective_mass: f64,
    speed: f64,
) -> Result<HertzImpact> {
    let e = positive("effective modulus", effective_modulus)?;
    let r = positive("effective radius", effective_radius)?;
    let m = positive("effective mass", effective_mass)?;
    let v = positive("impact speed", speed)?;
    let max_overlap = (15.0 * m * v * v / (16.0 * e * r.sqrt())).powf(0.4);
    Ok(HertzImpact {
        max_overlap,
        max_force: (4.0 / 3.0) * e * r.sqrt() * max_overlap.powf(1.5),
        contact_time: HERTZ_CONTACT_TIME_FACTOR * max_overlap / v,
    })
}

/// t_c v / δ_max of an elastic Hertz impact: 2 ∫₀¹ dx/√(1 − x^{5/2}) = 0.8 B(2/5, 1/2) = 2.94328
/// (Johnson 1985 rounds it to 2.94).
pub const HERTZ_CONTACT_TIME_FACTOR: f64 = 2.943_275_184_324_705;

/// Undamped stability limit of an explicit central-difference step: 2/ω = 2 √(m/k) (s).
pub fn critical_dt_undamped(stiffness: f64, mass: f64) -> Result<f64> {
    let k = positive("stiffness", stiffness)?;
    let m = positive("mass", mass)?;
    Ok(2.0 * (m / k).sqrt())
}

/// Stability limit (2/ω)(√(1+ζ²) − ζ) of the central-difference (leapfrog) step whose dashpot uses
/// the lagged half-step velocity, as PFC's does (Belytschko & Hughes 1983). A half-step-velocity
/// Verlet variant has a different limit: measure it, do not assume this one.
pub fn critical_dt_damped(stiffness: f64, mass: f64, damping_ratio: f64) -> Result<f64> {
    let zeta = non_negative("damping ratio", damping_ratio)?;
    Ok(critical_dt_undamped(stiffness, mass)? * ((1.0 + zeta * zeta).sqrt() - zeta))
}

/// Rayleigh-wave time t_R = π r √(ρ/G) / (0.1631 ν + 0.8766) (s), the usual Hertz DEM step scale.
pub fn rayleigh_time(radius: f64, density: f64, material: Elastic) -> Result<f64> {
    let r = positive("radius", radius)?;
    let rho = positive("density", density)?;
    material.validate()?;
    let g = material.shear_modulus();
    Ok(PI * r * (rho / g).sqrt() / (0.1631 * material.poisson_ratio + 0.8766))
}

/// Stability limit of the tangential (slip–spin) mode of a solid sphere on one fixed body, for the
/// same scheme as [`critical_dt_damped`].
///
/// The contact point moves with the centre and with the spin, so the shear spring acts on the
/// mass m_t = [1/m + r²/I]⁻¹ = m/3.5 (I = 0.4 m r²): ω_t = √(3.5 k_s/m). A dashpot set as
/// c = 2 β √(m k_s) from the body's mass is β √3.5 of critical for that mode (β = 0.5 gives 0.94),
/// which is why this limit, not the normal one, sets the step of the paper's scene.
pub fn critical_dt_tangential(shear_stiffness: f64, mass: f64, damping_ratio: f64) -> Result<f64> {
    let ks = positive("shear stiffness", shear_stiffness)?;
    let m = positive("mass", mass)?;
    let beta = non_negative("damping ratio", damping_ratio)?;
    let factor = 1.0 + 1.0 / 0.4;
    critical_dt_damped(factor * ks, m, beta * factor.sqrt())
}
