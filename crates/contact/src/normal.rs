//! Normal force laws: the linear spring–dashpot and Hertz with viscoelastic damping.

use crate::error::{Result, non_negative, positive};
use crate::kinematics::{Kinematics, PairMasses};
use crate::params;
pub use crate::tension::Tension;

/// What a normal law hands to the tangential and rolling laws, and to the engine.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NormalForce {
    /// Total normal force on body 1 along `n` (N); positive pushes the bodies apart.
    pub magnitude: f64,
    /// Spring (elastic) part alone (N), never negative; Coulomb and rolling limits scale with it.
    pub elastic: f64,
    /// Tangent stiffness dF/dδ at this overlap (N/m).
    pub stiffness: f64,
    /// Energy taken out by the normal dashpot in this step (J).
    pub dissipated: f64,
}

/// A normal contact law.
pub trait NormalModel: Clone + std::fmt::Debug + Send + Sync + 'static {
    /// Per-contact state kept between steps; `()` when the law has none.
    type State: Copy + Default + std::fmt::Debug + PartialEq + Send + Sync + 'static;
    /// Coefficients that depend only on the pair's masses (a dashpot coefficient), computed once
    /// for many contacts of one kind; `()` when there are none.
    type Coefficients: Copy + std::fmt::Debug + Send + Sync + 'static;
    /// Short name used in messages and specs.
    const NAME: &'static str;
    /// The coefficients of a pair with these masses.
    fn coefficients(&self, masses: PairMasses) -> Self::Coefficients;
    /// Normal force for this step with the pair's coefficients (those of its
    /// [`PairMasses`]); `dt` is the step over which the dissipation is counted.
    fn force_with(
        &self,
        kin: &Kinematics,
        coefficients: &Self::Coefficients,
        state: &mut Self::State,
        dt: f64,
    ) -> NormalForce;
    /// Normal force for this step; `dt` is the step over which the dissipation is counted.
    #[inline(always)]
    fn force(&self, kin: &Kinematics, state: &mut Self::State, dt: f64) -> NormalForce {
        let c = self.coefficients(PairMasses::of(kin));
        self.force_with(kin, &c, state, dt)
    }
    /// Elastic energy stored in the contact (J).
    fn stored_energy(&self, kin: &Kinematics, state: &Self::State) -> f64;
    /// Tangent stiffness at an overlap, for time-step estimates (N/m).
    fn stiffness_at(&self, effective_radius: f64, overlap: f64) -> f64;
    /// Dashpot coefficient at this contact (N s/m), for time-step estimates; 0 when undamped.
    fn damping_at(&self, _kin: &Kinematics) -> f64 {
        0.0
    }
}

/// Which mass sets the dashpot against a fixed partner (physics notes §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum FixedPartnerMass {
    /// The mobile body's own mass, the limit of m1 m2/(m1 + m2) (LAMMPS' choice for frozen atoms).
    #[default]
    Mobile,
    /// Half the mobile body's mass, as if the partner were an equal free body.
    Half,
}

impl FixedPartnerMass {
    /// The mass that sets the critical damping of this contact (kg).
    #[inline(always)]
    pub fn dashpot_mass(self, kin: &Kinematics) -> f64 {
        self.dashpot_mass_of(PairMasses::of(kin))
    }

    /// The mass that sets the critical damping of a pair with these masses (kg).
    #[inline(always)]
    pub fn dashpot_mass_of(self, masses: PairMasses) -> f64 {
        match self {
            Self::Half if masses.partner_fixed => 0.5 * masses.effective_mass,
            _ => masses.effective_mass,
        }
    }
}

/// How the normal dashpot of a linear law is given.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum LinearDamping {
    /// Critical damping ratio β ≥ 0 (c = 2 β √(m k)).
    CriticalRatio(f64),
    /// Coefficient of restitution e in (0, 1]; converted to β for the chosen tension mode.
    Restitution(f64),
}

/// Linear spring–dashpot: F = k δ + c δ', c = 2 β √(m_c k) (PFC3D linear model; physics notes §4).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LinearNormal {
    stiffness: f64,
    damping_ratio: f64,
    tension: Tension,
    fixed_partner_mass: FixedPartnerMass,
}

