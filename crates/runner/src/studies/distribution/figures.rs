//! The Distribution study's figures: the histogram and CDF of θ0 and of the critical impulse,
//! the critical curve's band (median and 10–90 % of the pockets) in the axes of the paper's
//! Figs. 9 and 10 with the scenario pocket's exact curve for reference, and the DEM against the
//! exact model on the subsample.

use std::path::{Path, PathBuf};

use entrain_plot::{Axis, Dash, Figure, LegendPosition, Marker, Orientation, Series};

use super::sample::{Stats, quantile};
use super::{DistributionSpec, Evaluated};
use crate::RunnerError;
use crate::context::Context;
use crate::level::Engine;
use crate::response::{Exact, Given, Response};
use crate::results::Row;
use crate::units::impulse_norm;

/// Bins of the histograms.
const BINS: usize = 30;
/// Most curves in one figure: beyond, the figure keeps the first ones (sortings, ratios, then
/// levels, then forces) so that it stays readable.
const MAX_CURVES: usize = 12;

/// How many figures the study writes (the DEM scatter only with a subsample).
pub fn count(spec: &DistributionSpec) -> usize {
    6 + usize::from(spec.dem.is_some())
}

/// Writes the figures; returns the files.
pub fn write(
    out: &Path,
    spec: &DistributionSpec,
    ctx: &Context,
    ev: &Evaluated,
    rows: &[Row],
) -> Result<Vec<PathBuf>, RunnerError> {
    let mut files = vec![];
    let name = &spec.name;
    let mut put = |fig: Figure, stem: &str| -> Result<(), RunnerError> {
        let w = fig.write(out.join(format!("{name}_{stem}")))?;
        files.extend([w.svg, w.png]);
        Ok(())
    };
    let theta: Vec<(String, Vec<f64>)> = spec
        .classes()
        .into_iter()
        .map(|(so, r)| {
            (
                spec.class_label(so, r),
                ev.rows()
                    .filter(|p| p.sorting == so && p.ratio == r)
                    .map(|p| p.theta0.to_degrees())
                    .collect(),
            )
        })
        .take(MAX_CURVES)
        .collect();
    let equal = (8f64.sqrt()).atan().to_degrees();
    put(
        histogram(
            &format!("{name}: pivot angle θ0 over the pockets"),
            Axis::linear("pivot angle θ0", "°"),
            &theta,
        )
        .with_ref_line(
            Orientation::Vertical,
            equal,
            "regular pocket, equal spheres",
        ),
        "theta0_hist",
    )?;
    put(
        cdf(
            &format!("{name}: pivot angle θ0, cumulative"),
            Axis::linear("pivot angle θ0", "°"),
            &theta,
        )
        .with_ref_line(
            Orientation::Vertical,
            equal,
            "regular pocket, equal spheres",
        ),
        "theta0_cdf",
    )?;
    let mut impulses = vec![];
    for (so, r) in spec.classes() {
        for (l, level) in spec.levels.iter().enumerate() {
            for (f, &fw) in spec.f_over_w.iter().enumerate() {
                let v: Vec<f64> = spec
                    .durations(ev, (so, r), l, f)
                    .into_iter()
                    .filter(|t| t.is_finite())
                    .map(|t| impulse_norm(ev.shape, fw, t))
                    .collect();
                impulses.push((
                    format!("{}, {}, F/W {fw}", spec.class_label(so, r), level.label()),
                    v,
                ));
            }
        }
    }
    impulses.truncate(MAX_CURVES);
    put(
        histogram(
            &format!("{name}: critical impulse over the pockets (pockets that entrain)"),
            Axis::linear("critical impulse I/(W t_ff)", ""),
            &impulses,
        ),
        "impulse_hist",
    )?;
    put(
        cdf(
            &format!("{name}: critical impulse, cumulative (pockets that entrain)"),
            Axis::linear("critical impulse I/(W t_ff)", ""),
            &impulses,
        ),
        "impulse_cdf",
    )?;
    put(band(spec, ctx, ev, false), "band_fig9")?;
    put(band(spec, ctx, ev, true), "band_fig10")?;
    if spec.dem.is_some() {
        put(dem_scatter(name, rows), "dem_vs_exact")?;
    }
    Ok(files)
}

