//! The whole record driving a model — the exact rolling model or the DEM — with the grain's
//! state carried from one event to the next, cut into windows (one per impulse event at the
//! static threshold, from its start to the next one's) so that what each event did is known;
//! each entrainment (crest crossing) recorded, and with re-seating the grain put back at rest
//! when the force first lets a grain at rest stay.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use entrain_contact::ContactLaw;
use entrain_dem::{Engine as DemEngine, ExternalForce, Goal, Recorders, RunControl, Stop};
use entrain_pivot::{Forcing, ImpulseEvent, Options, Pivot, Series, State, simulate_span};
use glam::DVec3;

use super::input::Loads;
use crate::RunnerError;
use crate::context::Context;
use crate::dem::{DemScene, SceneUser, with_scene};
use crate::level::Engine;
use crate::results::write_atomic;

/// One window of a drive: from an event's start to the next one's (the first window, before
/// any event, has none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// The impulse event at the static threshold that opens it.
    pub event: Option<usize>,
    /// Start (s, record time).
    pub start: f64,
    /// End (s).
    pub end: f64,
    /// Largest λ of the grain in the window; `None` when no grain was in the pocket (it left
    /// before and was not re-seated).
    pub lambda: Option<f64>,
    /// The grain's energy above rest when the window opened, over the climb energy m g Δh: 0
    /// for a grain at rest, > 0 for one still rocking from before (the criteria assume rest).
    pub energy_start: Option<f64>,
    /// When the grain crossed the crest in this window (s), if it did.
    pub crest: Option<f64>,
    /// When it was re-seated after that (s), if it was.
    pub reseated: Option<f64>,
}

/// One entrainment: the crest crossing, its window, and the re-seating after it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Entrainment {
    /// When the grain crossed the crest (s, record time).
    pub time: f64,
    /// Index of the window it happened in.
    pub window: usize,
    /// When the grain was put back at rest (s), if it was.
    pub reseated: Option<f64>,
}

/// What a whole record did to one model.
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    /// The windows, in time order.
    pub windows: Vec<Window>,
    /// The entrainments, in time order.
    pub entrainments: Vec<Entrainment>,
    /// Steps taken (the exact model's adaptive steps, or the DEM's); 0 when read back.
    pub steps: u64,
    /// The DEM's step (s).
    pub dt: Option<f64>,
}

/// The windows of a record: (start, end, event) from the base-level events, the first from the
/// record's start, the last to `end`.
pub fn windows(events: &[ImpulseEvent]) -> Vec<(f64, Option<usize>)> {
    let mut w = vec![(f64::NEG_INFINITY, None)];
    w.extend(events.iter().enumerate().map(|(i, e)| (e.start, Some(i))));
    w
}

/// What a drive is given: the record, its windows' starts, when to stop, whether to re-seat.
pub struct Plan<'a> {
    /// The record.
    pub loads: &'a Loads,
    /// The windows' starts and events ([`windows`]).
    pub windows: &'a [(f64, Option<usize>)],
    /// When the drive ends (s): the record's end and the time after it.
    pub end: f64,
    /// Re-seat after each entrainment.
    pub reseat: bool,
}

/// What a model did over one span.
struct SpanOut {
    lambda: f64,
    crest: Option<f64>,
}

/// A model the record drives, span by span.
trait Driver {
    /// Goes on from where it is to `until` (s, record time), or stops at a crest crossing.
    fn span(&mut self, until: f64) -> Result<SpanOut, RunnerError>;
    /// The grain back at rest in its pocket at `at` (s, record time).
    fn reseat(&mut self, at: f64) -> Result<(), RunnerError>;
    /// Steps taken so far.
    fn steps(&self) -> u64;
    /// The grain's kinetic and potential energy above rest over the climb energy.
    fn energy(&self) -> f64;
}