impl LinearNormal {
    /// Stiffness k (N/m, > 0) and critical damping ratio β (≥ 0).
    pub fn new(stiffness: f64, damping_ratio: f64, tension: Tension) -> Result<Self> {
        Ok(Self {
            stiffness: positive("normal stiffness", stiffness)?,
            damping_ratio: non_negative("normal damping ratio", damping_ratio)?,
            tension,
            fixed_partner_mass: FixedPartnerMass::default(),
        })
    }

    /// Stiffness k and a dashpot given as β or as restitution.
    pub fn with_damping(stiffness: f64, damping: LinearDamping, tension: Tension) -> Result<Self> {
        let ratio = match damping {
            LinearDamping::CriticalRatio(beta) => beta,
            LinearDamping::Restitution(e) => params::linear_damping_ratio(e, tension)?,
        };
        Self::new(stiffness, ratio, tension)
    }

    /// The law that gives contact time `t_c` (s) and restitution `e` for a contact of mass `m_c` (kg).
    pub fn from_contact_time(
        contact_time: f64,
        restitution: f64,
        contact_mass: f64,
        tension: Tension,
    ) -> Result<Self> {
        let (k, beta) =
            params::linear_from_contact_time(contact_time, restitution, contact_mass, tension)?;
        Self::new(k, beta, tension)
    }

    /// The same law with another convention for the dashpot mass against fixed bodies.
    pub fn with_fixed_partner_mass(mut self, convention: FixedPartnerMass) -> Self {
        self.fixed_partner_mass = convention;
        self
    }

    /// Spring stiffness k (N/m).
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// Critical damping ratio β.
    pub fn damping_ratio(&self) -> f64 {
        self.damping_ratio
    }

    /// Tension mode of the dashpot.
    pub fn tension(&self) -> Tension {
        self.tension
    }

    /// Convention for the dashpot mass against fixed bodies.
    pub fn fixed_partner_mass(&self) -> FixedPartnerMass {
        self.fixed_partner_mass
    }

    /// Dashpot coefficient c = 2 β √(m k) for a contact mass m (N s/m).
    pub fn damping_coefficient(&self, contact_mass: f64) -> f64 {
        2.0 * self.damping_ratio * (contact_mass * self.stiffness).sqrt()
    }

    /// Restitution of a head-on impact (closed form, β < 1).
    pub fn restitution(&self) -> Result<f64> {
        params::linear_restitution(self.damping_ratio, self.tension)
    }

    /// Duration of a head-on impact for contact mass m (s, closed form, β < 1).
    pub fn contact_time(&self, contact_mass: f64) -> Result<f64> {
        params::linear_contact_time(
            self.stiffness,
            self.damping_ratio,
            contact_mass,
            self.tension,
        )
    }
}

/// Total normal force from elastic and dashpot parts, honouring the tension mode; returns
/// `(total, dissipated)`.
#[inline(always)]
fn combine(elastic: f64, damping: f64, rate: f64, tension: Tension, dt: f64) -> (f64, f64) {
    let mut total = elastic + damping;
    if tension == Tension::CutOff && total < 0.0 {
        total = 0.0;
    }
    // Power of the dashpot's actual share of the force, times the step.
    (total, (total - elastic) * rate * dt)
}

impl NormalModel for LinearNormal {
    type State = ();
    /// The dashpot coefficient c = 2 β √(m_c k) (N s/m).
    type Coefficients = f64;
    const NAME: &'static str = "linear";

    #[inline(always)]
    fn coefficients(&self, masses: PairMasses) -> f64 {
        self.damping_coefficient(self.fixed_partner_mass.dashpot_mass_of(masses))
    }

    #[inline(always)]
    fn force_with(&self, kin: &Kinematics, c: &f64, _state: &mut (), dt: f64) -> NormalForce {
        let elastic = self.stiffness * kin.overlap;
        let c = *c;
        let (magnitude, dissipated) = combine(
            elastic,
            c * kin.overlap_rate,
            kin.overlap_rate,
            self.tension,
            dt,
        );
        NormalForce {
            magnitude,
            elastic,
            stiffness: self.stiffness,
            dissipated,
        }
    }

    #[inline]
    fn stored_energy(&self, kin: &Kinematics, _state: &()) -> f64 {
        0.5 * self.stiffness * kin.overlap * kin.overlap
    }

    fn stiffness_at(&self, _effective_radius: f64, _overlap: f64) -> f64 {
        self.stiffness
    }

    fn damping_at(&self, kin: &Kinematics) -> f64 {
        self.damping_coefficient(self.fixed_partner_mass.dashpot_mass(kin))
    }
}

