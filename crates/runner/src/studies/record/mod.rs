//! The Record study: a force or flow-velocity record drives the pocket. Its impulse events
//! (paper Eq. 1: each excursion of the force along the flow above a critical level) are judged
//! by the impulse criterion — the event's impulse against the critical impulse of a
//! rectangular pulse of its duration, from the exact model and from Eq. 5 — and by the peak
//! force alone; the whole record then drives the exact rolling model and the DEM, the grain's
//! state carried from one event to the next, and each entrainment is recorded with its time
//! and event (and, with `reseat`, the grain put back at rest when the force lets it stay). A
//! confusion table per predictor and critical level says how well each predicted what the
//! models did. `docs/records.md` has the inputs, the conventions and the outputs.

mod drive;
mod figures;
pub mod input;
mod score;
#[cfg(test)]
mod tests;

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{Output, StudySpec, positive, require};
use crate::RunnerError;
use crate::context::Context;
use crate::level::{Engine, Level};
use crate::limits::Plan;
use crate::results::{Case, Id, Kind, Measured, Observed, Predictor};
use crate::sink::{Sink, since};

pub use drive::{Drive, Entrainment, Window};
pub use input::{CsvRecord, FlowForce, Loads, PulseTrain, Source, Synthetic, Values};
pub use score::{Critical, EventVerdict, Level as CriticalLevel, Scored};

/// The Record study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordSpec {
    /// Name (unique in the scenario; the stem of its files).
    pub name: String,
    /// The record: `Csv((file: "…", values: FOverW("f_over_w")))`,
    /// `Synthetic((mean_f_over_w: …, intensity: …, integral_time_s: …, duration_s: …, dt_s: …))`
    /// or `Pulses((pulses: [(start_s, f_over_w, duration_s)], duration_s: …, dt_s: …))`.
    pub record: Source,
    /// How a velocity record becomes a force (drag, lift, area, buoyancy); ignored otherwise.
    #[serde(default)]
    pub flow: FlowForce,
    /// Critical force levels F_c/W defining the events, each at least the pocket's static
    /// threshold (below it a grain at rest cannot move, and an "event" would not be one).
    /// Default: the static threshold alone (the paper's choice).
    #[serde(default)]
    pub critical_f_over_w: Vec<f64>,
    /// Put the grain back at rest in its pocket after each entrainment, when the force first
    /// lets a grain at rest stay (the end of the event it left in), so one record yields many
    /// entrainments. Default true.
    #[serde(default = "yes")]
    pub reseat: bool,
    /// The models the record drives: `Pivot` (the exact rolling model) and `Dem`. Default both.
    #[serde(default = "default_engines")]
    pub engines: Vec<Engine>,
    /// How long the grain is followed after the record ends, in t_ff (> 0). Default 2.
    #[serde(default = "default_after")]
    pub after_tff: f64,
}

fn yes() -> bool {
    true
}

fn default_engines() -> Vec<Engine> {
    vec![Engine::Pivot, Engine::Dem]
}

fn default_after() -> f64 {
    2.0
}

/// The weight and the rolling model the events and the criteria are told with: the grain's
/// weight m g, or with a flow record's buoyancy its submerged weight m g (1 − ρ_f/ρ) (a constant
/// upthrust is a lighter grain; a varying lift is not in the criteria: see `docs/records.md`).
/// Durations stay over the dry t_ff = √(2 d/g), as everywhere else.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// The pocket with the weight W the criteria use.
    pub pivot: entrain_pivot::Pivot,
    /// W and t_ff (s).
    pub units: crate::units::Units,
}

impl Frame {
    /// The frame of a record and flow model in the pocket of `ctx`.
    pub fn of(ctx: &Context, spec: &RecordSpec) -> Self {
        let mut pivot = ctx.pivot;
        let mut units = ctx.units;
        if input::buoyant(&spec.record, &spec.flow) {
            let k = 1.0 - spec.flow.fluid_density / ctx.density;
            pivot.weight *= k;
            pivot.gravity *= k;
            units.weight *= k;
        }
        Self { pivot, units }
    }
}

