//! The Theory study: the closed form (Eq. 5) and the exact rolling model's critical durations
//! for chosen λ over a log-spaced range of F/W — the smooth curves of Figs. 9–10.

use std::time::Instant;

use entrain_pivot::Shape;
use serde::{Deserialize, Serialize};

use super::{Output, StudySpec, lambda_ok, require};
use crate::RunnerError;
use crate::context::Context;
use crate::level::{Engine, Level};
use crate::limits::Plan;
use crate::response::{Closed, Exact, Given, Response};
use crate::results::{Id, Kind, Measured};
use crate::search::threshold;
use crate::sink::{Sink, since};
use crate::units::impulse_norm;

/// The theory study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TheorySpec {
    /// Name.
    pub name: String,
    /// Mobility levels.
    pub lambdas: Vec<f64>,
    /// Smallest and largest F/W of the curves, and the number of points (log-spaced, ≥ 2).
    pub f_over_w: (f64, f64, usize),
}

#[derive(Debug, Clone, Copy)]
struct Point {
    engine: Engine,
    lambda: f64,
    f_over_w: f64,
}

impl TheorySpec {
    /// The models drawn: the exact model, and Eq. 5 where the pulse is rectangular (it has no
    /// other).
    fn engines(shape: Shape) -> &'static [Engine] {
        if shape == Shape::Rectangular {
            &[Engine::Pivot, Engine::ClosedForm]
        } else {
            &[Engine::Pivot]
        }
    }

    fn units(&self, shape: Shape) -> Vec<Point> {
        let (lo, hi, n) = self.f_over_w;
        let mut points = vec![];
        for &lambda in &self.lambdas {
            for i in 0..n {
                let f_over_w = lo * (hi / lo).powf(i as f64 / (n - 1) as f64);
                for &engine in Self::engines(shape) {
                    points.push(Point {
                        engine,
                        lambda,
                        f_over_w,
                    });
                }
            }
        }
        points
    }
}

impl StudySpec for TheorySpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn plan(&self, ctx: &Context) -> Plan {
        Plan {
            units: (self.lambdas.len() * self.f_over_w.2 * Self::engines(ctx.pulse).len()) as f64,
            ..Plan::default()
        }
    }

    fn check(&self, ctx: &Context) -> Result<(), RunnerError> {
        require(
            !self.lambdas.is_empty() && self.lambdas.iter().all(|x| lambda_ok(*x)),
            ctx,
            "lambdas",
            "give λ values in [1e-6, 1e3]",
        )?;
        let static_fw = ctx.pivot.static_threshold();
        let (a, b, n) = self.f_over_w;
        let max = crate::limits::MAX_F_OVER_W;
        require(
            a > static_fw && b > a && b <= max && (2..=100_000).contains(&n),
            ctx,
            "f_over_w",
            &format!(
                "(lo, hi, n) with static threshold {static_fw:.4} < lo < hi ≤ {max:e} and n in [2, 100000]"
            ),
        )
    }

    fn run(&self, ctx: &Context, sink: &Sink) -> Result<Output, RunnerError> {
        let exact = Exact { pivot: &ctx.pivot };
        let closed = Closed::new(&ctx.pivot);
        let (u, shape) = (&ctx.units, ctx.pulse);
        let rows = sink.units(
            &self.name,
            &self.units(shape),
            |p| Id {
                study: self.name.clone(),
                kind: Kind::Theory,
                engine: p.engine,
                target: Some(Level::Lambda(p.lambda)),
                case: None,
                key: format!("{}:{}:{}", p.engine.name(), p.lambda, p.f_over_w),
            },
            |_| 1.0,
            |p| {
                let t0 = Instant::now();
                let model: &dyn Response = match p.engine {
                    Engine::ClosedForm => &closed,
                    _ => &exact,
                };
                let level = Level::Lambda(p.lambda);
                let given = Given::Force(u.force(p.f_over_w));
                let t = threshold(model, shape, &level, given, f64::NAN, f64::NAN)?;
                let t_norm = u.t_norm(t.value);
                Ok(Measured {
                    f_over_w: Some(p.f_over_w),
                    t_s: Some(t.value),
                    t_norm: Some(t_norm),
                    i_norm: Some(impulse_norm(shape, p.f_over_w, t_norm)),
                    converged: t.converged,
                    runs: t.runs,
                    wall_s: since(t0),
                    ..Measured::default()
                })
            },
        )?;
        Ok(Output {
            rows,
            ..Output::default()
        })
    }
}
