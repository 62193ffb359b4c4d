//! The electromagnet study (paper §3, Figs. 4–7) as a virtual experiment.
//!
//! 1. **Sweep** (§3.1, Fig. 4): every pulse (V, T) of the grid is applied to the grain as a
//!    rectangular force F = c V² of duration T; its mobility λ comes from the exact rolling model
//!    ([`entrain_pivot::electromagnet::sweep`], by quadrature) and its class is the paper's:
//!    `below` (λ < 0.5), `near` (0.5 ≤ λ < 1, "prior to movement"), `moved` (λ ≥ 1, "movement").
//! 2. **Calibration** (§3.2, Figs. 5–6): along `tracked` voltages the near-critical shot — the
//!    shortest grid duration that moves the grain (1 ≤ λ ≤ `near_critical_max`) — is "filmed":
//!    its exact trajectory (x, z of the centre) is sampled at the camera's frame rate and seeded
//!    Gaussian noise is added. The force is fitted to each tracked trajectory
//!    ([`entrain_pivot::electromagnet::fit_force`]), then c to the (V², F) pairs.
//! 3. **Figures**: `fig4_electromagnet` (T in ms against V², shots by class, λ curves of Eq. 5
//!    and of the exact model converted to V² through c) and `fig7_phase` (θ' against θ of a few
//!    tracked shots, with the fitted force, as the paper draws them).
//!
//! Rows (`results.csv`): one per shot (`engine = pivot`, `level` = class, `runs = 1`), one per
//! force fit (`level = fit_force`, `error` = F_fit/(c V²) − 1, `runs = 0`: the fit does not
//! report how many forward runs it took) and one for c (`level = fit_c`, `error` = c_fit/c − 1,
//! the interval in `note`). `wall_s` is measured per row (for `fit_c`: the whole calibration).
//!
//! The synthetic tracker samples the same forward model the fit uses
//! ([`entrain_pivot::electromagnet::predicted_positions`]): in a virtual experiment the model *is*
//! the truth, so without noise the calibration checks the inversion alone (the pivot crate checks
//! the forward model against an independent solution, to 3e-11 m).
//!
//! In a scenario (every field may be left out; these are the defaults, `voltages` and
//! `durations` abbreviated — the defaults are the paper's whole grid, [`Grid::paper`]):
//!
//! ```ron
//! (
//!     c: 1.2e-3,                      // N/V²
//!     voltages: [2.5, 2.75, /* … */ 15.0],          // V
//!     durations: [0.003, 0.005, /* … */ 0.075],      // s
//!     lambda_levels: [0.27, 0.5, 1.0, 3.7],
//!     exact_curves: true,
//!     tracked: 5,
//!     near_critical_max: 1.5,
//!     frame_rate: 2100.0,             // frames/s
//!     track_window: 0.06,             // s
//!     tracking_noise: 8e-5,           // m
//!     seed: 2008,
//!     phase_curves: 3,
//! )
//! ```

use std::path::{Path, PathBuf};
use std::time::Instant;

mod figures;

use entrain_pivot::electromagnet::{
    Class, ConstantFit, Electromagnet, Grid, Response, fit_constant_relative, fit_force,
    predicted_positions, sweep,
};
use entrain_pivot::impulse::Normal;
use entrain_pivot::{Pivot, Shape};
use serde::{Deserialize, Serialize};

use super::{Output, StudySpec};
use crate::RunnerError;
use crate::context::Context;
use crate::level::Engine;
use crate::limits::Plan;
use crate::results::{Case, Id, Kind, Measured, Observed, Row};
use crate::sink::{Sink, since};
use crate::units::{Units, impulse_norm};

