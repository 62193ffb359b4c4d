//! Fitting each shot, the constant c, and the study's table of fits.
//!
//! A shot's unit (resumable by key) fits the pulse and stores F/W and T in its row; everything
//! else — the residual, the standard errors, λ of the model and of the largest θ observed — is
//! derived from the stored F/W and T, so a resumed run gives the same table and figures.

use std::path::{Path, PathBuf};
use std::time::Instant;

use entrain_pivot::electromagnet::{Class, ConstantFit, fit_constant_relative, theta_of_position};
use entrain_pivot::pulse_fit::{FitErrors, evaluate, fit_errors, fit_pulse, fit_track_force};
use entrain_pivot::reference::rectangular_mobility;
use entrain_pivot::{Pivot, Shape};
use serde::Serialize;

use super::input::Track;
use super::{Origin, Shot, TrackedSpec};
use crate::RunnerError;
use crate::context::Context;
use crate::level::Engine;
use crate::results::{Case, Id, Kind, Measured, Observed, Row, write_atomic};
use crate::sink::{Sink, since};
use crate::units::impulse_norm;

/// One shot, fitted, with what is derived from its fit.
pub(super) struct Fitted<'a> {
    /// The shot as written.
    pub shot: &'a Shot,
    /// Its file, read.
    pub track: &'a Track,
    /// Its row in `results.csv`.
    pub row: Row,
    /// The fitted force (N), from the row's F/W.
    pub force: f64,
    /// The pulse's duration (s): given, or fitted.
    pub duration: f64,
    /// What is derived from them.
    pub derived: Derived,
}

/// What follows from a shot's fitted pulse.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Derived {
    /// Root-mean-square distance between the tracked and the fitted centres (m).
    pub rms: f64,
    /// The offset of the tracked positions from the model's (δx, δz) (m): fitted with
    /// `FirstFrame`, zero with `Rest`.
    pub offset: (f64, f64),
    /// Standard errors of the fit.
    pub errors: FitErrors,
    /// λ of the fitted pulse by the exact model (0 at or below the static threshold).
    pub lambda_model: f64,
    /// θ of each fitted sample, from its position less the offset (rad).
    pub theta: Vec<f64>,
    /// The largest θ of the fitted samples smoothed by a local quadratic through 11 frames
    /// (rad): the largest raw θ is biased upwards by the noise.
    pub theta_max: f64,
    /// λ of the largest θ observed, Eq. 6 (1 once past the crest; ≥ 0).
    pub lambda_observed: f64,
    /// Root-mean-square displacement out of the rolling plane (m; 0 for pixels).
    pub off_plane: f64,
}

/// Frames of the local quadratic that smooths θ for its largest value.
const SMOOTH_FRAMES: usize = 11;

/// Each (t, θ) smoothed by the least-squares quadratic through the [`SMOOTH_FRAMES`] frames
/// nearest to it (the first and last windows serve the frames at the ends); the values as they
/// are when there are fewer frames.
pub(super) fn smoothed(points: &[(f64, f64)]) -> Vec<f64> {
    let n = points.len();
    if n < SMOOTH_FRAMES {
        return points.iter().map(|p| p.1).collect();
    }
    (0..n)
        .map(|i| {
            let lo = i.saturating_sub(SMOOTH_FRAMES / 2).min(n - SMOOTH_FRAMES);
            let w = &points[lo..lo + SMOOTH_FRAMES];
            let t0 = points[i].0;
            // Normal equations of θ = a + b τ + c τ², τ = t − t_i, in the moments of τ.
            let mut m = [0.0; 5];
            let mut r = [0.0; 3];
            for &(t, th) in w {
                let tau = t - t0;
                let mut p = 1.0;
                for (k, mk) in m.iter_mut().enumerate() {
                    *mk += p;
                    if k < 3 {
                        r[k] += p * th;
                    }
                    p *= tau;
                }
            }
            let det3 = |a: [[f64; 3]; 3]| {
                a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
                    - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
                    + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
            };
            let g = [[m[0], m[1], m[2]], [m[1], m[2], m[3]], [m[2], m[3], m[4]]];
            let mut ga = g;
            for (row, rk) in ga.iter_mut().zip(r) {
                row[0] = rk;
            }
            det3(ga) / det3(g)
        })
        .collect()
}

