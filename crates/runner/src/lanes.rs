//! Threshold searches side by side: many searches, each waiting on its next trial, and a few
//! drivers that step the waiting trials together in vector lanes (`entrain_dem::lanes`).
//!
//! A search is sequential: its next pulse depends on the last answer. One search cannot fill
//! four lanes, but a study has dozens of searches (levels × forces, or pockets), so every
//! search of a study asks a [`LanePool`] through its scene's [`InLanes`], the [`Response`]
//! whose [`Response::probe`] queues the trial and waits; [`LanePool::drive`], run by one
//! thread per core, admits queued trials into free lanes as they come and answers each search
//! when its trial ends. The trials in one driver's lanes may come from different scenes (the
//! pockets of a sampled bed, each its own bed, grain and step) under the same law.
//! [`side_by_side`] runs a study's searches so. Every trial's outcome is its engine's own
//! run's, bit for bit (`entrain_dem::lanes`), so every search takes the same steps to the same
//! answer as it would one trial at a time; only the wall time changes.
//!
//! ```
//! use entrain_runner::lanes::{LANES, searchers};
//! // Every search of a study at once, and enough waiting that every driver's lanes can stay
//! // full while some are between trials.
//! assert_eq!(searchers(2, 36), 36);
//! assert_eq!(searchers(2, 3), 4 * LANES);
//! ```

use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::sync::{Condvar, Mutex};

use entrain_contact::LinearCoulomb;
use entrain_dem::lanes::Trials;
use entrain_dem::{DemError, EnergyMode, Engine as DemEngine, Outcome, Recorders, RunControl};
use entrain_pivot::Shape;

use crate::RunnerError;
use crate::dem::DemScene;
use crate::level::{Answer, Engine, Level};
use crate::response::{Given, Response, Trial};
use crate::units::Pulse;

/// Trials a driver steps side by side: four, one AVX2 instruction's worth of f64. Eight took
/// fewer instructions a grain-step (518.7 against 548.5, `entrain-dem`'s `lane_steps`), but the
/// main job took 3.0–3.3 s with them against ~2.5: a driver then waits for eight searches, and a
/// study's last searches leave more lanes empty.
pub const LANES: usize = 4;

/// Searches to run at once for `drivers` drivers and `searches` searches to make: every search
/// at once, up to 64 threads, and at least twice the lanes (so that a lane freed by a
/// finished trial finds the next trial already queued while its own search thinks). All at
/// once, because a search's trials are sequential: a thread that made several searches one
/// after another would be the study's critical path while lanes stood empty.
pub fn searchers(drivers: usize, searches: usize) -> usize {
    searches.clamp(2 * drivers.max(1) * LANES, 64)
}

/// Whether studies run their DEM searches in lanes: yes unless the environment variable
/// `ENTRAIN_LANES` is `off` (the same answers either way, bit for bit; the switch is there to
/// measure what the lanes save, `docs/performance.md`).
pub fn enabled() -> bool {
    std::env::var("ENTRAIN_LANES").map_or(true, |v| v != "off")
}

/// A trial's answer, sent back to the search that waits on it.
type Reply = SyncSender<Result<Outcome, DemError>>;

/// A queued trial.
struct Request {
    engine: DemEngine<LinearCoulomb>,
    control: RunControl,
    reply: Reply,
}

/// What the searches and drivers share.
#[derive(Default)]
struct Queue {
    pending: VecDeque<Request>,
    /// No more trials will come: drivers end once their lanes are empty.
    closed: bool,
    /// A driver failed: trials are answered with an error instead of waiting forever.
    failed: bool,
}

/// The trials of a study's threshold searches, stepped side by side by [`LanePool::drive`]
/// (see the module's documentation); the searches reach it through [`InLanes`].
#[derive(Default)]
pub struct LanePool {
    queue: Mutex<Queue>,
    /// Wakes a driver when a trial is queued or the pool is closed.
    wake: Condvar,
}

impl std::fmt::Debug for LanePool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LanePool").finish_non_exhaustive()
    }
}

/// A DEM scene's searches through a [`LanePool`]: the [`Response`] they ask (everything but
/// a trial is the scene's own).
#[derive(Debug)]
pub struct InLanes<'a> {
    scene: &'a DemScene<LinearCoulomb>,
    pool: &'a LanePool,
}

