//! A contact law as a compile-time composition of a normal, a tangential and a rolling model.

use glam::DVec3;

use crate::kinematics::{Kinematics, PairMasses};
use crate::normal::{HertzNormal, LinearNormal, NormalForce, NormalModel};
use crate::rolling::{EpsdRolling, NoRolling, RollingModel};
use crate::tangential::{LinearTangential, MindlinTangential, NoFriction, TangentialModel};

/// Energy removed from one contact in one step, by mechanism (J).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dissipation {
    /// Normal dashpot.
    pub normal_damping: f64,
    /// Shear dashpot.
    pub tangential_damping: f64,
    /// Coulomb slip.
    pub friction: f64,
    /// Plastic rolling (moment at its limit).
    pub rolling_slip: f64,
    /// Rolling dashpot.
    pub rolling_damping: f64,
}

impl Dissipation {
    /// Sum over mechanisms (J).
    #[inline]
    pub fn total(&self) -> f64 {
        self.viscous() + self.slip()
    }

    /// The dashpots' share: power × dt, first order in dt.
    #[inline]
    pub fn viscous(&self) -> f64 {
        self.normal_damping + self.tangential_damping + self.rolling_damping
    }

    /// The sliders' share (Coulomb slip and plastic rolling): exact for the step's displacement.
    #[inline]
    pub fn slip(&self) -> f64 {
        self.friction + self.rolling_slip
    }
}

impl std::ops::AddAssign for Dissipation {
    fn add_assign(&mut self, rhs: Self) {
        self.normal_damping += rhs.normal_damping;
        self.tangential_damping += rhs.tangential_damping;
        self.friction += rhs.friction;
        self.rolling_slip += rhs.rolling_slip;
        self.rolling_damping += rhs.rolling_damping;
    }
}

/// Forces and torques of one contact in one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactOutput {
    /// Total force on body 1 (N); body 2 receives `−force`.
    pub force: DVec3,
    /// Torque on body 1 about its centre (N m).
    pub torque1: DVec3,
    /// Torque on body 2 about its centre (N m); zero against a plane.
    pub torque2: DVec3,
    /// The normal law's output (total and elastic normal force, stiffness).
    pub normal: NormalForce,
    /// The tangential force on body 1 (N), dashpot included: `force` less the normal part.
    pub tangential: DVec3,
    /// Whether the Coulomb slider slips.
    pub sliding: bool,
    /// Whether rolling resistance is fully mobilised.
    pub rolling_at_limit: bool,
    /// Energy dissipated in this step, estimated as dashpot power × dt at the given velocities
    /// (first order in dt); slip and plastic rolling are exact for the displacement of the step.
    pub dissipation: Dissipation,
    /// The dashpots' part of `force` (N). An engine that integrates the work of these forces with
    /// its own scheme (e.g. the trapezoid rule of velocity Verlet) closes its energy balance to
    /// second order, which the per-step estimate above cannot.
    pub viscous_force: DVec3,
    /// The dashpots' part of `torque1` (N m).
    pub viscous_torque1: DVec3,
    /// The dashpots' part of `torque2` (N m).
    pub viscous_torque2: DVec3,
}

/// The stiffness and viscous coefficient of each axis of one contact, for a time-step estimate.
///
/// Translation sees the normal and tangential springs; rotation sees the tangential spring at
/// the branch arm and the rolling spring. An engine sums these over a body's contacts and takes
/// the most restrictive mode (see `entrain-dem`'s time-step limit).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepModes {
    /// Normal tangent stiffness (N/m).
    pub normal_stiffness: f64,
    /// Normal dashpot coefficient (N s/m).
    pub normal_damping: f64,
    /// Tangential spring stiffness (N/m); 0 without friction.
    pub tangential_stiffness: f64,
    /// Tangential dashpot coefficient (N s/m).
    pub tangential_damping: f64,
    /// Rolling spring stiffness (N m/rad); 0 without rolling resistance.
    pub rolling_stiffness: f64,
    /// Rolling dashpot coefficient (N m s/rad).
    pub rolling_damping: f64,
}

