//! The events of a record at each critical level, each predictor's verdict on them, what the
//! driven models did in them, and the confusion tables; the events and entrainments files.
//!
//! Conventions (each said again in `docs/records.md`):
//! - An impulse event at level F_c is a maximal interval where the force along the flow exceeds
//!   F_c; its impulse is ∫F dt over it (paper Eq. 1; the whole force, not the excess over F_c).
//! - The impulse criterion predicts entrainment when the event's impulse reaches the critical
//!   impulse I_cr(T) = F_cr(T) T of a rectangular pulse of the event's duration T reaching the
//!   crest (λ = 1), with F_cr from the exact model or from Eq. 5. The lift does not enter it.
//! - The peak-force criterion predicts entrainment for every excursion above F_c (its peak
//!   exceeds F_c), so sweeping F_c sweeps the peak force a grain is taken to need.
//! - An entrainment (crest crossing at t_c) belongs to the last event at the level that started
//!   before t_c within the same window of the static-threshold events (levels above the static
//!   threshold give events inside those); one with no such event is a miss of every predictor.
//! - An event is judged when a grain met it: one was in the pocket at its start, or it entrained.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use entrain_pivot::{ClosedForm, Criterion, ImpulseEvent, Pivot, impulse_events};
use rayon::prelude::*;

use super::Frame;
use super::drive::Drive;
use super::input::{Loads, Source};
use crate::RunnerError;
use crate::level::Engine;
use crate::results::{Confusion, Predictor, write_atomic};

/// The events of a record above one critical level.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    /// The level F_c/W.
    pub f_over_w: f64,
    /// The events above it, in time order.
    pub events: Vec<ImpulseEvent>,
}

impl Level {
    /// The events of `loads` above `f_over_w` W.
    pub fn new(frame: &Frame, loads: &Loads, f_over_w: f64) -> Result<Self, RunnerError> {
        let events = impulse_events(&loads.along_series()?, f_over_w * frame.units.weight)?;
        Ok(Self { f_over_w, events })
    }
}

/// Relative distance from the interpolated critical impulse inside which the exact one is
/// computed: four times the interpolation's largest error (see the tests).
const REFINE: f64 = 0.02;

/// The critical impulses I_cr(T) of the events' durations: the exact model's, tabulated once
/// over the durations that occur (nodes 24 per decade, interpolated linearly in log F–log T)
/// and computed exactly for events within [`REFINE`] of the decision; Eq. 5's in closed form.
#[derive(Debug, Clone)]
pub struct Critical {
    pivot: Pivot,
    /// ln T and ln F_cr at the nodes.
    nodes: Vec<(f64, f64)>,
}

/// Nodes per decade of duration of the exact critical curve.
const PER_DECADE: f64 = 24.0;

impl Critical {
    /// The tables for the durations of the events of `levels`.
    pub fn new(frame: &Frame, levels: &[Level]) -> Result<Self, RunnerError> {
        let (lo, hi) = levels
            .iter()
            .flat_map(|l| &l.events)
            .map(|e| e.duration)
            .filter(|d| *d > 0.0)
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), d| {
                (lo.min(d), hi.max(d))
            });
        let pivot = frame.pivot;
        if hi == 0.0 {
            return Ok(Self {
                pivot,
                nodes: vec![],
            });
        }
        let (a, b) = ((lo / 1.2).ln(), (hi * 1.2).ln());
        let n = (((b - a) / std::f64::consts::LN_10 * PER_DECADE).ceil() as usize).clamp(8, 400);
        let nodes = (0..=n)
            .into_par_iter()
            .map(|i| {
                let x = a + (b - a) * i as f64 / n as f64;
                Ok((x, exact_force(&pivot, x.exp())?.ln()))
            })
            .collect::<Result<Vec<_>, RunnerError>>()?;
        Ok(Self { pivot, nodes })
    }

    /// The exact critical force F_cr(T) (N) from the table (T within its range).
    pub fn exact_force_table(&self, duration: f64) -> Option<f64> {
        let x = duration.ln();
        let nodes = &self.nodes;
        if nodes.len() < 2 || x < nodes[0].0 || x > nodes[nodes.len() - 1].0 {
            return None;
        }
        let i = nodes
            .partition_point(|n| n.0 <= x)
            .clamp(1, nodes.len() - 1);
        let ((x0, y0), (x1, y1)) = (nodes[i - 1], nodes[i]);
        Some((y0 + (x - x0) / (x1 - x0) * (y1 - y0)).exp())
    }

    /// The exact critical impulse I_cr(T) (N s) for an event of impulse `impulse`: from the
    /// table, or exactly when the event is near the decision or outside the table.
    pub fn exact_impulse(&self, duration: f64, impulse: f64) -> Result<f64, RunnerError> {
        if let Some(f) = self.exact_force_table(duration) {
            let icr = f * duration;
            if (impulse / icr - 1.0).abs() > REFINE {
                return Ok(icr);
            }
        }
        Ok(exact_force(&self.pivot, duration)? * duration)
    }

    /// Eq. 5's critical impulse I_cr(T) (N s).
    pub fn eq5_impulse(&self, duration: f64) -> Result<f64, RunnerError> {
        Ok(ClosedForm::new(self.pivot).force(duration, 1.0)? * duration)
    }
}

