//! Tangential (friction) laws: none, a linear Coulomb-capped spring (PFC), and Mindlin.

use glam::DVec3;

use crate::error::{Result, non_negative, positive};
use crate::kinematics::{Kinematics, PairMasses};
use crate::normal::{FixedPartnerMass, NormalForce};

/// What a tangential law returns for one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TangentialForce {
    /// Tangential force on body 1 (N), in the tangent plane.
    pub force: DVec3,
    /// Whether the Coulomb slider is slipping this step.
    pub sliding: bool,
    /// Energy taken out by the slider in this step (J).
    pub friction_dissipated: f64,
    /// Energy taken out by the shear dashpot in this step (J).
    pub damping_dissipated: f64,
    /// The shear dashpot's part of `force` (N).
    pub viscous: DVec3,
}

/// What the Coulomb limit caps while a contact slides, and whether the shear dashpot acts then:
/// the three conventions of the common codes (`docs/contact.md` sets them side by side).
///
/// With a dashpot of Table 1's size (β_s = 0.5) the choice matters: under [`Sliding::FullDashpot`]
/// the tangential force while sliding is the capped spring *plus* the dashpot, and exceeds the
/// Coulomb limit by c|v_t| — many times over at the start of a strong push.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Sliding {
    /// The spring is capped at the limit and the dashpot acts in full (PFC3D's linear model with
    /// the `dp_mode` shear bit clear; the project's reading of Table 1, and the default).
    #[default]
    FullDashpot,
    /// The spring is capped and the dashpot is off while sliding (LIGGGHTS
    /// `tangential_model_history.h`, YADE `Law2_ScGeom_ViscElPhys_Basic`; PFC3D with the shear
    /// bit set): |F_t| equals the limit while sliding (the dashpot still acts while sticking).
    NoDashpot,
    /// Spring and dashpot are capped together (LAMMPS `pair gran/hooke/history`,
    /// `gran/hertz/history`): the trial force −k u − c v_t is scaled back to the limit and the
    /// spring set to what is left once the dashpot is taken out, so |F_t| never exceeds it.
    CapSum,
}

/// Which normal force the Coulomb limit μ F_n scales with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum CapNormal {
    /// The spring part alone, never negative (PFC3D's slip condition on the linear force; the
    /// default).
    #[default]
    Spring,
    /// The magnitude of the whole normal force, spring and dashpot, |k δ + c δ'| (LAMMPS
    /// `xmu·|F_n|`, LIGGGHTS `xmu·|sidata.Fn|`, YADE `|k_n u_n + c_n v_n|`). With the tension
    /// allowed, a dashpot that pulls still gives a positive limit, as in those codes.
    Total,
}

impl Sliding {
    /// The convention of a "dashpot while sliding" flag: in full, or off.
    pub fn from_dashpot_flag(dashpot_while_sliding: bool) -> Self {
        if dashpot_while_sliding {
            Sliding::FullDashpot
        } else {
            Sliding::NoDashpot
        }
    }
}

impl CapNormal {
    /// The normal force the limit scales with (N).
    #[inline(always)]
    pub fn of(self, normal: &NormalForce) -> f64 {
        match self {
            CapNormal::Spring => normal.elastic,
            CapNormal::Total => normal.magnitude.abs(),
        }
    }
}

