//! Fitting a rectangular pulse to a tracked trajectory on user data (paper §3.2): with the
//! duration unknown, with the track's origin not the resting centre, and with standard errors.
//!
//! The samples are (t, x, z): time from the pulse start (s; samples before it, t < 0, are the
//! grain at rest) and the centre's displacement along `pivot.downstream` and `pivot.up` (m).
//! With `offset`, the positions are taken to be measured from a point near rest but not at it
//! (a track's first frames): the model is the exact trajectory plus a constant (δx, δz), fitted
//! with the pulse — for each trial pulse the best offset is the mean residual, so it costs
//! nothing more.
//!
//! - [`fit_track_force`]: the force of a pulse of known duration ([`fit_force`]'s scan and
//!   Brent minimiser, with the offset and the samples before the pulse).
//! - [`fit_pulse`]: force and duration, Brent's minimiser over the duration with the force
//!   fitted inside at each trial duration (the profile of the sum of squares over T).
//! - [`evaluate`]: the residual and the offset of a given pulse.
//! - [`fit_errors`]: the usual nonlinear least-squares standard errors, s² (JᵀJ)⁻¹ with the
//!   Jacobian J of the predicted positions by central differences (the offset profiled out:
//!   each column of J less its mean over the x and over the z coordinates) and s² the residual
//!   variance per coordinate; valid when the tracking errors are independent, of one variance
//!   on x and z, and small enough for the model to be linear over them.
//!
//! [`fit_force`]: crate::electromagnet::fit_force
//!
//! ```
//! use entrain_pivot::electromagnet::predicted_positions;
//! use entrain_pivot::pulse_fit::fit_pulse;
//! use entrain_pivot::{Pivot, Pocket, Setting};
//!
//! let pocket = Pocket::tetrahedral(0.008, 0.008)?;
//! let pivot = Pivot::from_pocket(&pocket, &Setting::horizontal(0.0, 7850.0)?)?;
//! let (force, duration) = (2.0 * pivot.weight, 0.012);
//! let times: Vec<f64> = (0..=80).map(|k| k as f64 / 2000.0).collect();
//! let track: Vec<(f64, f64, f64)> = predicted_positions(&pivot, force, duration, &times)?
//!     .into_iter()
//!     .zip(&times)
//!     .map(|((x, z), &t)| (t, x, z))
//!     .collect();
//! let fit = fit_pulse(&pivot, &track, (0.002, 0.04), false)?;
//! assert!((fit.force / force - 1.0).abs() < 1e-5 && (fit.duration / duration - 1.0).abs() < 1e-5);
//! # Ok::<(), entrain_pivot::PivotError>(())
//! ```

use entrain_base::search::brent_min;

use crate::electromagnet::{minimise_over_force, predicted_positions};
use crate::error::{PivotError, Result, positive};
use crate::geometry::Pivot;

/// Trial durations of the coarse scan of [`fit_pulse`], log-spaced over the range given.
const SCAN_DURATIONS: usize = 24;
/// Relative tolerance of Brent's minimiser in the duration. The profile is smooth and its
/// minimum quadratic, so 1e-8 in T puts the sum of squares within ~1e-16 of its minimum, far
/// inside the force fit's own 1e-10.
const DURATION_RTOL: f64 = 1e-8;
/// The sum of squares standing in for a trial duration at which no force in the force fit's
/// range (up to 1000 W) fits: large, and finite so that Brent's parabolas stay finite.
const NO_FIT: f64 = 1e300;
/// Relative step of the central differences of [`fit_errors`]: the forward model is good to
/// ~1e-9 relative (its integrator's tolerance), so the difference's rounding is ~1e-5 of the
/// derivative, and its truncation error, O(h²), ~1e-8.
const DIFF_STEP: f64 = 1e-4;

/// The best-fit force of a pulse of known duration.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TrackFit {
    /// The force (N).
    pub force: f64,
    /// Root-mean-square distance between tracked and predicted centres (offset included),
    /// √(Σ|Δ|²/n) (m).
    pub rms: f64,
    /// The fitted offset (δx, δz) of the positions (m; zero without `offset`): the tracked
    /// positions are the model's plus it.
    pub offset: (f64, f64),
}

