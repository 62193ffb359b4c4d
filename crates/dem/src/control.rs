//! What a run is asked for, as data: the time step, the integrator, the stop conditions, the
//! grain to watch, and the typed outcome a run returns.

use entrain_pivot::Pivot;
use glam::DVec3;

use crate::{EnergyAccount, FrictionUse, Records};

/// The integration scheme, chosen per run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Scheme {
    /// Velocity Verlet (kick–drift–kick): second order, symplectic; the default.
    #[default]
    VelocityVerlet,
    /// Symplectic (semi-implicit) Euler: first order, one force evaluation per step like Verlet —
    /// the cheaper-per-accuracy comparison for the work–precision diagram.
    SymplecticEuler,
}

/// How the time step is set.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum TimeStep {
    /// `safety` (0 < safety ≤ 1) times the stability limit of [`crate::Engine::stability_limit`].
    Auto {
        /// Fraction of the limit.
        safety: f64,
    },
    /// This step (s); refused when above the stability limit.
    Fixed(f64),
    /// This step (s), not checked: for stress tests that look for the blow-up on purpose.
    Unchecked(f64),
}

impl Default for TimeStep {
    fn default() -> Self {
        TimeStep::Auto {
            safety: DEFAULT_SAFETY,
        }
    }
}

/// The default fraction of the stability limit.
pub const DEFAULT_SAFETY: f64 = 0.5;

/// The stability limit of a scene: the largest stable step and what sets it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLimit {
    /// The limit (s).
    pub dt: f64,
    /// The body whose mode sets it.
    pub body: usize,
    /// Which mode: "normal", "tangential (slip-spin)" or "rolling".
    pub mode: &'static str,
    /// Contacts of that body counted (current ones, or the assumed coordination).
    pub contacts: usize,
}

/// A response a run may be asked to reach.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Goal {
    /// Mobility λ (Eq. 6 of the paper, from the rise of the potential energy over the climb).
    Lambda(f64),
    /// The centre has passed the crest of the pivot (λ = 1 in the rolling model).
    Crest,
    /// The centre has gone past the midpoint towards the k-th pocket downstream.
    Pockets(usize),
    /// The centre has moved further than this from its rest point (m).
    LeftPocket(f64),
}

/// A condition that ends a run early.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Stop {
    /// The watched grain reached the goal.
    Reached(Goal),
    /// All forcing has ended and the watched grain, short of the crest, has turned back: its
    /// pivot angle fell [`Watch::fall_margin`] below its largest value, so its largest λ is
    /// final (nothing can lift it further).
    FallingBack,
    /// All forcing has ended and the watched grain's energy — its λ now plus its kinetic energy
    /// and the energy stored in its contacts, over the climb energy — is below the λ of every
    /// `Reached(Lambda)`/`Reached(Crest)` goal asked, by more than a margin (1e-5, or 20
    /// resting overlaps of height over the climb if larger: the crest of a compliant pocket is
    /// that much lower). With no input left and dissipation never negative it cannot get there.
    /// Judged from one step after the last pulse's end, whose last kick spans that step. A
    /// `Reached(Pockets(k))` goal needs the next crest (λ = 1): judged before the first crest,
    /// and after it too when [`Watch::level_chain`] says no later crest is lower.
    OutOfEnergy,
    /// Every mobile body's speed and spin stayed below the thresholds for `duration` (s), after
    /// all forcing ended.
    AtRest {
        /// Speed threshold (m/s).
        speed: f64,
        /// Spin threshold (rad/s).
        spin: f64,
        /// How long (s).
        duration: f64,
    },
}

/// The grain a run follows, with the geometry of its pocket.
#[derive(Debug, Clone, PartialEq)]
pub struct Watch {
    /// The mobile body.
    pub body: usize,
    /// Its centre at rest (m).
    pub rest: DVec3,
    /// A point on the pivot axis (m).
    pub axis_point: DVec3,
    /// The pivot axis (unit).
    pub axis: DVec3,
    /// Downstream, normal to the axis (unit).
    pub downstream: DVec3,
    /// Up, normal to the axis (unit).
    pub up: DVec3,
    /// The pivot angle of the crest (rad), measured as [`Pivot::theta0`].
    pub theta_crest: f64,
    /// Potential energy to climb from rest to the crest (J): λ = ΔU / this.
    pub climb_energy: f64,
    /// Horizontal flow direction (unit).
    pub flow: DVec3,
    /// Distances along the flow of the pockets downstream, nearest first (m).
    pub chain: Vec<f64>,
    /// How far (rad) the pivot angle must fall below its largest value before the grain counts
    /// as falling back; the engine raises it to 20 times the grain's resting overlap over the
    /// pivot radius, so contact vibrations never decide a run.
    pub fall_margin: f64,
    /// The pivot radius (m), distance from the axis to the centre at rest.
    pub pivot_radius: f64,
    /// Whether no crest downstream is lower (above the start pocket's rest) than the first, as
    /// on a flat layer of equal spheres whose first crest is an edge saddle: then
    /// [`Stop::OutOfEnergy`] also judges a grain that has crossed crests already. Set it only
    /// when true; default false.
    pub level_chain: bool,
}

