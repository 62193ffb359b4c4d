//! The figures that draw on several studies' rows and records: Figs. 9–10 (threshold points of
//! the Threshold studies with the theory curves of the Theory studies), Fig. 11 (the Run
//! studies' energy histories) and the work–precision diagram (the Convergence studies). All
//! read typed rows; the electromagnet study writes its own Figs. 4 and 7.

use std::path::{Path, PathBuf};

use entrain_plot::{
    Curve, Dash, EnergyPanel, Figure, Orientation, RefLine, Series, fig9_force_duration,
    fig10_impulse, fig11_energy, work_precision,
};

use crate::RunnerError;
use crate::level::{Engine, Level};
use crate::results::{Case, Kind, Row};
use crate::studies::EnergyHistory;

/// The label of Fig. 10's impulse axis: which impulse is plotted.
pub const IMPULSE_AXIS: &str = "normalised impulse Iₙₒᵣₘ = ∫F dt /(W t_ff)";

/// Writes every figure the rows and records allow; returns the files.
pub fn write_all(
    out: &Path,
    rows: &[Row],
    energies: &[EnergyHistory],
) -> Result<Vec<PathBuf>, RunnerError> {
    let mut files = vec![];
    let curves = threshold_curves(rows);
    if !curves.is_empty() {
        let w = decorate(
            fig9_force_duration(&points(&curves, false), &[]),
            &curves,
            false,
        )
        .write(out.join("fig9_force_duration"))?;
        files.extend([w.svg, w.png]);
        let mut fig = decorate(fig10_impulse(&points(&curves, true), &[]), &curves, true);
        fig.y.quantity = IMPULSE_AXIS.into();
        // From zero: a range fitted to the data would magnify the near-constancy of the
        // impulse that the figure is about.
        let top = curves
            .iter()
            .flat_map(|l| l.dem.iter().chain(&l.exact).chain(&l.closed_form))
            .map(|p| p.2)
            .fold(0.0f64, f64::max);
        if top > 0.0 {
            fig.y = fig.y.with_range(0.0, 1.1 * top);
        }
        let w = fig.write(out.join("fig10_impulse"))?;
        files.extend([w.svg, w.png]);
    }
    if !energies.is_empty() {
        let mut panels = fig11_energy(&energy_panels(energies));
        for (fig, h) in panels.figures.iter_mut().zip(energies) {
            fig.ref_lines.push(RefLine {
                orientation: Orientation::Vertical,
                value: h.pulse_end,
                label: "pulse ends".into(),
            });
        }
        let w = panels.write(out.join("fig11_energy"))?;
        files.extend([w.svg, w.png]);
    }
    let precision = work_precision_curves(rows);
    if !precision.is_empty() {
        let w = work_precision(&precision, "threshold error |T_DEM − T_exact| / T_exact")
            .write(out.join("work_precision"))?;
        files.extend([w.svg, w.png]);
    }
    Ok(files)
}

/// One point of a threshold curve: T/t_ff, F/W and I_norm.
type Point = (f64, f64, f64);

/// One response level of Figs. 9–10: the DEM points and the two theory curves.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelCurves {
    /// The level (its theory λ draws the theory curves).
    pub level: Level,
    /// DEM thresholds.
    pub dem: Vec<Point>,
    /// The exact rolling model.
    pub exact: Vec<Point>,
    /// Eq. 5.
    pub closed_form: Vec<Point>,
}

fn point(r: &Row) -> Option<Point> {
    let (t, f, i) = (r.m.t_norm?, r.m.f_over_w?, r.m.i_norm?);
    (t.is_finite() && f.is_finite() && i.is_finite()).then_some((t, f, i))
}