/// Anything that turns contact kinematics and per-contact history into forces.
///
/// Engines are generic over this trait, so the law is fixed once per run and inlined into the
/// step loop.
pub trait ContactLaw: Clone + std::fmt::Debug + Send + Sync + 'static {
    /// Per-contact history; zero-sized when no axis keeps one.
    type State: Copy + Default + std::fmt::Debug + PartialEq + Send + Sync + 'static;
    /// Whether any axis keeps history, so engines can skip the bookkeeping for memoryless laws.
    const HAS_HISTORY: bool = std::mem::size_of::<Self::State>() != 0;
    /// Coefficients that depend only on the pair's masses (the linear laws' dashpot
    /// coefficients, a square root each): an engine works them out once for all contacts of one
    /// kind — a body against the fixed bed — with [`ContactLaw::coefficients`] and evaluates each
    /// contact with [`ContactLaw::evaluate_with`], to the same numbers as [`ContactLaw::evaluate`].
    type Coefficients: Copy + std::fmt::Debug + Send + Sync + 'static;
    /// A name for messages and reports, e.g. `linear+linear+none`.
    fn name(&self) -> String;
    /// The coefficients of a pair with these masses.
    fn coefficients(&self, masses: PairMasses) -> Self::Coefficients;
    /// Evaluates the contact for a step of length `dt` (s) with the coefficients of its
    /// [`PairMasses`], updating `state`.
    fn evaluate_with(
        &self,
        kin: &Kinematics,
        coefficients: &Self::Coefficients,
        state: &mut Self::State,
        dt: f64,
    ) -> ContactOutput;
    /// Evaluates the contact for a step of length `dt` (s), updating `state`.
    #[inline(always)]
    fn evaluate(&self, kin: &Kinematics, state: &mut Self::State, dt: f64) -> ContactOutput {
        let c = self.coefficients(PairMasses::of(kin));
        self.evaluate_with(kin, &c, state, dt)
    }
    /// The friction coefficient μ of the Coulomb limit; `None` for a frictionless law.
    fn friction(&self) -> Option<f64>;
    /// Elastic energy stored in the contact (J).
    fn stored_energy(&self, kin: &Kinematics, state: &Self::State) -> f64;
    /// Normal tangent stiffness at an overlap (N/m), for time-step estimates.
    fn normal_stiffness(&self, effective_radius: f64, overlap: f64) -> f64;
    /// Stiffness and damping of every axis at this contact, for time-step estimates. The default
    /// knows only the normal stiffness; a law with dashpots or a tangential spring should say more.
    fn step_modes(&self, kin: &Kinematics) -> StepModes {
        StepModes {
            normal_stiffness: self.normal_stiffness(kin.effective_radius, kin.overlap),
            ..StepModes::default()
        }
    }
}

/// The composition of a normal model `N`, a tangential model `T` and a rolling model `R`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Law<N, T = NoFriction, R = NoRolling> {
    /// Normal model.
    pub normal: N,
    /// Tangential model.
    pub tangential: T,
    /// Rolling model.
    pub rolling: R,
}

impl<N, T, R> Law<N, T, R> {
    /// Composes the three axes.
    pub fn new(normal: N, tangential: T, rolling: R) -> Self {
        Self {
            normal,
            tangential,
            rolling,
        }
    }
}

impl<N: NormalModel> Law<N, NoFriction, NoRolling> {
    /// A law with only a normal model.
    pub fn normal_only(normal: N) -> Self {
        Self::new(normal, NoFriction, NoRolling)
    }
}

impl<N: NormalModel, T: TangentialModel, R: RollingModel> ContactLaw for Law<N, T, R> {
    type State = (N::State, T::State, R::State);
    type Coefficients = (N::Coefficients, T::Coefficients);

    fn name(&self) -> String {
        format!("{}+{}+{}", N::NAME, T::NAME, R::NAME)
    }

    #[inline(always)]
    fn coefficients(&self, masses: PairMasses) -> Self::Coefficients {
        (
            self.normal.coefficients(masses),
            self.tangential.coefficients(masses),
        )
    }

