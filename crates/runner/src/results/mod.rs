//! Typed results and `results.csv`.
//!
//! A [`Row`] is built from typed values: the identity of its work unit ([`Id`]: study kind,
//! engine, target level, case) and what was measured ([`Measured`]). Strings appear only where
//! the CSV is written ([`Row::to_csv`]) and read back on resume ([`Stored`]). The columns are
//! documented in `docs/scenarios.md`; each row is appended and flushed as it is done, so an
//! interrupted study loses nothing.

mod file;

use entrain_dem::Scheme;

pub use file::{ResultsFile, Stored, csv_text, write_atomic};

use crate::level::{Engine, Level};

/// The column names of `results.csv`, in order; each is documented with its unit in
/// `docs/scenarios.md`. An empty cell is "not computed" (or does not apply to the row).
pub const COLUMNS: [&str; 35] = [
    "study",
    "kind",
    "engine",
    "case",
    "target",
    "target_lambda",
    "outcome",
    "f_over_w",
    "t_s",
    "t_norm",
    "i_norm",
    "lambda_reached",
    "pockets",
    "converged",
    "runs",
    "dt_s",
    "error",
    "scheme",
    "dt_fraction",
    "stiffness_n_m",
    "tangential_speed_m_s",
    "spin_rad_s",
    "voltage_v",
    "c_n_v2",
    "c_ci95_lo_n_v2",
    "c_ci95_hi_n_v2",
    "events",
    "hits",
    "misses",
    "false_alarms",
    "correct_rejections",
    "entrainments",
    "wall_s",
    "key",
    "note",
];

/// Which kind of study made a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// Threshold points (force–duration combinations reaching a level).
    Threshold,
    /// Theory curves (closed form and exact model).
    Theory,
    /// A force × duration grid, each cell classified.
    Sweep,
    /// One recorded run.
    Run,
    /// Run time against error.
    Convergence,
    /// Single impacts.
    Impact,
    /// The virtual electromagnet experiment.
    Electromagnet,
    /// A force or flow record driving the pocket, its events judged by the criteria.
    Record,
}

impl Kind {
    /// The name in `results.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Threshold => "threshold",
            Kind::Theory => "theory",
            Kind::Sweep => "sweep",
            Kind::Run => "run",
            Kind::Convergence => "convergence",
            Kind::Impact => "impact",
            Kind::Electromagnet => "electromagnet",
            Kind::Record => "record",
        }
    }
}

/// What a unit is, when that is more than its target: the setting of a convergence point, the
/// speeds of an impact, the voltage of an electromagnet shot or fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Case {
    /// A step as a fraction of the stability limit, with an integrator.
    Step {
        /// The integrator.
        scheme: Scheme,
        /// dt over the limit.
        fraction: f64,
    },
    /// A normal and shear stiffness (N/m) at the scenario's step policy, with its integrator.
    Stiffness {
        /// The stiffness (N/m).
        stiffness: f64,
        /// The integrator.
        scheme: Scheme,
    },
    /// An impact with a tangential speed (m/s) and a spin (rad/s).
    Impact {
        /// Tangential speed (m/s).
        tangential: f64,
        /// Spin (rad/s).
        spin: f64,
    },
    /// An electromagnet shot at this voltage (V).
    Shot {
        /// The voltage (V).
        voltage: f64,
    },
    /// A force fitted to the tracked trajectory of a shot at this voltage (V).
    FitForce {
        /// The voltage (V).
        voltage: f64,
    },
    /// The magnet constant fitted to the force fits.
    FitC,
    /// A whole record driving a model, the grain carried from event to event.
    Drive,
    /// A predictor of entrainment judged against a model driven by a record, at a critical
    /// force level (F/W).
    Predictor {
        /// Which predictor.
        predictor: Predictor,
        /// The critical force level F_c/W that defines the events.
        critical_f_over_w: f64,
    },
}