/// The best-fit rectangular pulse of a tracked trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PulseFit {
    /// The force (N).
    pub force: f64,
    /// The duration (s).
    pub duration: f64,
    /// Root-mean-square distance between tracked and predicted centres, √(Σ|Δ|²/n) (m).
    pub rms: f64,
    /// The fitted offset (δx, δz) (m; zero without `offset`).
    pub offset: (f64, f64),
    /// Whether the duration came out at an end of the range searched (the fit is then a bound,
    /// not a minimum: widen the range, or the data do not fix the duration).
    pub at_bound: bool,
}

/// The standard errors of a fitted pulse.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FitErrors {
    /// Standard error of the force (N).
    pub force: f64,
    /// Standard error of the duration (s), when it was fitted; infinite when the data do not
    /// fix it (the predicted positions do not change with it).
    pub duration: Option<f64>,
    /// Correlation of the force and duration estimates, when the duration was fitted and fixed.
    pub correlation: Option<f64>,
    /// The residual standard deviation per coordinate, s = √(Σ|Δ|²/(2n − p)) (m), p the
    /// parameters fitted (the offset's two included).
    pub residual: f64,
}

/// Samples usable by these fits: at least three, finite, times strictly increasing, at least
/// one at or after the pulse start.
fn check(samples: &[(f64, f64, f64)]) -> Result<()> {
    if samples.len() < 3 {
        return Err(PivotError::BadInput {
            what: "trajectory fit: at least three tracked samples are needed",
        });
    }
    for (i, &(t, x, z)) in samples.iter().enumerate() {
        if !(t.is_finite() && x.is_finite() && z.is_finite()) {
            return Err(PivotError::BadSeries {
                index: i,
                what: "time or position is not finite",
            });
        }
        if i > 0 && t <= samples[i - 1].0 {
            return Err(PivotError::BadSeries {
                index: i,
                what: "times are not strictly increasing",
            });
        }
    }
    if samples[samples.len() - 1].0 < 0.0 {
        return Err(PivotError::BadInput {
            what: "trajectory fit: no sample after the pulse start",
        });
    }
    Ok(())
}

/// The model's positions at the samples' times, flattened as x0, z0, x1, z1, …: at rest
/// before the pulse (t < 0), the exact model after it.
fn predict(
    pivot: &Pivot,
    force: f64,
    duration: f64,
    samples: &[(f64, f64, f64)],
) -> Result<Vec<f64>> {
    let first = samples
        .iter()
        .position(|s| s.0 >= 0.0)
        .unwrap_or(samples.len());
    let times: Vec<f64> = samples[first..].iter().map(|s| s.0).collect();
    let mut out = vec![0.0; 2 * first];
    out.extend(
        predicted_positions(pivot, force, duration, &times)?
            .into_iter()
            .flat_map(|(x, z)| [x, z]),
    );
    Ok(out)
}

/// The residuals of the samples against `predicted` (flattened as [`predict`]'s), less their
/// mean on x and on z with `offset`; and that offset.
fn residuals(
    samples: &[(f64, f64, f64)],
    predicted: &[f64],
    offset: bool,
) -> (Vec<f64>, (f64, f64)) {
    let mut r: Vec<f64> = samples
        .iter()
        .flat_map(|s| [s.1, s.2])
        .zip(predicted)
        .map(|(o, p)| o - p)
        .collect();
    let mut mean = (0.0, 0.0);
    if offset {
        let n = samples.len() as f64;
        mean = (
            r.iter().step_by(2).sum::<f64>() / n,
            r.iter().skip(1).step_by(2).sum::<f64>() / n,
        );
        for pair in r.chunks_exact_mut(2) {
            pair[0] -= mean.0;
            pair[1] -= mean.1;
        }
    }
    (r, mean)
}

fn sum_sq(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum()
}

