//! The Threshold study (paper Figs. 9–10): for each engine, response level and force F/W, the
//! shortest pulse that reaches the level; or, for each duration T/t_ff, the smallest force.
//! The DEM is searched by bisection around the exact model's answer; the exact model and the
//! closed form answer with their own solvers.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{Output, StudySpec, above_static, lambda_ok, positive, require};
use crate::RunnerError;
use crate::context::Context;
use crate::dem::with_response;
use crate::level::{Engine, Level};
use crate::limits::Plan;
use crate::response::{Closed, Exact, Given, Response, SEARCH_TRIALS};
use crate::results::{Id, Kind, Measured, Row};
use crate::search::threshold;
use crate::sink::{Sink, since};
use crate::units::{Pulse, impulse_norm};

/// The threshold study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThresholdSpec {
    /// Name (unique in the scenario).
    pub name: String,
    /// Engines to answer it.
    pub engines: Vec<Engine>,
    /// Responses.
    pub levels: Vec<Level>,
    /// Force levels F/W (each above the static threshold cot θ0): for each, the shortest pulse.
    #[serde(default)]
    pub f_over_w: Vec<f64>,
    /// Durations T/t_ff (> 0): for each, the smallest force. Default none.
    #[serde(default)]
    pub t_norm: Vec<f64>,
    /// Relative tolerance of the DEM bisection (on T, or on F), in [1e-7, 0.1]. Default 1e-3.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
}

fn default_tolerance() -> f64 {
    1e-3
}

/// One point: an engine, a level, and the fixed value (F/W, or T/t_ff when `by_duration`).
#[derive(Debug, Clone, Copy)]
struct Point {
    engine: Engine,
    level: Level,
    given: f64,
    by_duration: bool,
}

impl StudySpec for ThresholdSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn uses_dem(&self) -> bool {
        self.engines.contains(&Engine::Dem)
    }

    fn plan(&self, ctx: &Context) -> Plan {
        let points = (self.levels.len() * (self.f_over_w.len() + self.t_norm.len())) as f64;
        let mut plan = Plan {
            units: points * self.engines.len() as f64,
            ..Plan::default()
        };
        if !self.uses_dem() {
            return plan;
        }
        let (u, closed) = (&ctx.units, Closed::new(&ctx.pivot));
        for level in &self.levels {
            let lambda = level.theory_lambda();
            let durations = self
                .f_over_w
                .iter()
                .map(|&f| closed.closed.duration(u.force(f), lambda).unwrap_or(u.t_ff))
                .chain(self.t_norm.iter().map(|&t| u.duration(t)));
            for duration in durations {
                let steps = ctx.trial_steps(duration);
                plan.dem_runs += SEARCH_TRIALS;
                plan.dem_steps += SEARCH_TRIALS * steps;
                plan.longest_run = plan.longest_run.max(steps);
            }
        }
        plan.dem_steps += ctx.settle_steps();
        plan
    }

    fn check(&self, ctx: &Context) -> Result<(), RunnerError> {
        require(
            !self.engines.is_empty(),
            ctx,
            "engines",
            "name at least one engine",
        )?;
        require(
            !self.levels.is_empty(),
            ctx,
            "levels",
            "name at least one level",
        )?;
        require(
            !self.f_over_w.is_empty() || !self.t_norm.is_empty(),
            ctx,
            "f_over_w",
            "give force levels (f_over_w) or durations (t_norm), or both",
        )?;
        require(
            self.t_norm.iter().all(|x| positive(*x)),
            ctx,
            "t_norm",
            "durations T/t_ff must be > 0",
        )?;
        above_static(ctx, &self.f_over_w, "f_over_w")?;
        require(
            (1e-7..=0.1).contains(&self.tolerance),
            ctx,
            "tolerance",
            "must be in [1e-7, 0.1]",
        )?;
        if self.engines.contains(&Engine::Dem) {
            require(
                !self
                    .levels
                    .iter()
                    .any(|lv| matches!(lv, Level::Lambda(x) if *x > 1.0)),
                ctx,
                "levels",
                "the DEM reaches λ > 1 only as pockets: use Pockets(k: …, theory_lambda: …)",
            )?;
        }
        for lv in &self.levels {
            let ok = match lv {
                Level::Lambda(x) => lambda_ok(*x),
                Level::Crest => true,
                Level::Pockets { k, theory_lambda } => {
                    (1..=1000).contains(k) && lambda_ok(*theory_lambda)
                }
            };
            require(
                ok,
                ctx,
                "levels",
                "λ must be in [1e-6, 1e3]; pockets k in [1, 1000] with theory_lambda in [1e-6, 1e3]",
            )?;
        }
        if self.engines.contains(&Engine::ClosedForm)
            && ctx.pulse != entrain_pivot::Shape::Rectangular
        {
            return Err(ctx.error(
                "engines",
                format!(
                    "study {:?}: the closed form (Eq. 5) is for rectangular pulses only, and this \
                     scenario's pulse is {:?}; drop ClosedForm from `engines` or use \
                     `pulse: Rectangular`",
                    self.name, ctx.pulse
                ),
            ));
        }
        Ok(())
    }

    fn run(&self, ctx: &Context, sink: &Sink) -> Result<Output, RunnerError> {
        let rows = if self.engines.contains(&Engine::Dem) {
            with_response(ctx, &ctx.law, &ctx.control, |scene| {
                self.points(ctx, sink, Some(scene))
            })?
        } else {
            self.points(ctx, sink, None)?
        };
        Ok(Output {
            rows,
            ..Output::default()
        })
    }
}