/// A rectangular pulse's failure to fit a file: the data, not the scenario, are at fault.
fn fit_error(track: &Track, e: impl std::fmt::Display) -> RunnerError {
    RunnerError::Scenario {
        file: track.file.display().to_string(),
        location: None,
        field: "fit".into(),
        message: format!("no rectangular pulse fits this track: {e}"),
    }
}

/// The paper's class of λ, as a row's outcome.
fn class_of(lambda: f64) -> Observed {
    match Class::of(lambda) {
        Class::Below => Observed::Below,
        Class::Near => Observed::Near,
        Class::Moved => Observed::Moved,
    }
}

/// The durations searched when a shot's is not given: the study's range, else two median
/// frame intervals to the last fitted sample.
fn duration_range(spec: &TrackedSpec, samples: &[(f64, f64, f64)], step: f64) -> (f64, f64) {
    spec.duration_range.unwrap_or_else(|| {
        let last = samples.last().map_or(0.0, |s| s.0);
        (2.0 * step, last)
    })
}

/// Whether the study fits an offset: positions from the first frames, not from rest.
fn offset(spec: &TrackedSpec) -> bool {
    spec.origin == Origin::FirstFrame
}

/// Everything derived from a fitted pulse (F in N, T in s) on a track.
pub(super) fn derive(
    spec: &TrackedSpec,
    pivot: &Pivot,
    shot: &Shot,
    track: &Track,
    force: f64,
    duration: f64,
) -> Result<Derived, RunnerError> {
    let samples = track.samples(shot.start);
    let with_offset = offset(spec);
    let (rms, shift) = evaluate(pivot, &samples, force, duration, with_offset)?;
    let errors = fit_errors(
        pivot,
        &samples,
        force,
        duration,
        shot.duration.is_none(),
        with_offset,
    )?;
    let lambda_model = if force <= pivot.static_threshold() * pivot.weight {
        0.0
    } else {
        rectangular_mobility(pivot, force, duration)?
    };
    let theta: Vec<f64> = samples
        .iter()
        .map(|&(_, x, z)| theta_of_position(pivot, x - shift.0, z - shift.1))
        .collect();
    let points: Vec<(f64, f64)> = samples
        .iter()
        .zip(&theta)
        .map(|(s, &th)| (s.0, th))
        .collect();
    let theta_max = smoothed(&points)
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max);
    let fitted = &track.frames[track.fitted.clone()];
    let off2: f64 = fitted.iter().map(|f| f.off * f.off).sum();
    Ok(Derived {
        rms,
        offset: shift,
        errors,
        lambda_model,
        theta,
        theta_max,
        lambda_observed: pivot.mobility_at(theta_max.min(pivot.theta_crest)).max(0.0),
        off_plane: (off2 / fitted.len() as f64).sqrt(),
    })
}

/// The note of a shot's row: the fit in words.
fn note(ctx: &Context, shot: &Shot, track: &Track, force: f64, d: &Derived) -> String {
    let u = &ctx.units;
    let duration = match (shot.duration, d.errors.duration) {
        (Some(t), _) => format!("{:.4} ms given", 1e3 * t),
        (None, Some(se)) => format!("fitted ± {:.3} ms", 1e3 * se),
        (None, None) => "fitted".to_string(),
    };
    format!(
        "F = {force:.6e} N, F/W ± {:.3e}; T {duration}; rms {:.3e} m over {} of {} samples{}; λ observed {:.4} ({})",
        u.f_over_w(d.errors.force),
        d.rms,
        track.fitted.len(),
        track.frames.len(),
        if track.landed {
            " (to the landing)"
        } else {
            ""
        },
        d.lambda_observed,
        class_of(d.lambda_observed).name()
    )
}

