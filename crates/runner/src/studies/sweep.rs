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
use crate::response::{Exact, Response};
use crate::results::{Id, Kind, Measured, Observed, Row};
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
        Ok(Output {
            rows,
            ..Output::default()
        })
    }
}

impl SweepSpec {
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
