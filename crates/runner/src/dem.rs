//! The DEM side of a scenario: the settled grain in its pocket ([`DemScene`]), one trial ("given
//! this pulse, what happened?"), the stop conditions that decide a level as early as possible,
//! and [`with_scene`], which matches the scenario's law once and hands a monomorphised scene to
//! a study.

use entrain_contact::{ContactLaw, LawSpec, LawVisitor};
use entrain_dem::{
    EnergyMode, Engine as DemEngine, ExternalForce, FixedSpheres, Goal, Outcome, Recorders,
    RunControl, StepLimit, Stop, Wall, Watch,
};
use entrain_pivot::Pivot;
use glam::DVec3;

use crate::RunnerError;
use crate::context::{Context, Control};
use crate::level::{Answer, Engine, Level};
use crate::response::{Response, Trial};
use crate::units::{Pulse, Units};

/// The settled grain in its pocket, ready to be pushed; cloned for every trial.
#[derive(Debug, Clone)]
pub struct DemScene<L: ContactLaw> {
    /// The engine after settling.
    pub engine: DemEngine<L>,
    /// What a run watches.
    pub watch: Watch,
    /// The start pocket as the rolling model sees it.
    pub pivot: Pivot,
    /// Longest run after the pulse (s).
    pub max_time: f64,
    /// Whether trials watch the friction (`entrain_dem::Engine::track_friction`): each trial's
    /// outcome then has its largest |F_t|/(μ|F_n|) and time above 1, and a threshold search's
    /// [`crate::search::Threshold::friction`] is filled. Off by default (it costs the step a
    /// few per cent).
    pub friction: bool,
}

/// A study that needs the DEM: given the scene built with the scenario's law (one concrete law
/// type, so the step loop is monomorphised), it runs and returns its output.
pub trait SceneUser {
    /// What the study returns.
    type Output;
    /// Runs with the scene.
    fn with<L: ContactLaw>(self, scene: DemScene<L>) -> Result<Self::Output, RunnerError>;
}

struct Visit<'a, U> {
    ctx: &'a Context,
    control: &'a Control,
    user: U,
}

impl<U: SceneUser> LawVisitor for Visit<'_, U> {
    type Output = Result<U::Output, RunnerError>;

    fn visit<L: ContactLaw>(self, law: L) -> Self::Output {
        let scene = build(law, self.ctx, self.control)?;
        self.user.with(scene)
    }
}

/// Builds and settles the scene of `ctx` with the contact law `law` and the run control
/// `control`, and hands it to `user`.
pub fn with_scene<U: SceneUser>(
    ctx: &Context,
    law: &LawSpec,
    control: &Control,
    user: U,
) -> Result<U::Output, RunnerError> {
    law.build(Visit { ctx, control, user })?
}

/// Builds and settles the scene as [`with_scene`] does and hands it to `f` as a model: for
/// studies that only ask it "given this pulse, what happened?".
pub fn with_response<R>(
    ctx: &Context,
    law: &LawSpec,
    control: &Control,
    f: impl FnOnce(&dyn Response) -> Result<R, RunnerError>,
) -> Result<R, RunnerError> {
    with_scene(ctx, law, control, AsResponse(f))
}

struct AsResponse<F>(F);

impl<R, F: FnOnce(&dyn Response) -> Result<R, RunnerError>> SceneUser for AsResponse<F> {
    type Output = R;

    fn with<L: ContactLaw>(self, scene: DemScene<L>) -> Result<R, RunnerError> {
        (self.0)(&scene)
    }
}

/// The DEM step of a scenario and the stability limit it comes from, as a run would resolve
/// them (the grain at rest on its supports, before settling); nothing is simulated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// The step (s).
    pub dt: f64,
    /// The stability limit and what sets it.
    pub limit: StepLimit,
}

/// The step a run of `ctx` would take (see [`StepInfo`]); errors as a run's start would give.
pub fn step_info(ctx: &Context) -> Result<StepInfo, RunnerError> {
    struct Info<'a>(&'a Context);
    impl LawVisitor for Info<'_> {
        type Output = Result<StepInfo, RunnerError>;
        fn visit<L: ContactLaw>(self, law: L) -> Self::Output {
            let mut engine = unsettled(law, self.0, &self.0.control);
            let dt = engine.resolve()?;
            let limit = engine.stability_limit(self.0.control.coordination);
            Ok(StepInfo { dt, limit })
        }
    }
    ctx.law.build(Info(ctx))?
}