/// The fit of a given pulse (F in N, T in s) to the samples: the root-mean-square distance
/// between tracked and predicted centres (m) and the best offset (δx, δz) (m; zero without
/// `offset`) — what a fit returns, for a pulse known from elsewhere (a stored fit).
pub fn evaluate(
    pivot: &Pivot,
    samples: &[(f64, f64, f64)],
    force: f64,
    duration: f64,
    offset: bool,
) -> Result<(f64, (f64, f64))> {
    check(samples)?;
    let (r, mean) = residuals(samples, &predict(pivot, force, duration, samples)?, offset);
    Ok(((sum_sq(&r) / samples.len() as f64).sqrt(), mean))
}

/// The force (N) of a rectangular pulse of known duration T (s) whose predicted trajectory
/// (plus a fitted offset, with `offset`) best fits the samples in least squares: the scan and
/// Brent minimiser of [`crate::electromagnet::fit_force`], to 1e-10 relative in F. Without
/// `offset` and with no sample before the pulse it is `fit_force`, to rounding.
pub fn fit_track_force(
    pivot: &Pivot,
    samples: &[(f64, f64, f64)],
    duration: f64,
    offset: bool,
) -> Result<TrackFit> {
    check(samples)?;
    positive("duration", duration)?;
    let cost = |force: f64| -> Result<f64> {
        Ok(sum_sq(
            &residuals(samples, &predict(pivot, force, duration, samples)?, offset).0,
        ))
    };
    let (force, sum) = minimise_over_force(pivot, cost)?;
    let (_, mean) = residuals(samples, &predict(pivot, force, duration, samples)?, offset);
    Ok(TrackFit {
        force,
        rms: (sum / samples.len() as f64).sqrt(),
        offset: mean,
    })
}

/// The force (N) and duration (s) of a rectangular pulse (plus an offset, with `offset`) whose
/// predicted trajectory best fits the samples in least squares, the duration searched in
/// `durations` (s, lo < hi).
///
/// The profile S(T) = min_F Σ|Δ|² is scanned at 24 log-spaced durations, and the best scan
/// point's neighbours bracket Brent's minimiser, run to 1e-8 relative in T; the force is then
/// fitted at that duration. A duration at which no force up to 1000 W fits counts as a very bad
/// fit; a range where none fits is [`PivotError::NoBracket`].
pub fn fit_pulse(
    pivot: &Pivot,
    samples: &[(f64, f64, f64)],
    durations: (f64, f64),
    offset: bool,
) -> Result<PulseFit> {
    let (lo, hi) = (
        positive("shortest duration", durations.0)?,
        positive("longest duration", durations.1)?,
    );
    if lo >= hi {
        return Err(PivotError::BadInput {
            what: "pulse fit: the duration range must have lo < hi",
        });
    }
    let n = samples.len() as f64;
    let cost = |duration: f64| -> Result<f64> {
        match fit_track_force(pivot, samples, duration, offset) {
            Ok(fit) => Ok(fit.rms * fit.rms * n),
            Err(PivotError::NoBracket { .. }) => Ok(NO_FIT),
            Err(e) => Err(e),
        }
    };
    let ratio = (hi / lo).ln();
    let at = |i: usize| lo * (ratio * i as f64 / (SCAN_DURATIONS - 1) as f64).exp();
    let mut best = (0, f64::INFINITY);
    for i in 0..SCAN_DURATIONS {
        let c = cost(at(i))?;
        if c < best.1 {
            best = (i, c);
        }
    }
    if best.1 >= NO_FIT {
        return Err(PivotError::NoBracket {
            what: "pulse duration fitting the trajectory",
            lo,
            hi,
        });
    }
    let a = at(best.0.saturating_sub(1));
    let b = at((best.0 + 1).min(SCAN_DURATIONS - 1));
    let (duration, sum) = brent_min(cost, a, b, DURATION_RTOL)?;
    let duration = if sum <= best.1 { duration } else { at(best.0) };
    let fit = fit_track_force(pivot, samples, duration, offset)?;
    // Brent never evaluates the ends themselves: a minimum within its tolerance of an end of
    // the whole range is that end.
    let near = |end: f64| (duration - end).abs() <= 1e3 * DURATION_RTOL * end;
    Ok(PulseFit {
        force: fit.force,
        duration,
        rms: fit.rms,
        offset: fit.offset,
        at_bound: near(lo) || near(hi),
    })
}