/// The exact model's critical force for the crest in a rectangular pulse of `duration` (N).
/// A long pulse's is the static threshold to within the solver's resolution (the grain leaves
/// its unstable rest ever more slowly as F approaches it: T grows as ln 1/(F − F_s)); when the
/// bracket closes on the threshold there, the threshold is the answer.
fn exact_force(pivot: &Pivot, duration: f64) -> Result<f64, RunnerError> {
    let threshold = pivot.static_threshold() * pivot.weight;
    match Criterion::exact(*pivot, 1.0)?.critical_force(duration) {
        Err(entrain_pivot::PivotError::NoBracket { hi, .. }) if hi <= threshold * (1.0 + 1e-9) => {
            Ok(hi)
        }
        other => Ok(other?),
    }
}

/// One event at one level: the predictors' verdicts and what each driven model did.
#[derive(Debug, Clone, PartialEq)]
pub struct EventVerdict {
    /// The event.
    pub event: ImpulseEvent,
    /// The window (of the static-threshold events) it lies in.
    pub window: usize,
    /// Samples of the record inside it.
    pub samples: usize,
    /// The exact model's critical impulse for its duration (N s).
    pub icr_exact: f64,
    /// Eq. 5's (N s).
    pub icr_eq5: f64,
    /// Per driven model (the drives' order): a grain met the event.
    pub met: Vec<bool>,
    /// Per driven model: an entrainment belongs to the event.
    pub entrained: Vec<bool>,
}

impl EventVerdict {
    /// The impulse criterion with the exact model's I_cr.
    pub fn by_exact(&self) -> bool {
        self.event.impulse >= self.icr_exact
    }

    /// The impulse criterion with Eq. 5's I_cr.
    pub fn by_eq5(&self) -> bool {
        self.event.impulse >= self.icr_eq5
    }
}

/// A level's events judged: the verdicts, and per driven model the entrainments that belong to
/// no event at this level.
#[derive(Debug, Clone, PartialEq)]
pub struct Scored {
    /// The level F_c/W.
    pub f_over_w: f64,
    /// Per event.
    pub events: Vec<EventVerdict>,
    /// Per driven model.
    pub unattributed: Vec<usize>,
}

/// Judges the events of `level`; `base` is the static-threshold level (its events open the
/// drives' windows).
pub fn verdicts(
    loads: &Loads,
    level: &Level,
    base: &Level,
    critical: &Critical,
    drives: &[(Engine, Drive)],
) -> Result<Scored, RunnerError> {
    let window_of = |t: f64| base.events.partition_point(|e| e.start <= t);
    let mut events: Vec<EventVerdict> = level
        .events
        .par_iter()
        .map(|e| {
            let met = drives
                .iter()
                .map(|(_, d)| {
                    !d.entrainments
                        .iter()
                        .any(|en| en.time < e.start && en.reseated.is_none_or(|r| r > e.start))
                })
                .collect();
            Ok(EventVerdict {
                event: *e,
                window: window_of(e.start),
                samples: loads.samples_within(e.start, e.end()),
                icr_exact: critical.exact_impulse(e.duration, e.impulse)?,
                icr_eq5: critical.eq5_impulse(e.duration)?,
                met,
                entrained: vec![false; drives.len()],
            })
        })
        .collect::<Result<_, RunnerError>>()?;
    let mut unattributed = vec![0; drives.len()];
    for (j, (_, d)) in drives.iter().enumerate() {
        for en in &d.entrainments {
            let owner = events
                .iter()
                .rposition(|v| v.window == en.window && v.event.start <= en.time);
            match owner {
                Some(i) => {
                    events[i].entrained[j] = true;
                    events[i].met[j] = true;
                }
                None => unattributed[j] += 1,
            }
        }
    }
    Ok(Scored {
        f_over_w: level.f_over_w,
        events,
        unattributed,
    })
}

