//! The Record study's figures: the record with its events and entrainments; the events in the
//! (duration, impulse) plane with the critical curves and what the grain did; the confusion
//! table at the static threshold as bars; the predictors over the critical levels.

use std::path::{Path, PathBuf};

use entrain_plot::{Axis, Dash, Figure, LegendPosition, Marker, Orientation, Series};

use super::Frame;
use super::drive::Drive;
use super::input::Loads;
use super::score::{Critical, Scored};
use crate::RunnerError;
use crate::level::Engine;
use crate::results::{Case, Predictor, Row};

/// Most points of the record's line: beyond, each bucket keeps its lowest and highest sample
/// (a peak is never lost to the thinning).
const MAX_LINE_POINTS: usize = 8000;

fn engine_label(e: Engine) -> &'static str {
    match e {
        Engine::Dem => "DEM",
        Engine::Pivot => "exact model",
        Engine::ClosedForm => "Eq. 5",
    }
}

fn predictor_label(p: Predictor) -> &'static str {
    match p {
        Predictor::CriterionExact => "impulse criterion (exact I_cr)",
        Predictor::CriterionEq5 => "impulse criterion (Eq. 5 I_cr)",
        Predictor::PeakForce => "peak force above F_c",
        Predictor::PivotDriven => "exact model driven",
    }
}

/// Writes the four figures (those with anything to show); returns the files.
#[allow(clippy::too_many_arguments)]
pub fn write(
    out: &Path,
    name: &str,
    frame: &Frame,
    loads: &Loads,
    scored: &[Scored],
    critical: &Critical,
    drives: &[(Engine, Drive)],
    rows: &[Row],
) -> Result<Vec<PathBuf>, RunnerError> {
    let mut files = vec![];
    let mut put = |fig: Figure, stem: &str| -> Result<(), RunnerError> {
        let w = fig.write(out.join(format!("{name}_{stem}")))?;
        files.extend([w.svg, w.png]);
        Ok(())
    };
    put(record(name, frame, loads, &scored[0], drives), "record")?;
    if !scored[0].events.is_empty() {
        put(plane(name, frame, &scored[0], critical, drives)?, "events")?;
    }
    if let Some(fig) = confusion_bars(name, rows, scored[0].f_over_w) {
        put(fig, "confusion")?;
    }
    if scored.len() > 1
        && let Some(fig) = levels(name, rows)
    {
        put(fig, "levels")?;
    }
    Ok(files)
}

/// The record's F/W against time, thinned to [`MAX_LINE_POINTS`] keeping each bucket's extremes.
fn thinned(loads: &Loads, weight: f64) -> (Vec<f64>, Vec<f64>) {
    let n = loads.times.len();
    let (t, f) = (&loads.times, &loads.along);
    if n <= MAX_LINE_POINTS {
        return (t.clone(), f.iter().map(|x| x / weight).collect());
    }
    let per = n.div_ceil(MAX_LINE_POINTS / 2);
    let (mut x, mut y) = (vec![], vec![]);
    for chunk in (0..n).collect::<Vec<_>>().chunks(per) {
        let (lo, hi) = chunk.iter().fold((chunk[0], chunk[0]), |(lo, hi), &i| {
            (
                if f[i] < f[lo] { i } else { lo },
                if f[i] > f[hi] { i } else { hi },
            )
        });
        let pair = if lo <= hi { [lo, hi] } else { [hi, lo] };
        for i in pair.into_iter().take(if lo == hi { 1 } else { 2 }) {
            x.push(t[i]);
            y.push(f[i] / weight);
        }
    }
    (x, y)
}