/// The central difference of the predicted positions in one parameter (per unit of it), less
/// its mean over the x and over the z coordinates with `offset` (the offset profiled out).
fn derivative(plus: &[f64], minus: &[f64], step: f64, offset: bool) -> Vec<f64> {
    let mut d: Vec<f64> = plus
        .iter()
        .zip(minus)
        .map(|(p, m)| (p - m) / (2.0 * step))
        .collect();
    if offset {
        let n = (d.len() / 2) as f64;
        let mean = (
            d.iter().step_by(2).sum::<f64>() / n,
            d.iter().skip(1).step_by(2).sum::<f64>() / n,
        );
        for pair in d.chunks_exact_mut(2) {
            pair[0] -= mean.0;
            pair[1] -= mean.1;
        }
    }
    d
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Standard errors of a pulse (force F in N, duration T in s) fitted to `samples`, with
/// `duration_fitted` saying whether T was fitted too or known, and `offset` whether an offset
/// was: the square roots of the diagonal of s² (JᵀJ)⁻¹, where J holds the derivatives of the 2n
/// predicted coordinates in F (and T) by central differences (steps 1e-4 of each), each less
/// its mean over the x and the z coordinates with `offset` — the offset's own columns projected
/// out, which is exact for parameters that enter linearly — and s² = Σ|Δ|²/(2n − p), p counting
/// the offset's two.
///
/// When JᵀJ is singular to rounding (the positions do not depend on T: a pulse that ends after
/// the last sample) the duration's error is infinite and the force's is the one-parameter one.
pub fn fit_errors(
    pivot: &Pivot,
    samples: &[(f64, f64, f64)],
    force: f64,
    duration: f64,
    duration_fitted: bool,
    offset: bool,
) -> Result<FitErrors> {
    check(samples)?;
    positive("force", force)?;
    positive("duration", duration)?;
    let params = usize::from(duration_fitted) + 1 + if offset { 2 } else { 0 };
    if 2 * samples.len() <= params {
        return Err(PivotError::BadInput {
            what: "fit errors: more coordinates than fitted parameters are needed",
        });
    }
    let (r, _) = residuals(samples, &predict(pivot, force, duration, samples)?, offset);
    let residual = (sum_sq(&r) / (r.len() - params) as f64).sqrt();
    let hf = DIFF_STEP * force;
    let jf = derivative(
        &predict(pivot, force + hf, duration, samples)?,
        &predict(pivot, force - hf, duration, samples)?,
        hf,
        offset,
    );
    let aff = dot(&jf, &jf);
    let one = residual / aff.sqrt();
    if !duration_fitted {
        return Ok(FitErrors {
            force: one,
            duration: None,
            correlation: None,
            residual,
        });
    }
    let ht = DIFF_STEP * duration;
    let jt = derivative(
        &predict(pivot, force, duration + ht, samples)?,
        &predict(pivot, force, duration - ht, samples)?,
        ht,
        offset,
    );
    let (att, aft) = (dot(&jt, &jt), dot(&jf, &jt));
    let det = aff * att - aft * aft;
    // Singular to the differences' accuracy (~1e-5 relative in each derivative): T is not
    // determined by these positions.
    if det.is_nan() || det <= 1e-9 * aff * att {
        return Ok(FitErrors {
            force: one,
            duration: Some(f64::INFINITY),
            correlation: None,
            residual,
        });
    }
    let s2 = residual * residual;
    let (var_f, var_t, cov) = (s2 * att / det, s2 * aff / det, -s2 * aft / det);
    Ok(FitErrors {
        force: var_f.sqrt(),
        duration: Some(var_t.sqrt()),
        correlation: Some(cov / (var_f * var_t).sqrt()),
        residual,
    })
}