impl<'a> InLanes<'a> {
    /// `scene`'s searches through `pool`, if the lanes step its trials: the [`LinearCoulomb`]
    /// law (any of the conventions the lanes take), one grain, plane walls only, the friction
    /// not watched. `None` otherwise: its searches then run one trial at a time.
    pub fn of<L: entrain_contact::ContactLaw>(
        scene: &'a DemScene<L>,
        pool: &'a LanePool,
    ) -> Option<Self> {
        let scene = (scene as &dyn std::any::Any).downcast_ref::<DemScene<LinearCoulomb>>()?;
        if scene.friction {
            return None;
        }
        let mut template = scene.engine.clone();
        template.set_energy(EnergyMode::Guard);
        // What a driver's lanes would refuse, refused here (one lane is the same test without
        // the copies of the template that fill `LANES`): the searches run trial by trial.
        Trials::<(), 1>::new(template).ok()?;
        Some(Self { scene, pool })
    }
}

/// Whether the DEM scenes of `law` can have their trials in lanes: its law is
/// [`LinearCoulomb`]. (A scene may still be refused, [`InLanes::of`]; its searches then run
/// trial by trial.) A study asks before it starts the many search threads lanes need.
pub fn law_has_lanes(law: &entrain_contact::LawSpec) -> bool {
    struct Kind;
    impl entrain_contact::LawVisitor for Kind {
        type Output = bool;
        fn visit<L: entrain_contact::ContactLaw>(self, _: L) -> bool {
            std::any::TypeId::of::<L>() == std::any::TypeId::of::<LinearCoulomb>()
        }
    }
    law.build(Kind).unwrap_or(false)
}

/// Runs `searches` (a study's searches, each asking its scene's [`InLanes`] of `pool`) on a
/// thread pool of their own, [`searchers`] threads for `count` searches, while one driver a
/// thread of the current pool steps their trials; the pool is closed when they end.
pub fn side_by_side<R: Send>(
    pool: &LanePool,
    count: usize,
    searches: impl FnOnce() -> Result<R, RunnerError> + Send,
) -> Result<R, RunnerError> {
    let drivers = rayon::current_num_threads();
    let threads = rayon::ThreadPoolBuilder::new()
        .num_threads(searchers(drivers, count))
        .build();
    std::thread::scope(|s| {
        let running: Vec<_> = (0..drivers).map(|_| s.spawn(|| pool.drive())).collect();
        let found = match threads {
            Ok(t) => t.install(searches),
            // No threads of their own: the searches share the current pool's.
            Err(_) => searches(),
        };
        pool.close();
        let failed = running.into_iter().any(|d| d.join().is_err());
        if failed && found.is_ok() {
            return Err(RunnerError::Unsupported(
                "a DEM lane driver failed after its searches ended".into(),
            ));
        }
        found
    })
}

impl LanePool {
    /// An empty pool.
    pub fn new() -> Self {
        Self::default()
    }

    /// The queue, whatever a panicking thread left in it (every change to it is one push, pop
    /// or flag, so it is never half made).
    fn lock(&self) -> std::sync::MutexGuard<'_, Queue> {
        self.queue
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// A trial's outcome, by the lanes: queued, then waited for. Once the run is interrupted
    /// no trial is queued: every search of the study is under way at once, so "the units under
    /// way finish" would be the whole study; each stops at its next trial instead, its unit
    /// left for `--resume` (a trial already in a lane ends first).
    fn decide(
        &self,
        scene: &DemScene<LinearCoulomb>,
        pulse: &Pulse,
        level: &Level,
    ) -> Result<Outcome, RunnerError> {
        if crate::interrupted() {
            return Err(RunnerError::Interrupted);
        }
        let (engine, control) = scene.prepared(
            pulse,
            scene.stops_for(level),
            Recorders::default(),
            EnergyMode::Guard,
        )?;
        let (reply, answer): (Reply, Receiver<_>) = sync_channel(1);
        {
            let mut q = self.lock();
            if q.failed {
                return Err(driver_failed());
            }
            q.pending.push_back(Request {
                engine,
                control,
                reply,
            });
        }
        self.wake.notify_one();
        Ok(answer.recv().map_err(|_| driver_failed())??)
    }

