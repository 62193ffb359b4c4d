//! Threshold searches side by side: many searches, each waiting on its next trial, and a few
//! drivers that step the waiting trials together in vector lanes (`entrain_dem::lanes`).
//!
//! A search is sequential: its next pulse depends on the last answer. One search cannot fill
//! four lanes, but a study has dozens of searches (levels × forces), so [`LanePool`] is the
//! [`Response`] that every search of a study asks: [`Response::probe`] queues the trial and
//! waits; [`LanePool::drive`], run by one thread per core, admits queued trials into free lanes
//! as they come and answers each search when its trial ends. Every trial's outcome is its
//! engine's own run's, bit for bit (`entrain_dem::lanes`), so every search takes the same steps
//! to the same answer as it would one trial at a time; only the wall time changes.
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

/// The trials of a DEM scene's threshold searches, stepped side by side by [`LanePool::drive`]
/// (see the module's documentation).
pub struct LanePool<'s> {
    scene: &'s DemScene<LinearCoulomb>,
    /// The settled engine as every trial starts from it, under the growth check alone.
    template: DemEngine<LinearCoulomb>,
    queue: Mutex<Queue>,
    /// Wakes a driver when a trial is queued or the pool is closed.
    wake: Condvar,
}

impl std::fmt::Debug for LanePool<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LanePool").finish_non_exhaustive()
    }
}

impl<'s> LanePool<'s> {
    /// The pool of a scene whose trials the lanes step: the [`LinearCoulomb`] law (any of the
    /// conventions the lanes take), one grain, no walls, the friction not watched. `None`
    /// otherwise: its searches then run one trial at a time.
    pub fn of<L: entrain_contact::ContactLaw>(scene: &'s DemScene<L>) -> Option<Self> {
        let scene = (scene as &dyn std::any::Any).downcast_ref::<DemScene<LinearCoulomb>>()?;
        if scene.friction {
            return None;
        }
        let mut template = scene.engine.clone();
        template.set_energy(EnergyMode::Guard);
        // The lanes a driver will make: refused here, the searches run trial by trial.
        Trials::<(), LANES>::new(template.clone()).ok()?;
        Some(Self {
            scene,
            template,
            queue: Mutex::new(Queue::default()),
            wake: Condvar::new(),
        })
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
    fn decide(&self, pulse: &Pulse, level: &Level) -> Result<Outcome, RunnerError> {
        if crate::interrupted() {
            return Err(RunnerError::Interrupted);
        }
        let (engine, control) = self.scene.prepared(
            pulse,
            self.scene.stops_for(level),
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
        struct Guard<'a, 's>(&'a LanePool<'s>);
        impl Drop for Guard<'_, '_> {
            fn drop(&mut self) {
                if std::thread::panicking() {
                    self.0.fail();
                }
            }
        }
        let _guard = Guard(self);
        let Ok(mut lanes) = Trials::<Reply, LANES>::new(self.template.clone()) else {
            // `of` made the same lanes, so this does not happen; if it did, say so.
            self.fail();
            return;
        };
        loop {
            let mut refused = vec![];
            {
                let mut q = self.lock();
                loop {
                    while lanes.free() > 0
                        && let Some(r) = q.pending.pop_front()
                    {
                        match lanes.admit(r.engine, r.control, r.reply) {
                            Ok(None) => {}
                            // A search that has gone (an error elsewhere) no longer listens.
                            Ok(Some(f)) => drop(f.tag.send(f.outcome)),
                            Err(r) => refused.push(r),
                        }
                    }
                    if !lanes.is_idle() || !refused.is_empty() {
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
            // Every trial is the scene's engine pushed, as the template is, so none is refused
            // unless that changes; one that is runs alone, to the same outcome.
            for mut r in refused {
                drop(r.tag.send(r.engine.run(&r.control)));
            }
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

impl Response for LanePool<'_> {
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
        let out = self.decide(pulse, level)?;
        Ok(DemScene::<LinearCoulomb>::trial_of(&out, level))
    }
}
