//! The study's two figures, from its typed rows: the critical impact speed against the angle
//! (one curve per level), and the delivered impulses in the impulse criterion's plane (the exact
//! model's critical impulse of a rectangular pulse against its duration, with the impacts'
//! points at their contact times).

use std::path::{Path, PathBuf};

use entrain_plot::{Axis, Dash, Figure, LegendPosition, Marker, Series};

use super::{ImpactEntrainmentSpec, critical_force};
use crate::RunnerError;
use crate::context::Context;
use crate::level::{Engine, Level};
use crate::response::Exact;
use crate::results::{Case, Row};

/// Points of the exact model's curve, log-spaced in T/t_ff.
const CURVE_POINTS: usize = 48;

/// Writes `impact_speed_<name>` and `impact_impulse_<name>` (SVG and PNG); returns the files.
pub fn write(
    spec: &ImpactEntrainmentSpec,
    ctx: &Context,
    out: &Path,
    rows: &[Row],
) -> Result<Vec<PathBuf>, RunnerError> {
    let mut files = vec![];
    let dem: Vec<&Row> = rows.iter().filter(|r| r.id.engine == Engine::Dem).collect();
    let speed = speed_figure(spec, &dem);
    let w = speed.write(out.join(format!("impact_speed_{}", spec.name)))?;
    files.extend([w.svg, w.png]);
    let impulse = impulse_figure(spec, ctx, &dem)?;
    let w = impulse.write(out.join(format!("impact_impulse_{}", spec.name)))?;
    files.extend([w.svg, w.png]);
    Ok(files)
}

fn angle(r: &Row) -> Option<f64> {
    match r.id.case {
        Some(Case::ImpactAngle { angle_deg }) => Some(angle_deg),
        _ => None,
    }
}

fn of_level<'a>(dem: &'a [&'a Row], level: &'a Level) -> impl Iterator<Item = &'a Row> + 'a {
    dem.iter()
        .copied()
        .filter(move |r| r.id.target.is_some_and(|t| t.same_target(level)))
}

fn speed_figure(spec: &ImpactEntrainmentSpec, dem: &[&Row]) -> Figure {
    let mut fig = Figure::new(
        format!(
            "Impact entrainment {}: critical impact speed against angle (aim {:?})",
            spec.name, spec.aim
        ),
        Axis::linear("impact angle below the horizontal", "°"),
        Axis::linear("critical impact speed v_c", "m/s"),
    );
    for (i, level) in spec.levels.iter().enumerate() {
        let (x, y): (Vec<f64>, Vec<f64>) = of_level(dem, level)
            .filter_map(|r| Some((angle(r)?, r.m.impact_speed?)))
            .unzip();
        if !x.is_empty() {
            fig.push(
                Series::line_points(format!("DEM, {}", level.label()), x, y)
                    .with_colour(i)
                    .with_marker(Marker::nth(i))
                    .with_dash(Dash::nth(i)),
            );
        }
    }
    fig.with_legend(LegendPosition::Outside)
        .with_size(1000, 600)
}

fn impulse_figure(
    spec: &ImpactEntrainmentSpec,
    ctx: &Context,
    dem: &[&Row],
) -> Result<Figure, RunnerError> {
    let mut fig = Figure::new(
        format!(
            "Impact entrainment {}: delivered impulse against the impulse criterion",
            spec.name
        ),
        Axis::log10("normalised duration Tₙₒᵣₘ = T/√(2d/g)", ""),
        Axis::log10("normalised impulse Iₙₒᵣₘ = ∫F dt /(W t_ff)", ""),
    );
    let times: Vec<f64> = dem.iter().filter_map(|r| r.m.t_norm).collect();
    let lo = times.iter().copied().fold(f64::INFINITY, f64::min);
    // From a decade below the shortest contact to a pulse of one t_ff: the impacts sit at the
    // short-pulse end of the curve the Threshold study draws.
    let (lo, hi) = if lo.is_finite() {
        (0.1 * lo, 1.0)
    } else {
        (1e-5, 1.0)
    };
    let exact = Exact { pivot: &ctx.pivot };
    let u = &ctx.units;
    for (i, level) in spec.levels.iter().enumerate() {
        let mut curve = (vec![], vec![]);
        for k in 0..CURVE_POINTS {
            let t = lo * (hi / lo).powf(k as f64 / (CURVE_POINTS - 1) as f64);
            let f = critical_force(&exact, level, u.duration(t))?;
            curve.0.push(t);
            curve.1.push(u.f_over_w(f) * t);
        }
        fig.push(
            Series::line(
                format!(
                    "exact model, rectangular pulse, λ = {}",
                    level.theory_lambda()
                ),
                curve.0,
                curve.1,
            )
            .with_colour(i)
            .with_dash(Dash::nth(i)),
        );
        let (x, y): (Vec<f64>, Vec<f64>) = of_level(dem, level)
            .filter_map(|r| Some((r.m.t_norm?, r.m.i_norm?)))
            .unzip();
        if !x.is_empty() {
            fig.push(
                Series::points(format!("impacts at v_c, {}", level.label()), x, y)
                    .with_colour(i)
                    .with_marker(Marker::nth(i)),
            );
        }
    }
    Ok(fig
        .with_legend(LegendPosition::Outside)
        .with_size(1100, 650))
}