/// The engine of a scenario with the grain placed at rest, its step policy not yet resolved.
fn unsettled<L: ContactLaw>(law: L, ctx: &Context, control: &Control) -> DemEngine<L> {
    let placement = ctx.placement();
    let gravity = DVec3::new(0.0, 0.0, -ctx.gravity);
    let mut engine = DemEngine::new(law, FixedSpheres::from_bed(&ctx.bed), gravity, control.step)
        .with_coordination(control.coordination);
    for w in Wall::from_bed(&ctx.bed) {
        engine.add_wall(w);
    }
    engine.add_sphere(
        placement.pocket.rest,
        0.5 * placement.grain_diameter(),
        ctx.density,
    );
    engine.set_scheme(control.scheme);
    engine
}

/// Builds and settles the DEM scene of a scenario with `law` and `control`.
pub fn build<L: ContactLaw>(
    law: L,
    ctx: &Context,
    control: &Control,
) -> Result<DemScene<L>, RunnerError> {
    let (bed, placement, pivot) = (&ctx.bed, ctx.placement(), ctx.pivot);
    let mut engine = unsettled(law, ctx, control);
    // The step is fixed here, from the grain at rest on its supports (before settling).
    engine.resolve()?;
    engine.run_for(control.settle_s)?;
    let chain = placement.chain.iter().map(|l| l.distance).collect();
    let mut watch = Watch::from_pivot(0, &pivot, engine.position(0), placement.flow, chain);
    // No crest downstream lower than the first: on a flat layer of equal spheres every pocket
    // rests at one height and an edge saddle is the lowest way out of any pocket, so when the
    // first crest is an edge saddle none after it is lower (a vertex crest is higher).
    let z0 = placement.pocket.rest.z;
    let r0 = placement.pocket.radii[0];
    watch.level_chain = matches!(placement.downstream, entrain_bed::Downstream::Edge { .. })
        && bed
            .fixed
            .radii()
            .iter()
            .all(|r| (r - r0).abs() < 1e-12 * r0)
        && placement
            .chain
            .iter()
            .all(|l| (l.rest.z - z0).abs() < 1e-9 * placement.grain_diameter());
    let max_time = ctx.units.duration(control.max_time_tff);
    Ok(DemScene {
        engine,
        watch,
        pivot,
        max_time,
        friction: false,
    })
}

impl<L: ContactLaw> DemScene<L> {
    /// Everything at rest: speed and spin below 1e-3 of their scales √(g d) and √(g/d) for
    /// 0.2 t_ff.
    pub fn at_rest(&self) -> Stop {
        let (g, d) = (self.pivot.gravity, self.pivot.diameter);
        Stop::AtRest {
            speed: 1e-3 * (g * d).sqrt(),
            spin: 1e-3 * (g / d).sqrt(),
            duration: 0.2 * Units::of(&self.pivot).t_ff,
        }
    }

    /// The stop conditions that decide `level` as early as possible.
    pub fn stops_for(&self, level: &Level) -> Vec<Stop> {
        let goal = match level {
            Level::Lambda(l) => Goal::Lambda(*l),
            Level::Crest => Goal::Crest,
            Level::Pockets { k, .. } => Goal::Pockets(*k),
        };
        let mut stops = vec![Stop::Reached(goal), Stop::OutOfEnergy, Stop::FallingBack];
        if matches!(level, Level::Pockets { .. }) {
            stops.push(self.at_rest());
        }
        stops
    }

    /// The settled scene's engine with `pulse` applied to the grain along the flow from now: what
    /// a trial runs (without its friction watch).
    pub fn pushed(&self, pulse: &Pulse) -> Result<DemEngine<L>, RunnerError> {
        let mut e = self.engine.clone();
        let start = e.time();
        e.add_force(ExternalForce {
            body: 0,
            direction: self.watch.flow,
            history: pulse.forcing()?,
            start,
        });
        Ok(e)
    }

    /// One trial: `pulse` along the flow from the settled state, with `stops` and `record`.
    pub fn trial(
        &self,
        pulse: &Pulse,
        stops: Vec<Stop>,
        record: Recorders,
    ) -> Result<(DemEngine<L>, Outcome), RunnerError> {
        self.trial_with(pulse, stops, record, EnergyMode::Account)
    }