/// The confusion table of `predictor` against the model `reference` at one level.
pub fn confusion(
    scored: &Scored,
    reference: Engine,
    predictor: Predictor,
    drives: &[(Engine, Drive)],
) -> Confusion {
    let j = drives
        .iter()
        .position(|(e, _)| *e == reference)
        .expect("a driven reference");
    let pivot = drives.iter().position(|(e, _)| *e == Engine::Pivot);
    let mut c = Confusion::default();
    for v in scored.events.iter().filter(|v| v.met[j]) {
        let predicted = match predictor {
            Predictor::CriterionExact => v.by_exact(),
            Predictor::CriterionEq5 => v.by_eq5(),
            Predictor::PeakForce => true,
            Predictor::PivotDriven => pivot.is_some_and(|p| v.entrained[p]),
        };
        c.events += 1;
        match (predicted, v.entrained[j]) {
            (true, true) => c.hits += 1,
            (false, true) => c.misses += 1,
            (true, false) => c.false_alarms += 1,
            (false, false) => c.correct_rejections += 1,
        }
    }
    c.misses += scored.unattributed[j];
    c
}

fn flag(b: bool) -> &'static str {
    if b { "true" } else { "false" }
}

/// Writes `records/<name>_events.csv` (every event at every level, its verdicts and what each
/// model did), `records/<name>_entrainments.csv` and, for a made record of at most 2·10⁶
/// samples, `records/<name>_record.csv` (the record itself, to be reused); returns the files.
#[allow(clippy::too_many_arguments)]
pub fn write(
    out: &Path,
    name: &str,
    frame: &Frame,
    loads: &Loads,
    source: &Source,
    scored: &[Scored],
    drives: &[(Engine, Drive)],
) -> Result<Vec<PathBuf>, RunnerError> {
    let dir = out.join("records");
    std::fs::create_dir_all(&dir).map_err(|source| RunnerError::Io {
        path: dir.clone(),
        source,
    })?;
    let u = &frame.units;
    let i_scale = u.weight * u.t_ff;
    let mut text = String::from(
        "critical_f_over_w,event,start_s,duration_s,samples,peak_f_over_w,impulse_n_s,t_norm,i_norm,icr_exact_norm,icr_eq5_norm,criterion_exact,criterion_eq5",
    );
    for (e, _) in drives {
        let n = e.name();
        let _ = write!(text, ",met_{n},entrained_{n},lambda_{n},energy_start_{n}");
    }
    text.push('\n');
    for (li, s) in scored.iter().enumerate() {
        for (k, v) in s.events.iter().enumerate() {
            let e = &v.event;
            let _ = write!(
                text,
                "{:e},{k},{:e},{:e},{},{:e},{:e},{:e},{:e},{:e},{:e},{},{}",
                s.f_over_w,
                e.start,
                e.duration,
                v.samples,
                e.peak / u.weight,
                e.impulse,
                e.duration / u.t_ff,
                e.impulse / i_scale,
                v.icr_exact / i_scale,
                v.icr_eq5 / i_scale,
                flag(v.by_exact()),
                flag(v.by_eq5()),
            );
            for (j, (_, d)) in drives.iter().enumerate() {
                // λ and the start energy per event only at the static threshold: its events
                // are the windows.
                let window = d.windows.get(v.window).filter(|_| li == 0);
                let cell = |x: Option<f64>| x.map(|x| format!("{x:e}")).unwrap_or_default();
                let _ = write!(
                    text,
                    ",{},{},{},{}",
                    flag(v.met[j]),
                    flag(v.entrained[j]),
                    cell(window.and_then(|w| w.lambda)),
                    cell(window.and_then(|w| w.energy_start)),
                );
            }
            text.push('\n');
        }
    }
    let events = dir.join(format!("{name}_events.csv"));
    write_atomic(&events, text.as_bytes())?;
    let mut text = String::from("engine,time_s,t_norm,window,event,f_over_w_at_crest,reseated_s\n");
    let series = loads.along_series()?;
    for (e, d) in drives {
        for en in &d.entrainments {
            let event = d.windows.get(en.window).and_then(|w| w.event);
            let _ = writeln!(
                text,
                "{},{:e},{:e},{},{},{:e},{}",
                e.name(),
                en.time,
                en.time / u.t_ff,
                en.window,
                event.map(|k| k.to_string()).unwrap_or_default(),
                series.at(en.time) / u.weight,
                en.reseated.map(|r| format!("{r:e}")).unwrap_or_default()
            );
        }
    }
    let entrainments = dir.join(format!("{name}_entrainments.csv"));
    write_atomic(&entrainments, text.as_bytes())?;
    let mut files = vec![events, entrainments];
    if !matches!(source, Source::Csv(_)) && loads.times.len() <= 2_000_000 {
        let mut text = String::from("t_s,f_over_w,lift_over_w\n");
        for k in 0..loads.times.len() {
            let _ = writeln!(
                text,
                "{:e},{:e},{:e}",
                loads.times[k],
                loads.along[k] / u.weight,
                loads.up[k] / u.weight
            );
        }
        let record = dir.join(format!("{name}_record.csv"));
        write_atomic(&record, text.as_bytes())?;
        files.push(record);
    }
    Ok(files)
}