/// Largest number of shots (voltages × durations) a study may ask for.
const MAX_SHOTS: usize = 100_000;
/// Largest number of λ levels (Fig. 4 has four dash patterns; eight lines stay readable).
const MAX_LEVELS: usize = 8;
/// Largest number of phase trajectories in Fig. 7 (one palette colour each).
const MAX_PHASE: usize = 8;
/// Points of each λ curve of Fig. 4.
const CURVE_POINTS: usize = 240;
/// Palette index of the exact model's λ curves in Fig. 4 (reddish purple; the classes use 0–2).
const EXACT_COLOUR: usize = 3;

/// The electromagnet study as written in a RON scenario; every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ElectromagnetSpec {
    /// Magnet constant c of F_e = c V² (N/V²) that generates the virtual experiment; finite and
    /// in (0, 1]. Default 1.2e-3: illustrative (the paper gives none), 2.5 V is then just above
    /// the static threshold of the paper's 8 mm steel grain and 15 V about 13 W.
    pub c: f64,
    /// Voltages V of the sweep (V): 1 to 1000 values, each in (0, 1e4], strictly increasing.
    /// Default: the paper's 2.5 to 15 V in 0.25 V steps (51 values).
    pub voltages: Vec<f64>,
    /// Pulse durations T of the sweep (s): 1 to 1000 values, finite, in (0, 10], strictly
    /// increasing. Default: the paper's 3, 5, …, 21 ms, 25, 29, …, 73 ms and 75 ms (24 values).
    pub durations: Vec<f64>,
    /// Mobility levels λ of the theory curves of Fig. 4: 1 to 8 values, each finite and in
    /// (0, 100]. Default [0.27, 0.5, 1.0, 3.7]: the class boundaries 0.5 and 1 (§3.1) and the
    /// paper's sub-critical and three-pocket levels (§4).
    pub lambda_levels: Vec<f64>,
    /// Also draw the exact model's λ curves in Fig. 4, next to Eq. 5's (default true).
    pub exact_curves: bool,
    /// Near-critical shots tracked and refitted, one per voltage, spread evenly over the
    /// voltages that have one (see `near_critical_max`): 2 to the number of voltages (default 5).
    pub tracked: usize,
    /// Largest λ of a near-critical shot. Along each voltage the near-critical shot is the
    /// shortest duration that moves the grain (λ ≥ 1), if its λ is at most this; finite, in
    /// [1, 100] (default 1.5: on the paper's grid at c = 1.2e-3 the first moving shot of
    /// 6.25–6.5 V, 7.5–8.25 V and every voltage above 9.25 V, at the short durations where the
    /// grid is coarse, goes past it, up to λ = 10.9 at 15 V; 21 of the 50 moving voltages remain).
    pub near_critical_max: f64,
    /// Frame rate of the synthetic camera (frames/s), finite, in [100, 1e6] (default 2100, the
    /// paper's Phantom v4.2 at full resolution).
    pub frame_rate: f64,
    /// Tracking window from the pulse start (s), finite, in (0, 1], at least 2 frame intervals
    /// long (default 0.06).
    pub track_window: f64,
    /// Standard deviation of the tracking noise on each of x and z (m), finite, in [0, 0.01]
    /// (default 8e-5, 1 % of the paper's 8 mm grain).
    pub tracking_noise: f64,
    /// Seed of the tracking noise: any integer in [0, 2⁶⁴) (default 2008).
    pub seed: u64,
    /// Tracked shots whose phase trajectory Fig. 7 draws, spread evenly over them: 1 to
    /// min(`tracked`, 8) (default 3, as the paper's T = 9, 15 and 70 ms).
    pub phase_curves: usize,
}

impl Default for ElectromagnetSpec {
    fn default() -> Self {
        let grid = Grid::paper();
        Self {
            c: 1.2e-3,
            voltages: grid.voltages,
            durations: grid.durations,
            lambda_levels: vec![0.27, 0.5, 1.0, 3.7],
            exact_curves: true,
            tracked: 5,
            near_critical_max: 1.5,
            frame_rate: 2100.0,
            track_window: 0.06,
            tracking_noise: 8e-5,
            seed: 2008,
            phase_curves: 3,
        }
    }
}

