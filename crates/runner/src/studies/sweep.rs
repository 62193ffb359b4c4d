//! The Sweep study: a force × duration grid, each pulse's response classified — `moved` (over
//! the crest) or `rocked` (fell back) — with the largest λ and, for the DEM, the pockets passed:
//! the simulated counterpart of the electromagnet's Fig. 4.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{Output, StudySpec, above_static, positive, require};
use crate::RunnerError;
use crate::context::Context;
use crate::dem::with_response;
use crate::level::Engine;
use crate::level::Level;
use crate::limits::Plan;
use crate::response::{Exact, Given, Response};
use crate::results::{Id, Kind, Measured, Observed, Row};
use entrain_plot::{Axis, Dash, Figure, LegendPosition, Marker, Series};

/// A class of the sweep figure: its legend and which cells it holds.
type Bin = (&'static str, fn(&Measured) -> bool);

/// Whether a cell's grain left its pocket.
fn moved(m: &Measured) -> bool {
    m.outcome == Some(Observed::Moved)
}
use crate::sink::{Sink, since};
use crate::units::{Pulse, impulse_norm};

/// The sweep study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Name.
    pub name: String,
    /// Engine (`Dem` or `Pivot`).
    pub engine: Engine,
    /// Force levels F/W.
    pub f_over_w: Vec<f64>,
    /// Durations T/t_ff.
    pub t_norm: Vec<f64>,
}

impl StudySpec for SweepSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn uses_dem(&self) -> bool {
        self.engine == Engine::Dem
    }

    fn plan(&self, ctx: &Context) -> Plan {
        let cells = (self.f_over_w.len() * self.t_norm.len()) as f64;
        let mut plan = Plan {
            units: cells,
            files: 2.0,
            ..Plan::default()
        };
        if self.uses_dem() {
            for &t in &self.t_norm {
                let steps = ctx.trial_steps(ctx.units.duration(t));
                let n = self.f_over_w.len() as f64;
                plan.dem_runs += n;
                plan.dem_steps += n * steps;
                plan.longest_run = plan.longest_run.max(steps);
            }
            plan.dem_steps += ctx.settle_steps();
        }
        plan
    }

    fn check(&self, ctx: &Context) -> Result<(), RunnerError> {
        require(
            matches!(self.engine, Engine::Dem | Engine::Pivot),
            ctx,
            "engine",
            "a sweep runs on Dem or Pivot",
        )?;
        above_static(ctx, &self.f_over_w, "f_over_w")?;
        require(
            !self.t_norm.is_empty() && self.t_norm.iter().all(|x| positive(*x)),
            ctx,
            "t_norm",
            "give durations T/t_ff > 0",
        )
    }

    fn run(&self, ctx: &Context, sink: &Sink) -> Result<Output, RunnerError> {
        let rows = match self.engine {
            Engine::Dem => with_response(ctx, &ctx.law, &ctx.control, |scene| {
                self.cells(ctx, sink, scene)
            })?,
            _ => self.cells(ctx, sink, &Exact { pivot: &ctx.pivot })?,
        };
        if sink.plots() {
            let stem = sink.out().join(format!("sweep_{}", self.name));
            let w = self.figure(ctx, &rows)?.write(stem)?;
            sink.wrote([w.svg, w.png]);
        }
        Ok(Output {
            rows,
            ..Output::default()
        })
    }
}