/// A tangential contact law.
pub trait TangentialModel: Clone + std::fmt::Debug + Send + Sync + 'static {
    /// Per-contact history; `()` for a law without one.
    type State: Copy + Default + std::fmt::Debug + PartialEq + Send + Sync + 'static;
    /// Short name used in messages and specs.
    const NAME: &'static str;
    /// Coefficients that depend only on the pair's masses (a dashpot coefficient), computed once
    /// for many contacts of one kind; `()` when there are none.
    type Coefficients: Copy + std::fmt::Debug + Send + Sync + 'static;
    /// `false` only for the "off" law: the composed law then skips all tangential work.
    const ACTIVE: bool = true;
    /// The coefficients of a pair with these masses.
    fn coefficients(&self, masses: PairMasses) -> Self::Coefficients;
    /// Tangential force for this step, given the normal law's output and the pair's
    /// coefficients (those of its [`PairMasses`]).
    fn force_with(
        &self,
        kin: &Kinematics,
        coefficients: &Self::Coefficients,
        normal: &NormalForce,
        state: &mut Self::State,
        dt: f64,
    ) -> TangentialForce;
    /// Tangential force for this step, given the normal law's output.
    #[inline(always)]
    fn force(
        &self,
        kin: &Kinematics,
        normal: &NormalForce,
        state: &mut Self::State,
        dt: f64,
    ) -> TangentialForce {
        let c = self.coefficients(PairMasses::of(kin));
        self.force_with(kin, &c, normal, state, dt)
    }
    /// The friction coefficient μ of the Coulomb limit; `None` for the "off" law.
    fn friction(&self) -> Option<f64> {
        None
    }
    /// Elastic energy stored in the tangential spring (J).
    fn stored_energy(&self, kin: &Kinematics, normal: &NormalForce, state: &Self::State) -> f64;
    /// Spring stiffness (N/m) and dashpot coefficient (N s/m) at this contact, for time-step
    /// estimates; zero for the "off" law.
    fn modes_at(&self, _kin: &Kinematics) -> (f64, f64) {
        (0.0, 0.0)
    }
}

/// No tangential force, no history, no code on the hot path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NoFriction;

impl TangentialModel for NoFriction {
    type State = ();
    type Coefficients = ();
    const NAME: &'static str = "none";
    const ACTIVE: bool = false;

    #[inline(always)]
    fn coefficients(&self, _: PairMasses) {}

    #[inline(always)]
    fn force_with(
        &self,
        _: &Kinematics,
        _: &(),
        _: &NormalForce,
        _: &mut (),
        _: f64,
    ) -> TangentialForce {
        TangentialForce::default()
    }

    #[inline(always)]
    fn stored_energy(&self, _: &Kinematics, _: &NormalForce, _: &()) -> f64 {
        0.0
    }
}

/// Carries a history vector (a shear displacement or a rolling angle) into the current tangent
/// plane: project it onto the plane normal to `n`, turn it about `n` by `twist` (rad), and keep its
/// length (Cundall–Strack; PFC3D rotates the shear force the same way each step).
#[inline(always)]
pub fn rotate_history(history: DVec3, normal: DVec3, twist: f64) -> DVec3 {
    rotate_history_at(history, normal, twist, 1.0)
}

/// [`rotate_history`] by `twist = spin · dt`, the product left to the end: the spin about the
/// normal is the last input a contact knows, so its multiplication is the only one it waits on.
#[inline(always)]
pub(crate) fn rotate_history_at(history: DVec3, normal: DVec3, spin: f64, dt: f64) -> DVec3 {
    let length2 = history.length_squared();
    if length2 == 0.0 {
        return history;
    }
    // The history is known before the contact's geometry, so this division runs beside the
    // normal's square root instead of after it.
    let inv_length2 = 1.0 / length2;
    let along = history.dot(normal);
    // First-order turn about n of the projection h − (h·n) n; n × (h − (h·n) n) = n × h.
    let turned = (history - along * normal) + (dt * normal.cross(history)) * spin;
    // |turned|² = (|h|² − (h·n)²)(1 + τ²) exactly, so the rescale back to |h| is (1 − u)^(−½)
    // with u = s − τ² + s τ², s = (h·n)²/|h|². A step turns the tangent plane by far less than
    // 10⁻⁴ rad, so u is tiny and (1 − u)^(−½) = 1 + u/2 to rounding (the next term, 3u²/8, is
    // below 4·10⁻¹⁷ for |u| < 10⁻⁸, under half the spacing of doubles at 1); a larger turn takes
    // the square root. Added as a correction, the rescale is the last thing the result waits on.
    let s = along * along * inv_length2;
    let twist = spin * dt;
    let t2 = twist * twist;
    let u = s * (1.0 + t2) - t2;
    if u.abs() < 1e-8 {
        turned + turned * (0.5 * u)
    } else {
        let turned2 = turned.length_squared();
        if turned2 == 0.0 {
            DVec3::ZERO
        } else {
            turned * (length2 / turned2).sqrt()
        }
    }
}