impl ThresholdSpec {
    /// Every point, in the order engines × levels × (forces, then durations).
    fn units(&self) -> Vec<Point> {
        let mut points = vec![];
        for &engine in &self.engines {
            for &level in &self.levels {
                for &given in &self.f_over_w {
                    points.push(Point {
                        engine,
                        level,
                        given,
                        by_duration: false,
                    });
                }
                for &given in &self.t_norm {
                    points.push(Point {
                        engine,
                        level,
                        given,
                        by_duration: true,
                    });
                }
            }
        }
        points
    }

    fn id(&self, p: &Point) -> Id {
        let key = if p.by_duration {
            format!("{}:{}:T={}", p.engine.name(), p.level.label(), p.given)
        } else {
            format!("{}:{}:{}", p.engine.name(), p.level.label(), p.given)
        };
        Id {
            study: self.name.clone(),
            kind: Kind::Threshold,
            engine: p.engine,
            target: Some(p.level),
            case: None,
            key,
        }
    }

    /// Every point; the DEM's searches side by side in lanes where the scene has them
    /// ([`crate::lanes`]): more searches at once than threads, each waiting on its trial, and
    /// one driver a thread stepping the trials.
    fn points(
        &self,
        ctx: &Context,
        sink: &Sink,
        dem: Option<&dyn Response>,
    ) -> Result<Vec<Row>, RunnerError> {
        let pool = crate::lanes::LanePool::new();
        let lanes = dem
            .filter(|_| crate::lanes::enabled())
            .and_then(|d| d.in_lanes(&pool));
        let Some(lanes) = lanes else {
            return self.points_with(ctx, sink, dem);
        };
        let dem_points = self
            .units()
            .iter()
            .filter(|p| p.engine == Engine::Dem)
            .count();
        crate::lanes::side_by_side(&pool, dem_points, || {
            self.points_with(ctx, sink, Some(&lanes))
        })
    }

    /// [`ThresholdSpec::points`] with `dem` as the DEM.
    fn points_with(
        &self,
        ctx: &Context,
        sink: &Sink,
        dem: Option<&dyn Response>,
    ) -> Result<Vec<Row>, RunnerError> {
        let exact = Exact { pivot: &ctx.pivot };
        let closed = Closed::new(&ctx.pivot);
        let model = |e: Engine| -> &dyn Response {
            match e {
                Engine::Dem => dem.expect("a scene is built when the DEM is asked"),
                Engine::Pivot => &exact,
                Engine::ClosedForm => &closed,
            }
        };
        sink.units(
            &self.name,
            &self.units(),
            |p| self.id(p),
            |p| self.cost(ctx, model(p.engine), &closed, p),
            |p| self.point(ctx, model(p.engine), &exact, p),
        )
    }

    /// A point's rough cost: a search of trials around Eq. 5's duration (or at the given one).
    fn cost(&self, ctx: &Context, model: &dyn Response, closed: &Closed, p: &Point) -> f64 {
        let u = &ctx.units;
        let lambda = p.level.theory_lambda();
        let pulse = if p.by_duration {
            let duration = u.duration(p.given);
            let force = closed.closed.force(duration, lambda).unwrap_or(u.weight);
            Pulse {
                shape: ctx.pulse,
                force,
                duration,
            }
        } else {
            let force = u.force(p.given);
            let duration = closed.closed.duration(force, lambda).unwrap_or(u.t_ff);
            Pulse {
                shape: ctx.pulse,
                force,
                duration,
            }
        };
        SEARCH_TRIALS * model.trial_cost(&pulse, Some(&p.level))
    }

    /// One threshold point, searched around the exact model's answer.
    fn point(
        &self,
        ctx: &Context,
        model: &dyn Response,
        exact: &Exact<'_>,
        p: &Point,
    ) -> Result<Measured, RunnerError> {
        let t0 = Instant::now();
        let (u, shape) = (&ctx.units, ctx.pulse);
        let (given, fixed) = if p.by_duration {
            let duration = u.duration(p.given);
            (Given::Duration(duration), duration)
        } else {
            let force = u.force(p.given);
            (Given::Force(force), force)
        };
        let guess = if model.engine() == Engine::Dem {
            exact
                .solve(shape, &p.level, given)
                .expect("the exact model has a solver")?
        } else {
            f64::NAN
        };
        let t = threshold(model, shape, &p.level, given, guess, self.tolerance)?;
        // The given value as given; the found one converted back.
        let (f_over_w, t_s) = if p.by_duration {
            (u.f_over_w(t.value), fixed)
        } else {
            (p.given, t.value)
        };
        let t_norm = u.t_norm(t_s);
        Ok(Measured {
            f_over_w: Some(f_over_w),
            t_s: Some(t_s),
            t_norm: Some(t_norm),
            i_norm: Some(impulse_norm(shape, f_over_w, t_norm)),
            converged: t.converged,
            runs: t.runs,
            dt_s: model.dt(),
            wall_s: since(t0),
            note: if p.by_duration {
                "force for a given duration".into()
            } else {
                String::new()
            },
            ..Measured::default()
        })
    }
}
