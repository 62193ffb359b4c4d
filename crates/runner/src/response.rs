//! One question, three models: "given this pulse, what happened?" The DEM scene
//! ([`crate::dem::DemScene`]), the exact rolling model ([`Exact`]) and the closed form
//! ([`Closed`]) all answer it through [`Response`]; the threshold search ([`crate::search`])
//! does not know which one it drives.

use entrain_dem::FrictionUse;
use entrain_pivot::exact::{self, Options};
use entrain_pivot::{ClosedForm, Pivot, Shape};

use crate::RunnerError;
use crate::level::{Answer, Engine, Level};
use crate::units::Pulse;

/// What is held fixed in a threshold search; the other quantity is searched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Given {
    /// The force (N): search the shortest duration.
    Force(f64),
    /// The duration (s): search the smallest force.
    Duration(f64),
}

impl Given {
    /// The pulse of the searched value `x` (s for a given force, N for a given duration).
    pub fn pulse(self, shape: Shape, x: f64) -> Pulse {
        match self {
            Given::Force(force) => Pulse {
                shape,
                force,
                duration: x,
            },
            Given::Duration(duration) => Pulse {
                shape,
                force: x,
                duration,
            },
        }
    }
}

/// What one trial tells a threshold search ([`crate::search`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trial {
    /// Whether the level was reached.
    pub reached: bool,
    /// How high the grain's energy took it, as a mobility λ: the rolling models' λ (past 1 from
    /// the energy left at the crest); for the DEM its highest λ plus the kinetic energy it still
    /// had there over the climb energy or, for a run stopped for want of energy before the
    /// crest, the most λ it could still reach. Continuous through the threshold, where it
    /// equals the level's bar ([`crate::search::bar`]). `None` when the model has none.
    pub height: Option<f64>,
    /// For a DEM trial that reached pockets: the highest λ it passed on its way, the crest it
    /// had to clear (the search's bar for the other trials).
    pub cleared: Option<f64>,
    /// How far the tangential forces went past μ |F_n| in this trial, for a model that watches
    /// its friction.
    pub friction: Option<FrictionUse>,
}

/// A model of the grain in its pocket.
pub trait Response: Sync {
    /// Which model this is.
    fn engine(&self) -> Engine;

    /// What happened under `pulse`. With `decide`, the model may stop as soon as it knows
    /// whether that level is reached; without, it follows the grain until it rests.
    fn respond(&self, pulse: &Pulse, decide: Option<&Level>) -> Result<Answer, RunnerError>;

    /// The model's own threshold for `level` (the searched value, s or N), where it has a
    /// precise one: the exact model's root search to 1e-9, Eq. 5 inverted. `None`: the search
    /// brackets and bisects [`Response::respond`].
    fn solve(
        &self,
        _shape: Shape,
        _level: &Level,
        _given: Given,
    ) -> Option<Result<f64, RunnerError>> {
        None
    }

    /// The time step (s), for a model that has one.
    fn dt(&self) -> Option<f64> {
        None
    }

    /// A rough cost of one [`Response::respond`], in DEM steps (an analytic model's answer
    /// costs about one): what progress bars and shards weigh units by.
    fn trial_cost(&self, _pulse: &Pulse, _decide: Option<&Level>) -> f64 {
        1.0
    }

    /// The model's trials side by side in the vector lanes of `pool`
    /// ([`crate::lanes::InLanes`]), where it has them: a DEM scene the lanes step. `None`:
    /// trials run one by one.
    fn in_lanes<'a>(
        &'a self,
        pool: &'a crate::lanes::LanePool,
    ) -> Option<crate::lanes::InLanes<'a>> {
        let _ = pool;
        None
    }

    /// One trial of a threshold search for `level`: whether it was reached and how high the
    /// grain's energy took it. By default from [`Response::respond`], with λ as the height for
    /// the rolling models (continuous in the pulse) and none for a model that counts pockets.
    fn probe(&self, pulse: &Pulse, level: &Level) -> Result<Trial, RunnerError> {
        let answer = self.respond(pulse, Some(level))?;
        Ok(Trial {
            reached: answer.reached(level),
            height: answer.pockets.is_none().then_some(answer.lambda),
            cleared: None,
            friction: None,
        })
    }
}

/// Trials a threshold search takes, about: the bracket and a bisection to 1e-3.
pub const SEARCH_TRIALS: f64 = 10.0;

/// The exact rolling model of the pocket (paper Eqs. 2–6 without linearisation).
#[derive(Debug, Clone, Copy)]
pub struct Exact<'a> {
    /// The pocket.
    pub pivot: &'a Pivot,
}

/// The relative tolerance of the exact model's thresholds: the project's standard.
pub const EXACT_RTOL: f64 = 1e-9;

impl Response for Exact<'_> {
    fn engine(&self) -> Engine {
        Engine::Pivot
    }

    fn respond(&self, pulse: &Pulse, _decide: Option<&Level>) -> Result<Answer, RunnerError> {
        let o = exact::simulate(self.pivot, &pulse.forcing()?, &Options::decide_only())?;
        Ok(Answer {
            lambda: o.lambda,
            crossed: o.crest_time.is_some(),
            pockets: None,
        })
    }

    fn solve(&self, shape: Shape, level: &Level, given: Given) -> Option<Result<f64, RunnerError>> {
        let lambda = level.theory_lambda();
        let options = Options::decide_only();
        Some(
            match given {
                Given::Force(f) => {
                    exact::critical_duration(self.pivot, shape, f, lambda, &options, EXACT_RTOL)
                }
                Given::Duration(t) => {
                    exact::critical_force(self.pivot, shape, t, lambda, &options, EXACT_RTOL)
                }
            }
            .map_err(RunnerError::from),
        )
    }
}

/// The closed form, Eq. 5 of the paper (rectangular pulses only).
#[derive(Debug, Clone, Copy)]
pub struct Closed {
    /// Eq. 5 for the pocket.
    pub closed: ClosedForm,
}

impl Closed {
    /// Eq. 5 for a pocket.
    pub fn new(pivot: &Pivot) -> Self {
        Self {
            closed: ClosedForm::new(*pivot),
        }
    }

    fn rectangular(shape: Shape) -> Result<(), RunnerError> {
        if shape == Shape::Rectangular {
            Ok(())
        } else {
            Err(RunnerError::Unsupported(format!(
                "the closed form (Eq. 5) is for rectangular pulses only, not {shape:?}"
            )))
        }
    }
}

impl Response for Closed {
    fn engine(&self) -> Engine {
        Engine::ClosedForm
    }

    fn respond(&self, pulse: &Pulse, _decide: Option<&Level>) -> Result<Answer, RunnerError> {
        Self::rectangular(pulse.shape)?;
        let lambda = self.closed.mobility(pulse.force, pulse.duration)?;
        Ok(Answer {
            lambda,
            crossed: lambda >= 1.0,
            pockets: None,
        })
    }

    fn solve(&self, shape: Shape, level: &Level, given: Given) -> Option<Result<f64, RunnerError>> {
        let lambda = level.theory_lambda();
        Some(Self::rectangular(shape).and_then(|()| {
            match given {
                Given::Force(f) => self.closed.duration(f, lambda),
                Given::Duration(t) => self.closed.force(t, lambda),
            }
            .map_err(RunnerError::from)
        }))
    }
}
