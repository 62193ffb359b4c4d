//! The Tracked study's figures: each shot's θ(t) tracked and fitted (the paper's Fig. 5), F
//! against V² with the fitted c (Fig. 6), and the phase plot θ′ against θ with the observed
//! points and the fitted model told apart (Fig. 7).

use std::path::{Path, PathBuf};

use entrain_pivot::electromagnet::{predicted_positions, theta_of_position};
use entrain_pivot::exact::{Options, simulate};
use entrain_pivot::{Forcing, Pivot};
use entrain_plot::{
    AngleUnit, Axis, Curve, Dash, Figure, Marker, Orientation, Panels, Series, fig7_phase,
};

use super::TrackedSpec;
use super::fit::{ConstantRow, Fitted};
use crate::RunnerError;
use crate::context::Context;

/// Points of each fitted θ(t) line.
const LINE_POINTS: usize = 400;
/// Frames on each side of the one whose θ′ a straight line through 2 × HALF + 1 frames gives (a
/// Savitzky–Golay first derivative): differences of neighbouring frames amplify the tracking
/// noise far beyond the signal. As the electromagnet study's Fig. 7.
const HALF: usize = 5;

/// `k` indices spread evenly over `0..n` (first and last included; distinct when k ≤ n).
fn spread(n: usize, k: usize) -> Vec<usize> {
    match k.min(n) {
        0 => vec![],
        1 => vec![(n - 1) / 2],
        k => (0..k)
            .map(|i| ((i * (n - 1)) as f64 / (k - 1) as f64).round() as usize)
            .collect(),
    }
}

/// The legend's words for a shot's fitted pulse.
fn pulse_words(ctx: &Context, f: &Fitted<'_>) -> String {
    let how = if f.shot.duration.is_some() {
        ""
    } else {
        " (fitted)"
    };
    format!(
        "{} fit: F/W {:.3}, T {:.2} ms{how}, λ {:.2}",
        f.track.name,
        ctx.units.f_over_w(f.force),
        1e3 * f.duration,
        f.derived.lambda_model
    )
}

/// Fig. 5: θ against the time from the pulse start of each drawn shot: the tracked frames
/// (markers, those before the pulse too, θ from the positions less the fitted offset) and the
/// fitted model (a line of the same colour).
fn fig_fit(ctx: &Context, shown: &[&Fitted<'_>], study: &str) -> Result<Figure, RunnerError> {
    let pivot = &ctx.pivot;
    let mut fig = Figure::new(
        format!("Tracked shots of {study}: θ(t) observed (markers) and fitted (lines)"),
        Axis::linear("time from the pulse start t", "ms"),
        Axis::linear("pivot angle θ", "rad"),
    )
    .with_ref_line(Orientation::Horizontal, pivot.theta_crest, "crest");
    for (k, f) in shown.iter().enumerate() {
        let frames = &f.track.frames[f.track.fitted.clone()];
        let (x, y) = frames
            .iter()
            .zip(&f.derived.theta)
            .map(|(fr, &th)| (1e3 * (fr.t - f.shot.start), th))
            .unzip();
        fig.push(
            Series::points(format!("{} (tracked)", f.track.name), x, y)
                .with_colour(k)
                .with_marker(Marker::nth(k))
                .with_marker_scale(0.5),
        );
        let last = frames.last().map_or(0.0, |fr| fr.t - f.shot.start).max(0.0);
        let times: Vec<f64> = (0..LINE_POINTS)
            .map(|i| last * i as f64 / (LINE_POINTS - 1) as f64)
            .collect();
        let theta: Vec<f64> = predicted_positions(pivot, f.force, f.duration, &times)?
            .into_iter()
            .map(|(x, z)| theta_of_position(pivot, x, z))
            .collect();
        fig.push(
            Series::line(
                pulse_words(ctx, f),
                times.iter().map(|t| 1e3 * t).collect(),
                theta,
            )
            .with_colour(k)
            .with_dash(Dash::nth(k)),
        );
    }
    Ok(fig.with_size(1200, 800))
}

/// Fig. 6, two panels: the fitted force of every shot with a voltage against V² with the line
/// F = c V² of the fitted c (left, as the paper draws it), and F/V² with ±1 standard error
/// against V² with c and its 95 % interval (right: there the scatter and the interval show).
fn fig_c(fitted: &[Fitted<'_>], c: &ConstantRow, study: &str) -> Panels {
    let with: Vec<(f64, &Fitted<'_>)> = fitted
        .iter()
        .filter_map(|f| f.shot.voltage.map(|v| (v * v, f)))
        .collect();
    let x: Vec<f64> = with.iter().map(|(v2, _)| *v2).collect();
    let top = 1.1 * x.iter().fold(0.0_f64, |m, &v| m.max(v));
    let fit = &c.fit;
    let left = Figure::new(
        format!("{study}: fitted force against V²"),
        Axis::linear("squared voltage V²", "V²"),
        Axis::linear("fitted force F", "N"),
    )
    .with_series(Series::points(
        "fitted force of each shot",
        x.clone(),
        with.iter().map(|(_, f)| f.force).collect(),
    ))
    .with_series(
        Series::line(
            format!("F = c V², c = {:.4e} N/V²", fit.c),
            vec![0.0, top],
            vec![0.0, fit.c * top],
        )
        .with_colour(1),
    );
    // Error bars as one line series broken by NaN between the bars.
    let (mut bx, mut by) = (vec![], vec![]);
    for (v2, f) in &with {
        let (r, se) = (f.force / v2, f.derived.errors.force / v2);
        bx.extend([*v2, *v2, f64::NAN]);
        by.extend([r - se, r + se, f64::NAN]);
    }
    let level = |y: f64| vec![y, y];
    let span = vec![0.0, top];
    let right = Figure::new(
        format!("{study}: F/V² of each shot and the fitted c"),
        Axis::linear("squared voltage V²", "V²"),
        Axis::linear("F/V²", "N/V²"),
    )
    .with_series(Series::points(
        "F/V² of each shot",
        x,
        with.iter().map(|(v2, f)| f.force / v2).collect(),
    ))
    .with_series(Series::line("±1 standard error", bx, by))
    .with_series(
        Series::line(
            format!("c = {:.4e} N/V²", fit.c),
            span.clone(),
            level(fit.c),
        )
        .with_colour(1),
    )
    .with_series(
        Series::line(
            format!("95 % interval [{:.4e}, {:.4e}]", fit.ci95.0, fit.ci95.1),
            span.clone(),
            level(fit.ci95.0),
        )
        .with_colour(1)
        .with_dash(Dash::nth(1)),
    )
    .with_series(
        Series::line("", span, level(fit.ci95.1))
            .with_colour(1)
            .with_dash(Dash::nth(1)),
    );
    Panels {
        rows: 1,
        cols: 2,
        figures: vec![left.with_size(800, 650), right.with_size(800, 650)],
    }
}

/// The least-squares slope of (t, θ) points.
fn slope(w: &[(f64, f64)]) -> f64 {
    let n = w.len() as f64;
    let (mt, mv) = w
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (num, den) = w.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.0 - mt) * (p.1 - mv), b + (p.0 - mt) * (p.0 - mt))
    });
    num / den
}