/// Drives the record through `driver` window by window.
fn drive_with(driver: &mut dyn Driver, plan: &Plan, pivot: &Pivot) -> Result<Drive, RunnerError> {
    let first = plan.loads.times[0];
    let mut windows: Vec<Window> = plan
        .windows
        .iter()
        .enumerate()
        .map(|(k, &(start, event))| Window {
            event,
            start: start.max(first),
            end: plan.windows.get(k + 1).map_or(plan.end, |w| w.0),
            lambda: None,
            energy_start: None,
            crest: None,
            reseated: None,
        })
        .collect();
    let mut entrainments = vec![];
    let mut t = first;
    // `pending`: the grain has left; it is put back then (None: never).
    let mut present = true;
    let mut pending: Option<f64> = None;
    for (k, w) in windows.iter_mut().enumerate() {
        if present {
            w.energy_start = Some(driver.energy());
        }
        while t < w.end {
            if crate::interrupted() {
                return Err(RunnerError::Interrupted);
            }
            if !present {
                match pending {
                    Some(r) if r < w.end => {
                        driver.reseat(r)?;
                        w.reseated = w.reseated.or(Some(r));
                        if let Some(last) = entrainments.last_mut() {
                            let e: &mut Entrainment = last;
                            e.reseated = Some(r);
                        }
                        present = true;
                        pending = None;
                    }
                    _ => break,
                }
            }
            let s = driver.span(w.end)?;
            w.lambda = Some(w.lambda.unwrap_or(0.0).max(s.lambda));
            match s.crest {
                Some(tc) => {
                    w.crest = w.crest.or(Some(tc));
                    entrainments.push(Entrainment {
                        time: tc,
                        window: k,
                        reseated: None,
                    });
                    present = false;
                    pending = if plan.reseat {
                        reseat_time(plan.loads, pivot, tc)
                    } else {
                        None
                    };
                    t = tc;
                }
                None => t = w.end,
            }
        }
    }
    Ok(Drive {
        windows,
        entrainments,
        steps: driver.steps(),
        dt: None,
    })
}

/// The first time at or after `after` when a grain at rest in its pocket would stay there: the
/// net load along its path at θ0 (force along the flow and lift) not pushing it out. Linear in
/// the record between samples, so the crossing is interpolated. `None` if the record ends first.
pub fn reseat_time(loads: &Loads, pivot: &Pivot, after: f64) -> Option<f64> {
    let load = |i: usize| pivot.tangential_load(loads.along[i], loads.up[i], pivot.theta0);
    let times = &loads.times;
    let i0 = times.partition_point(|&t| t <= after);
    if i0 == 0 {
        return Some(after);
    }
    for i in i0..times.len() {
        let (g0, g1) = (load(i - 1), load(i));
        if g1 <= 0.0 {
            let (t0, t1) = (times[i - 1], times[i]);
            let t = if g0 > 0.0 {
                t0 + g0 / (g0 - g1) * (t1 - t0)
            } else {
                t0
            };
            return Some(t.max(after));
        }
    }
    None
}

/// The exact rolling model, span by span: the force along the flow and the lift.
struct Exact<'a> {
    pivot: &'a Pivot,
    forcing: Forcing,
    lift: Option<Forcing>,
    state: State,
    options: Options,
    steps: u64,
}

impl Driver for Exact<'_> {
    fn span(&mut self, until: f64) -> Result<SpanOut, RunnerError> {
        if until <= self.state.t {
            return Ok(SpanOut {
                lambda: self.pivot.mobility_at(self.state.theta).max(0.0),
                crest: None,
            });
        }
        let s = simulate_span(
            self.pivot,
            &self.forcing,
            self.lift.as_ref(),
            self.state,
            until,
            &self.options,
        )?;
        self.steps += s.steps as u64;
        self.state = s.end;
        let mut lambda = self.pivot.mobility_at(s.theta_max).max(0.0);
        if s.crest_time.is_some() {
            lambda = lambda.max(1.0);
        }
        Ok(SpanOut {
            lambda,
            crest: s.crest_time,
        })
    }

    fn reseat(&mut self, at: f64) -> Result<(), RunnerError> {
        self.state = State::at_rest(self.pivot, at);
        Ok(())
    }

    fn steps(&self) -> u64 {
        self.steps
    }

    fn energy(&self) -> f64 {
        let (p, y) = (self.pivot, self.state);
        let kinetic = 0.5 * p.modified_mass * (p.path_radius * y.theta_rate).powi(2);
        (kinetic + p.potential(y.theta)) / p.climb_energy()
    }
}

