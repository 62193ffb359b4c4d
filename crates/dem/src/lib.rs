//! A discrete-element engine for a few mobile spheres on a fixed bed of any size — the
//! paper's PFC3D runs, and single-impact benchmarks, at the cost of the contacts that exist.
//!
//! Mobile bodies are structure-of-arrays; the fixed bed sits in a static grid queried through
//! per-body Verlet candidate lists (a step does not grow with the bed); mobile–mobile pairs come
//! from a dynamic grid with a Verlet skin; walls are planes or any parry3d shape. The contact law
//! is a type parameter, so it is inlined into the loop, and per-contact history exists only for
//! laws that have one. Velocity Verlet or symplectic Euler; the step is derived from (or checked
//! against) the stability limit of all six degrees of freedom, damping included. A run stops on
//! data-described conditions (reached λ, the crest, k pockets; fell back; at rest) and returns a
//! typed [`Outcome`] with the records asked for. Blow-ups (non-finite state, overlap beyond 10 %
//! of a radius, energy growing with no input) are errors naming the body, the time and the cause.
//! Many bodies run on rayon with results identical for any thread count (called from outside
//! rayon's pool, a step or run of many bodies goes to the global pool whole, not loop by loop).
//!
//! ```
//! use entrain_contact::{Law, LinearNormal, Tension};
//! use entrain_dem::{Engine, FixedSpheres, TimeStep};
//! use glam::DVec3;
//!
//! let law = Law::normal_only(LinearNormal::new(1e8, 0.5, Tension::Allowed)?);
//! let bed = FixedSpheres::new(vec![DVec3::ZERO], vec![0.004]);
//! // Half the stability limit, resolved once the scene is built (here: at `resolve`).
//! let step = TimeStep::Auto { safety: 0.5 };
//! let mut engine = Engine::new(law, bed, DVec3::new(0.0, 0.0, -9.81), step);
//! let grain = engine.add_sphere(DVec3::new(0.0, 0.0, 0.0081), 0.004, 7850.0);
//! let dt = engine.resolve()?;
//! assert!(dt > 1e-7 && dt < 1e-5);
//! engine.run_for(0.05)?;                      // drops 0.1 mm, bounces, settles
//! assert!((engine.position(grain).z - 0.008).abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

// The stages of a step, each with its state; `engine` holds them, `step` and `run` drive them.
mod bed_contacts;
mod bodies;
mod contacts;
pub mod control;
mod energy;
mod engine;
mod forcing;
mod friction;
mod integrate;
pub mod lanes;
mod pair_contacts;
mod parallel;
pub mod pour;
pub mod record;
mod run;
pub mod scenes;
mod step;
mod step_limit;
mod walls;

use entrain_base::Grid;
use glam::DVec3;

pub use control::{
    DEFAULT_SAFETY, Goal, Outcome, RunControl, Scheme, StepLimit, Stop, StopReason, TimeStep, Watch,
};
pub use energy::{EnergyAccount, EnergyMode};
pub use engine::Engine;
pub use forcing::ExternalForce;
pub use friction::{ABOVE_ONE_SLACK, FrictionUse};
pub use record::{ContactEvent, EnergySample, Partner, Recorders, Records, TrajectorySample};
pub use walls::Wall;

/// Why a run stopped with an error, or refused to start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DemError {
    /// The state became non-finite, a contact overlap exceeded its limit, or energy grew with
    /// nothing putting it in: the step is too large.
    #[error("body {body} went unstable at t = {time:e} s: {what} (time step {dt:e} s)")]
    Unstable {
        /// The body.
        body: usize,
        /// When (s).
        time: f64,
        /// What was seen.
        what: &'static str,
        /// The step in use (s).
        dt: f64,
    },
    /// A set time step above the stability limit.
    #[error(
        "time step {dt:e} s is above the stability limit {limit:e} s (set by the {mode} mode of \
         body {body} with {contacts} contacts); use a step ≤ {limit:e} s, `TimeStep::Auto`, or \
         `TimeStep::Unchecked` to run it anyway"
    )]
    StepAboveLimit {
        /// The step asked for (s).
        dt: f64,
        /// The limit (s).
        limit: f64,
        /// The body that sets it.
        body: usize,
        /// The mode that sets it.
        mode: &'static str,
        /// Contacts of that body counted.
        contacts: usize,
    },
    /// A parameter out of its range.
    #[error("{field} = {value} is out of range: {valid}")]
    BadInput {
        /// The parameter.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        valid: &'static str,
    },
    /// A contact law refused a pair (both fixed, coincident centres).
    #[error(transparent)]
    Contact(#[from] entrain_contact::ContactError),
}

/// The fixed spheres of a bed: centres and radii, never integrated, never paired with each other.
#[derive(Debug, Clone)]
pub struct FixedSpheres {
    centres: Vec<DVec3>,
    radii: Vec<f64>,
    max_radius: f64,
    grid: Grid,
}

impl FixedSpheres {
    /// The bed from centres (m) and radii (m), binned once in a static grid.
    pub fn new(centres: Vec<DVec3>, radii: Vec<f64>) -> Self {
        let max_radius = radii.iter().fold(0.0_f64, |m, &r| m.max(r));
        let grid = Grid::from_points(&centres, 2.0 * max_radius.max(f64::MIN_POSITIVE));
        Self {
            centres,
            radii,
            max_radius,
            grid,
        }
    }

    /// The fixed spheres of a built bed.
    pub fn from_bed(bed: &entrain_bed::Bed) -> Self {
        Self::new(bed.fixed.centres().to_vec(), bed.fixed.radii().to_vec())
    }

    /// The centres (m).
    pub fn centres(&self) -> &[DVec3] {
        &self.centres
    }

    /// The radii (m).
    pub fn radii(&self) -> &[f64] {
        &self.radii
    }

    /// Number of fixed spheres.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Heap bytes per fixed sphere, the grid included.
    pub fn bytes_per_sphere(&self) -> f64 {
        let data = 8 * (3 * self.centres.capacity() + self.radii.capacity());
        (data + self.grid.heap_bytes()) as f64 / self.centres.len().max(1) as f64
    }
}