/// The outcome of [`run`]: the rows, the calibrated constant and the figures written.
#[derive(Debug, Clone, PartialEq)]
pub struct ElectromagnetReport {
    /// One row per shot (voltages outer, durations inner), then one per force fit, then `fit_c`.
    pub rows: Vec<Row>,
    /// The fitted magnet constant c (N/V²).
    pub c_fitted: f64,
    /// Its Student-t 95 % confidence interval (N/V²).
    pub c_interval: (f64, f64),
    /// The files written: `fig4_electromagnet` and `fig7_phase`, each `.svg` then `.png`.
    pub figures: Vec<PathBuf>,
}

/// A field that is wrong, and why (with its valid range).
type Invalid = (&'static str, String);

fn check_range(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    open_lo: bool,
) -> Result<(), Invalid> {
    let bracket = if open_lo { "(" } else { "[" };
    entrain_base::check::within(value, (lo, hi), (open_lo, false), "")
        .map(|_| ())
        .map_err(|_| {
            (
                field,
                format!("must be finite and in {bracket}{lo:e}, {hi:e}], got {value}"),
            )
        })
}

fn check_list(
    field: &'static str,
    values: &[f64],
    max_len: usize,
    hi: f64,
    increasing: bool,
) -> Result<(), Invalid> {
    let range = if increasing {
        format!("1 to {max_len} values, each finite and in (0, {hi:e}], strictly increasing")
    } else {
        format!("1 to {max_len} values, each finite and in (0, {hi:e}]")
    };
    if values.is_empty() || values.len() > max_len {
        return Err((
            field,
            format!("must hold {range}; got {} values", values.len()),
        ));
    }
    for (i, &v) in values.iter().enumerate() {
        if !(v.is_finite() && v > 0.0 && v <= hi) {
            return Err((field, format!("must hold {range}; value {i} is {v}")));
        }
        if increasing && i > 0 && v <= values[i - 1] {
            return Err((
                field,
                format!(
                    "must hold {range}; value {i} ({v}) is not above the one before ({})",
                    values[i - 1]
                ),
            ));
        }
    }
    Ok(())
}

fn check(spec: &ElectromagnetSpec) -> Result<(), Invalid> {
    check_range("c", spec.c, 0.0, 1.0, true)?;
    check_list("voltages", &spec.voltages, 1000, 1e4, true)?;
    check_list("durations", &spec.durations, 1000, 10.0, true)?;
    let shots = spec.voltages.len() * spec.durations.len();
    if shots > MAX_SHOTS {
        return Err((
            "durations",
            format!("voltages × durations must be at most {MAX_SHOTS} shots; got {shots}"),
        ));
    }
    check_list(
        "lambda_levels",
        &spec.lambda_levels,
        MAX_LEVELS,
        100.0,
        false,
    )?;
    if !(2..=spec.voltages.len()).contains(&spec.tracked) {
        return Err((
            "tracked",
            format!(
                "must be in [2, {}] (one shot per voltage, two to fit c); got {}",
                spec.voltages.len(),
                spec.tracked
            ),
        ));
    }
    check_range(
        "near_critical_max",
        spec.near_critical_max,
        1.0,
        100.0,
        false,
    )?;
    check_range("frame_rate", spec.frame_rate, 100.0, 1e6, false)?;
    check_range("track_window", spec.track_window, 0.0, 1.0, true)?;
    if spec.track_window * spec.frame_rate < 2.0 {
        return Err((
            "track_window",
            format!(
                "must span at least 2 frame intervals (≥ {:e} s at {} frames/s) for 3 tracked frames; got {} s",
                2.0 / spec.frame_rate,
                spec.frame_rate,
                spec.track_window
            ),
        ));
    }
    check_range("tracking_noise", spec.tracking_noise, 0.0, 0.01, false)?;
    let max_phase = spec.tracked.min(MAX_PHASE);
    if !(1..=max_phase).contains(&spec.phase_curves) {
        return Err((
            "phase_curves",
            format!(
                "must be in [1, {max_phase}] (at most `tracked` and 8); got {}",
                spec.phase_curves
            ),
        ));
    }
    Ok(())
}

/// Checks every field of `spec`; the message names the field and its valid range.
pub fn validate(spec: &ElectromagnetSpec) -> Result<(), String> {
    check(spec).map_err(|(field, message)| format!("{field}: {message}"))
}

/// `k` indices spread evenly over `0..n` (first and last included; distinct when k ≤ n).
fn spread(n: usize, k: usize) -> Vec<usize> {
    match k {
        0 => vec![],
        1 => vec![(n - 1) / 2],
        _ => (0..k)
            .map(|i| ((i * (n - 1)) as f64 / (k - 1) as f64).round() as usize)
            .collect(),
    }
}

/// A number as short text: `f64`'s shortest round-trip form after rounding to 1e-9 relative
/// (so 9.000000000000001 ms prints as 9).
fn short(x: f64) -> String {
    let digits = 9 - x.abs().log10().ceil().clamp(-300.0, 300.0) as i32;
    let scale = 10f64.powi(digits.clamp(-300, 300));
    format!("{}", (x * scale).round() / scale)
}

/// One tracked near-critical shot: the sweep's response and the force fitted to its trajectory.
struct Tracked {
    voltage: f64,
    duration: f64,
    lambda: f64,
    force_fit: f64,
    /// The tracked centre: (t, x, z), s and m from rest.
    samples: Vec<(f64, f64, f64)>,
}

impl StudySpec for ElectromagnetSpec {
    fn name(&self) -> &str {
        "electromagnet"
    }

    fn plan(&self, _ctx: &Context) -> Plan {
        Plan {
            units: (self.voltages.len() * self.durations.len() + self.tracked + 1) as f64,
            files: 4.0,
            ..Plan::default()
        }
    }

    fn check(&self, ctx: &Context) -> Result<(), RunnerError> {
        validate(self).map_err(|m| ctx.error("Electromagnet", m))
    }

    fn run(&self, ctx: &Context, sink: &Sink) -> Result<Output, RunnerError> {
        let report = run(self.name(), self, &ctx.pivot, sink.out())?;
        for r in &report.rows {
            sink.append(r)?;
        }
        sink.wrote(report.figures);
        Ok(Output {
            rows: report.rows,
            ..Output::default()
        })
    }
}

/// The row identity of a shot, a force fit or the c fit.
fn id(study: &str, case: Option<Case>, key: String) -> Id {
    Id {
        study: study.into(),
        kind: Kind::Electromagnet,
        engine: Engine::Pivot,
        target: None,
        case,
        key,
    }
}

/// The observed class of a shot.
fn observed(class: Class) -> Observed {
    match class {
        Class::Below => Observed::Below,
        Class::Near => Observed::Near,
        Class::Moved => Observed::Moved,
    }
}

/// Runs the whole virtual experiment (sweep, calibration, Figs. 4 and 7 in `out_dir`) of the
/// paper's pocket seen as `pivot`; rows are labelled `study`.
pub fn run(
    study: &str,
    spec: &ElectromagnetSpec,
    pivot: &Pivot,
    out_dir: &Path,
) -> Result<ElectromagnetReport, RunnerError> {
    let scenario = |field: &str, message: String| RunnerError::Scenario {
        file: format!("study '{study}'"),
        location: None,
        field: field.into(),
        message,
    };
    check(spec).map_err(|(field, message)| scenario(field, message))?;
    std::fs::create_dir_all(out_dir).map_err(|source| RunnerError::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let magnet = Electromagnet::new(spec.c)?;
    let units = Units::of(pivot);
    let (mut rows, responses) = shots(study, spec, pivot, &magnet, &units)?;
    // Near-critical: along each voltage, the first (shortest) duration that moves the grain,
    // unless it goes past `near_critical_max`.
    let candidates: Vec<_> = responses
        .chunks(spec.durations.len())
        .filter_map(|row| row.iter().find(|r| r.class == Class::Moved))
        .filter(|r| r.lambda <= spec.near_critical_max)
        .collect();
    if candidates.len() < 2 {
        return Err(scenario(
            "tracked",
            format!(
                "only {} voltage(s) have a near-critical shot (shortest moving duration with 1 ≤ λ ≤ {}) at c = {:e} N/V²; two are needed to fit c",
                candidates.len(),
                spec.near_critical_max,
                spec.c
            ),
        ));
    }
    let calibration = calibrate(study, spec, pivot, &units, &candidates)?;
    rows.extend(calibration.rows);
    let mut figures = Vec::with_capacity(4);
    let written =
        figures::fig4(spec, pivot, &responses)?.write(out_dir.join("fig4_electromagnet"))?;
    figures.extend([written.svg, written.png]);
    let written = figures::fig7(pivot, &calibration.tracked, spec.phase_curves)?
        .write(out_dir.join("fig7_phase"))?;
    figures.extend([written.svg, written.png]);
    Ok(ElectromagnetReport {
        rows,
        c_fitted: calibration.c,
        c_interval: calibration.ci95,
        figures,
    })
}

/// The sweep (§3.1), one shot at a time so that each row has its own wall time: the rows and
/// the responses, voltages outer, durations inner.
fn shots(
    study: &str,
    spec: &ElectromagnetSpec,
    pivot: &Pivot,
    magnet: &Electromagnet,
    units: &Units,
) -> Result<(Vec<Row>, Vec<Response>), RunnerError> {
    let n = spec.voltages.len() * spec.durations.len();
    let (mut rows, mut responses) = (
        Vec::with_capacity(n + spec.tracked + 1),
        Vec::with_capacity(n),
    );
    for &voltage in &spec.voltages {
        for &duration in &spec.durations {
            let start = Instant::now();
            let r = sweep(pivot, magnet, &Grid::new(vec![voltage], vec![duration])?)?[0];
            let f_over_w = units.f_over_w(r.force);
            let t_norm = units.t_norm(duration);
            rows.push(Row {
                id: id(
                    study,
                    Some(Case::Shot { voltage }),
                    format!("shot:V={}:T={}", short(voltage), short(duration)),
                ),
                m: Measured {
                    outcome: Some(observed(r.class)),
                    f_over_w: Some(f_over_w),
                    t_s: Some(duration),
                    t_norm: Some(t_norm),
                    i_norm: Some(impulse_norm(Shape::Rectangular, f_over_w, t_norm)),
                    lambda_reached: Some(r.lambda),
                    converged: true,
                    runs: 1,
                    wall_s: since(start),
                    ..Measured::default()
                },
            });
            responses.push(r);
        }
    }
    Ok((rows, responses))
}

/// The row of the c fit: its error against the true c, the fit and its interval in the note.
fn fit_c_row(
    study: &str,
    spec: &ElectromagnetSpec,
    cfit: &ConstantFit,
    tracked: usize,
    candidates: usize,
    wall_s: f64,
) -> Row {
    let shortfall = if tracked < spec.tracked {
        format!(
            "; tracked {tracked} of {} asked: only {candidates} voltages have a near-critical shot",
            spec.tracked
        )
    } else {
        String::new()
    };
    Row {
        id: id(study, Some(Case::FitC), "fit_c".into()),
        m: Measured {
            converged: true,
            runs: 0,
            error: Some(cfit.c / spec.c - 1.0),
            c: Some((cfit.c, cfit.ci95)),
            wall_s,
            note: format!(
                "c={:.6e} N/V² (true {:e}); CI95=[{:.6e} {:.6e}] N/V²; se={:.3e}; n={}; noise={:e} m; seed={}{shortfall}",
                cfit.c,
                spec.c,
                cfit.ci95.0,
                cfit.ci95.1,
                cfit.standard_error,
                cfit.n,
                spec.tracking_noise,
                spec.seed
            ),
            ..Measured::default()
        },
    }
}

/// What the calibration gives: the fit rows, the tracked shots, c and its interval.
struct Calibration {
    rows: Vec<Row>,
    tracked: Vec<Tracked>,
    c: f64,
    ci95: (f64, f64),
}

/// The calibration (§3.2): the near-critical shots are "filmed", the force is fitted to each
/// tracked trajectory, then c to the (V², F) pairs.
fn calibrate(
    study: &str,
    spec: &ElectromagnetSpec,
    pivot: &Pivot,
    units: &Units,
    candidates: &[&Response],
) -> Result<Calibration, RunnerError> {
    let picked = spread(candidates.len(), spec.tracked.min(candidates.len()));
    let frames = (spec.track_window * spec.frame_rate + 1e-9).floor() as usize;
    let times: Vec<f64> = (0..=frames).map(|k| k as f64 / spec.frame_rate).collect();
    let sigma = spec.tracking_noise;
    let mut noise = Normal::new(spec.seed);
    let mut tracked = Vec::with_capacity(picked.len());
    let mut rows = Vec::with_capacity(picked.len() + 1);
    let mut pairs = Vec::with_capacity(picked.len());
    let fits_start = Instant::now();
    for &i in &picked {
        let r = candidates[i];
        let start = Instant::now();
        let samples: Vec<(f64, f64, f64)> =
            predicted_positions(pivot, r.force, r.duration, &times)?
                .into_iter()
                .zip(&times)
                .map(|((x, z), &t)| (t, x + sigma * noise.sample(), z + sigma * noise.sample()))
                .collect();
        let fit = fit_force(pivot, &samples, r.duration)?;
        let v2 = r.voltage * r.voltage;
        let f_over_w = units.f_over_w(fit.force);
        let t_norm = units.t_norm(r.duration);
        rows.push(Row {
            id: id(
                study,
                Some(Case::FitForce { voltage: r.voltage }),
                format!("fit_force:V={}:T={}", short(r.voltage), short(r.duration)),
            ),
            m: Measured {
                f_over_w: Some(f_over_w),
                t_s: Some(r.duration),
                t_norm: Some(t_norm),
                i_norm: Some(impulse_norm(Shape::Rectangular, f_over_w, t_norm)),
                lambda_reached: Some(r.lambda),
                converged: true,
                runs: 0,
                error: Some(fit.force / r.force - 1.0),
                wall_s: since(start),
                note: format!(
                    "V²={} V²; true F/W={:.6}; rms={:.3e} m over {} frames",
                    short(v2),
                    units.f_over_w(r.force),
                    fit.rms,
                    times.len()
                ),
                ..Measured::default()
            },
        });
        pairs.push((v2, fit.force));
        tracked.push(Tracked {
            voltage: r.voltage,
            duration: r.duration,
            lambda: r.lambda,
            force_fit: fit.force,
            samples,
        });
    }
    // Relative (weighted) fit: with a fixed tracking noise in metres, the error of a fitted
    // force grows about in proportion to the force (docs/theory.md §7), so over the paper's wide
    // V² range (≈ 13–175 V²) the ordinary least squares through the origin, which assumes equal
    // absolute errors, lets the largest forces dominate and its interval under-covers the true c
    // (73 of 100 seeds against a nominal 95). Weights σ_i ∝ V_i² give c = mean(F_i/V_i²) with a
    // valid Student-t interval.
    let cfit = fit_constant_relative(&pairs)?;
    rows.push(fit_c_row(
        study,
        spec,
        &cfit,
        tracked.len(),
        candidates.len(),
        since(fits_start),
    ));
    Ok(Calibration {
        rows,
        tracked,
        c: cfit.c,
        ci95: cfit.ci95,
    })
}

#[cfg(test)]
mod tests;
