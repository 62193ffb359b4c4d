//! Runs: for a time, until a condition, or as data — stop conditions, recorders and the
//! watched grain — returning a typed outcome.

use entrain_contact::ContactLaw;

use crate::control::{Goal, Outcome, RunControl, Stop, StopReason, Watch};
use crate::record::{EnergySample, Recorders, Records, TrajectorySample};
use crate::{DemError, Engine};

/// The trajectory and energy samplers of a run: when each is next due.
struct Sampler<'a> {
    rec: &'a Recorders,
    /// When the run started (s, engine time).
    start: f64,
    /// The run's initial energy, for the balance residual.
    origin: f64,
    next_trajectory: f64,
    next_energy: f64,
}

impl Sampler<'_> {
    /// Records what is due at the engine's time.
    fn sample<L: ContactLaw>(&mut self, e: &Engine<L>, records: &mut Records) {
        let rec = self.rec;
        if let Some(every) = rec.trajectory
            && e.time >= self.next_trajectory - 1e-12 * every
        {
            let all: Vec<usize>;
            let bodies = if rec.bodies.is_empty() {
                all = (0..e.len()).collect();
                &all
            } else {
                &rec.bodies
            };
            for &b in bodies {
                records.trajectory.push(TrajectorySample {
                    time: e.time - self.start,
                    body: b,
                    position: e.position(b),
                    velocity: e.velocity(b),
                    angular_velocity: e.angular_velocity(b),
                });
            }
            self.next_trajectory += every;
        }
        if let Some(every) = rec.energies
            && e.time >= self.next_energy - 1e-12 * every
        {
            let (kt, kr, u, stored) = e.energy_parts();
            let account = e.energy();
            records.energies.push(EnergySample {
                time: e.time - self.start,
                kinetic_translational: kt,
                kinetic_rotational: kr,
                potential: u,
                stored,
                viscous: account.viscous,
                friction: account.slip,
                external_work: account.external_work,
                residual: e.energy_balance(self.origin),
            });
            self.next_energy += every;
        }
    }
}

impl<L: ContactLaw> Engine<L> {
    /// Runs for `duration` (s). Resolves the time-step policy first ([`Engine::resolve`]).
    pub fn run_for(&mut self, duration: f64) -> Result<(), DemError> {
        let dt = self.resolve()?;
        let end = self.time + duration;
        while self.time < end - 0.5 * dt {
            self.step()?;
        }
        Ok(())
    }

    /// Runs until `stop` returns `Some`, or `limit` (s) has passed (`None`). The first step
    /// resolves the time-step policy.
    pub fn run_until<T>(
        &mut self,
        limit: f64,
        mut stop: impl FnMut(&Self) -> Option<T>,
    ) -> Result<Option<T>, DemError> {
        let end = self.time + limit;
        while self.time < end {
            self.step()?;
            if let Some(v) = stop(self) {
                return Ok(Some(v));
            }
        }
        Ok(None)
    }

    /// A run with stop conditions and recorders, returning a typed outcome. Stops as soon as
    /// one condition holds, so a threshold search pays only for deciding its question. Resolves
    /// the time-step policy first ([`Engine::resolve`]).
    pub fn run(&mut self, control: &RunControl) -> Result<Outcome, DemError> {
        let clock = std::time::Instant::now();
        let dt = self.resolve()?;
        let start = self.time;
        let start_steps = self.steps;
        let end = start + control.duration;
        // The last kick of a pulse stands for the half step past its end: count from after it.
        let forcing_end = self.forcing_end() + dt;
        let rec = &control.record;
        let mut records = Records::default();
        self.contacts.record_events = rec.contacts;
        self.contacts.events.clear();
        let left_distance = control.stops.iter().find_map(|s| match s {
            Stop::Reached(Goal::LeftPocket(d)) => Some(*d),
            _ => None,
        });
        let rest_rule = control.stops.iter().find_map(|s| match s {
            Stop::AtRest {
                speed,
                spin,
                duration,
            } => Some((*speed, *spin, *duration)),
            _ => None,
        });
        self.friction.reset();
        let account = self.energy.account;
        let origin =
            self.mechanical_energy() + account.viscous + account.slip - account.external_work;
        let mut out = Outcome {
            reason: StopReason::TimeLimit,
            time: 0.0,
            steps: 0,
            dt,
            lambda_max: 0.0,
            crest_time: None,
            pockets: 0,
            left_pocket_time: None,
            max_displacement: 0.0,
            energy: account,
            friction: None,
            records: Records::default(),
            wall_seconds: 0.0,
        };
        let mut sampler = Sampler {
            rec,
            start,
            origin,
            next_trajectory: start,
            next_energy: start,
        };
        let mut quiet_since: Option<f64> = None;
        let mut theta_max = f64::NEG_INFINITY;
        let (fall_margin, energy_margin) = self.margins(control.watch.as_ref());
        sampler.sample(self, &mut records);
        let result = loop {
            if self.time >= end - 0.5 * dt {
                break Ok(StopReason::TimeLimit);
            }
            if let Err(e) = self.step() {
                break Err(e);
            }
            if rec.contacts {
                for mut ev in self.contacts.events.drain(..) {
                    ev.time -= start;
                    records.contacts.push(ev);
                }
            }
            sampler.sample(self, &mut records);
            if let Some(w) = &control.watch
                && let Some(reason) = self.watch_step(
                    w,
                    &control.stops,
                    (start, forcing_end),
                    left_distance,
                    (&mut theta_max, fall_margin, energy_margin),
                    &mut out,
                )
            {
                break Ok(reason);
            }
            if let Some(rule) = rest_rule
                && self.time > forcing_end
                && self.at_rest(rule, &mut quiet_since)
            {
                break Ok(StopReason::AtRest);
            }
        };
        self.contacts.record_events = false;
        out.reason = result?;
        out.time = self.time - start;
        out.steps = self.steps - start_steps;
        out.energy = self.energy.account;
        out.friction = self.friction_use();
        out.records = records;
        out.wall_seconds = clock.elapsed().as_secs_f64();
        Ok(out)
    }

