//! Impulse events of a force record (paper Eq. 1) and the impulse criterion against the exact
//! model.
//!
//! An impulse event is a maximal interval over which the force stays above a critical level F_cr;
//! its impulse is I_i = ∫ F dt over the event (paper Eq. 1, after Diplas et al. 2008, Science
//! 322:717). The criterion predicts entrainment (mobility λ) when an event's impulse reaches the
//! critical impulse of a rectangular pulse of the same duration, I_cr(T_i) = F_cr(T_i) T_i, with
//! F_cr(T) the smallest rectangular force reaching λ in a pulse of length T (exact model or the
//! closed form). [`compare`] drives the exact model with the same record to see whether, when and
//! after which event the grain actually crossed the crest. [`TurbulentRecord`] makes seeded
//! synthetic records to try it on.

use entrain_base::random::{Spare, SplitMix64, Stream};

use crate::closed_form::{ClosedForm, Conventions};
use crate::error::{PivotError, Result, non_negative, positive};
use crate::exact::{Options, Outcome, critical_force, simulate};
use crate::forcing::{Forcing, Series, Shape};
use crate::geometry::Pivot;

/// One interval of a record over which F(t) > F_cr (paper Eq. 1).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ImpulseEvent {
    /// When the force rises above F_cr (s), interpolated between samples.
    pub start: f64,
    /// How long it stays above, T_i (s).
    pub duration: f64,
    /// Largest force in the event (N).
    pub peak: f64,
    /// I_i = ∫ F dt over the event (N s), exact for the linearly interpolated record.
    pub impulse: f64,
}

impl ImpulseEvent {
    /// When the force falls back to F_cr (s).
    pub fn end(&self) -> f64 {
        self.start + self.duration
    }

    /// Mean force over the event, I_i / T_i (N).
    pub fn mean_force(&self) -> f64 {
        self.impulse / self.duration
    }
}

/// An event being accumulated while scanning the record.
struct Open {
    start: f64,
    peak: f64,
    impulse: f64,
}

/// The impulse events of a record: the maximal intervals where the linearly interpolated force
/// exceeds `critical` (N, finite and ≥ 0), with the crossings interpolated between samples.
///
/// The impulse of each event is the exact integral of the piecewise-linear record over it
/// (trapezoids, with the end pieces cut at the interpolated crossings; paper Eq. 1 after Diplas et
/// al. 2008, Science 322:717). An event already open at the first sample starts there, and one
/// still open at the last sample ends there: both are clipped to the record, so their duration
/// and impulse are lower bounds. A force exactly equal to `critical` is not above it.
pub fn impulse_events(series: &Series, critical: f64) -> Result<Vec<ImpulseEvent>> {
    non_negative("critical force", critical)?;
    let (times, forces) = (series.times(), series.forces());
    let mut events = Vec::new();
    let mut open: Option<Open> = None;
    if forces[0] > critical {
        open = Some(Open {
            start: times[0],
            peak: forces[0],
            impulse: 0.0,
        });
    }
    for i in 1..times.len() {
        let (t0, t1) = (times[i - 1], times[i]);
        let (f0, f1) = (forces[i - 1], forces[i]);
        let (above0, above1) = (f0 > critical, f1 > critical);
        // Where the segment crosses the level (only used when exactly one end is above it).
        let crossing = || t0 + (critical - f0) / (f1 - f0) * (t1 - t0);
        match (above0, above1) {
            (true, true) => {
                if let Some(e) = open.as_mut() {
                    e.impulse += 0.5 * (f0 + f1) * (t1 - t0);
                    e.peak = e.peak.max(f1);
                }
            }
            (true, false) => {
                let tc = crossing().clamp(t0, t1);
                if let Some(e) = open.take() {
                    let impulse = e.impulse + 0.5 * (f0 + critical) * (tc - t0);
                    events.push(ImpulseEvent {
                        start: e.start,
                        duration: tc - e.start,
                        peak: e.peak,
                        impulse,
                    });
                }
            }
            (false, true) => {
                let tc = crossing().clamp(t0, t1);
                open = Some(Open {
                    start: tc,
                    peak: f1,
                    impulse: 0.5 * (critical + f1) * (t1 - tc),
                });
            }
            (false, false) => {}
        }
    }
    if let Some(e) = open {
        let end = times[times.len() - 1];
        events.push(ImpulseEvent {
            start: e.start,
            duration: end - e.start,
            peak: e.peak,
            impulse: e.impulse,
        });
    }
    Ok(events)
}

