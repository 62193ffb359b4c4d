//! Law specifications as data (for RON scenario files), and the one place where a specification
//! becomes a concrete, monomorphised law.

use crate::error::{ContactError, Result};
use crate::law::{ContactLaw, Law};
use crate::normal::{
    FixedPartnerMass, HertzDamping, HertzNormal, LinearDamping, LinearNormal, Tension,
};
use crate::params::{self, Elastic};
#[cfg(feature = "serde")]
use crate::rolling::EPSD_STIFFNESS_FACTOR_3D;
use crate::rolling::{EpsdRolling, NoRolling};
use crate::tangential::{CapNormal, LinearTangential, MindlinTangential, NoFriction, Sliding};

/// The normal axis of a law specification.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub enum NormalSpec {
    /// Linear spring–dashpot.
    Linear {
        /// k_n (N/m), > 0.
        stiffness: f64,
        /// Dashpot as critical ratio or restitution.
        damping: LinearDamping,
        /// Whether the dashpot may pull (default: allowed).
        #[cfg_attr(feature = "serde", serde(default))]
        tension: Tension,
        /// Dashpot mass against fixed bodies (default: the mobile body's mass).
        #[cfg_attr(feature = "serde", serde(default))]
        fixed_partner_mass: FixedPartnerMass,
    },
    /// Hertz with Tsuji damping.
    Hertz {
        /// Material of body 1.
        material: Elastic,
        /// Material of body 2 (default: the same as body 1).
        #[cfg_attr(feature = "serde", serde(default))]
        partner: Option<Elastic>,
        /// Dashpot as restitution or Tsuji coefficient.
        damping: HertzDamping,
        /// Whether the dashpot may pull (default: allowed).
        #[cfg_attr(feature = "serde", serde(default))]
        tension: Tension,
    },
}

/// The tangential axis of a law specification.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub enum TangentialSpec {
    /// No friction.
    #[default]
    None,
    /// Linear shear spring with Coulomb cap.
    Linear {
        /// k_s (N/m), > 0.
        stiffness: f64,
        /// μ, ≥ 0.
        friction: f64,
        /// Shear dashpot critical ratio β_s, ≥ 0 (default 0).
        #[cfg_attr(feature = "serde", serde(default))]
        damping_ratio: f64,
        /// Whether the shear dashpot acts while sliding (default true): the older spelling of
        /// `sliding` (`false` is `NoDashpot`).
        #[cfg_attr(feature = "serde", serde(default = "yes"))]
        dashpot_while_sliding: bool,
        /// What the Coulomb limit caps while sliding: `FullDashpot` (PFC3D, the default),
        /// `NoDashpot` (LIGGGHTS, YADE) or `CapSum` (LAMMPS); default from
        /// `dashpot_while_sliding`.
        #[cfg_attr(
            feature = "serde",
            serde(default, skip_serializing_if = "Option::is_none")
        )]
        sliding: Option<Sliding>,
        /// The normal force of the Coulomb limit: `Spring` (the default) or `Total`.
        #[cfg_attr(feature = "serde", serde(default))]
        cap_normal: CapNormal,
        /// Dashpot mass against fixed bodies (default: the mobile body's mass).
        #[cfg_attr(feature = "serde", serde(default))]
        fixed_partner_mass: FixedPartnerMass,
    },
    /// Mindlin stiffness from the Hertz materials, with Coulomb cap.
    Mindlin {
        /// μ, ≥ 0.
        friction: f64,
        /// Dashpot critical ratio β_t, ≥ 0 (default 0).
        #[cfg_attr(feature = "serde", serde(default))]
        damping_ratio: f64,
        /// Whether the dashpot acts while sliding (default true): the older spelling of
        /// `sliding` (`false` is `NoDashpot`).
        #[cfg_attr(feature = "serde", serde(default = "yes"))]
        dashpot_while_sliding: bool,
        /// What the Coulomb limit caps while sliding (default from `dashpot_while_sliding`).
        #[cfg_attr(
            feature = "serde",
            serde(default, skip_serializing_if = "Option::is_none")
        )]
        sliding: Option<Sliding>,
        /// The normal force of the Coulomb limit (default `Spring`).
        #[cfg_attr(feature = "serde", serde(default))]
        cap_normal: CapNormal,
    },
}

/// The sliding convention of a spec: `sliding` when given, else the older flag; a `false` flag
/// with any `sliding` but `NoDashpot` is a contradiction.
fn sliding_of(dashpot_while_sliding: bool, sliding: Option<Sliding>) -> Result<Sliding> {
    match sliding {
        None => Ok(Sliding::from_dashpot_flag(dashpot_while_sliding)),
        Some(s) if dashpot_while_sliding || s == Sliding::NoDashpot => Ok(s),
        Some(s) => Err(ContactError::OutOfRange {
            parameter: "dashpot_while_sliding",
            value: 0.0,
            valid: match s {
                Sliding::CapSum => "true (or left out) with sliding: CapSum",
                _ => "true (or left out) with sliding: FullDashpot",
            },
        }),
    }
}

#[cfg(feature = "serde")]
fn yes() -> bool {
    true
}

#[cfg(feature = "serde")]
fn epsd_factor() -> f64 {
    EPSD_STIFFNESS_FACTOR_3D
}

/// The rolling axis of a law specification.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub enum RollingSpec {
    /// No rolling resistance.
    #[default]
    None,
    /// EPSD rolling resistance.
    Epsd {
        /// μ_r, ≥ 0.
        coefficient: f64,
        /// Prefactor of k_r (default 2.25).
        #[cfg_attr(feature = "serde", serde(default = "epsd_factor"))]
        stiffness_factor: f64,
        /// Viscous ratio η_r, ≥ 0 (default 0).
        #[cfg_attr(feature = "serde", serde(default))]
        damping_ratio: f64,
    },
}