/// The curves of Figs. 9–10, one per level of the Threshold studies (in their order): the DEM
/// points, and the theory curves from a Theory study's rows at the level's λ when there are
/// any (smooth), else from the Threshold study's own analytic rows.
pub fn threshold_curves(rows: &[Row]) -> Vec<LevelCurves> {
    let mut levels: Vec<Level> = vec![];
    for r in rows.iter().filter(|r| r.id.kind == Kind::Threshold) {
        if let Some(t) = r.id.target
            && !levels.iter().any(|l| l.same_target(&t))
        {
            levels.push(t);
        }
    }
    let pick = |kind: Kind, engine: Engine, level: &Level| -> Vec<Point> {
        let mut pts: Vec<Point> = rows
            .iter()
            .filter(|r| {
                r.id.kind == kind
                    && r.id.engine == engine
                    && r.id.case.is_none()
                    && r.id.target.is_some_and(|t| t.same_target(level))
            })
            .filter_map(point)
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts
    };
    let theory = |engine: Engine, level: &Level| {
        let smooth = pick(Kind::Theory, engine, &Level::Lambda(level.theory_lambda()));
        if smooth.is_empty() {
            pick(Kind::Threshold, engine, level)
        } else {
            smooth
        }
    };
    levels
        .iter()
        .map(|level| LevelCurves {
            level: *level,
            dem: pick(Kind::Threshold, Engine::Dem, level),
            exact: theory(Engine::Pivot, level),
            closed_form: theory(Engine::ClosedForm, level),
        })
        .collect()
}

fn describe(level: &Level) -> String {
    match level {
        Level::Lambda(l) => format!("λ = {l}"),
        Level::Crest => "crest".into(),
        Level::Pockets { k, .. } => format!("pockets: {k}"),
    }
}

fn curve(name: String, pts: &[Point], impulse: bool) -> Curve {
    Curve::new(
        name,
        pts.iter().map(|p| p.0).collect(),
        pts.iter()
            .map(|p| if impulse { p.2 } else { p.1 })
            .collect(),
    )
}

/// The DEM points of each level, as force or impulse.
fn points(curves: &[LevelCurves], impulse: bool) -> Vec<Curve> {
    curves
        .iter()
        .map(|l| curve(format!("DEM, {}", describe(&l.level)), &l.dem, impulse))
        .collect()
}

/// Level i keeps colour i: DEM markers, the exact model solid, Eq. 5 dashed.
fn decorate(mut fig: Figure, curves: &[LevelCurves], impulse: bool) -> Figure {
    for (i, l) in curves.iter().enumerate() {
        let lambda = l.level.theory_lambda();
        for (pts, name, dash) in [
            (&l.exact, format!("exact model, λ = {lambda}"), Dash::Solid),
            (&l.closed_form, format!("Eq. 5, λ = {lambda}"), Dash::Dashed),
        ] {
            let c = curve(name, pts, impulse);
            fig.push(
                Series::line(c.name, c.x, c.y)
                    .with_colour(i)
                    .with_dash(dash),
            );
        }
    }
    fig
}

/// Panels for Fig. 11 from the energy records of the run studies.
pub fn energy_panels(records: &[EnergyHistory]) -> Vec<EnergyPanel> {
    records
        .iter()
        .map(|h| {
            let u0 = h.samples.first().map_or(0.0, |s| s.potential);
            EnergyPanel {
                title: h.name.clone(),
                t: h.samples.iter().map(|s| s.time).collect(),
                potential: h
                    .samples
                    .iter()
                    .map(|s| (s.potential - u0) / h.scale)
                    .collect(),
                kinetic: h
                    .samples
                    .iter()
                    .map(|s| (s.kinetic_translational + s.kinetic_rotational) / h.scale)
                    .collect(),
            }
        })
        .collect()
}

/// Error against run time for each series of the Convergence studies: the step series per
/// integrator, and the stiffness series.
fn work_precision_curves(rows: &[Row]) -> Vec<Curve> {
    let mut curves: Vec<Curve> = vec![];
    for r in rows.iter().filter(|r| r.id.kind == Kind::Convergence) {
        let Some(error) = r.m.error.filter(|e| e.is_finite()) else {
            continue;
        };
        let name = match r.id.case {
            Some(Case::Stiffness { .. }) => "stiffness series (default step)".to_string(),
            Some(Case::Step { scheme, .. }) => format!("{scheme:?} (step series)"),
            _ => continue,
        };
        // A log axis cannot show an exact zero: errors are drawn at 1e-9 or above.
        let e = error.max(1e-9);
        match curves.iter_mut().find(|c| c.name == name) {
            Some(c) => {
                c.x.push(e);
                c.y.push(r.m.wall_s);
            }
            None => curves.push(Curve::new(name, vec![e], vec![r.m.wall_s])),
        }
    }
    curves
}