    /// A trial whose outcome only decides a response (λ reached, crest, pockets, the height
    /// margin): no recorders, and the energy account cut to its growth check
    /// ([`EnergyMode::Guard`]), as no balance is read — the same motion and outcome for 12 %
    /// fewer instructions a step (`examples/pocket_steps.rs` with and without `guard`).
    pub fn decide(&self, pulse: &Pulse, stops: Vec<Stop>) -> Result<Outcome, RunnerError> {
        let (_, out) = self.trial_with(pulse, stops, Recorders::default(), EnergyMode::Guard)?;
        Ok(out)
    }

    /// [`DemScene::trial`] keeping `energy` of the account.
    fn trial_with(
        &self,
        pulse: &Pulse,
        stops: Vec<Stop>,
        record: Recorders,
        energy: EnergyMode,
    ) -> Result<(DemEngine<L>, Outcome), RunnerError> {
        let (mut e, control) = self.prepared(pulse, stops, record, energy)?;
        let out = e.run(&control)?;
        Ok((e, out))
    }

    /// The engine and run control of a trial: `pulse` applied, `energy` of the account kept,
    /// the friction watched as the scene says.
    pub(crate) fn prepared(
        &self,
        pulse: &Pulse,
        stops: Vec<Stop>,
        record: Recorders,
        energy: EnergyMode,
    ) -> Result<(DemEngine<L>, RunControl), RunnerError> {
        let mut e = self.pushed(pulse)?;
        e.set_energy(energy);
        e.track_friction(self.friction);
        let control = RunControl {
            duration: pulse.duration + self.max_time,
            stops,
            watch: Some(self.watch.clone()),
            record,
        };
        Ok((e, control))
    }

    /// What a threshold search for `level` reads of a trial's outcome.
    pub(crate) fn trial_of(out: &Outcome, level: &Level) -> Trial {
        let answer = Answer {
            lambda: out.lambda_max,
            crossed: out.crest_time.is_some(),
            pockets: Some(out.pockets),
        };
        let reached = answer.reached(level);
        // Stopped for want of energy before the crest, the grain may still have been rising:
        // what it could still reach is its height; otherwise its highest point and the kinetic
        // energy it had there.
        let height = match out.energy_left {
            Some(left) if out.crest_time.is_none() => left,
            _ => out.lambda_max + out.peak_reserve,
        };
        Trial {
            reached,
            height: Some(height),
            cleared: (reached && matches!(level, Level::Pockets { .. })).then_some(out.lambda_max),
            friction: out.friction,
        }
    }
}

impl<L: ContactLaw> Response for DemScene<L> {
    fn engine(&self) -> Engine {
        Engine::Dem
    }

    fn respond(&self, pulse: &Pulse, decide: Option<&Level>) -> Result<Answer, RunnerError> {
        let stops = match decide {
            Some(level) => self.stops_for(level),
            None => vec![Stop::FallingBack, self.at_rest()],
        };
        let out = self.decide(pulse, stops)?;
        Ok(Answer {
            lambda: out.lambda_max,
            crossed: out.crest_time.is_some(),
            pockets: Some(out.pockets),
        })
    }

    fn dt(&self) -> Option<f64> {
        Some(self.engine.dt())
    }

    /// The pulse, then the time to decide: a fraction of t_ff below the crest, and for k
    /// pockets the travel and the coming to rest (each pocket about half a t_ff).
    fn trial_cost(&self, pulse: &Pulse, decide: Option<&Level>) -> f64 {
        let t_ff = Units::of(&self.pivot).t_ff;
        let after = match decide {
            Some(Level::Pockets { k, .. }) => (0.5 * *k as f64 + 0.3) * t_ff,
            Some(_) => 0.1 * t_ff,
            None => 0.5 * t_ff,
        };
        (pulse.duration + after) / self.engine.dt()
    }

    fn probe(&self, pulse: &Pulse, level: &Level) -> Result<Trial, RunnerError> {
        let out = self.decide(pulse, self.stops_for(level))?;
        Ok(Self::trial_of(&out, level))
    }

    fn in_lanes<'a>(
        &'a self,
        pool: &'a crate::lanes::LanePool,
    ) -> Option<crate::lanes::InLanes<'a>> {
        crate::lanes::InLanes::of(self, pool)
    }
}