impl SweepSpec {
    /// The λ reached over the F/W–duration plane, by class, with the exact model's critical
    /// curves for λ = 0.25, 0.5 and 1 across the sweep's forces.
    fn figure(&self, ctx: &Context, rows: &[Row]) -> Result<Figure, RunnerError> {
        let bins: [Bin; 5] = [
            ("λ < 0.25", |m| {
                !moved(m) && m.lambda_reached.unwrap_or(0.0) < 0.25
            }),
            ("0.25 ≤ λ < 0.5", |m| {
                !moved(m) && (0.25..0.5).contains(&m.lambda_reached.unwrap_or(0.0))
            }),
            ("0.5 ≤ λ, rocked back", |m| {
                !moved(m) && m.lambda_reached.unwrap_or(0.0) >= 0.5
            }),
            ("moved: 1 pocket (or over the crest)", |m| {
                moved(m) && m.pockets.unwrap_or(0) <= 1
            }),
            ("moved: 2 pockets or more", |m| {
                moved(m) && m.pockets.unwrap_or(0) >= 2
            }),
        ];
        let mut fig = Figure::new(
            format!(
                "Sweep {}: the response over the force–duration plane ({:?})",
                self.name, self.engine
            ),
            Axis::log10("normalised duration Tₙₒᵣₘ = T/√(2d/g)", ""),
            Axis::log10("normalised force Fₙₒᵣₘ = F/W", ""),
        );
        for (i, (name, test)) in bins.iter().enumerate() {
            let (x, y): (Vec<f64>, Vec<f64>) = rows
                .iter()
                .filter(|r| test(&r.m))
                .filter_map(|r| Some((r.m.t_norm?, r.m.f_over_w?)))
                .unzip();
            if !x.is_empty() {
                // Five classes, four marker shapes: the last repeats the second in another colour.
                let marker = Marker::nth(if i == 4 { 1 } else { i });
                fig.push(
                    Series::points(*name, x, y)
                        .with_colour(i)
                        .with_marker(marker),
                );
            }
        }
        let (lo, hi) = self
            .f_over_w
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &f| (a.min(f), b.max(f)));
        let exact = Exact { pivot: &ctx.pivot };
        let u = &ctx.units;
        for (j, lambda) in [0.25, 0.5, 1.0].into_iter().enumerate() {
            let mut pts = vec![];
            for k in 0..=40 {
                let f = lo * (hi / lo).powf(k as f64 / 40.0);
                let level = Level::Lambda(lambda);
                if let Some(Ok(t)) = exact.solve(ctx.pulse, &level, Given::Force(u.force(f))) {
                    pts.push((u.t_norm(t), f));
                }
            }
            let (x, y) = pts.into_iter().unzip();
            fig.push(
                Series::line(format!("exact model, λ = {lambda}"), x, y)
                    .with_colour(j.min(2))
                    .with_dash(Dash::nth(j)),
            );
        }
        Ok(fig
            .with_legend(LegendPosition::Outside)
            .with_size(1100, 700))
    }

    fn cells(
        &self,
        ctx: &Context,
        sink: &Sink,
        model: &dyn Response,
    ) -> Result<Vec<Row>, RunnerError> {
        let cells: Vec<(f64, f64)> = self
            .f_over_w
            .iter()
            .flat_map(|&f| self.t_norm.iter().map(move |&t| (f, t)))
            .collect();
        let (u, shape) = (&ctx.units, ctx.pulse);
        sink.units(
            &self.name,
            &cells,
            |(f, t)| Id {
                study: self.name.clone(),
                kind: Kind::Sweep,
                engine: self.engine,
                target: None,
                case: None,
                key: format!("{}:{f}:{t}", self.engine.name()),
            },
            |&(f, tn)| {
                let pulse = Pulse {
                    shape,
                    force: u.force(f),
                    duration: u.duration(tn),
                };
                model.trial_cost(&pulse, None)
            },
            |&(f, tn)| {
                let t0 = Instant::now();
                let pulse = Pulse {
                    shape,
                    force: u.force(f),
                    duration: u.duration(tn),
                };
                let answer = model.respond(&pulse, None)?;
                Ok(Measured {
                    // A grain over the crest has moved, whatever λ the DEM's height gives at
                    // the crest (a hair under 1 on a compliant pocket).
                    outcome: Some(if answer.moved() {
                        Observed::Moved
                    } else {
                        Observed::Rocked
                    }),
                    f_over_w: Some(f),
                    t_s: Some(pulse.duration),
                    t_norm: Some(tn),
                    i_norm: Some(impulse_norm(shape, f, tn)),
                    lambda_reached: Some(answer.lambda),
                    pockets: answer.pockets,
                    converged: true,
                    runs: 1,
                    dt_s: model.dt(),
                    wall_s: since(t0),
                    ..Measured::default()
                })
            },
        )
    }
}