impl RecordSpec {
    /// The critical levels F_c/W, sorted, the static threshold first (it is always scored: it
    /// defines the windows the models' outcomes are told per event with).
    pub fn levels(&self, ctx: &Context) -> Vec<f64> {
        let base = ctx.pivot.static_threshold();
        let mut levels = vec![base];
        levels.extend(
            self.critical_f_over_w
                .iter()
                .copied()
                .filter(|&l| l > base * (1.0 + 1e-12)),
        );
        levels.sort_by(f64::total_cmp);
        levels.dedup();
        levels
    }

    /// The driving engines in a fixed order (the exact model first).
    fn drive_engines(&self) -> Vec<Engine> {
        [Engine::Pivot, Engine::Dem]
            .into_iter()
            .filter(|e| self.engines.contains(e))
            .collect()
    }
}

impl StudySpec for RecordSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn uses_dem(&self) -> bool {
        self.engines.contains(&Engine::Dem)
    }

    fn plan(&self, ctx: &Context) -> Plan {
        let duration = input::duration_hint(ctx, &self.record).unwrap_or(0.0)
            + ctx.units.duration(self.after_tff);
        let levels = self.levels(ctx).len() as f64;
        let drives = self.drive_engines().len() as f64;
        // Three predictors per reference, and the exact model as a fourth against the DEM.
        let both = if drives > 1.0 { 1.0 } else { 0.0 };
        let mut plan = Plan {
            units: drives + levels * (3.0 * drives + both),
            files: 6.0 + 2.0 * drives,
            ..Plan::default()
        };
        if self.uses_dem() {
            let steps = duration / ctx.dt();
            plan.dem_runs = 1.0;
            plan.dem_steps = steps + ctx.settle_steps();
            plan.longest_run = steps;
        }
        plan
    }

    fn check(&self, ctx: &Context) -> Result<(), RunnerError> {
        require(
            !self.engines.is_empty()
                && self
                    .engines
                    .iter()
                    .all(|e| matches!(e, Engine::Pivot | Engine::Dem)),
            ctx,
            "engines",
            "must list Pivot and/or Dem (the models a record drives; Eq. 5 is a predictor, always scored)",
        )?;
        require(
            positive(self.after_tff) && self.after_tff <= 1e3,
            ctx,
            "after_tff",
            "must be in (0, 1e3] free-fall times",
        )?;
        let base = ctx.pivot.static_threshold();
        for &l in &self.critical_f_over_w {
            require(
                l.is_finite() && l >= base * (1.0 - 1e-9) && l <= crate::limits::MAX_F_OVER_W,
                ctx,
                "critical_f_over_w",
                &format!(
                    "each level must be in [{base:.4}, 1e6]: at least the pocket's static threshold F/W = {base:.4} (below it a grain at rest cannot move)"
                ),
            )?;
        }
        require(
            self.critical_f_over_w.len() <= 64,
            ctx,
            "critical_f_over_w",
            "at most 64 levels",
        )?;
        input::check(ctx, &self.record, &self.flow)?;
        // The record itself: a CSV is read and checked here, so `entrain check` finds its errors.
        let loads = input::load(ctx, &self.record, &self.flow)?;
        input::check_loads(ctx, &Frame::of(ctx, self), &self.record, &loads)
    }

    fn run(&self, ctx: &Context, sink: &Sink) -> Result<Output, RunnerError> {
        let loads = input::load(ctx, &self.record, &self.flow)?;
        let frame = Frame::of(ctx, self);
        let after = ctx.units.duration(self.after_tff);
        let values = self.levels(ctx);
        let levels: Vec<score::Level> = values
            .iter()
            .map(|&l| score::Level::new(&frame, &loads, l))
            .collect::<Result<_, _>>()?;
        let windows = drive::windows(&levels[0].events);
        let engines = self.drive_engines();
        let drives = std::sync::Mutex::new(Vec::<(Engine, Drive)>::new());
        let plan = drive::Plan {
            loads: &loads,
            windows: &windows,
            end: loads.end() + after,
            reseat: self.reseat,
        };
        let mut rows = sink.units(
            &self.name,
            &engines,
            |&engine| self.id(engine, Case::Drive, None),
            |&engine| match engine {
                Engine::Dem => plan.end / ctx.dt(),
                _ => loads.times.len() as f64,
            },
            |&engine| {
                let t = Instant::now();
                let d = drive::run(ctx, engine, &plan)?;
                let file = drive::write(sink.out(), &self.name, engine, &d)?;
                sink.wrote([file]);
                let m = drive_measured(&d, since(t));
                drives.lock().expect("not poisoned").push((engine, d));
                Ok(m)
            },
        )?;
        // Units resumed from disk: their drives are read back from their files.
        let mut drives = drives.into_inner().expect("not poisoned");
        for &engine in &engines {
            if !drives.iter().any(|(e, _)| *e == engine) {
                let d = drive::read(sink.out(), &self.name, engine, &windows)?;
                sink.wrote([drive::path(sink.out(), &self.name, engine)]);
                drives.push((engine, d));
            }
        }
        drives.sort_by_key(|(e, _)| *e != Engine::Pivot);
        let critical = Critical::new(&frame, &levels)?;
        let scored: Vec<score::Scored> = levels
            .iter()
            .map(|level| score::verdicts(&loads, level, &levels[0], &critical, &drives))
            .collect::<Result<_, _>>()?;
        let mut units = vec![];
        for (li, level) in levels.iter().enumerate() {
            for (reference, _) in &drives {
                for predictor in predictor_list(*reference, drives.len() > 1) {
                    units.push((li, level.f_over_w, *reference, predictor));
                }
            }
        }
        rows.extend(sink.units(
            &self.name,
            &units,
            |&(_, level, reference, predictor)| {
                self.id(
                    reference,
                    Case::Predictor {
                        predictor,
                        critical_f_over_w: level,
                    },
                    Some(level),
                )
            },
            |_| 1.0,
            |&(li, level, reference, predictor)| {
                let t = Instant::now();
                let confusion = score::confusion(&scored[li], reference, predictor, &drives);
                let unattributed = drives
                    .iter()
                    .position(|(e, _)| *e == reference)
                    .map_or(0, |j| scored[li].unattributed[j]);
                Ok(Measured {
                    f_over_w: Some(level),
                    confusion: Some(confusion),
                    converged: true,
                    wall_s: since(t),
                    note: if unattributed > 0 {
                        format!("{unattributed} entrainment(s) outside every event at this level, counted as misses")
                    } else {
                        String::new()
                    },
                    ..Measured::default()
                })
            },
        )?);
        let files = score::write(
            sink.out(),
            &self.name,
            &frame,
            &loads,
            &self.record,
            &scored,
            &drives,
        )?;
        sink.wrote(files);
        if sink.plots() {
            let files = figures::write(
                sink.out(),
                &self.name,
                &frame,
                &loads,
                &scored,
                &critical,
                &drives,
                &rows,
            )?;
            sink.wrote(files);
        }
        Ok(Output {
            rows,
            energies: vec![],
        })
    }
}