impl Watch {
    /// Watches `body` in the pocket the rolling model describes, with the pocket chain's
    /// distances along `flow`.
    pub fn from_pivot(
        body: usize,
        pivot: &Pivot,
        rest: DVec3,
        flow: DVec3,
        chain: Vec<f64>,
    ) -> Self {
        Self {
            body,
            rest,
            axis_point: pivot.axis_point,
            axis: pivot.axis,
            downstream: pivot.downstream,
            up: pivot.up,
            theta_crest: pivot.theta_crest,
            climb_energy: pivot.climb_energy(),
            flow: flow.normalize_or_zero(),
            chain,
            fall_margin: 1e-6,
            pivot_radius: pivot.path_radius,
            level_chain: false,
        }
    }

    /// The pivot angle of a centre at `p` (rad).
    #[inline]
    pub fn theta(&self, p: DVec3) -> f64 {
        let (x, y) = self.plane(p);
        y.atan2(x)
    }

    /// The coordinates of a centre at `p` in the plane normal to the axis, upstream and up: the
    /// pivot angle is `atan2(y, x)`.
    #[inline]
    pub fn plane(&self, p: DVec3) -> (f64, f64) {
        let v = p - self.axis_point;
        let v = v - v.dot(self.axis) * self.axis;
        (-v.dot(self.downstream), v.dot(self.up))
    }

    /// Where along the flow each pocket of the chain starts to count (m): the midpoint from the
    /// one before, the start pocket at 0.
    pub fn midpoints(&self) -> Vec<f64> {
        let mut before = 0.0;
        self.chain
            .iter()
            .map(|&d| {
                let m = 0.5 * (before + d);
                before = d;
                m
            })
            .collect()
    }

    /// Mobility of a centre at `p` for a body of mass m (kg) under gravity g (m/s²).
    #[inline]
    pub fn lambda(&self, p: DVec3, mass: f64, gravity: DVec3) -> f64 {
        -mass * gravity.dot(p - self.rest) / self.climb_energy
    }

    /// Pockets passed at a displacement `s` along the flow (m): k once past the midpoint between
    /// pocket k − 1 and pocket k (the start pocket is at 0).
    pub fn pockets_at(&self, s: f64) -> usize {
        let mut before = 0.0;
        let mut k = 0;
        for &d in &self.chain {
            if s >= 0.5 * (before + d) {
                k += 1;
                before = d;
            } else {
                break;
            }
        }
        k
    }
}

/// What a run is asked to do.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunControl {
    /// The longest time the run may take (s).
    pub duration: f64,
    /// Conditions that end it early (any of them).
    pub stops: Vec<Stop>,
    /// The grain to follow (needed by the goals and `FallingBack`).
    pub watch: Option<Watch>,
    /// What to record.
    pub record: crate::Recorders,
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopReason {
    /// Its duration ran out.
    TimeLimit,
    /// The watched grain reached the goal.
    Reached(Goal),
    /// The watched grain fell back short of the crest after the forcing.
    FallingBack,
    /// The watched grain had too little energy left to reach its goal.
    OutOfEnergy,
    /// Everything came to rest.
    AtRest,
}

/// The typed result of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Why it ended.
    pub reason: StopReason,
    /// Simulated time at the end (s), counted from the start of the run.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// The time step (s).
    pub dt: f64,
    /// Largest λ of the watched grain (0 without a watch).
    pub lambda_max: f64,
    /// The watched grain's kinetic energy over its climb energy at the step that set
    /// `lambda_max`: what it still had at its highest point (0 without a watch). Near a
    /// threshold it goes to 0 from above, as `lambda_max` goes to the level from below: the two
    /// make a continuous margin for a threshold search.
    pub peak_reserve: f64,
    /// For a run stopped by [`Stop::OutOfEnergy`]: λ plus the kinetic and stored energy over the
    /// climb energy when it stopped, the most λ the grain could still reach.
    pub energy_left: Option<f64>,
    /// When the watched grain crossed the crest (s from the start), if it did.
    pub crest_time: Option<f64>,
    /// Pockets passed downstream (largest reached).
    pub pockets: usize,
    /// When it first left its pocket by more than the `LeftPocket` distance, if asked and it did.
    pub left_pocket_time: Option<f64>,
    /// Largest displacement of the watched grain along the flow (m).
    pub max_displacement: f64,
    /// The energy account at the end.
    pub energy: EnergyAccount,
    /// How far the tangential forces went past μ |F_n| in this run, while the friction is
    /// watched ([`crate::Engine::track_friction`]); `None` otherwise.
    pub friction: Option<FrictionUse>,
    /// What was recorded.
    pub records: Records,
    /// Wall-clock time of the run (s).
    pub wall_seconds: f64,
    /// Steps at which the watched grain was inside its calm region, where none of its tests can
    /// change what the run has noted, so they were not made (0 for
    /// [`crate::Engine::run_testing_every_step`]): what the shortcut saved.
    pub calm_steps: u64,
}

impl Outcome {
    /// Whether a goal was reached (judged from the whole run, not only the stop reason).
    pub fn reached(&self, goal: Goal) -> bool {
        match goal {
            Goal::Lambda(l) => self.lambda_max >= l || self.crest_time.is_some() && l <= 1.0,
            Goal::Crest => self.crest_time.is_some(),
            Goal::Pockets(k) => self.pockets >= k,
            Goal::LeftPocket(_) => self.left_pocket_time.is_some(),
        }
    }
}