fn record(
    name: &str,
    frame: &Frame,
    loads: &Loads,
    base: &Scored,
    drives: &[(Engine, Drive)],
) -> Figure {
    let w = frame.units.weight;
    let (x, y) = thinned(loads, w);
    let top = y.iter().copied().fold(0.0f64, f64::max).max(base.f_over_w) * 1.1;
    let bottom = y.iter().copied().fold(0.0f64, f64::min).min(0.0);
    let mut fig = Figure::new(
        format!(
            "{name}: the record, its {} events above F_c/W = {:.3} (shaded) and the entrainments",
            base.events.len(),
            base.f_over_w
        ),
        Axis::linear("time t", "s"),
        Axis::linear("force along the flow F/W", "").with_range(bottom, top),
    )
    .with_size(1400, 600)
    .with_legend(LegendPosition::Outside)
    .with_ref_line(Orientation::Horizontal, base.f_over_w, "static threshold");
    let (mx, my): (Vec<f64>, Vec<f64>) = base
        .events
        .iter()
        .map(|v| (v.event.start + 0.5 * v.event.duration, v.event.peak / w))
        .unzip();
    // The events as bars under the line: one bar per event, its width the event's duration.
    for (k, v) in base.events.iter().enumerate() {
        let bar = Series::bars(
            if k == 0 { "impulse events" } else { "" },
            vec![mx[k]],
            vec![my[k]],
            v.event.duration,
        )
        .with_colour(7);
        fig.push(bar);
    }
    fig.push(Series::line("F/W", x, y).with_colour(0));
    let series = loads.along_series().ok();
    for (i, (e, d)) in drives.iter().enumerate() {
        let tx: Vec<f64> = d.entrainments.iter().map(|en| en.time).collect();
        let ty: Vec<f64> = tx
            .iter()
            .map(|&t| series.as_ref().map_or(f64::NAN, |s| s.at(t) / w))
            .collect();
        fig.push(
            Series::points(
                format!("{} entrained ({})", engine_label(*e), tx.len()),
                tx,
                ty,
            )
            .with_colour(1 + i)
            .with_marker(if *e == Engine::Dem {
                Marker::Triangle
            } else {
                Marker::Circle
            }),
        );
    }
    fig
}

/// The events in the (T/t_ff, I/(W t_ff)) plane, marked by what the reference model did, with
/// the critical curves of the exact model and of Eq. 5.
fn plane(
    name: &str,
    frame: &Frame,
    base: &Scored,
    critical: &Critical,
    drives: &[(Engine, Drive)],
) -> Result<Figure, RunnerError> {
    let u = &frame.units;
    let scale = u.weight * u.t_ff;
    // Against the last driven model: the DEM when it ran.
    let j = drives.len().saturating_sub(1);
    let reference = drives.get(j).map_or(Engine::Pivot, |d| d.0);
    let mut fig = Figure::new(
        format!(
            "{name}: impulse events above F_c/W = {:.3} and what the {} did",
            base.f_over_w,
            engine_label(reference)
        ),
        Axis::log10("event duration T/t_ff", ""),
        Axis::log10("event impulse I/(W t_ff)", ""),
    )
    .with_legend(LegendPosition::Outside)
    .with_size(1100, 700);
    let (lo, hi) = base
        .events
        .iter()
        .map(|v| v.event.duration)
        .fold((f64::INFINITY, 0.0f64), |(a, b), d| (a.min(d), b.max(d)));
    let n = 80;
    let (mut cx, mut ce, mut c5) = (vec![], vec![], vec![]);
    for i in 0..=n {
        let t = (lo.ln() + (hi.ln() - lo.ln()) * i as f64 / n as f64).exp();
        cx.push(t / u.t_ff);
        ce.push(
            critical
                .exact_force_table(t)
                .map_or(f64::NAN, |f| f * t / scale),
        );
        c5.push(critical.eq5_impulse(t).map_or(f64::NAN, |i| i / scale));
    }
    fig.push(Series::line("critical impulse, exact model", cx.clone(), ce).with_colour(0));
    fig.push(
        Series::line("critical impulse, Eq. 5", cx, c5)
            .with_colour(3)
            .with_dash(Dash::Dashed),
    );
    let classes = [
        ("entrained", Marker::Triangle, 1usize),
        ("not entrained", Marker::Circle, 2),
        ("no grain in the pocket", Marker::Cross, 7),
    ];
    for (label, marker, colour) in classes {
        let pick = |v: &&super::score::EventVerdict| match label {
            "entrained" => v.entrained.get(j).copied().unwrap_or(false),
            "not entrained" => v.met.get(j).copied().unwrap_or(false) && !v.entrained[j],
            _ => !v.met.get(j).copied().unwrap_or(false),
        };
        let (x, y): (Vec<f64>, Vec<f64>) = base
            .events
            .iter()
            .filter(pick)
            .map(|v| (v.event.duration / u.t_ff, v.event.impulse / scale))
            .unzip();
        if !x.is_empty() {
            fig.push(
                Series::points(format!("{label} ({})", x.len()), x, y)
                    .with_marker(marker)
                    .with_colour(colour)
                    .with_marker_scale(0.7),
            );
        }
    }
    Ok(fig)
}