/// How the dashpot of a Hertz law is given.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum HertzDamping {
    /// Coefficient of restitution e in [0.05, 1], converted exactly (see [`params::hertz_damping_coefficient`]).
    Restitution(f64),
    /// Tsuji's dimensionless coefficient α ≥ 0 directly.
    Coefficient(f64),
}

/// Hertz elastic force F = (4/3) E* √R* δ^{3/2} with the viscoelastic dashpot of Tsuji, Tanaka &
/// Ishida (1992, Powder Technol. 71:239), F_d = α √(m* K) δ^{1/4} δ', K = (4/3) E* √R*.
///
/// With this form the restitution does not depend on the impact speed, and α(e) is found by solving
/// the dimensionless impact exactly (not by the linear-oscillator formula, which misses e by several
/// per cent).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HertzNormal {
    effective_modulus: f64,
    alpha: f64,
    tension: Tension,
}

impl HertzNormal {
    /// From the pair's effective modulus E* (Pa) and a damping specification.
    pub fn new(effective_modulus: f64, damping: HertzDamping, tension: Tension) -> Result<Self> {
        let alpha = match damping {
            HertzDamping::Coefficient(alpha) => non_negative("Hertz damping coefficient", alpha)?,
            HertzDamping::Restitution(e) => params::hertz_damping_coefficient(e, tension)?,
        };
        Ok(Self {
            effective_modulus: positive("effective modulus", effective_modulus)?,
            alpha,
            tension,
        })
    }

    /// From two materials' Young's moduli (Pa) and Poisson ratios.
    pub fn from_materials(
        a: params::Elastic,
        b: params::Elastic,
        damping: HertzDamping,
        tension: Tension,
    ) -> Result<Self> {
        Self::new(params::effective_modulus(a, b)?, damping, tension)
    }

    /// Effective modulus E* (Pa).
    pub fn effective_modulus(&self) -> f64 {
        self.effective_modulus
    }

    /// Tsuji damping coefficient α.
    pub fn damping_coefficient(&self) -> f64 {
        self.alpha
    }

    /// Tension mode of the dashpot.
    pub fn tension(&self) -> Tension {
        self.tension
    }

    /// Restitution of a head-on impact with this damping (speed-independent).
    pub fn restitution(&self) -> f64 {
        params::hertz_restitution(self.alpha, self.tension)
    }
}

impl NormalModel for HertzNormal {
    type State = ();
    /// None: the dashpot follows the overlap.
    type Coefficients = ();
    const NAME: &'static str = "hertz";

    #[inline(always)]
    fn coefficients(&self, _masses: PairMasses) {}

    #[inline(always)]
    fn force_with(&self, kin: &Kinematics, _: &(), _state: &mut (), dt: f64) -> NormalForce {
        let sqrt_rd = (kin.effective_radius * kin.overlap).sqrt();
        // K √δ = (4/3) E* √(R* δ): the secant stiffness, of which the tangent stiffness is 3/2.
        let secant = (4.0 / 3.0) * self.effective_modulus * sqrt_rd;
        let elastic = secant * kin.overlap;
        let c = self.alpha * (kin.effective_mass * secant).sqrt();
        let (magnitude, dissipated) = combine(
            elastic,
            c * kin.overlap_rate,
            kin.overlap_rate,
            self.tension,
            dt,
        );
        NormalForce {
            magnitude,
            elastic,
            stiffness: 1.5 * secant,
            dissipated,
        }
    }

    #[inline]
    fn stored_energy(&self, kin: &Kinematics, _state: &()) -> f64 {
        // U = (8/15) E* √R* δ^{5/2} = (2/5) F δ.
        let sqrt_rd = (kin.effective_radius * kin.overlap).sqrt();
        (8.0 / 15.0) * self.effective_modulus * sqrt_rd * kin.overlap * kin.overlap
    }

    fn stiffness_at(&self, effective_radius: f64, overlap: f64) -> f64 {
        2.0 * self.effective_modulus * (effective_radius * overlap.max(0.0)).sqrt()
    }

    fn damping_at(&self, kin: &Kinematics) -> f64 {
        let secant = (4.0 / 3.0)
            * self.effective_modulus
            * (kin.effective_radius * kin.overlap.max(0.0)).sqrt();
        self.alpha * (kin.effective_mass * secant).sqrt()
    }
}