/// A predictor of entrainment by an impulse event (the Record study).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Predictor {
    /// The impulse criterion with the exact model's critical impulse I_cr(T).
    CriterionExact,
    /// The impulse criterion with Eq. 5's critical impulse.
    CriterionEq5,
    /// The peak force alone: every excursion above the critical level entrains.
    PeakForce,
    /// The exact rolling model driven by the whole record (judged against the DEM).
    PivotDriven,
}

impl Predictor {
    /// The name in the `case` column and the events file.
    pub fn name(self) -> &'static str {
        match self {
            Predictor::CriterionExact => "criterion_exact",
            Predictor::CriterionEq5 => "criterion_eq5",
            Predictor::PeakForce => "peak_force",
            Predictor::PivotDriven => "pivot_driven",
        }
    }
}

/// A confusion table: how a predictor's verdicts on a record's events compare with what a
/// model did. Each event is one trial; an entrainment outside every event is a miss.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Confusion {
    /// Events judged (those met by a grain in its pocket).
    pub events: usize,
    /// Predicted, and it entrained.
    pub hits: usize,
    /// Not predicted, and it entrained (or an entrainment with no event at this level).
    pub misses: usize,
    /// Predicted, and it did not entrain.
    pub false_alarms: usize,
    /// Not predicted, and it did not entrain.
    pub correct_rejections: usize,
}

impl Case {
    /// The name in the `case` column.
    pub fn name(&self) -> &'static str {
        match self {
            Case::Step { .. } => "step",
            Case::Stiffness { .. } => "stiffness",
            Case::Impact { .. } => "impact",
            Case::Shot { .. } => "shot",
            Case::FitForce { .. } => "fit_force",
            Case::FitC => "fit_c",
            Case::Drive => "drive",
            Case::Predictor { predictor, .. } => predictor.name(),
        }
    }

    fn scheme(&self) -> Option<Scheme> {
        match self {
            Case::Step { scheme, .. } | Case::Stiffness { scheme, .. } => Some(*scheme),
            _ => None,
        }
    }
}

/// What a model says happened, as a class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Observed {
    /// λ < 0.5 (electromagnet classes, paper §3.1).
    Below,
    /// 0.5 ≤ λ < 1: "prior to movement".
    Near,
    /// Over the crest: "movement".
    Moved,
    /// Rocked in its pocket and fell back.
    Rocked,
}

impl Observed {
    /// The name in the `outcome` column.
    pub fn name(self) -> &'static str {
        match self {
            Observed::Below => "below",
            Observed::Near => "near",
            Observed::Moved => "moved",
            Observed::Rocked => "rocked",
        }
    }

    pub(crate) fn parse(text: &str) -> Option<Observed> {
        Some(match text {
            "below" => Observed::Below,
            "near" => Observed::Near,
            "moved" => Observed::Moved,
            "rocked" => Observed::Rocked,
            _ => return None,
        })
    }
}

/// The identity of a row: which unit of which study, as the study made it.
#[derive(Debug, Clone, PartialEq)]
pub struct Id {
    /// Study name (from the scenario).
    pub study: String,
    /// The kind of study.
    pub kind: Kind,
    /// The model that answered.
    pub engine: Engine,
    /// The level searched for, if the unit is a search.
    pub target: Option<Level>,
    /// The unit's setting, when it has one beyond the target.
    pub case: Option<Case>,
    /// Identity of the unit within its study, used to resume (unique per study).
    pub key: String,
}