impl RecordSpec {
    fn id(&self, engine: Engine, case: Case, level: Option<f64>) -> Id {
        let key = match case {
            Case::Drive => format!("drive:{}", engine.name()),
            Case::Predictor { predictor, .. } => format!(
                "{}:{}:{:e}",
                engine.name(),
                predictor.name(),
                level.unwrap_or(0.0)
            ),
            _ => String::new(),
        };
        Id {
            study: self.name.clone(),
            kind: Kind::Record,
            engine,
            target: Some(Level::Crest),
            case: Some(case),
            key,
        }
    }
}

/// A drive's row: its entrainments, its steps and why it stopped where it did.
fn drive_measured(d: &Drive, wall_s: f64) -> Measured {
    Measured {
        outcome: Some(if d.entrainments.is_empty() {
            Observed::Rocked
        } else {
            Observed::Moved
        }),
        lambda_reached: Some(
            d.windows
                .iter()
                .filter_map(|w| w.lambda)
                .fold(0.0, f64::max),
        ),
        entrainments: Some(d.entrainments.len()),
        converged: true,
        runs: 1,
        dt_s: d.dt,
        wall_s,
        note: format!("{} steps", d.steps),
        ..Measured::default()
    }
}

/// The predictors a reference is judged with: the exact model as one only against the DEM.
pub(crate) fn predictor_list(reference: Engine, has_pivot: bool) -> Vec<Predictor> {
    let mut list = vec![
        Predictor::CriterionExact,
        Predictor::CriterionEq5,
        Predictor::PeakForce,
    ];
    if reference == Engine::Dem && has_pivot {
        list.push(Predictor::PivotDriven);
    }
    list
}
