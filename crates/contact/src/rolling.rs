//! Rolling resistance: none, or the elastic–plastic spring–dashpot (EPSD) model.

use glam::DVec3;

use crate::error::{Result, non_negative, positive};
use crate::kinematics::Kinematics;
use crate::normal::NormalForce;
use crate::tangential::{Sliding, SpringSlider};

/// What a rolling law returns for one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RollingTorque {
    /// Torque on body 1 (N m); body 2 receives its opposite.
    pub torque: DVec3,
    /// Whether the resistance is fully mobilised (the plastic limit is reached).
    pub at_limit: bool,
    /// Energy dissipated by plastic rolling (the moment at its limit) in this step (J).
    pub slip_dissipated: f64,
    /// Energy taken out by the rolling dashpot in this step (J).
    pub damping_dissipated: f64,
    /// The rolling dashpot's part of `torque` (N m).
    pub viscous: DVec3,
}

/// A rolling-resistance law.
pub trait RollingModel: Clone + std::fmt::Debug + Send + Sync + 'static {
    /// Per-contact history; `()` for a law without one.
    type State: Copy + Default + std::fmt::Debug + PartialEq + Send + Sync + 'static;
    /// Short name used in messages and specs.
    const NAME: &'static str;
    /// `false` only for the "off" law.
    const ACTIVE: bool = true;
    /// Rolling torque for this step.
    fn torque(
        &self,
        kin: &Kinematics,
        normal: &NormalForce,
        state: &mut Self::State,
        dt: f64,
    ) -> RollingTorque;
    /// Elastic energy stored in the rolling spring (J).
    fn stored_energy(&self, kin: &Kinematics, normal: &NormalForce, state: &Self::State) -> f64;
    /// Rolling stiffness (N m/rad) and dashpot coefficient (N m s/rad) at this contact, given the
    /// normal tangent stiffness (N/m), for time-step estimates; zero for the "off" law.
    fn modes_at(&self, _kin: &Kinematics, _normal_stiffness: f64) -> (f64, f64) {
        (0.0, 0.0)
    }
}

/// No rolling resistance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NoRolling;

impl RollingModel for NoRolling {
    type State = ();
    const NAME: &'static str = "none";
    const ACTIVE: bool = false;

    #[inline(always)]
    fn torque(&self, _: &Kinematics, _: &NormalForce, _: &mut (), _: f64) -> RollingTorque {
        RollingTorque::default()
    }

    #[inline(always)]
    fn stored_energy(&self, _: &Kinematics, _: &NormalForce, _: &()) -> f64 {
        0.0
    }
}

/// EPSD rolling resistance (Ai, Chen, Rotter & Ooi 2011, Powder Technol. 206:269, model C).
///
/// A spring k_r = f k_n μ_r² R*² (f = 2.25 for 3-D, the paper's value) on the relative rolling angle,
/// capped at M_m = μ_r R* F_n(spring), with a dashpot C_r = η_r 2 √(I_r k_r) that is off while the
/// resistance is fully mobilised. The twisting part of the relative spin (along n) is not resisted.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EpsdRolling {
    coefficient: f64,
    stiffness_factor: f64,
    damping_ratio: f64,
}

/// Ai et al.'s prefactor of the rolling stiffness in 3-D.
pub const EPSD_STIFFNESS_FACTOR_3D: f64 = 2.25;

impl EpsdRolling {
    /// Rolling friction μ_r (≥ 0), stiffness factor f (> 0; 2.25 in 3-D), damping ratio η_r (≥ 0).
    pub fn new(coefficient: f64, stiffness_factor: f64, damping_ratio: f64) -> Result<Self> {
        Ok(Self {
            coefficient: non_negative("rolling friction coefficient", coefficient)?,
            stiffness_factor: positive("rolling stiffness factor", stiffness_factor)?,
            damping_ratio: non_negative("rolling damping ratio", damping_ratio)?,
        })
    }

    /// Rolling friction coefficient μ_r.
    pub fn coefficient(&self) -> f64 {
        self.coefficient
    }

    /// Rolling stiffness k_r for a contact (N m/rad).
    #[inline]
    pub fn stiffness(&self, kin: &Kinematics, normal: &NormalForce) -> f64 {
        let arm = self.coefficient * kin.effective_radius;
        self.stiffness_factor * normal.stiffness * arm * arm
    }
}

/// The rolling rate: ω1 − ω2 without its twisting part along n.
#[inline]
fn rolling_rate(kin: &Kinematics) -> DVec3 {
    let w = kin.relative_angular_velocity;
    w - w.dot(kin.normal) * kin.normal
}

impl RollingModel for EpsdRolling {
    type State = DVec3;
    const NAME: &'static str = "epsd";

    fn modes_at(&self, kin: &Kinematics, normal_stiffness: f64) -> (f64, f64) {
        let normal = NormalForce {
            stiffness: normal_stiffness,
            ..NormalForce::default()
        };
        let stiffness = self.stiffness(kin, &normal);
        (
            stiffness,
            self.damping_ratio * 2.0 * (kin.rolling_inertia() * stiffness).sqrt(),
        )
    }

    #[inline]
    fn torque(
        &self,
        kin: &Kinematics,
        normal: &NormalForce,
        state: &mut DVec3,
        dt: f64,
    ) -> RollingTorque {
        let stiffness = self.stiffness(kin, normal);
        if stiffness <= 0.0 {
            *state = DVec3::ZERO;
            return RollingTorque::default();
        }
        let damping = self.damping_ratio * 2.0 * (kin.rolling_inertia() * stiffness).sqrt();
        let limit = self.coefficient * kin.effective_radius * normal.elastic;
        let step = SpringSlider {
            stiffness,
            damping,
            limit,
            // Ai et al. switch the rolling dashpot off while fully mobilised.
            sliding: Sliding::NoDashpot,
        }
        .step(state, kin, rolling_rate(kin), dt);
        RollingTorque {
            torque: step.force,
            at_limit: step.sliding,
            slip_dissipated: step.slip_dissipated,
            damping_dissipated: step.damping_dissipated,
            viscous: step.viscous,
        }
    }

    #[inline]
    fn stored_energy(&self, kin: &Kinematics, normal: &NormalForce, state: &DVec3) -> f64 {
        0.5 * self.stiffness(kin, normal) * state.length_squared()
    }
}
