//! The rolling-pivot model of grain entrainment (M. Valyrakis, P. Diplas, C. L. Dancey, "On the
//! impulse criterion for entrainment of coarse grains in air"), the exact reference the DEM is
//! judged against.
//!
//! - [`geometry`]: from sphere centres and radii to the rolling motion out of a pocket (θ0, R, L,
//!   m_mod, the climb, the static threshold), for any radii, positions, flow direction and slope.
//! - [`closed_form`]: the paper's Eqs. 2–6 for every mobility λ, with named conventions.
//! - [`exact`]: the rolling equation integrated for any forcing; thresholds to 1e-9.
//! - [`reference`]: the rectangular pulse's thresholds by quadrature, an independent check.
//! - [`forcing`]: pulses of standard shapes and tabulated force records.
//! - [`impulse`]: impulse events of a force record (paper Eq. 1) and a seeded synthetic record.
//! - [`electromagnet`]: the electromagnet experiment's forward model and its fits (paper §3).
//! - [`stats`]: the Student-t distribution behind the fits' confidence intervals.
//!
//! ```
//! use entrain_pivot::{ClosedForm, Pivot, Pocket, Setting};
//!
//! // The paper's pocket: equal 8 mm spheres, steel grain (7850 kg/m³ assumed), flow along +x.
//! let pocket = Pocket::tetrahedral(0.008, 0.008)?;
//! let pivot = Pivot::from_pocket(&pocket, &Setting::horizontal(0.0, 7850.0)?)?;
//! assert!((pivot.theta0.tan() - 2.0 * 2f64.sqrt()).abs() < 1e-12);
//! let closed = ClosedForm::new(pivot);
//! let t = closed.duration(2.0 * pivot.weight, 1.0)?;     // F/W = 2, full entrainment
//! assert!(t > 0.0 && t < pivot.free_fall_time());
//! # Ok::<(), entrain_pivot::PivotError>(())
//! ```

pub mod closed_form;
pub mod electromagnet;
pub mod error;
pub mod exact;
pub mod forcing;
pub mod geometry;
pub mod impulse;
pub mod reference;
pub mod stats;

pub use closed_form::{
    ClimbFactor, ClosedForm, ClosedVsExact, Conventions, LeverArm, Normalized, force_levels,
};
pub use error::{PivotError, Result};
pub use exact::{
    End, Integrator, Options, Outcome, Sample, Span, State, critical_duration, critical_force,
    simulate, simulate_span, simulate_with_lift,
};
pub use forcing::{Forcing, Series, Shape};
pub use geometry::{MassModel, Pivot, Pivoting, Pocket, Setting, Sphere};

pub use glam;

// Impulse events (paper Eq. 1) and the electromagnet experiment (paper §3).
pub use electromagnet::{
    ConstantFit, Electromagnet, ForceFit, fit_constant, fit_constant_relative, fit_force,
};
pub use impulse::{Comparison, Criterion, ImpulseEvent, TurbulentRecord, impulse_events};