/// Fig. 7: θ′ against θ of each drawn shot: the fitted model (lines, from the pulse start to
/// the landing or the return) and the tracked frames (markers: θ of each fitted frame, θ′ the
/// slope of a straight line through the 11 frames around it).
fn fig_phase(ctx: &Context, shown: &[&Fitted<'_>], study: &str) -> Result<Figure, RunnerError> {
    let pivot: &Pivot = &ctx.pivot;
    let options = Options {
        record: true,
        ..Options::default()
    };
    let mut curves = Vec::with_capacity(shown.len());
    let mut observed = Vec::with_capacity(shown.len());
    for f in shown {
        let outcome = simulate(pivot, &Forcing::rectangular(f.force, f.duration)?, &options)?;
        let (x, y) = outcome
            .trajectory
            .iter()
            .map(|p| (p.theta, p.theta_rate))
            .unzip();
        curves.push(Curve::new(pulse_words(ctx, f), x, y));
        let theta: Vec<(f64, f64)> = f.track.frames[f.track.fitted.clone()]
            .iter()
            .zip(&f.derived.theta)
            .map(|(fr, &th)| (fr.t, th))
            .collect();
        observed.push(
            theta
                .windows(2 * HALF + 1)
                .map(|w| (w[HALF].1, slope(w)))
                .unzip::<f64, f64, Vec<f64>, Vec<f64>>(),
        );
    }
    let mut fig = fig7_phase(&curves, AngleUnit::Radian);
    for (k, ((x, y), f)) in observed.into_iter().zip(shown).enumerate() {
        fig.push(
            Series::points(format!("{} (tracked)", f.track.name), x, y)
                .with_colour(k)
                .with_marker(Marker::nth(k))
                .with_marker_scale(0.5),
        );
    }
    // Short enough for the figure's width; the legend says which is which.
    fig.title = format!("{study}: phase space, tracked (markers) and fitted (lines)");
    Ok(fig.with_size(1200, 800))
}

/// Writes the study's figures in `out` (SVG and PNG each); returns the files.
pub(super) fn write(
    spec: &TrackedSpec,
    ctx: &Context,
    out: &Path,
    fitted: &[Fitted<'_>],
    c: Option<&ConstantRow>,
) -> Result<Vec<PathBuf>, RunnerError> {
    let shown: Vec<&Fitted<'_>> = spread(fitted.len(), spec.figure_shots)
        .into_iter()
        .map(|i| &fitted[i])
        .collect();
    let stem = |what: &str| out.join(format!("tracked_{}_{what}", spec.name));
    let mut files = vec![];
    let mut put = |written: entrain_plot::Written| {
        files.extend([written.svg, written.png]);
    };
    put(fig_fit(ctx, &shown, &spec.name)?.write(stem("fit"))?);
    if let Some(c) = c {
        put(fig_c(fitted, c, &spec.name).write(stem("c"))?);
    }
    put(fig_phase(ctx, &shown, &spec.name)?.write(stem("phase"))?);
    Ok(files)
}
