//! The studies on the two engines: the DEM scene of a scenario, one trial ("given this pulse,
//! what happened?"), the threshold search that does not know which engine it drives, sweeps,
//! single runs with recorders, and the convergence (work–precision) study.

use std::time::Instant;

use entrain_contact::{ContactLaw, LawSpec, NormalSpec, TangentialSpec};
use entrain_dem::{
    DemError, Engine as DemEngine, ExternalForce, FixedSpheres, Goal, Outcome, Recorders,
    RunControl, Scheme, Stop, TimeStep, Wall, Watch,
};
use entrain_pivot::exact::{self, Options};
use entrain_pivot::{ClosedForm, Forcing, Pivot, Shape};
use glam::DVec3;

use crate::RunnerError;
use crate::results::Row;
use crate::scenario::{Control, Engine, Level, Loaded};

/// The settled grain in its pocket, ready to be pushed; cloned for every trial.
#[derive(Debug, Clone)]
pub struct DemScene<L: ContactLaw> {
    /// The engine after settling.
    pub engine: DemEngine<L>,
    /// What a run watches.
    pub watch: Watch,
    /// The start pocket as the rolling model sees it.
    pub pivot: Pivot,
    /// Longest run (s).
    pub max_time: f64,
}

/// The pocket of a loaded scenario as the rolling model sees it.
pub fn pivot_of(loaded: &Loaded) -> Result<Pivot, RunnerError> {
    let placement = loaded.bed.placement.as_ref().expect("checked at load");
    let pivot = placement.pivot(loaded.scenario.density)?;
    if (pivot.gravity - loaded.scenario.gravity).abs() > 1e-12 {
        // The bed's glue uses standard gravity; rebuild with the scenario's.
        let (grain, supports) = (
            entrain_pivot::Sphere {
                center: placement.pocket.rest,
                radius: 0.5 * placement.grain_diameter(),
            },
            [0, 1, 2].map(|m| entrain_pivot::Sphere {
                center: placement.pocket.centres[m],
                radius: placement.pocket.radii[m],
            }),
        );
        let setting = entrain_pivot::Setting {
            flow: placement.flow,
            gravity: DVec3::new(0.0, 0.0, -loaded.scenario.gravity),
            ..entrain_pivot::Setting::horizontal(0.0, loaded.scenario.density)?
        };
        return Ok(Pivot::from_pocket(
            &entrain_pivot::Pocket { grain, supports },
            &setting,
        )?);
    }
    Ok(pivot)
}

/// Builds and settles the DEM scene of a scenario with `law` and `control`.
pub fn dem_scene<L: ContactLaw>(
    law: L,
    loaded: &Loaded,
    control: &Control,
) -> Result<DemScene<L>, RunnerError> {
    let bed = &loaded.bed;
    let placement = bed.placement.as_ref().expect("checked at load");
    let pivot = pivot_of(loaded)?;
    let gravity = DVec3::new(0.0, 0.0, -loaded.scenario.gravity);
    let mut engine = DemEngine::new(law, FixedSpheres::from_bed(bed), gravity, control.step);
    for w in Wall::from_bed(bed) {
        engine.add_wall(w);
    }
    engine.add_sphere(
        placement.pocket.rest,
        0.5 * placement.grain_diameter(),
        loaded.scenario.density,
    );
    engine.set_scheme(control.scheme);
    engine.set_time_step(control.step, control.coordination)?;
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
    let max_time = control.max_time_tff * pivot.free_fall_time();
    Ok(DemScene {
        engine,
        watch,
        pivot,
        max_time,
    })
}

/// The stop conditions that decide a level as early as possible.
fn stops_for(level: &Level, pivot: &Pivot) -> Vec<Stop> {
    let t_ff = pivot.free_fall_time();
    let d = pivot.diameter;
    let g = pivot.gravity;
    let rest = Stop::AtRest {
        speed: 1e-3 * (g * d).sqrt(),
        spin: 1e-3 * (g / d).sqrt(),
        duration: 0.2 * t_ff,
    };
    match level {
        Level::Lambda(l) => vec![
            Stop::Reached(Goal::Lambda(*l)),
            Stop::OutOfEnergy,
            Stop::FallingBack,
        ],
        Level::Crest => vec![
            Stop::Reached(Goal::Crest),
            Stop::OutOfEnergy,
            Stop::FallingBack,
        ],
        Level::Pockets { k, .. } => vec![
            Stop::Reached(Goal::Pockets(*k)),
            Stop::OutOfEnergy,
            Stop::FallingBack,
            rest,
        ],
    }
}