/// The confusion counts at the static threshold as grouped bars: per predictor (x) the hits,
/// misses and false alarms against each reference.
fn confusion_bars(name: &str, rows: &[Row], level: f64) -> Option<Figure> {
    let mut fig = Figure::new(
        format!("{name}: predictors against the driven models at F_c/W = {level:.3}"),
        Axis::linear(
            "predictor: 1 criterion (exact I_cr), 2 criterion (Eq. 5), 3 peak force, 4 exact model driven",
            "",
        )
        .with_range(0.4, 4.6),
        Axis::linear("events", ""),
    )
    .with_size(1200, 650)
    .with_legend(LegendPosition::Outside);
    let order = [
        Predictor::CriterionExact,
        Predictor::CriterionEq5,
        Predictor::PeakForce,
        Predictor::PivotDriven,
    ];
    let mut any = false;
    let references: Vec<Engine> = [Engine::Pivot, Engine::Dem]
        .into_iter()
        .filter(|e| rows.iter().any(|r| r.id.engine == *e))
        .collect();
    let groups = 3 * references.len();
    let width = 0.8 / groups as f64;
    let mut top = 0usize;
    for (ri, reference) in references.iter().enumerate() {
        for (ci, class) in ["hits", "misses", "false alarms"].iter().enumerate() {
            let (mut x, mut y) = (vec![], vec![]);
            for r in rows.iter().filter(|r| r.id.engine == *reference) {
                let (
                    Some(Case::Predictor {
                        predictor,
                        critical_f_over_w,
                    }),
                    Some(c),
                ) = (r.id.case, r.m.confusion)
                else {
                    continue;
                };
                if (critical_f_over_w - level).abs() > 1e-12 * level {
                    continue;
                }
                let p = order.iter().position(|o| *o == predictor)? as f64 + 1.0;
                let slot = (ri * 3 + ci) as f64;
                x.push(p - 0.4 + width * (slot + 0.5));
                let n = [c.hits, c.misses, c.false_alarms][ci];
                top = top.max(n);
                y.push(n as f64);
            }
            if !x.is_empty() {
                any = true;
                fig.push(
                    Series::bars(
                        format!("{class} vs the {}", engine_label(*reference)),
                        x,
                        y,
                        0.9 * width,
                    )
                    .with_colour(ci + 3 * ri),
                );
            }
        }
    }
    fig.y = fig.y.with_range(0.0, (top.max(1) as f64) * 1.1);
    any.then_some(fig)
}

/// Each predictor's probability of detection, hits/(hits + misses), and false-alarm rate,
/// false alarms/(false alarms + correct rejections), against the last reference over the
/// critical levels (a rate with nothing to count is left out).
fn levels(name: &str, rows: &[Row]) -> Option<Figure> {
    let reference = if rows.iter().any(|r| r.id.engine == Engine::Dem) {
        Engine::Dem
    } else {
        Engine::Pivot
    };
    let mut fig = Figure::new(
        format!(
            "{name}: the predictors over the critical level, against the {}",
            engine_label(reference)
        ),
        Axis::linear("critical level F_c/W", ""),
        Axis::linear("rate", "").with_range(-0.02, 1.02),
    )
    .with_size(1200, 650)
    .with_legend(LegendPosition::Outside);
    let order = [
        Predictor::CriterionExact,
        Predictor::CriterionEq5,
        Predictor::PeakForce,
        Predictor::PivotDriven,
    ];
    let ratio = |a: usize, b: usize| {
        if a + b == 0 {
            f64::NAN
        } else {
            a as f64 / (a + b) as f64
        }
    };
    let mut any = false;
    for (i, p) in order.iter().enumerate() {
        let mut pts: Vec<(f64, f64, f64)> = rows
            .iter()
            .filter(|r| r.id.engine == reference)
            .filter_map(|r| match (r.id.case, r.m.confusion) {
                (
                    Some(Case::Predictor {
                        predictor,
                        critical_f_over_w,
                    }),
                    Some(c),
                ) if predictor == *p => Some((
                    critical_f_over_w,
                    ratio(c.hits, c.misses),
                    ratio(c.false_alarms, c.correct_rejections),
                )),
                _ => None,
            })
            .collect();
        if pts.is_empty() {
            continue;
        }
        any = true;
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
        fig.push(
            Series::line_points(
                format!("detection, {}", predictor_label(*p)),
                x.clone(),
                pts.iter().map(|p| p.1).collect(),
            )
            .with_colour(i)
            .with_marker(Marker::nth(i)),
        );
        fig.push(
            Series::line_points(
                format!("false alarms, {}", predictor_label(*p)),
                x,
                pts.iter().map(|p| p.2).collect(),
            )
            .with_colour(i)
            .with_marker(Marker::nth(i))
            .with_dash(Dash::Dashed),
        );
    }
    any.then_some(fig)
}