/// The finite range of the samples, widened a little when it is a single value.
fn range(samples: &[(String, Vec<f64>)]) -> Option<(f64, f64)> {
    let (lo, hi) = samples
        .iter()
        .flat_map(|(_, v)| v.iter().copied().filter(|x| x.is_finite()))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if !lo.is_finite() {
        return None;
    }
    let pad = if hi > lo {
        0.0
    } else {
        0.5e-2 * lo.abs().max(1e-3)
    };
    Some((lo - pad, hi + pad))
}

/// A histogram of each sample (fraction of the sample per bin), bars side by side.
fn histogram(title: &str, x: Axis, samples: &[(String, Vec<f64>)]) -> Figure {
    let mut fig = Figure::new(
        title,
        x,
        Axis::linear("fraction of the pockets per bin", ""),
    )
    .with_legend(LegendPosition::Outside)
    .with_size(1200, 650);
    let Some((lo, hi)) = range(samples) else {
        return fig;
    };
    let width = (hi - lo) / BINS as f64;
    let n = samples.len().max(1) as f64;
    for (s, (label, v)) in samples.iter().enumerate() {
        let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        if finite.is_empty() {
            continue;
        }
        let mut counts = [0usize; BINS];
        for x in &finite {
            let b = (((x - lo) / width) as usize).min(BINS - 1);
            counts[b] += 1;
        }
        let xs: Vec<f64> = (0..BINS)
            .map(|b| lo + (b as f64 + (s as f64 + 0.5) / n) * width)
            .collect();
        let ys: Vec<f64> = counts
            .iter()
            .map(|&c| c as f64 / finite.len() as f64)
            .collect();
        fig.push(
            Series::bars(
                format!("{label} ({} pockets)", finite.len()),
                xs,
                ys,
                width / n,
            )
            .with_colour(s),
        );
    }
    fig
}

/// The empirical CDF of each sample.
fn cdf(title: &str, x: Axis, samples: &[(String, Vec<f64>)]) -> Figure {
    let mut fig = Figure::new(
        title,
        x,
        Axis::linear("fraction of the pockets below", "").with_range(0.0, 1.0),
    )
    .with_legend(LegendPosition::Outside)
    .with_size(1200, 650);
    for (s, (label, v)) in samples.iter().enumerate() {
        let mut sorted: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        if sorted.is_empty() {
            continue;
        }
        sorted.sort_by(f64::total_cmp);
        let n = v.len() as f64;
        // A step per value, thinned to ~400 points (the quantiles of the sample).
        let steps = 400.min(sorted.len());
        let (mut xs, mut ys) = (vec![], vec![]);
        for i in 0..=steps {
            let p = i as f64 / steps as f64;
            xs.push(quantile(&sorted, p));
            ys.push(p * sorted.len() as f64 / n);
        }
        fig.push(
            Series::line(label.clone(), xs, ys)
                .with_colour(s)
                .with_dash(Dash::nth(s / 8)),
        );
    }
    fig
}