/// Fits one shot: its row's values.
fn fit_shot(
    spec: &TrackedSpec,
    ctx: &Context,
    shot: &Shot,
    track: &Track,
) -> Result<Measured, RunnerError> {
    let clock = Instant::now();
    let pivot = &ctx.pivot;
    let samples = track.samples(shot.start);
    let (force, duration, converged) = match shot.duration {
        Some(t) => (
            fit_track_force(pivot, &samples, t, offset(spec))
                .map_err(|e| fit_error(track, e))?
                .force,
            t,
            true,
        ),
        None => {
            let range = duration_range(spec, &samples, track.step);
            if !(range.0 > 0.0 && range.0 < range.1) {
                return Err(fit_error(
                    track,
                    format!(
                        "the durations to search, {:e} to {:e} s, are empty: give the shot's `duration` or the study's `duration_range`",
                        range.0, range.1
                    ),
                ));
            }
            let fit =
                fit_pulse(pivot, &samples, range, offset(spec)).map_err(|e| fit_error(track, e))?;
            (fit.force, fit.duration, !fit.at_bound)
        }
    };
    // The force as the row stores it (F/W), so that a resumed run derives the same values.
    let u = &ctx.units;
    let f_over_w = u.f_over_w(force);
    let force = u.force(f_over_w);
    let d = derive(spec, pivot, shot, track, force, duration)?;
    let t_norm = u.t_norm(duration);
    Ok(Measured {
        outcome: Some(class_of(d.lambda_model)),
        f_over_w: Some(f_over_w),
        t_s: Some(duration),
        t_norm: Some(t_norm),
        i_norm: Some(impulse_norm(Shape::Rectangular, f_over_w, t_norm)),
        lambda_reached: Some(d.lambda_model),
        converged: converged && d.errors.duration.is_none_or(f64::is_finite),
        runs: 0,
        wall_s: since(clock),
        note: note(ctx, shot, track, force, &d),
        ..Measured::default()
    })
}

/// The identity of a shot's row: keyed by its name and its file's fingerprint.
fn shot_id(spec: &TrackedSpec, shot: &Shot, track: &Track) -> Id {
    Id {
        study: spec.name.clone(),
        kind: Kind::Tracked,
        engine: Engine::Pivot,
        target: None,
        case: Some(Case::Track {
            voltage: shot.voltage,
        }),
        key: format!("track:{}:{:016x}", track.name, track.fingerprint),
    }
}

/// Fits every shot (in parallel, resumed by key) and derives the rest from each row.
pub(super) fn shots<'a>(
    spec: &'a TrackedSpec,
    ctx: &Context,
    sink: &Sink,
    tracks: &'a [Track],
) -> Result<Vec<Fitted<'a>>, RunnerError> {
    let units: Vec<usize> = (0..tracks.len()).collect();
    let rows = sink.units(
        &spec.name,
        &units,
        |&i| shot_id(spec, &spec.shots[i], &tracks[i]),
        // A two-parameter fit costs about 50 force fits.
        |&i| {
            let per = if spec.shots[i].duration.is_some() {
                1.0
            } else {
                50.0
            };
            per * tracks[i].fitted.len() as f64
        },
        |&i| fit_shot(spec, ctx, &spec.shots[i], &tracks[i]),
    )?;
    rows.into_iter()
        .zip(spec.shots.iter().zip(tracks))
        .map(|(row, (shot, track))| {
            let (Some(f_over_w), Some(duration)) = (row.m.f_over_w, row.m.t_s) else {
                return Err(RunnerError::Resume {
                    path: sink.out().join("results.csv"),
                    message: format!(
                        "the row of {} has no F/W or T: start afresh with --force",
                        row.id.key
                    ),
                });
            };
            let force = ctx.units.force(f_over_w);
            let derived = derive(spec, &ctx.pivot, shot, track, force, duration)?;
            Ok(Fitted {
                shot,
                track,
                row,
                force,
                duration,
                derived,
            })
        })
        .collect()
}

/// The fit of c and its row.
pub(super) struct ConstantRow {
    /// The fit.
    pub fit: ConstantFit,
    /// Its row in `results.csv`.
    pub row: Row,
}