/// An elastic spring in series with a Coulomb slider, and a dashpot in parallel: the shared core of
/// the tangential laws and of rolling resistance.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SpringSlider {
    /// Spring stiffness (force per unit of history).
    pub stiffness: f64,
    /// Dashpot coefficient (force per unit of rate).
    pub damping: f64,
    /// Largest force the slider carries: the spring's, or spring and dashpot's under
    /// [`Sliding::CapSum`].
    pub limit: f64,
    /// What is capped, and whether the dashpot acts while slipping.
    pub sliding: Sliding,
}

/// One step of a [`SpringSlider`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct SliderStep {
    /// Spring plus dashpot force.
    pub force: DVec3,
    /// Whether the slider slipped.
    pub sliding: bool,
    /// Energy dissipated by slip.
    pub slip_dissipated: f64,
    /// Energy dissipated by the dashpot.
    pub damping_dissipated: f64,
    /// The dashpot's part of `force`.
    pub viscous: DVec3,
}

impl SpringSlider {
    /// Advances the elongation `history` (force −k u) by `rate` over `dt`, after carrying it into the
    /// contact's current tangent plane.
    #[inline(always)]
    pub fn step(&self, history: &mut DVec3, kin: &Kinematics, rate: DVec3, dt: f64) -> SliderStep {
        let trial = rotate_history_at(*history, kin.normal, kin.mean_spin_normal, dt) + rate * dt;
        if self.sliding == Sliding::CapSum {
            return self.step_capped_sum(history, trial, rate, dt);
        }
        let k = self.stiffness;
        let sliding = k * k * trial.length_squared() > self.limit * self.limit;
        let mut slip_dissipated = 0.0;
        *history = if sliding {
            let trial_length = trial.length();
            let allowed = self.limit / k;
            // The slider dissipates the force it carries times the distance it slips.
            slip_dissipated = self.limit * (trial_length - allowed);
            trial * (allowed / trial_length)
        } else {
            trial
        };
        let (viscous, damping_dissipated) = if !sliding || self.sliding == Sliding::FullDashpot {
            (
                -self.damping * rate,
                self.damping * rate.length_squared() * dt,
            )
        } else {
            (DVec3::ZERO, 0.0)
        };
        SliderStep {
            force: viscous - k * *history,
            sliding,
            slip_dissipated,
            damping_dissipated,
            viscous,
        }
    }

    /// [`Sliding::CapSum`]: the trial force of spring and dashpot together is held to the limit;
    /// the spring keeps what is left of it once the (full) dashpot is taken out.
    #[inline(always)]
    fn step_capped_sum(
        &self,
        history: &mut DVec3,
        trial: DVec3,
        rate: DVec3,
        dt: f64,
    ) -> SliderStep {
        let k = self.stiffness;
        let viscous = -self.damping * rate;
        let force = viscous - k * trial;
        let sliding = force.length_squared() > self.limit * self.limit;
        let mut slip_dissipated = 0.0;
        let force = if sliding {
            let capped = force * (self.limit / force.length());
            // The spring part of the capped force, −k u = capped − viscous.
            *history = (viscous - capped) / k;
            // The spring's force times the distance the slider took off it: the standard
            // slider's μ F_n × slip when spring and trial are parallel.
            slip_dissipated = (k * *history).dot(trial - *history);
            capped
        } else {
            *history = trial;
            force
        };
        SliderStep {
            force,
            sliding,
            slip_dissipated,
            damping_dissipated: self.damping * rate.length_squared() * dt,
            viscous,
        }
    }
}

impl From<SliderStep> for TangentialForce {
    #[inline(always)]
    fn from(s: SliderStep) -> Self {
        Self {
            force: s.force,
            sliding: s.sliding,
            friction_dissipated: s.slip_dissipated,
            damping_dissipated: s.damping_dissipated,
            viscous: s.viscous,
        }
    }
}

