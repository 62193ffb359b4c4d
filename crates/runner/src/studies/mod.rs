//! The studies, one module each, all with the same small interface ([`StudySpec`]): a study
//! checks its own fields against the scenario's [`Context`] and runs, handing its independent
//! work units to the [`Sink`] (which runs them in parallel, resumes, and appends each row as it
//! is done). `docs/architecture.md` shows how to add one.

pub mod convergence;
pub mod electromagnet;
pub mod impact;
pub mod record;
pub mod run;
pub mod sweep;
pub mod theory;
pub mod threshold;

use serde::{Deserialize, Serialize};

use crate::RunnerError;
use crate::context::Context;
use crate::limits::Plan;
use crate::results::Row;
use crate::sink::Sink;

/// What a study gives back besides its rows on disk.
#[derive(Debug, Clone, Default)]
pub struct Output {
    /// Every row of the study, in the study's order.
    pub rows: Vec<Row>,
    /// Energy histories for Fig. 11 (the Run study).
    pub energies: Vec<EnergyHistory>,
}

/// One run's energy record, for Fig. 11.
#[derive(Debug, Clone)]
pub struct EnergyHistory {
    /// The panel's title: the run, its pulse and what it did.
    pub name: String,
    /// When the pulse ended (s from its start), marked on the panel.
    pub pulse_end: f64,
    /// The samples.
    pub samples: Vec<entrain_dem::EnergySample>,
    /// m g d (J), the scale of the figure's energies.
    pub scale: f64,
}

/// The interface of every study.
pub trait StudySpec: Sync {
    /// The study's name (unique in the scenario; its rows' `study`).
    fn name(&self) -> &str;
    /// Checks the study's fields against the scenario (nothing is run); errors name the field.
    fn check(&self, ctx: &Context) -> Result<(), RunnerError>;
    /// Runs the study.
    fn run(&self, ctx: &Context, sink: &Sink) -> Result<Output, RunnerError>;

    /// Whether the study runs the DEM (its step is then resolved when the scenario is loaded).
    fn uses_dem(&self) -> bool {
        false
    }

    /// An estimate of the study's work, for `check` and the limits (`crate::limits`).
    fn plan(&self, ctx: &Context) -> Plan;
}

/// A study, as written in a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Study {
    /// For each force level and response, the shortest pulse that reaches it.
    Threshold(threshold::ThresholdSpec),
    /// Closed-form and exact curves T(F) for chosen λ.
    Theory(theory::TheorySpec),
    /// A force × duration grid, each response classified.
    Sweep(sweep::SweepSpec),
    /// One simulation with its recorders (trajectory, energies).
    Run(run::RunSpec),
    /// The virtual electromagnet experiment and the calibration fit.
    Electromagnet(electromagnet::ElectromagnetSpec),
    /// Run time against error over the step, the stiffness and the integrator.
    Convergence(convergence::ConvergenceSpec),
    /// Single impacts (Chung & Ooi's benchmarks), with their own Hertz–Mindlin law.
    Impact(impact::ImpactSpec),
    /// A force or flow record driving the pocket; its events judged by the criteria.
    Record(record::RecordSpec),
}

impl Study {
    /// The study behind the interface.
    pub fn spec(&self) -> &dyn StudySpec {
        match self {
            Study::Threshold(s) => s,
            Study::Theory(s) => s,
            Study::Sweep(s) => s,
            Study::Run(s) => s,
            Study::Electromagnet(s) => s,
            Study::Convergence(s) => s,
            Study::Impact(s) => s,
            Study::Record(s) => s,
        }
    }

    /// The study's name.
    pub fn name(&self) -> &str {
        self.spec().name()
    }

    /// The study's kind, as written in a scenario.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Study::Threshold(_) => "Threshold",
            Study::Theory(_) => "Theory",
            Study::Sweep(_) => "Sweep",
            Study::Run(_) => "Run",
            Study::Electromagnet(_) => "Electromagnet",
            Study::Convergence(_) => "Convergence",
            Study::Impact(_) => "Impact",
            Study::Record(_) => "Record",
        }
    }
}

/// Values that must be finite and > 0.
pub(crate) fn positive(x: f64) -> bool {
    entrain_base::check::positive(x).is_ok()
}

/// F/W values must be above the pocket's static threshold and at most
/// [`crate::limits::MAX_F_OVER_W`].
pub(crate) fn above_static(ctx: &Context, f: &[f64], field: &str) -> Result<(), RunnerError> {
    let static_fw = ctx.pivot.static_threshold();
    let max = crate::limits::MAX_F_OVER_W;
    for &x in f {
        if !(x.is_finite() && x > static_fw) {
            return Err(ctx.error(
                field,
                format!(
                    "F/W = {} must be above the static threshold {static_fw:.4} of this pocket",
                    crate::limits::short(x)
                ),
            ));
        }
        if x > max {
            return Err(ctx.error(
                field,
                format!(
                    "F/W = {} is out of range: at most {max:e}",
                    crate::limits::short(x)
                ),
            ));
        }
    }
    Ok(())
}

/// A mobility level λ (or a level's theory λ) in [`crate::limits::LAMBDA_RANGE`].
pub(crate) fn lambda_ok(x: f64) -> bool {
    let (lo, hi) = crate::limits::LAMBDA_RANGE;
    x.is_finite() && x >= lo && x <= hi
}

/// `Ok` when `ok`, else an error about `field`.
pub(crate) fn require(
    ok: bool,
    ctx: &Context,
    field: &str,
    message: &str,
) -> Result<(), RunnerError> {
    if ok {
        Ok(())
    } else {
        Err(ctx.error(field, message.to_string()))
    }
}