/// A contact law as data: one choice per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct LawSpec {
    /// Normal model.
    pub normal: NormalSpec,
    /// Tangential model (default none).
    #[cfg_attr(feature = "serde", serde(default))]
    pub tangential: TangentialSpec,
    /// Rolling model (default none).
    #[cfg_attr(feature = "serde", serde(default))]
    pub rolling: RollingSpec,
}

/// Receives the concrete law a [`LawSpec`] names; its generic method is instantiated once per
/// named law, so the caller's step loop is monomorphised.
pub trait LawVisitor {
    /// What the visit produces.
    type Output;
    /// Called with the built law.
    fn visit<L: ContactLaw>(self, law: L) -> Self::Output;
}

/// The combinations that exist, as listed in error messages.
pub const OFFERED_LAWS: &str = "linear+none+none, linear+linear+none, linear+linear+epsd, \
     hertz+none+none, hertz+mindlin+none, hertz+mindlin+epsd";

impl NormalSpec {
    fn name(&self) -> &'static str {
        match self {
            Self::Linear { .. } => "linear",
            Self::Hertz { .. } => "hertz",
        }
    }
}

impl TangentialSpec {
    fn name(&self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Linear { .. } => "linear",
            Self::Mindlin { .. } => "mindlin",
        }
    }
}

impl RollingSpec {
    fn name(&self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Epsd { .. } => "epsd",
        }
    }
}

impl LawSpec {
    /// `normal+tangential+rolling`, the name [`ContactLaw::name`] gives the built law.
    pub fn name(&self) -> String {
        format!(
            "{}+{}+{}",
            self.normal.name(),
            self.tangential.name(),
            self.rolling.name()
        )
    }

    /// Validates every parameter and the combination, without building anything for a visitor.
    pub fn validate(&self) -> Result<()> {
        struct Nothing;
        impl LawVisitor for Nothing {
            type Output = ();
            fn visit<L: ContactLaw>(self, _: L) {}
        }
        self.build(Nothing)
    }

    /// Builds the named law and hands it to `visitor`.
    pub fn build<V: LawVisitor>(&self, visitor: V) -> Result<V::Output> {
        let rolling = match self.rolling {
            RollingSpec::None => None,
            RollingSpec::Epsd {
                coefficient,
                stiffness_factor,
                damping_ratio,
            } => Some(EpsdRolling::new(
                coefficient,
                stiffness_factor,
                damping_ratio,
            )?),
        };
        match (self.normal, self.tangential) {
            (
                NormalSpec::Linear {
                    stiffness,
                    damping,
                    tension,
                    fixed_partner_mass,
                },
                tangential @ (TangentialSpec::None | TangentialSpec::Linear { .. }),
            ) => {
                let normal = LinearNormal::with_damping(stiffness, damping, tension)?
                    .with_fixed_partner_mass(fixed_partner_mass);
                match (tangential, rolling) {
                    (TangentialSpec::None, None) => Ok(visitor.visit(Law::normal_only(normal))),
                    (
                        TangentialSpec::Linear {
                            stiffness,
                            friction,
                            damping_ratio,
                            dashpot_while_sliding,
                            sliding,
                            cap_normal,
                            fixed_partner_mass,
                        },
                        rolling,
                    ) => {
                        let t = LinearTangential::new(
                            stiffness,
                            friction,
                            damping_ratio,
                            dashpot_while_sliding,
                        )?
                        .with_sliding(sliding_of(dashpot_while_sliding, sliding)?)
                        .with_cap_normal(cap_normal)
                        .with_fixed_partner_mass(fixed_partner_mass);
                        Ok(match rolling {
                            None => visitor.visit(Law::new(normal, t, NoRolling)),
                            Some(r) => visitor.visit(Law::new(normal, t, r)),
                        })
                    }
                    _ => Err(self.unsupported()),
                }
            }
            (
                NormalSpec::Hertz {
                    material,
                    partner,
                    damping,
                    tension,
                },
                tangential @ (TangentialSpec::None | TangentialSpec::Mindlin { .. }),
            ) => {
                let partner = partner.unwrap_or(material);
                let normal = HertzNormal::from_materials(material, partner, damping, tension)?;
                match (tangential, rolling) {
                    (TangentialSpec::None, None) => {
                        Ok(visitor.visit(Law::new(normal, NoFriction, NoRolling)))
                    }
                    (
                        TangentialSpec::Mindlin {
                            friction,
                            damping_ratio,
                            dashpot_while_sliding,
                            sliding,
                            cap_normal,
                        },
                        rolling,
                    ) => {
                        let g = params::effective_shear_modulus(material, partner)?;
                        let t = MindlinTangential::new(
                            g,
                            friction,
                            damping_ratio,
                            dashpot_while_sliding,
                        )?
                        .with_sliding(sliding_of(dashpot_while_sliding, sliding)?)
                        .with_cap_normal(cap_normal);
                        Ok(match rolling {
                            None => visitor.visit(Law::new(normal, t, NoRolling)),
                            Some(r) => visitor.visit(Law::new(normal, t, r)),
                        })
                    }
                    _ => Err(self.unsupported()),
                }
            }
            _ => Err(self.unsupported()),
        }
    }

    fn unsupported(&self) -> ContactError {
        ContactError::UnsupportedCombination {
            normal: self.normal.name(),
            tangential: self.tangential.name(),
            rolling: self.rolling.name(),
            offered: OFFERED_LAWS,
        }
    }
}