/// The DEM, span by span: the settled scene, cloned at each re-seating, with the record's
/// force as up to three external forces (along the flow, across it, up), each interpolated
/// from the samples at every step (no other per-sample cost).
struct Dem<'a, L: ContactLaw> {
    scene: &'a DemScene<L>,
    engine: DemEngine<L>,
    forces: Vec<(DVec3, Forcing)>,
    /// Engine time minus record time.
    origin: f64,
    steps: u64,
}

impl<L: ContactLaw> Dem<'_, L> {
    fn seat(&mut self, at: f64) {
        self.steps += self.engine.steps() - self.scene.engine.steps();
        self.engine = self.scene.engine.clone();
        self.origin = self.engine.time() - at;
        for (direction, history) in &self.forces {
            self.engine.add_force(ExternalForce {
                body: 0,
                direction: *direction,
                history: history.clone(),
                start: self.origin,
            });
        }
    }
}

impl<L: ContactLaw> Driver for Dem<'_, L> {
    fn span(&mut self, until: f64) -> Result<SpanOut, RunnerError> {
        let now = self.engine.time() - self.origin;
        let duration = until - now;
        if duration <= 0.0 {
            return Ok(SpanOut {
                lambda: 0.0,
                crest: None,
            });
        }
        let control = RunControl {
            duration,
            stops: vec![Stop::Reached(Goal::Crest)],
            watch: Some(self.scene.watch.clone()),
            record: Recorders::default(),
        };
        let out = self.engine.run(&control)?;
        Ok(SpanOut {
            lambda: out.lambda_max,
            crest: out.crest_time.map(|tc| now + tc),
        })
    }

    fn reseat(&mut self, at: f64) -> Result<(), RunnerError> {
        self.seat(at);
        Ok(())
    }

    fn steps(&self) -> u64 {
        self.steps + self.engine.steps() - self.scene.engine.steps()
    }

    fn energy(&self) -> f64 {
        (self.engine.mechanical_energy() - self.scene.engine.mechanical_energy())
            / self.scene.pivot.climb_energy()
    }
}

/// The record's force on the DEM grain: along the flow, across it (horizontal) and up, each a
/// tabulated history; the components that are zero throughout are left out.
fn dem_forces(loads: &Loads, flow: DVec3) -> Result<Vec<(DVec3, Forcing)>, RunnerError> {
    let along = flow.normalize_or_zero();
    let across = DVec3::Z.cross(along).normalize_or_zero();
    let mut out = vec![];
    for dir in [along, across, DVec3::Z] {
        if dir == DVec3::ZERO {
            continue;
        }
        let values: Vec<f64> = if dir == along {
            loads.along.clone()
        } else {
            loads.vector.iter().map(|v| v.dot(dir)).collect()
        };
        if values.iter().any(|&v| v != 0.0) {
            let series = Series::new(loads.times.clone(), values)?;
            out.push((dir, Forcing::Tabulated(series)));
        }
    }
    Ok(out)
}

struct DemDrive<'a> {
    plan: &'a Plan<'a>,
}

impl SceneUser for DemDrive<'_> {
    type Output = Drive;

    fn with<L: ContactLaw>(self, scene: DemScene<L>) -> Result<Drive, RunnerError> {
        let loads = self.plan.loads;
        let mut dem = Dem {
            engine: scene.engine.clone(),
            scene: &scene,
            forces: dem_forces(loads, scene.watch.flow)?,
            origin: 0.0,
            steps: 0,
        };
        dem.seat(loads.times[0]);
        dem.steps = 0;
        let mut d = drive_with(&mut dem, self.plan, &scene.pivot)?;
        d.dt = Some(scene.engine.dt());
        Ok(d)
    }
}