/// Fits c of F = c V² to the shots with a voltage (none: no fit), as one resumable unit keyed by
/// a fingerprint of its (V², F) pairs.
pub(super) fn constant(
    spec: &TrackedSpec,
    sink: &Sink,
    fitted: &[Fitted<'_>],
) -> Result<Option<ConstantRow>, RunnerError> {
    let pairs: Vec<(f64, f64)> = fitted
        .iter()
        .filter_map(|f| f.shot.voltage.map(|v| (v * v, f.force)))
        .collect();
    if pairs.is_empty() {
        return Ok(None);
    }
    let fit = fit_constant_relative(&pairs)?;
    let bits = pairs
        .iter()
        .flat_map(|p| [p.0.to_bits(), p.1.to_bits()])
        .flat_map(u64::to_le_bytes);
    let key = format!("fit_c:{:016x}", crate::outdir::fnv1a(bits));
    let id = |_: &()| Id {
        study: spec.name.clone(),
        kind: Kind::Tracked,
        engine: Engine::Pivot,
        target: None,
        case: Some(Case::FitC),
        key: key.clone(),
    };
    let rows = sink.units(
        &spec.name,
        &[()],
        id,
        |_| 1.0,
        |_| {
            Ok(Measured {
                converged: true,
                c: Some((fit.c, fit.ci95)),
                note: format!(
                    "c = {:.6e} N/V², 95 % interval [{:.6e}, {:.6e}], se {:.3e}, from {} shots (relative fit: the mean of F/V²)",
                    fit.c, fit.ci95.0, fit.ci95.1, fit.standard_error, fit.n
                ),
                ..Measured::default()
            })
        },
    )?;
    Ok(rows.into_iter().next().map(|row| ConstantRow { fit, row }))
}

/// One line of `tracked_<name>.csv`: a shot's whole fit (docs/records.md).
#[derive(Debug, Serialize)]
struct TableRow<'a> {
    shot: &'a str,
    file: String,
    voltage_v: Option<f64>,
    duration_fitted: bool,
    f_n: f64,
    f_se_n: f64,
    f_over_w: f64,
    f_over_w_se: f64,
    t_s: f64,
    t_se_s: Option<f64>,
    correlation_f_t: Option<f64>,
    impulse_n_s: f64,
    impulse_se_n_s: f64,
    i_norm: f64,
    lambda_model: f64,
    class_model: &'static str,
    theta_max_rad: f64,
    lambda_observed: f64,
    class_observed: &'static str,
    rms_m: f64,
    residual_sd_m: f64,
    offset_x_m: f64,
    offset_z_m: f64,
    off_plane_rms_m: f64,
    samples_fitted: usize,
    samples_after_start: usize,
    samples_in_file: usize,
    to_landing: bool,
    converged: bool,
}

/// The standard error of the impulse F T from those of F and T and their correlation.
pub(super) fn impulse_se(force: f64, duration: f64, e: &FitErrors) -> f64 {
    match (e.duration, e.correlation) {
        (Some(st), Some(r)) => {
            let var = (duration * e.force).powi(2)
                + (force * st).powi(2)
                + 2.0 * force * duration * r * e.force * st;
            var.max(0.0).sqrt()
        }
        (Some(st), None) => st * force,
        _ => duration * e.force,
    }
}

/// Writes `tracked_<name>.csv` in `out` (whole, through a temporary file): one line per shot.
pub(super) fn write_table(
    spec: &TrackedSpec,
    ctx: &Context,
    out: &Path,
    fitted: &[Fitted<'_>],
) -> Result<PathBuf, RunnerError> {
    let u = &ctx.units;
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(vec![]);
    let path = out.join(format!("tracked_{}.csv", spec.name));
    let io = |e: csv::Error| RunnerError::Io {
        path: path.clone(),
        source: std::io::Error::other(e.to_string()),
    };
    for f in fitted {
        let (d, e) = (&f.derived, &f.derived.errors);
        w.serialize(TableRow {
            shot: &f.track.name,
            file: f.shot.file.clone(),
            voltage_v: f.shot.voltage,
            duration_fitted: f.shot.duration.is_none(),
            f_n: f.force,
            f_se_n: e.force,
            f_over_w: u.f_over_w(f.force),
            f_over_w_se: u.f_over_w(e.force),
            t_s: f.duration,
            t_se_s: e.duration,
            correlation_f_t: e.correlation,
            impulse_n_s: f.force * f.duration,
            impulse_se_n_s: impulse_se(f.force, f.duration, e),
            i_norm: u.f_over_w(f.force) * u.t_norm(f.duration),
            lambda_model: d.lambda_model,
            class_model: class_of(d.lambda_model).name(),
            theta_max_rad: d.theta_max,
            lambda_observed: d.lambda_observed,
            class_observed: class_of(d.lambda_observed).name(),
            rms_m: d.rms,
            residual_sd_m: e.residual,
            offset_x_m: d.offset.0,
            offset_z_m: d.offset.1,
            off_plane_rms_m: d.off_plane,
            samples_fitted: f.track.fitted.len(),
            samples_after_start: f.track.fitted.end - f.track.after,
            samples_in_file: f.track.frames.len(),
            to_landing: f.track.landed,
            converged: f.row.m.converged,
        })
        .map_err(io)?;
    }
    let bytes = w.into_inner().map_err(|e| RunnerError::Io {
        path: path.clone(),
        source: std::io::Error::other(e.to_string()),
    })?;
    write_atomic(&path, &bytes)?;
    Ok(path)
}