    /// Margins that keep contact vibrations and the compliance of the crest from deciding a
    /// run: 20 resting overlaps of the watched grain, as an angle and as a fraction of the
    /// climb energy.
    fn margins(&self, watch: Option<&Watch>) -> (f64, f64) {
        watch.map_or((0.0, 0.0), |w| {
            let mut overlap: f64 = 0.0;
            self.contacts.for_each_open(&self.bodies, |i, j, kin, _| {
                if i == w.body || j == Some(w.body) {
                    overlap = overlap.max(kin.overlap);
                }
            });
            let weight = self.mass(w.body) * self.gravity.length();
            (
                w.fall_margin
                    .max(20.0 * overlap / w.pivot_radius.max(f64::MIN_POSITIVE)),
                1e-5f64.max(20.0 * overlap * weight / w.climb_energy),
            )
        })
    }

    /// Whether every body has stayed below the speed and spin thresholds for the hold time;
    /// `quiet_since` is when they last went quiet.
    fn at_rest(&self, (speed, spin, hold): (f64, f64, f64), quiet_since: &mut Option<f64>) -> bool {
        let b = &self.bodies;
        let quiet = (0..self.len())
            .all(|i| b.velocity[i].length() < speed && b.angular_velocity[i].length() < spin);
        if quiet {
            let since = *quiet_since.get_or_insert(self.time);
            self.time - since >= hold
        } else {
            *quiet_since = None;
            false
        }
    }

    /// Follows the watched grain one step; returns a stop reason when one holds.
    fn watch_step(
        &self,
        w: &Watch,
        stops: &[Stop],
        (start, forcing_end): (f64, f64),
        left_distance: Option<f64>,
        (theta_max, fall_margin, energy_margin): (&mut f64, f64, f64),
        out: &mut Outcome,
    ) -> Option<StopReason> {
        let p = self.bodies.position[w.body];
        let theta = w.theta(p);
        *theta_max = theta_max.max(theta);
        let m = self.mass(w.body);
        let lambda = w.lambda(p, m, self.gravity);
        out.lambda_max = out.lambda_max.max(lambda);
        if out.crest_time.is_none() && theta >= w.theta_crest {
            out.crest_time = Some(self.time - start);
        }
        let s = (p - w.rest).dot(w.flow);
        out.max_displacement = out.max_displacement.max(s);
        out.pockets = out.pockets.max(w.pockets_at(s));
        if let Some(d) = left_distance
            && out.left_pocket_time.is_none()
            && (p - w.rest).length() > d
        {
            out.left_pocket_time = Some(self.time - start);
        }
        for stop in stops {
            match *stop {
                Stop::Reached(goal) if out.reached(goal) => return Some(StopReason::Reached(goal)),
                Stop::OutOfEnergy
                    if self.time > forcing_end && (out.crest_time.is_none() || w.level_chain) =>
                {
                    let crossed = out.crest_time.is_some();
                    let target = stops
                        .iter()
                        .filter_map(|s| match s {
                            Stop::Reached(Goal::Lambda(l)) if !crossed => Some(*l),
                            Stop::Reached(Goal::Crest) if !crossed => Some(1.0),
                            Stop::Reached(Goal::Pockets(_)) => Some(1.0),
                            _ => None,
                        })
                        .fold(f64::INFINITY, f64::min);
                    if target.is_finite() {
                        let reserve = self.body_energy(w.body) / w.climb_energy;
                        if lambda + reserve < target - energy_margin {
                            return Some(StopReason::OutOfEnergy);
                        }
                    }
                }
                Stop::FallingBack
                    if self.time > forcing_end
                        && out.crest_time.is_none()
                        && theta < *theta_max - fall_margin =>
                {
                    return Some(StopReason::FallingBack);
                }
                _ => {}
            }
        }
        None
    }
}
