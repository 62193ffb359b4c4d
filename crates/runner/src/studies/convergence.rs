//! The Convergence study (the work–precision diagram): the DEM's critical duration for crossing
//! the crest at one F/W against the exact rolling model, over the step (fractions of the
//! six-degree-of-freedom stability limit) for each integrator, and over the contact stiffness at
//! the scenario's step policy; each point's run time and relative error.

use std::time::Instant;

use entrain_contact::{ContactLaw, LawSpec, NormalSpec, TangentialSpec};
use entrain_dem::{Scheme, TimeStep};
use serde::{Deserialize, Serialize};

use super::{Output, StudySpec, above_static, positive, require};
use crate::RunnerError;
use crate::context::Context;
use crate::dem::{DemScene, SceneUser, with_scene};
use crate::level::{Engine, Level};
use crate::limits::Plan;
use crate::response::{Exact, Given, Response, SEARCH_TRIALS};
use crate::results::{Case, Id, Kind, Measured, Row};
use crate::search::{Threshold, threshold};
use crate::sink::{Sink, since};
use crate::units::impulse_norm;

/// The convergence study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvergenceSpec {
    /// Name.
    pub name: String,
    /// Force F/W of the threshold measured.
    pub f_over_w: f64,
    /// Steps as fractions of the stability limit, each in (0, 1.2].
    pub dt_fractions: Vec<f64>,
    /// Integrators compared.
    pub schemes: Vec<Scheme>,
    /// Normal and shear stiffness values (N/m) for the stiffness series (at the default step).
    #[serde(default)]
    pub stiffness: Vec<f64>,
    /// Bisection tolerance (relative), in [1e-8, 1e-3]. Default 1e-6.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
}

fn default_tolerance() -> f64 {
    1e-6
}

/// The law specification with its linear normal and shear stiffness set to `k`.
pub fn with_stiffness(spec: &LawSpec, k: f64) -> Result<LawSpec, String> {
    let mut s = *spec;
    match &mut s.normal {
        NormalSpec::Linear { stiffness, .. } => *stiffness = k,
        _ => return Err("the stiffness series needs a linear normal law".into()),
    }
    if let TangentialSpec::Linear { stiffness, .. } = &mut s.tangential {
        *stiffness = k;
    }
    Ok(s)
}

/// The normal stiffness of a linear law (N/m; NaN for another law).
fn law_stiffness(spec: &LawSpec) -> f64 {
    match spec.normal {
        NormalSpec::Linear { stiffness, .. } => stiffness,
        _ => f64::NAN,
    }
}

/// The case of a point, in the order steps (per scheme) then stiffness values.
fn cases(spec: &ConvergenceSpec, control_scheme: Scheme) -> Vec<Case> {
    let mut cases = vec![];
    for &scheme in &spec.schemes {
        for &fraction in &spec.dt_fractions {
            cases.push(Case::Step { scheme, fraction });
        }
    }
    cases.extend(spec.stiffness.iter().map(|&stiffness| Case::Stiffness {
        stiffness,
        scheme: control_scheme,
    }));
    cases
}

impl StudySpec for ConvergenceSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn uses_dem(&self) -> bool {
        true
    }

    fn plan(&self, ctx: &Context) -> Plan {
        // A bisection to 1e-6 takes about twice the trials of one to 1e-3.
        let trials = 2.0 * SEARCH_TRIALS;
        let closed = crate::response::Closed::new(&ctx.pivot);
        let duration = closed
            .closed
            .duration(ctx.units.force(self.f_over_w), 1.0)
            .unwrap_or(ctx.units.t_ff);
        let limit = ctx.step.map_or(f64::NAN, |s| s.limit.dt);
        let base = ctx.trial_steps(duration);
        let mut plan = Plan {
            units: (self.schemes.len() * self.dt_fractions.len() + self.stiffness.len()) as f64,
            ..Plan::default()
        };
        for &fraction in &self.dt_fractions {
            let steps = base * ctx.dt() / (fraction * limit);
            plan.dem_runs += trials * self.schemes.len() as f64;
            plan.dem_steps += trials * steps * self.schemes.len() as f64;
            plan.longest_run = plan.longest_run.max(steps);
        }
        let k0 = law_stiffness(&ctx.law);
        for &k in &self.stiffness {
            // The stable step scales as 1/√k.
            let steps = base * (k / k0).sqrt();
            plan.dem_runs += trials;
            plan.dem_steps += trials * steps + ctx.settle_steps() * (k / k0).sqrt();
            plan.longest_run = plan.longest_run.max(steps);
        }
        plan.dem_steps += ctx.settle_steps();
        plan.files = 2.0;
        plan
    }

    fn check(&self, ctx: &Context) -> Result<(), RunnerError> {
        above_static(ctx, &[self.f_over_w], "f_over_w")?;
        require(
            !self.dt_fractions.is_empty()
                && self.dt_fractions.iter().all(|x| *x > 0.0 && *x <= 1.2),
            ctx,
            "dt_fractions",
            "give fractions in (0, 1.2]",
        )?;
        require(
            !self.schemes.is_empty(),
            ctx,
            "schemes",
            "name at least one scheme",
        )?;
        require(
            self.stiffness.iter().all(|k| positive(*k)),
            ctx,
            "stiffness",
            "stiffness values must be > 0 N/m",
        )?;
        if !self.stiffness.is_empty() {
            with_stiffness(&ctx.law, 1.0).map_err(|m| ctx.error("stiffness", m))?;
        }
        require(
            (1e-8..=1e-3).contains(&self.tolerance),
            ctx,
            "tolerance",
            "must be in [1e-8, 1e-3]",
        )
    }

    fn run(&self, ctx: &Context, sink: &Sink) -> Result<Output, RunnerError> {
        let force = ctx.units.force(self.f_over_w);
        let exact = Exact { pivot: &ctx.pivot }
            .solve(ctx.pulse, &Level::Crest, Given::Force(force))
            .expect("the exact model has a solver")?;
        let rows = with_scene(
            ctx,
            &ctx.law,
            &ctx.control,
            Points {
                spec: self,
                ctx,
                sink,
                force,
                exact,
            },
        )?;
        Ok(Output {
            rows,
            ..Output::default()
        })
    }
}