/// How the critical force F_cr(T) of a rectangular pulse is computed for the criterion.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Threshold {
    /// The exact rolling model ([`critical_force`], default options, to 1e-9 relative).
    Exact,
    /// The paper's closed form (Eq. 5) under the given conventions.
    ClosedForm(Conventions),
}

/// The impulse criterion for one pocket and one target mobility.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Criterion {
    /// The rolling geometry.
    pub pivot: Pivot,
    /// Target mobility λ (1: full entrainment over the crest).
    pub lambda: f64,
    /// How F_cr(T) is computed.
    pub threshold: Threshold,
}

/// The criterion's verdict on one event.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EventPrediction {
    /// The event.
    pub event: ImpulseEvent,
    /// I_cr(T_i) = F_cr(T_i) T_i of a rectangular pulse of the event's duration (N s).
    pub critical_impulse: f64,
    /// Whether the event's impulse reaches the critical impulse (predicted to reach λ).
    pub predicted: bool,
}

impl Criterion {
    /// The criterion with the exact model's thresholds.
    pub fn exact(pivot: Pivot, lambda: f64) -> Result<Self> {
        Ok(Self {
            pivot,
            lambda: positive("lambda", lambda)?,
            threshold: Threshold::Exact,
        })
    }

    /// The criterion with the closed form's thresholds (default conventions).
    pub fn closed_form(pivot: Pivot, lambda: f64) -> Result<Self> {
        Ok(Self {
            pivot,
            lambda: positive("lambda", lambda)?,
            threshold: Threshold::ClosedForm(Conventions::default()),
        })
    }

    /// F_cr(T): the smallest rectangular force (N) reaching λ in a pulse of duration T (s).
    pub fn critical_force(&self, duration: f64) -> Result<f64> {
        positive("duration", duration)?;
        positive("lambda", self.lambda)?;
        match self.threshold {
            Threshold::Exact => critical_force(
                &self.pivot,
                Shape::Rectangular,
                duration,
                self.lambda,
                &Options::decide_only(),
                1e-9,
            ),
            Threshold::ClosedForm(conventions) => {
                ClosedForm::with_conventions(self.pivot, conventions).force(duration, self.lambda)
            }
        }
    }

    /// I_cr(T) = F_cr(T) T (N s), the critical impulse of a rectangular pulse of duration T.
    pub fn critical_impulse(&self, duration: f64) -> Result<f64> {
        Ok(self.critical_force(duration)? * duration)
    }

    /// The verdict on each event: entrains if I_i ≥ I_cr(T_i) (Diplas et al. 2008, Science
    /// 322:717; paper Eq. 1).
    pub fn assess(&self, events: &[ImpulseEvent]) -> Result<Vec<EventPrediction>> {
        events
            .iter()
            .map(|&event| {
                let critical_impulse = self.critical_impulse(event.duration)?;
                Ok(EventPrediction {
                    event,
                    critical_impulse,
                    predicted: event.impulse >= critical_impulse,
                })
            })
            .collect()
    }
}

/// The criterion's predictions for a record next to the exact model driven by the same record.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Comparison {
    /// The verdict on every impulse event of the record, in time order.
    pub predictions: Vec<EventPrediction>,
    /// Index of the first event predicted to reach λ.
    pub first_predicted: Option<usize>,
    /// Whether the exact model reached the target λ.
    pub reached: bool,
    /// When the exact model's grain crossed the crest (s).
    pub crest_time: Option<f64>,
    /// Index of the event containing the crest crossing, or else the last one ending before it.
    pub crest_event: Option<usize>,
    /// The exact run.
    pub outcome: Outcome,
}

impl Comparison {
    /// Whether the criterion and the exact model agree that λ is (or is not) reached.
    pub fn agrees(&self) -> bool {
        self.first_predicted.is_some() == self.reached
    }
}

/// Finds the impulse events of `series` above `critical` (N; usually the static threshold
/// `pivot.static_threshold() * pivot.weight`), judges them with `criterion`, and runs the exact
/// model from rest at t = 0 under the same record (linearly interpolated, zero outside it).
///
/// `options` are passed to [`simulate`] except that the run always continues after the record
/// ends, so that a crest crossing after the last event is seen. The exact run starts at t = 0:
/// the part of a record before it is judged by the criterion but does not act on the grain.
pub fn compare(
    criterion: &Criterion,
    series: &Series,
    critical: f64,
    options: &Options,
) -> Result<Comparison> {
    let events = impulse_events(series, critical)?;
    let predictions = criterion.assess(&events)?;
    let first_predicted = predictions.iter().position(|p| p.predicted);
    let opts = Options {
        stop_after_forcing: false,
        ..*options
    };
    let outcome = simulate(&criterion.pivot, &Forcing::Tabulated(series.clone()), &opts)?;
    let crest_time = outcome.crest_time;
    let crest_event = crest_time.and_then(|tc| {
        events
            .iter()
            .position(|e| e.start <= tc && tc <= e.end())
            .or_else(|| events.iter().rposition(|e| e.end() < tc))
    });
    Ok(Comparison {
        predictions,
        first_predicted,
        reached: outcome.lambda >= criterion.lambda,
        crest_time,
        crest_event,
        outcome,
    })
}