    fn friction(&self) -> Option<f64> {
        self.tangential.friction()
    }

    #[inline(always)]
    fn evaluate_with(
        &self,
        kin: &Kinematics,
        coefficients: &Self::Coefficients,
        state: &mut Self::State,
        dt: f64,
    ) -> ContactOutput {
        let normal = self
            .normal
            .force_with(kin, &coefficients.0, &mut state.0, dt);
        let mut out = ContactOutput {
            force: normal.magnitude * kin.normal,
            viscous_force: (normal.magnitude - normal.elastic) * kin.normal,
            normal,
            ..ContactOutput::default()
        };
        out.dissipation.normal_damping = normal.dissipated;
        // The normal force acts along the branch vectors, so it has no torque; only the axes that
        // are on add any, and the "off" axes compile to nothing.
        if T::ACTIVE {
            let t = self
                .tangential
                .force_with(kin, &coefficients.1, &normal, &mut state.1, dt);
            out.force += t.force;
            out.tangential = t.force;
            out.torque1 = kin.branch1.cross(t.force);
            out.torque2 = kin.branch2.cross(-t.force);
            out.sliding = t.sliding;
            out.dissipation.friction = t.friction_dissipated;
            out.dissipation.tangential_damping = t.damping_dissipated;
            out.viscous_force += t.viscous;
            out.viscous_torque1 = kin.branch1.cross(t.viscous);
            out.viscous_torque2 = kin.branch2.cross(-t.viscous);
        }
        if R::ACTIVE {
            let r = self.rolling.torque(kin, &normal, &mut state.2, dt);
            out.torque1 += r.torque;
            out.torque2 -= r.torque;
            out.rolling_at_limit = r.at_limit;
            out.dissipation.rolling_slip = r.slip_dissipated;
            out.dissipation.rolling_damping = r.damping_dissipated;
            out.viscous_torque1 += r.viscous;
            out.viscous_torque2 -= r.viscous;
        }
        out
    }

    fn stored_energy(&self, kin: &Kinematics, state: &Self::State) -> f64 {
        let mut normal_state = state.0;
        let normal = self.normal.force(kin, &mut normal_state, 0.0);
        self.normal.stored_energy(kin, &state.0)
            + self.tangential.stored_energy(kin, &normal, &state.1)
            + self.rolling.stored_energy(kin, &normal, &state.2)
    }

    fn normal_stiffness(&self, effective_radius: f64, overlap: f64) -> f64 {
        self.normal.stiffness_at(effective_radius, overlap)
    }

    fn step_modes(&self, kin: &Kinematics) -> StepModes {
        let normal_stiffness = self.normal.stiffness_at(kin.effective_radius, kin.overlap);
        let (tangential_stiffness, tangential_damping) = self.tangential.modes_at(kin);
        let (rolling_stiffness, rolling_damping) = self.rolling.modes_at(kin, normal_stiffness);
        StepModes {
            normal_stiffness,
            normal_damping: self.normal.damping_at(kin),
            tangential_stiffness,
            tangential_damping,
            rolling_stiffness,
            rolling_damping,
        }
    }
}

/// Linear spring–dashpot, no friction: no history, no tangential code.
pub type LinearFrictionless = Law<LinearNormal, NoFriction, NoRolling>;
/// PFC3D's linear model: linear normal, Coulomb-capped linear shear spring.
pub type LinearCoulomb = Law<LinearNormal, LinearTangential, NoRolling>;
/// PFC3D's linear model with EPSD rolling resistance.
pub type LinearCoulombEpsd = Law<LinearNormal, LinearTangential, EpsdRolling>;
/// Hertz normal law alone (elastic impacts, Chung & Ooi tests 1–3).
pub type HertzFrictionless = Law<HertzNormal, NoFriction, NoRolling>;
/// Hertz–Mindlin with Coulomb cap.
pub type HertzMindlin = Law<HertzNormal, MindlinTangential, NoRolling>;
/// Hertz–Mindlin with EPSD rolling resistance.
pub type HertzMindlinEpsd = Law<HertzNormal, MindlinTangential, EpsdRolling>;