    /// Steps queued trials in lanes until the pool is closed and its lanes are empty: one
    /// thread per core calls it while the searches run.
    pub fn drive(&self) {
        // A panic here must not leave searches waiting on trials no one will run.
        struct Guard<'a>(&'a LanePool);
        impl Drop for Guard<'_> {
            fn drop(&mut self) {
                if std::thread::panicking() {
                    self.0.fail();
                }
            }
        }
        let _guard = Guard(self);
        // Made from the first trial: its law and gravity are every trial's that the lanes take.
        let mut made: Option<Trials<Reply, LANES>> = None;
        loop {
            let mut refused: Vec<(DemEngine<LinearCoulomb>, RunControl, Reply)> = vec![];
            {
                let mut q = self.lock();
                loop {
                    while made.as_ref().is_none_or(|l| l.free() > 0)
                        && let Some(r) = q.pending.pop_front()
                    {
                        let lanes = match &mut made {
                            Some(l) => l,
                            None => match Trials::new(r.engine.clone()) {
                                Ok(l) => made.insert(l),
                                Err(_) => {
                                    refused.push((r.engine, r.control, r.reply));
                                    continue;
                                }
                            },
                        };
                        match lanes.admit(r.engine, r.control, r.reply) {
                            Ok(None) => {}
                            // A search that has gone (an error elsewhere) no longer listens.
                            Ok(Some(f)) => drop(f.tag.send(f.outcome)),
                            Err(r) => refused.push((r.engine, r.control, r.tag)),
                        }
                    }
                    let idle = made.as_ref().is_none_or(|l| l.is_idle());
                    if !idle || !refused.is_empty() {
                        break;
                    }
                    if q.closed || q.failed {
                        return;
                    }
                    q = self
                        .wake
                        .wait(q)
                        .unwrap_or_else(std::sync::PoisonError::into_inner);
                }
            }
            // `InLanes::of` admits only scenes whose trials the lanes take, so none is refused
            // unless a study mixes laws or gravities; one that is runs alone, to the same
            // outcome.
            for (mut engine, control, reply) in refused {
                drop(reply.send(engine.run(&control)));
            }
            let Some(lanes) = &mut made else { continue };
            // While a lane is free, come back now and then for trials queued meanwhile.
            let steps = if lanes.free() > 0 { 256 } else { usize::MAX };
            for f in lanes.advance(steps) {
                drop(f.tag.send(f.outcome));
            }
        }
    }

    /// A driver cannot go on: every trial queued, and every one queued later, is answered with
    /// an error (dropping a reply tells its search).
    fn fail(&self) {
        let mut q = self.lock();
        q.failed = true;
        q.pending.clear();
        drop(q);
        self.wake.notify_all();
    }

    /// No more trials will be queued: the drivers end once their lanes are empty.
    pub fn close(&self) {
        self.lock().closed = true;
        self.wake.notify_all();
    }
}

/// The error of a trial whose driver failed.
fn driver_failed() -> RunnerError {
    RunnerError::Unsupported("a DEM lane driver failed while the trial waited".into())
}

impl Response for InLanes<'_> {
    fn engine(&self) -> Engine {
        Engine::Dem
    }

    fn respond(&self, pulse: &Pulse, decide: Option<&Level>) -> Result<Answer, RunnerError> {
        self.scene.respond(pulse, decide)
    }

    fn solve(&self, shape: Shape, level: &Level, given: Given) -> Option<Result<f64, RunnerError>> {
        self.scene.solve(shape, level, given)
    }

    fn dt(&self) -> Option<f64> {
        self.scene.dt()
    }

    fn trial_cost(&self, pulse: &Pulse, decide: Option<&Level>) -> f64 {
        self.scene.trial_cost(pulse, decide)
    }

    fn probe(&self, pulse: &Pulse, level: &Level) -> Result<Trial, RunnerError> {
        let out = self.pool.decide(self.scene, pulse, level)?;
        Ok(DemScene::<LinearCoulomb>::trial_of(&out, level))
    }
}