/// Standard normal deviates by the Box–Muller transform, two per pair of uniforms.
#[derive(Debug, Clone)]
pub struct Normal {
    rng: SplitMix64,
    spare: Spare,
}

impl Normal {
    /// A generator for a seed; the same seed gives the same sequence.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: SplitMix64(seed),
            spare: Spare::default(),
        }
    }

    /// The next standard normal deviate.
    pub fn sample(&mut self) -> f64 {
        // Both uniforms from the open interval: the records and virtual experiments seeded so
        // far were made with this stream.
        let rng = &mut self.rng;
        self.spare.next(|| (rng.uniform_open(), rng.uniform_open()))
    }
}

/// A seeded synthetic turbulent-like force record.
///
/// The streamwise velocity is u = 1 + intensity · X, X an Ornstein–Uhlenbeck process of unit
/// variance and correlation time `integral_time`, started from its stationary law and advanced
/// exactly, X_{n+1} = X_n e^{−dt/τ} + √(1 − e^{−2dt/τ}) ξ_n. The force is the drag-like
/// F = mean_force · u|u| / (1 + intensity²), whose mean is `mean_force` while u stays positive
/// (the deficit from u < 0 is below 1e-5 of the mean for intensity ≤ 0.3).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TurbulentRecord {
    /// Mean force (N), finite and ≥ 0.
    pub mean_force: f64,
    /// Turbulence intensity, the standard deviation of u over its mean (≥ 0).
    pub intensity: f64,
    /// Correlation (integral) time τ of the velocity (s), > 0.
    pub integral_time: f64,
    /// Sampling interval (s), > 0.
    pub dt: f64,
    /// Length of the record (s), ≥ dt.
    pub duration: f64,
    /// Seed of the random sequence.
    pub seed: u64,
}

/// Longest record [`TurbulentRecord::generate`] makes, in samples.
pub const MAX_RECORD_SAMPLES: usize = 100_000_000;

impl TurbulentRecord {
    /// Number of samples of the record: ⌊duration/dt⌋ + 1 (at t = 0, dt, 2dt, …).
    pub fn samples(&self) -> Result<usize> {
        positive("dt", self.dt)?;
        positive("duration", self.duration)?;
        let steps = (self.duration / self.dt).floor();
        if steps < 1.0 {
            return Err(PivotError::BadInput {
                what: "turbulent record: the duration must hold at least one step dt",
            });
        }
        if steps >= MAX_RECORD_SAMPLES as f64 {
            return Err(PivotError::BadInput {
                what: "turbulent record: more than MAX_RECORD_SAMPLES samples",
            });
        }
        Ok(steps as usize + 1)
    }

    /// The standardised velocity fluctuation X at each sample (unit variance, mean 0).
    pub fn fluctuation(&self) -> Result<Vec<f64>> {
        let n = self.samples()?;
        let tau = positive("integral_time", self.integral_time)?;
        let rho = (-self.dt / tau).exp();
        let kick = (-(-2.0 * self.dt / tau).exp_m1()).sqrt();
        let mut normal = Normal::new(self.seed);
        let mut x = normal.sample();
        let mut out = Vec::with_capacity(n);
        out.push(x);
        for _ in 1..n {
            x = x * rho + kick * normal.sample();
            out.push(x);
        }
        Ok(out)
    }

    /// The force record, sampled at t = 0, dt, 2dt, … up to `duration`.
    pub fn generate(&self) -> Result<Series> {
        non_negative("mean_force", self.mean_force)?;
        non_negative("intensity", self.intensity)?;
        let x = self.fluctuation()?;
        let scale = self.mean_force / (1.0 + self.intensity * self.intensity);
        let times = (0..x.len()).map(|i| i as f64 * self.dt).collect();
        let forces = x
            .iter()
            .map(|&xi| {
                let u = 1.0 + self.intensity * xi;
                scale * u * u.abs()
            })
            .collect();
        Series::new(times, forces)
    }
}