fn check_tangential(friction: f64, damping_ratio: f64) -> Result<()> {
    non_negative("friction coefficient", friction)?;
    non_negative("tangential damping ratio", damping_ratio)?;
    Ok(())
}

/// Linear incremental shear spring k_s with a Coulomb cap μ F_n(spring) and an optional shear
/// dashpot c_s = 2 β_s √(m_c k_s): PFC3D's linear model with Cundall–Strack history.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LinearTangential {
    stiffness: f64,
    friction: f64,
    damping_ratio: f64,
    sliding: Sliding,
    cap_normal: CapNormal,
    fixed_partner_mass: FixedPartnerMass,
}

impl LinearTangential {
    /// Shear stiffness k_s (N/m, > 0), friction μ (≥ 0), shear damping ratio β_s (≥ 0), and whether the
    /// dashpot acts while the slider slips (PFC `dp_mode` shear bit).
    pub fn new(
        stiffness: f64,
        friction: f64,
        damping_ratio: f64,
        dashpot_while_sliding: bool,
    ) -> Result<Self> {
        check_tangential(friction, damping_ratio)?;
        Ok(Self {
            stiffness: positive("shear stiffness", stiffness)?,
            friction,
            damping_ratio,
            sliding: Sliding::from_dashpot_flag(dashpot_while_sliding),
            cap_normal: CapNormal::Spring,
            fixed_partner_mass: FixedPartnerMass::default(),
        })
    }

    /// The same law with another convention for what is capped while sliding.
    pub fn with_sliding(mut self, sliding: Sliding) -> Self {
        self.sliding = sliding;
        self
    }

    /// The same law with another normal force in the Coulomb limit.
    pub fn with_cap_normal(mut self, cap_normal: CapNormal) -> Self {
        self.cap_normal = cap_normal;
        self
    }

    /// What is capped while sliding.
    pub fn sliding(&self) -> Sliding {
        self.sliding
    }

    /// The normal force of the Coulomb limit.
    pub fn cap_normal(&self) -> CapNormal {
        self.cap_normal
    }

    /// The same law with another convention for the dashpot mass against fixed bodies.
    pub fn with_fixed_partner_mass(mut self, convention: FixedPartnerMass) -> Self {
        self.fixed_partner_mass = convention;
        self
    }

    /// Shear stiffness k_s (N/m).
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// Friction coefficient μ.
    pub fn friction(&self) -> f64 {
        self.friction
    }

    /// Shear damping ratio β_s.
    pub fn damping_ratio(&self) -> f64 {
        self.damping_ratio
    }

    /// Whether the shear dashpot acts while sliding (in full, or inside the cap).
    pub fn dashpot_while_sliding(&self) -> bool {
        self.sliding != Sliding::NoDashpot
    }
}

impl TangentialModel for LinearTangential {
    type State = DVec3;
    /// The shear dashpot coefficient c_s = 2 β_s √(m_c k_s) (N s/m).
    type Coefficients = f64;
    const NAME: &'static str = "linear";

    #[inline(always)]
    fn coefficients(&self, masses: PairMasses) -> f64 {
        let mass = self.fixed_partner_mass.dashpot_mass_of(masses);
        2.0 * self.damping_ratio * (mass * self.stiffness).sqrt()
    }

    fn friction(&self) -> Option<f64> {
        Some(self.friction)
    }

    #[inline(always)]
    fn force_with(
        &self,
        kin: &Kinematics,
        damping: &f64,
        normal: &NormalForce,
        state: &mut DVec3,
        dt: f64,
    ) -> TangentialForce {
        SpringSlider {
            stiffness: self.stiffness,
            damping: *damping,
            limit: self.friction * self.cap_normal.of(normal),
            sliding: self.sliding,
        }
        .step(state, kin, kin.tangential_velocity, dt)
        .into()
    }

    #[inline]
    fn stored_energy(&self, _kin: &Kinematics, _normal: &NormalForce, state: &DVec3) -> f64 {
        0.5 * self.stiffness * state.length_squared()
    }