/// The points, run with the scenario's scene (the step series) or a scene of their own (the
/// stiffness series).
struct Points<'a> {
    spec: &'a ConvergenceSpec,
    ctx: &'a Context,
    sink: &'a Sink,
    force: f64,
    exact: f64,
}

impl SceneUser for Points<'_> {
    type Output = Vec<Row>;

    fn with<L: ContactLaw>(self, base: DemScene<L>) -> Result<Vec<Row>, RunnerError> {
        let (spec, ctx) = (self.spec, self.ctx);
        let control = ctx.control;
        let limit = base.engine.stability_limit(control.coordination).dt;
        self.sink.units(
            &spec.name,
            &cases(spec, control.scheme),
            |c| {
                let (scheme, fraction, stiffness) = match *c {
                    Case::Step { scheme, fraction } => (scheme, Some(fraction), None),
                    Case::Stiffness { stiffness, scheme } => (scheme, None, Some(stiffness)),
                    _ => unreachable!("only steps and stiffness values"),
                };
                Id {
                    study: spec.name.clone(),
                    kind: Kind::Convergence,
                    engine: Engine::Dem,
                    target: Some(Level::Crest),
                    case: Some(*c),
                    key: format!("{scheme:?}:{fraction:?}:{stiffness:?}"),
                }
            },
            |c| {
                // The crest search at this step: the base scene's cost over the step fraction.
                let pulse = crate::units::Pulse {
                    shape: ctx.pulse,
                    force: self.force,
                    duration: self.exact,
                };
                let scale = match *c {
                    Case::Step { fraction, .. } => base.engine.dt() / (fraction * limit),
                    _ => 1.0,
                };
                SEARCH_TRIALS * base.trial_cost(&pulse, Some(&Level::Crest)) * scale
            },
            |c| {
                let t0 = Instant::now();
                let (t, dt, scheme) = match *c {
                    Case::Stiffness { stiffness: k, .. } => {
                        let law =
                            with_stiffness(&ctx.law, k).map_err(|m| ctx.error("stiffness", m))?;
                        let (t, dt) = with_scene(ctx, &law, &control, Search { point: &self })?;
                        (t, dt, control.scheme)
                    }
                    Case::Step { scheme, fraction } => {
                        let mut scene = base.clone();
                        scene.engine.set_scheme(scheme);
                        scene.engine.set_time_step(
                            TimeStep::Unchecked(fraction * limit),
                            control.coordination,
                        )?;
                        let (t, dt) = Search { point: &self }.with(scene)?;
                        (t, dt, scheme)
                    }
                    _ => unreachable!("only steps and stiffness values"),
                };
                let u = &ctx.units;
                let t_norm = u.t_norm(t.value);
                Ok(Measured {
                    f_over_w: Some(spec.f_over_w),
                    t_s: Some(t.value),
                    t_norm: Some(t_norm),
                    i_norm: Some(impulse_norm(ctx.pulse, spec.f_over_w, t_norm)),
                    converged: t.converged,
                    runs: t.runs,
                    dt_s: Some(dt),
                    error: Some((t.value - self.exact).abs() / self.exact),
                    wall_s: since(t0),
                    note: format!("{scheme:?}"),
                    ..Measured::default()
                })
            },
        )
    }
}

/// The DEM's critical duration for the crest on one scene, and its step.
struct Search<'a, 'b> {
    point: &'a Points<'b>,
}

impl SceneUser for Search<'_, '_> {
    type Output = (Threshold, f64);

    fn with<L: ContactLaw>(self, scene: DemScene<L>) -> Result<Self::Output, RunnerError> {
        let p = self.point;
        let t = threshold(
            &scene,
            p.ctx.pulse,
            &Level::Crest,
            Given::Force(p.force),
            p.exact,
            p.spec.tolerance,
        )?;
        Ok((t, scene.engine.dt()))
    }
}
