//! What every study is given: the scenario's resolved physics — law, bed, grain placement, the
//! pocket's rolling model (built once), the units, the pulse shape and the DEM's run control —
//! and a way to point errors at the scenario text.

use std::path::{Path, PathBuf};

use entrain_bed::{Bed, Placement};
use entrain_contact::LawSpec;
use entrain_dem::{Scheme, TimeStep};
use entrain_pivot::{Pivot, Shape};
use serde::{Deserialize, Serialize};

use crate::RunnerError;
use crate::units::Units;

/// DEM run control.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Control {
    /// Time step: `Auto(safety: 0.5)` (fraction of the stability limit, in (0, 1]), `Fixed(dt)`
    /// (s, refused above the limit) or `Unchecked(dt)`.
    pub step: TimeStep,
    /// Integrator: `VelocityVerlet` or `SymplecticEuler`.
    pub scheme: Scheme,
    /// Contacts per body assumed in the step limit (≥ 1); 3 for a grain in a pocket.
    pub coordination: usize,
    /// Settling time under gravity before the first push (s), ≥ 0.
    pub settle_s: f64,
    /// Longest run, in free-fall times t_ff = √(2 d/g), > 0.
    pub max_time_tff: f64,
}

impl Default for Control {
    fn default() -> Self {
        Self {
            step: TimeStep::default(),
            scheme: Scheme::VelocityVerlet,
            coordination: 3,
            settle_s: 0.002,
            max_time_tff: 50.0,
        }
    }
}

/// The resolved physics of a scenario, shared by its studies.
#[derive(Debug, Clone)]
pub struct Context {
    /// The scenario file.
    pub file: PathBuf,
    /// Its text (for locating fields in messages).
    pub text: String,
    /// The contact law.
    pub law: LawSpec,
    /// The built bed (with a placement).
    pub bed: Bed,
    /// The report of each poured piece of the bed (its index and what was measured); empty
    /// when the bed has none.
    pub pours: Vec<(usize, entrain_dem::pour::PourReport)>,
    /// The start pocket as the rolling model sees it, with the scenario's density and gravity.
    pub pivot: Pivot,
    /// Its scales (W, t_ff, m g d).
    pub units: Units,
    /// Grain density (kg/m³).
    pub density: f64,
    /// Gravitational acceleration (m/s²).
    pub gravity: f64,
    /// Shape of the force pulses.
    pub pulse: Shape,
    /// How the DEM runs.
    pub control: Control,
    /// The DEM step a run takes and the stability limit it comes from, resolved when the
    /// scenario is loaded if any study uses the DEM (so a refused step is a load error).
    pub step: Option<crate::dem::StepInfo>,
}

impl Context {
    /// The grain's placement (a loaded scenario always has one).
    pub fn placement(&self) -> &Placement {
        self.bed.placement.as_ref().expect("checked at load")
    }

    /// An error about `field`, located in the scenario text.
    pub fn error(&self, field: &str, message: impl Into<String>) -> RunnerError {
        locate_error(&self.file, &self.text, field, message)
    }

    /// The DEM step (s); NaN when no study uses the DEM.
    pub fn dt(&self) -> f64 {
        self.step.map_or(f64::NAN, |s| s.dt)
    }

    /// The most steps a DEM trial with a pulse of `duration` (s) can take: the pulse and the
    /// longest wait after it (`control.max_time_tff`).
    pub fn trial_steps(&self, duration: f64) -> f64 {
        (duration + self.units.duration(self.control.max_time_tff)) / self.dt()
    }

    /// The steps of settling one DEM scene.
    pub fn settle_steps(&self) -> f64 {
        self.control.settle_s / self.dt()
    }
}

/// An error about `field` of the scenario `file`, located in its `text`.
pub fn locate_error(
    file: &Path,
    text: &str,
    field: &str,
    message: impl Into<String>,
) -> RunnerError {
    RunnerError::Scenario {
        file: file.display().to_string(),
        location: entrain_base::ron::FieldMap::new(text).locate(field),
        field: field.to_string(),
        message: message.into(),
    }
}