/// What one unit measured. `None` is "not computed".
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Measured {
    /// The class of the response, for units that classify.
    pub outcome: Option<Observed>,
    /// Force over the grain's weight.
    pub f_over_w: Option<f64>,
    /// Pulse duration (s).
    pub t_s: Option<f64>,
    /// Duration over the free-fall time over one diameter, √(2 d / g).
    pub t_norm: Option<f64>,
    /// Normalised impulse ∫F dt / (W t_ff) (= F/W · T/t_ff for a rectangular pulse).
    pub i_norm: Option<f64>,
    /// Largest mobility λ reached.
    pub lambda_reached: Option<f64>,
    /// Pockets passed downstream.
    pub pockets: Option<usize>,
    /// Whether the search or fit met its tolerance.
    pub converged: bool,
    /// Simulations this row took.
    pub runs: u64,
    /// Time step (s; the DEM only).
    pub dt_s: Option<f64>,
    /// Relative error against the reference of the study.
    pub error: Option<f64>,
    /// A fitted magnet constant c of F = c V² (N/V²), and its 95 % confidence interval.
    pub c: Option<(f64, (f64, f64))>,
    /// A predictor's confusion table (the Record study).
    pub confusion: Option<Confusion>,
    /// Entrainments seen when a record drove a model (the Record study).
    pub entrainments: Option<usize>,
    /// Wall-clock time of this row (s).
    pub wall_s: f64,
    /// Free text.
    pub note: String,
}

/// One result: a threshold point, a sweep cell, a convergence run, an electromagnet shot.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Which unit.
    pub id: Id,
    /// What it measured.
    pub m: Measured,
}

fn number(x: Option<f64>) -> String {
    match x {
        Some(x) if !x.is_nan() => format!("{x:e}"),
        _ => String::new(),
    }
}

fn count(x: Option<usize>) -> String {
    x.map(|n| n.to_string()).unwrap_or_default()
}

impl Row {
    /// The row's cells, in the order of [`COLUMNS`].
    pub fn cells(&self) -> Vec<String> {
        let (id, m) = (&self.id, &self.m);
        let case = id.case.as_ref();
        let pick = |f: fn(&Case) -> Option<f64>| number(case.and_then(f));
        let c = m.c;
        vec![
            id.study.clone(),
            id.kind.name().into(),
            id.engine.name().into(),
            case.map_or("", Case::name).into(),
            id.target.map(|t| t.label()).unwrap_or_default(),
            number(id.target.map(|t| t.theory_lambda())),
            m.outcome.map_or("", Observed::name).into(),
            number(m.f_over_w),
            number(m.t_s),
            number(m.t_norm),
            number(m.i_norm),
            number(m.lambda_reached),
            m.pockets.map(|p| p.to_string()).unwrap_or_default(),
            m.converged.to_string(),
            m.runs.to_string(),
            number(m.dt_s),
            number(m.error),
            case.and_then(Case::scheme)
                .map(|s| format!("{s:?}"))
                .unwrap_or_default(),
            pick(|c| match c {
                Case::Step { fraction, .. } => Some(*fraction),
                _ => None,
            }),
            pick(|c| match c {
                Case::Stiffness { stiffness, .. } => Some(*stiffness),
                _ => None,
            }),
            pick(|c| match c {
                Case::Impact { tangential, .. } => Some(*tangential),
                _ => None,
            }),
            pick(|c| match c {
                Case::Impact { spin, .. } => Some(*spin),
                _ => None,
            }),
            pick(|c| match c {
                Case::Shot { voltage } | Case::FitForce { voltage } => Some(*voltage),
                _ => None,
            }),
            number(c.map(|c| c.0)),
            number(c.map(|c| c.1.0)),
            number(c.map(|c| c.1.1)),
            count(m.confusion.map(|c| c.events)),
            count(m.confusion.map(|c| c.hits)),
            count(m.confusion.map(|c| c.misses)),
            count(m.confusion.map(|c| c.false_alarms)),
            count(m.confusion.map(|c| c.correct_rejections)),
            count(m.entrainments),
            format!("{:.6}", m.wall_s),
            id.key.clone(),
            m.note.clone(),
        ]
    }

    /// The CSV line (no newline), quoted where a cell needs it.
    pub fn to_csv(&self) -> String {
        csv_line(&self.cells())
    }
}

/// One CSV record of `cells` (no newline), quoted where a cell needs it.
pub(crate) fn csv_line(cells: &[String]) -> String {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(vec![]);
    // Writing to memory cannot fail.
    let _ = w.write_record(cells);
    let mut bytes = w.into_inner().unwrap_or_default();
    bytes.pop();
    String::from_utf8(bytes).unwrap_or_default()
}

#[cfg(test)]
mod tests;