fn goal_of(level: &Level) -> Goal {
    match level {
        Level::Lambda(l) => Goal::Lambda(*l),
        Level::Crest => Goal::Crest,
        Level::Pockets { k, .. } => Goal::Pockets(*k),
    }
}

/// One DEM trial: a pulse of force F (N) and duration T (s) along the flow.
pub fn dem_trial<L: ContactLaw>(
    scene: &DemScene<L>,
    shape: Shape,
    force: f64,
    duration: f64,
    stops: Vec<Stop>,
    record: Recorders,
) -> Result<(DemEngine<L>, Outcome), RunnerError> {
    let mut e = scene.engine.clone();
    let start = e.time();
    e.add_force(ExternalForce {
        body: 0,
        direction: scene.watch.flow,
        history: Forcing::pulse(shape, force, duration)?,
        start,
    });
    let control = RunControl {
        duration: duration + scene.max_time,
        stops,
        watch: Some(scene.watch.clone()),
        record,
    };
    let out = e.run(&control)?;
    Ok((e, out))
}

/// A threshold found by one engine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Threshold {
    /// The duration (s).
    pub duration: f64,
    /// Simulations it took.
    pub runs: u64,
    /// Whether the bracket closed to the tolerance.
    pub converged: bool,
}

impl Threshold {
    /// No threshold: the engine has none for this case (e.g. Eq. 5 for a non-rectangular pulse).
    pub fn none() -> Self {
        Self {
            duration: f64::NAN,
            runs: 0,
            converged: false,
        }
    }
}

/// The exact rolling model's critical duration for λ (s).
pub fn pivot_threshold(
    pivot: &Pivot,
    shape: Shape,
    force: f64,
    lambda: f64,
) -> Result<f64, RunnerError> {
    Ok(exact::critical_duration(
        pivot,
        shape,
        force,
        lambda,
        &Options::decide_only(),
        1e-9,
    )?)
}

/// The smallest x reaching the level, for a response monotone in x: bracket around `guess`
/// (widening by 1.5 at most 40 times), then bisect (geometric mean) to `tolerance` relative.
fn bisect(
    guess: f64,
    tolerance: f64,
    mut reaches: impl FnMut(f64) -> Result<bool, RunnerError>,
) -> Result<Threshold, RunnerError> {
    let mut runs = 0u64;
    let mut test = |x: f64| {
        runs += 1;
        reaches(x)
    };
    let (mut lo, mut hi) = (guess / 1.05, guess * 1.05);
    let mut widen = 0;
    // Widen down while the lower end still reaches; the old lower end is then a known upper one.
    let mut hi_known = false;
    while test(lo)? {
        hi = lo;
        hi_known = true;
        lo /= 1.5;
        widen += 1;
        if widen > 40 {
            return Ok(Threshold {
                duration: lo,
                runs,
                converged: false,
            });
        }
    }
    if !hi_known {
        while !test(hi)? {
            lo = hi;
            hi *= 1.5;
            widen += 1;
            if widen > 40 {
                return Ok(Threshold {
                    duration: hi,
                    runs,
                    converged: false,
                });
            }
        }
    }
    while hi / lo - 1.0 > tolerance {
        let mid = (lo * hi).sqrt();
        if test(mid)? { hi = mid } else { lo = mid }
    }
    Ok(Threshold {
        duration: (lo * hi).sqrt(),
        runs,
        converged: true,
    })
}

/// The DEM's shortest duration reaching `level` with force F (N), searched around `guess` (s)
/// to `tolerance` (relative).
pub fn dem_threshold<L: ContactLaw>(
    scene: &DemScene<L>,
    shape: Shape,
    force: f64,
    level: &Level,
    guess: f64,
    tolerance: f64,
) -> Result<Threshold, RunnerError> {
    let goal = goal_of(level);
    bisect(guess, tolerance, |t| {
        let (_, out) = dem_trial(
            scene,
            shape,
            force,
            t,
            stops_for(level, &scene.pivot),
            Recorders::default(),
        )?;
        Ok(out.reached(goal))
    })
}