    fn modes_at(&self, kin: &Kinematics) -> (f64, f64) {
        let mass = self.fixed_partner_mass.dashpot_mass(kin);
        (
            self.stiffness,
            2.0 * self.damping_ratio * (mass * self.stiffness).sqrt(),
        )
    }
}

/// Mindlin's no-slip tangential stiffness k_t = 8 G* a, a = √(R* δ), with a Coulomb cap
/// μ F_n(spring) and a dashpot c_t = 2 β_t √(m* k_t) (Mindlin 1949; the usual Hertz–Mindlin DEM law,
/// Di Renzo & Di Maio 2004).
///
/// The history is the shear displacement, so the force follows k_t as the contact radius changes and
/// no energy is created on unloading.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MindlinTangential {
    effective_shear_modulus: f64,
    friction: f64,
    damping_ratio: f64,
    sliding: Sliding,
    cap_normal: CapNormal,
}

impl MindlinTangential {
    /// G* (Pa, > 0), friction μ (≥ 0), damping ratio β_t (≥ 0), dashpot while sliding.
    pub fn new(
        effective_shear_modulus: f64,
        friction: f64,
        damping_ratio: f64,
        dashpot_while_sliding: bool,
    ) -> Result<Self> {
        check_tangential(friction, damping_ratio)?;
        Ok(Self {
            effective_shear_modulus: positive("effective shear modulus", effective_shear_modulus)?,
            friction,
            damping_ratio,
            sliding: Sliding::from_dashpot_flag(dashpot_while_sliding),
            cap_normal: CapNormal::Spring,
        })
    }

    /// The same law with another convention for what is capped while sliding.
    pub fn with_sliding(mut self, sliding: Sliding) -> Self {
        self.sliding = sliding;
        self
    }

    /// The same law with another normal force in the Coulomb limit.
    pub fn with_cap_normal(mut self, cap_normal: CapNormal) -> Self {
        self.cap_normal = cap_normal;
        self
    }

    /// What is capped while sliding.
    pub fn sliding(&self) -> Sliding {
        self.sliding
    }

    /// The normal force of the Coulomb limit.
    pub fn cap_normal(&self) -> CapNormal {
        self.cap_normal
    }

    /// Effective shear modulus G* (Pa).
    pub fn effective_shear_modulus(&self) -> f64 {
        self.effective_shear_modulus
    }

    /// Friction coefficient μ.
    pub fn friction(&self) -> f64 {
        self.friction
    }

    /// Tangential stiffness 8 G* √(R* δ) at a contact (N/m).
    #[inline(always)]
    pub fn stiffness(&self, kin: &Kinematics) -> f64 {
        8.0 * self.effective_shear_modulus * (kin.effective_radius * kin.overlap).sqrt()
    }
}

impl TangentialModel for MindlinTangential {
    type State = DVec3;
    /// None: the stiffness, and with it the dashpot, follow the overlap.
    type Coefficients = ();
    const NAME: &'static str = "mindlin";

    #[inline(always)]
    fn coefficients(&self, _: PairMasses) {}

    fn friction(&self) -> Option<f64> {
        Some(self.friction)
    }

    #[inline]
    fn force_with(
        &self,
        kin: &Kinematics,
        _: &(),
        normal: &NormalForce,
        state: &mut DVec3,
        dt: f64,
    ) -> TangentialForce {
        let stiffness = self.stiffness(kin);
        let damping = 2.0 * self.damping_ratio * (kin.effective_mass * stiffness).sqrt();
        SpringSlider {
            stiffness,
            damping,
            limit: self.friction * self.cap_normal.of(normal),
            sliding: self.sliding,
        }
        .step(state, kin, kin.tangential_velocity, dt)
        .into()
    }

    #[inline]
    fn modes_at(&self, kin: &Kinematics) -> (f64, f64) {
        let stiffness = self.stiffness(kin);
        (
            stiffness,
            2.0 * self.damping_ratio * (kin.effective_mass * stiffness).sqrt(),
        )
    }

    fn stored_energy(&self, kin: &Kinematics, _normal: &NormalForce, state: &DVec3) -> f64 {
        0.5 * self.stiffness(kin) * state.length_squared()
    }
}