/// The critical curve's band over the pockets: for each sorting, ratio and level, the median
/// and the 10 and 90 % quantiles of the critical duration at each force, in Fig. 9's axes
/// (T/t_ff, F/W) or Fig. 10's (T/t_ff, I/(W t_ff)); and the scenario pocket's exact curve for
/// reference.
fn band(spec: &DistributionSpec, ctx: &Context, ev: &Evaluated, impulse: bool) -> Figure {
    let y = if impulse {
        Axis::linear("normalised impulse Iₙₒᵣₘ = ∫F dt/(W t_ff)", "")
    } else {
        Axis::log10("normalised force Fₙₒᵣₘ = F/W", "")
    };
    let mut fig = Figure::new(
        format!(
            "{}: critical pulses over the pockets — median (solid) and 10–90 % (dashed)",
            spec.name
        ),
        Axis::log10("normalised duration Tₙₒᵣₘ = T/√(2d/g)", ""),
        y,
    )
    .with_legend(LegendPosition::Outside)
    .with_size(1300, 750);
    let mut colour = 0;
    for (so, r) in spec.classes() {
        for (l, level) in spec.levels.iter().enumerate() {
            if colour >= MAX_CURVES {
                break;
            }
            let mut q = [vec![], vec![], vec![]];
            let mut fs = vec![];
            for (f, &fw) in spec.f_over_w.iter().enumerate() {
                let s = Stats::of(&spec.durations(ev, (so, r), l, f));
                q[0].push(s.q[0]);
                q[1].push(s.q[2]);
                q[2].push(s.q[4]);
                fs.push(fw);
            }
            let to_y = |ts: &[f64]| -> Vec<f64> {
                ts.iter()
                    .zip(&fs)
                    .map(|(&t, &fw)| {
                        if impulse {
                            impulse_norm(ev.shape, fw, t)
                        } else if t.is_finite() {
                            fw
                        } else {
                            f64::NAN
                        }
                    })
                    .collect()
            };
            let label = format!("{}, {}", spec.class_label(so, r), level.label());
            fig.push(
                Series::line_points(format!("{label}: median"), q[1].clone(), to_y(&q[1]))
                    .with_colour(colour)
                    .with_marker(Marker::nth(colour)),
            );
            for (k, which) in [(0, "10 %"), (2, "90 %")] {
                fig.push(
                    Series::line(
                        if k == 0 {
                            format!("{label}: 10–90 %")
                        } else {
                            String::new()
                        },
                        q[k].clone(),
                        to_y(&q[k]),
                    )
                    .with_colour(colour)
                    .with_dash(Dash::Dashed),
                );
                let _ = which;
            }
            colour += 1;
        }
    }
    // The scenario's own pocket (the paper's, usually), exact, at the same forces.
    let exact = Exact { pivot: &ctx.pivot };
    for (l, level) in spec.levels.iter().enumerate().take(MAX_CURVES) {
        let (mut xs, mut ys) = (vec![], vec![]);
        for &fw in &spec.f_over_w {
            if fw <= ctx.pivot.static_threshold() {
                continue;
            }
            let force = ctx.units.force(fw);
            if let Some(Ok(t)) = exact.solve(ctx.pulse, level, Given::Force(force)) {
                let tn = ctx.units.t_norm(t);
                xs.push(tn);
                ys.push(if impulse {
                    impulse_norm(ctx.pulse, fw, tn)
                } else {
                    fw
                });
            }
        }
        if !xs.is_empty() {
            fig.push(
                Series::line(format!("scenario pocket, exact, {}", level.label()), xs, ys)
                    .with_colour(l)
                    .with_dash(Dash::Dotted),
            );
        }
    }
    fig
}

/// The DEM's critical durations on the subsample against the exact model's, with y = x.
fn dem_scatter(name: &str, rows: &[Row]) -> Figure {
    let mut fig = Figure::new(
        format!("{name}: DEM against the exact model on the sampled pockets"),
        Axis::log10("exact model T/t_ff", ""),
        Axis::log10("DEM T/t_ff", ""),
    )
    .with_legend(LegendPosition::Outside)
    .with_size(1100, 800);
    let dem: Vec<&Row> = rows.iter().filter(|r| r.id.engine == Engine::Dem).collect();
    let (mut x, mut y) = (vec![], vec![]);
    for r in &dem {
        if let (Some(t), Some(e)) = (r.m.t_norm, r.m.error) {
            x.push(t / (1.0 + e));
            y.push(t);
        }
    }
    let (lo, hi) = x
        .iter()
        .chain(&y)
        .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    if lo.is_finite() && hi > 0.0 {
        fig.push(Series::line("DEM = exact", vec![lo, hi], vec![lo, hi]).with_colour(7));
    }
    let worst = dem
        .iter()
        .filter_map(|r| r.m.error)
        .fold(0.0f64, |a, e| a.max(e.abs()));
    fig.push(
        Series::points(
            format!("{} points, |T_DEM/T_exact − 1| ≤ {worst:.2e}", x.len()),
            x,
            y,
        )
        .with_colour(1)
        .with_marker(Marker::Triangle),
    );
    fig
}
