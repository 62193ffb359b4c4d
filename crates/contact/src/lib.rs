//! Contact force laws for discrete-element (DEM) simulation of spheres, usable on their own.
//!
//! A law is a compile-time composition [`Law<N, T, R>`] of a normal model ([`LinearNormal`],
//! [`HertzNormal`]), a tangential model ([`NoFriction`], [`LinearTangential`],
//! [`MindlinTangential`]) and a rolling model ([`NoRolling`], [`EpsdRolling`]). "Off" axes are
//! zero-sized with state `()`, so a frictionless linear law stores no history and runs no
//! tangential code. An engine is generic over [`ContactLaw`]; a [`LawSpec`] read from a file is
//! turned into one concrete law, once, by [`LawSpec::build`].
//!
//! Everything is SI and `f64`. Conventions (normal direction, contact point, signs) are in
//! [`kinematics`]; formulas and references in `docs/contact.md` of the repository.
//!
//! ```
//! use entrain_contact::{Body, ContactLaw, Kinematics, LinearCoulomb, LinearNormal,
//!                       LinearTangential, Law, NoRolling, Tension};
//! use glam::DVec3;
//!
//! // The paper's Table 1 contact: k_n = k_s = 1e8 N/m, β = 0.5, μ = 0.5.
//! let law: LinearCoulomb = Law::new(
//!     LinearNormal::new(1e8, 0.5, Tension::Allowed)?,
//!     LinearTangential::new(1e8, 0.5, 0.5, true)?,
//!     NoRolling,
//! );
//! let grain = Body::mobile(DVec3::new(0.0, 0.0, 0.00799), DVec3::new(0.1, 0.0, -0.2),
//!                          DVec3::ZERO, 0.004, 2.1e-3)?;
//! let bed = Body::fixed(DVec3::ZERO, 0.004)?;
//! let kin = Kinematics::sphere_sphere(&grain, &bed)?.expect("they overlap by 10 µm");
//! let mut history = <LinearCoulomb as ContactLaw>::State::default();
//! let out = law.evaluate(&kin, &mut history, 1e-6);
//! assert!(out.force.z > 0.0);                        // pushes the grain up
//! assert!((out.normal.elastic - 1e8 * 1e-5).abs() < 1e-6);
//! # Ok::<(), entrain_contact::ContactError>(())
//! ```

pub mod error;
pub mod impact;
pub mod kinematics;
pub mod law;
pub mod normal;
pub mod params;
pub mod rolling;
pub mod spec;
pub mod tangential;
mod tension;

pub use error::{ContactError, Result};
pub use kinematics::{Body, Kinematics, PairMasses, Plane, Probe, Touch};
pub use law::{
    ContactLaw, ContactOutput, Dissipation, HertzFrictionless, HertzMindlin, HertzMindlinEpsd, Law,
    LinearCoulomb, LinearCoulombEpsd, LinearFrictionless, StepModes,
};
pub use normal::{
    FixedPartnerMass, HertzDamping, HertzNormal, LinearDamping, LinearNormal, NormalForce,
    NormalModel, Tension,
};
pub use params::Elastic;
pub use rolling::{EpsdRolling, NoRolling, RollingModel, RollingTorque};
pub use spec::{LawSpec, LawVisitor, NormalSpec, RollingSpec, TangentialSpec};
pub use tangential::{
    CapNormal, LinearTangential, MindlinTangential, NoFriction, Sliding, TangentialForce,
    TangentialModel, rotate_history,
};

pub use glam;