/// Drives the record of `plan` through `engine` (`Pivot` or `Dem`).
pub fn run(ctx: &Context, engine: Engine, plan: &Plan) -> Result<Drive, RunnerError> {
    match engine {
        Engine::Dem => with_scene(ctx, &ctx.law, &ctx.control, DemDrive { plan }),
        _ => {
            let loads = plan.loads;
            let lift = if loads.has_up() {
                Some(Forcing::Tabulated(Series::new(
                    loads.times.clone(),
                    loads.up.clone(),
                )?))
            } else {
                None
            };
            let mut exact = Exact {
                pivot: &ctx.pivot,
                forcing: Forcing::Tabulated(loads.along_series()?),
                lift,
                state: State::at_rest(&ctx.pivot, loads.times[0]),
                options: Options::default(),
                steps: 0,
            };
            drive_with(&mut exact, plan, &ctx.pivot)
        }
    }
}

/// `records/<name>_drive_<engine>.csv`.
pub fn path(out: &Path, name: &str, engine: Engine) -> PathBuf {
    out.join("records")
        .join(format!("{name}_drive_{}.csv", engine.name()))
}

const HEADER: &str = "window,event,start_s,end_s,lambda_max,energy_start,crest_s,reseated_s";

fn cell(x: Option<f64>) -> String {
    x.map(|x| format!("{x:e}")).unwrap_or_default()
}

/// Writes a drive's windows (whole, through a rename); returns the file.
pub fn write(out: &Path, name: &str, engine: Engine, d: &Drive) -> Result<PathBuf, RunnerError> {
    let file = path(out, name, engine);
    let dir = file.parent().expect("in records/");
    std::fs::create_dir_all(dir).map_err(|source| RunnerError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut text = format!("{HEADER}\n");
    for (k, w) in d.windows.iter().enumerate() {
        let _ = writeln!(
            text,
            "{k},{},{:e},{:e},{},{},{},{}",
            w.event.map(|e| e.to_string()).unwrap_or_default(),
            w.start,
            w.end,
            cell(w.lambda),
            cell(w.energy_start),
            cell(w.crest),
            cell(w.reseated)
        );
    }
    write_atomic(&file, text.as_bytes())?;
    Ok(file)
}

/// Reads back a drive written by [`write`] (a resumed run), checked against the windows of the
/// record as it is now.
pub fn read(
    out: &Path,
    name: &str,
    engine: Engine,
    windows: &[(f64, Option<usize>)],
) -> Result<Drive, RunnerError> {
    let file = path(out, name, engine);
    let resume = |message: String| RunnerError::Resume {
        path: file.clone(),
        message,
    };
    let mut reader = csv::Reader::from_path(&file).map_err(|e| {
        resume(format!(
            "the drive's windows cannot be read ({e}); start afresh with --force"
        ))
    })?;
    let mut d = Drive {
        windows: vec![],
        entrainments: vec![],
        steps: 0,
        dt: None,
    };
    let number = |s: &str| -> Result<Option<f64>, RunnerError> {
        if s.is_empty() {
            Ok(None)
        } else {
            s.parse()
                .map(Some)
                .map_err(|_| resume(format!("`{s}` is not a number; start afresh with --force")))
        }
    };
    for (k, record) in reader.records().enumerate() {
        let r = record.map_err(|e| resume(format!("{e}; start afresh with --force")))?;
        let get = |i: usize| r.get(i).unwrap_or("");
        let w = Window {
            event: get(1).parse().ok(),
            start: number(get(2))?.unwrap_or(f64::NAN),
            end: number(get(3))?.unwrap_or(f64::NAN),
            lambda: number(get(4))?,
            energy_start: number(get(5))?,
            crest: number(get(6))?,
            reseated: number(get(7))?,
        };
        if let Some(tc) = w.crest {
            d.entrainments.push(Entrainment {
                time: tc,
                window: k,
                reseated: None,
            });
        }
        if let Some(r) = w.reseated
            && let Some(e) = d.entrainments.iter_mut().rev().find(|e| e.time <= r)
        {
            e.reseated = Some(r);
        }
        d.windows.push(w);
    }
    let same = d.windows.len() == windows.len()
        && d.windows.iter().zip(windows).all(|(a, b)| a.event == b.1);
    if !same {
        return Err(resume(format!(
            "its {} windows are not the {} of the record as it is now (was the record changed?); start afresh with --force",
            d.windows.len(),
            windows.len()
        )));
    }
    Ok(d)
}