/// The DEM's smallest force (N) reaching `level` with a pulse of duration T (s), searched around
/// `guess` (N); the result's `duration` field holds the force.
pub fn dem_force_threshold<L: ContactLaw>(
    scene: &DemScene<L>,
    shape: Shape,
    duration: f64,
    level: &Level,
    guess: f64,
    tolerance: f64,
) -> Result<Threshold, RunnerError> {
    let goal = goal_of(level);
    bisect(guess, tolerance, |f| {
        let (_, out) = dem_trial(
            scene,
            shape,
            f,
            duration,
            stops_for(level, &scene.pivot),
            Recorders::default(),
        )?;
        Ok(out.reached(goal))
    })
}

/// The analytic engines' smallest force (N) for a level at duration T (s).
pub fn analytic_force(
    engine: Engine,
    pivot: &Pivot,
    shape: Shape,
    duration: f64,
    level: &Level,
) -> Result<Option<f64>, RunnerError> {
    let lambda = level.theory_lambda();
    Ok(match engine {
        Engine::Pivot => Some(exact::critical_force(
            pivot,
            shape,
            duration,
            lambda,
            &Options::decide_only(),
            1e-9,
        )?),
        Engine::ClosedForm if shape == Shape::Rectangular => {
            Some(ClosedForm::new(*pivot).force(duration, lambda)?)
        }
        Engine::ClosedForm => None,
        Engine::Dem => unreachable!("the DEM is searched, not evaluated"),
    })
}

/// A row for a threshold point, normalized.
#[allow(clippy::too_many_arguments)]
pub fn threshold_row(
    study: &str,
    engine: Engine,
    level: &Level,
    pivot: &Pivot,
    f_over_w: f64,
    t: &Threshold,
    dt: f64,
    wall: f64,
) -> Row {
    let t_norm = t.duration / pivot.free_fall_time();
    Row {
        study: study.into(),
        engine: engine.name().into(),
        level: level.label(),
        f_over_w,
        t_s: t.duration,
        t_norm,
        i_norm: f_over_w * t_norm,
        lambda_reached: f64::NAN,
        pockets: -1,
        converged: t.converged,
        runs: t.runs,
        dt_s: dt,
        error: f64::NAN,
        wall_s: wall,
        key: format!("{}:{}:{f_over_w}", engine.name(), level.label()),
        note: String::new(),
    }
}

/// The analytic engines' threshold for a level.
pub fn analytic_threshold(
    engine: Engine,
    pivot: &Pivot,
    shape: Shape,
    force: f64,
    level: &Level,
) -> Result<Option<Threshold>, RunnerError> {
    let lambda = level.theory_lambda();
    let duration = match engine {
        Engine::Pivot => pivot_threshold(pivot, shape, force, lambda)?,
        Engine::ClosedForm => {
            if shape != Shape::Rectangular {
                // Eq. 5 is for rectangular pulses only.
                return Ok(None);
            }
            ClosedForm::new(*pivot).duration(force, lambda)?
        }
        Engine::Dem => unreachable!("the DEM is searched, not evaluated"),
    };
    Ok(Some(Threshold {
        duration,
        runs: 1,
        converged: true,
    }))
}

/// The time-step policy and integrator of a convergence point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setting {
    /// Integrator.
    pub scheme: Scheme,
    /// Step as a fraction of the stability limit (None: the scenario's policy).
    pub dt_fraction: Option<f64>,
    /// Normal and shear stiffness override (N/m).
    pub stiffness: Option<f64>,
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

/// The control of a convergence point: the step as a fraction of the limit (unchecked above 1).
pub fn control_for(base: &Control, setting: &Setting) -> Control {
    let mut c = *base;
    c.scheme = setting.scheme;
    if let Some(f) = setting.dt_fraction {
        c.step = if f <= 1.0 {
            TimeStep::Auto { safety: f }
        } else {
            TimeStep::Auto { safety: 1.0 }
        };
    }
    c
}

/// Re-sets a scene's step to `fraction` of its limit (for fractions above 1, unchecked).
pub fn scale_step<L: ContactLaw>(
    scene: &mut DemScene<L>,
    fraction: f64,
    coordination: usize,
) -> Result<f64, DemError> {
    let limit = scene.engine.stability_limit(coordination).dt;
    scene
        .engine
        .set_time_step(TimeStep::Unchecked(fraction * limit), coordination)
}

/// Elapsed seconds since `t`.
pub fn since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}
