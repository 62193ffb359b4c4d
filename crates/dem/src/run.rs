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
    /// From when a sample may be due (s): the earlier of the two, less their slack; ∞ when
    /// nothing is recorded, so a run without recorders only compares a time per step.
    next: f64,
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
                    contact_force: e.force(b) - e.external_force(b),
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
        self.next = self.due();
    }

    /// [`Sampler::next`] from the two schedules.
    fn due(&self) -> f64 {
        let due = |every: Option<f64>, next: f64| every.map_or(f64::INFINITY, |e| next - 1e-12 * e);
        due(self.rec.trajectory, self.next_trajectory).min(due(self.rec.energies, self.next_energy))
    }
}

/// What a run keeps while following the watched grain: its constants, worked out once, and the
/// running largest pivot angle.
struct Follow<'a> {
    watch: &'a Watch,
    /// The grain's mass and moment of inertia (kg, kg m²).
    mass: f64,
    inertia: f64,
    /// cos and sin of the crest angle.
    crest: (f64, f64),
    /// Along the flow, where each pocket of the chain starts to count: the midpoint from the one
    /// before (m), as [`Watch::pockets_at`] has them.
    midpoints: Vec<f64>,
    /// Whether the largest angle is needed ([`Stop::FallingBack`] is asked).
    track_max: bool,
    theta_max: f64,
    fall_margin: f64,
    energy_margin: f64,
    /// [`energy_targets`].
    targets: (f64, f64),
    left_distance: Option<f64>,
    /// When the run started and when its forcing is over (s, engine time).
    start: f64,
    forcing_end: f64,
}

/// How far from the crest angle, as a fraction of the distance from the axis, the cross product
/// decides the crest test without the angle: 1e-9 rad, far beyond the rounding of either
/// (~1e-16), so the answer is the one the angle gives.
const CREST_SLACK: f64 = 1e-9;

impl Follow<'_> {
    /// Whether the grain at plane coordinates (x, y) is at or past the crest, θ ≥ θ_crest, with
    /// θ = atan2(y, x) (given when it was computed). Above the axis (y > 0) both angles lie in
    /// (0, π), so y cos θ_c − x sin θ_c = r sin(θ − θ_c) has the sign of θ − θ_c: clear of the
    /// slack it decides; near the crest, or below the axis, the angle does.
    #[inline]
    fn past_crest(&self, x: f64, y: f64, theta: Option<f64>) -> bool {
        let crest = self.watch.theta_crest;
        if let Some(t) = theta {
            return t >= crest;
        }
        let (c, s) = self.crest;
        let side = y * c - x * s;
        let slack = CREST_SLACK * (x.abs() + y.abs());
        if y > 0.0 && side < -slack {
            false
        } else if y > 0.0 && side > slack {
            true
        } else {
            y.atan2(x) >= crest
        }
    }
}

/// Whether `|v| < limit`, as `v.length() < limit` decides it, without the square root unless
/// |v|² is within 1e-9 of limit² (the root is correctly rounded and increasing, so clear of that
/// slack the squares give the same answer).
#[inline]
fn below(v: glam::DVec3, limit: f64) -> bool {
    let (l2, lim2) = (v.length_squared(), limit * limit);
    if l2 < lim2 * (1.0 - 1e-9) {
        true
    } else if l2 > lim2 * (1.0 + 1e-9) {
        false
    } else {
        v.length() < limit
    }
}

/// The λ that [`Stop::OutOfEnergy`] judges against, before and after the first crest: the
/// smallest of the goals asked (`Reached(Lambda(l))` and `Reached(Crest)` only before the crest,
/// `Reached(Pockets(_))`, which needs the next crest, λ = 1, either way); ∞ when none.
fn energy_targets(stops: &[Stop]) -> (f64, f64) {
    let target = |crossed: bool| {
        stops
            .iter()
            .filter_map(|s| match s {
                Stop::Reached(Goal::Lambda(l)) if !crossed => Some(*l),
                Stop::Reached(Goal::Crest) if !crossed => Some(1.0),
                Stop::Reached(Goal::Pockets(_)) => Some(1.0),
                _ => None,
            })
            .fold(f64::INFINITY, f64::min)
    };
    (target(false), target(true))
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
        self.contacts.record_events(rec.contacts);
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
            peak_reserve: 0.0,
            energy_left: None,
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
            next: f64::NEG_INFINITY,
        };
        let mut quiet_since: Option<f64> = None;
        let (fall_margin, energy_margin) = self.margins(control.watch.as_ref());
        let mut follow = control.watch.as_ref().map(|w| Follow {
            watch: w,
            mass: self.mass(w.body),
            inertia: 1.0 / self.bodies.inv_inertia[w.body],
            crest: (w.theta_crest.cos(), w.theta_crest.sin()),
            midpoints: w.midpoints(),
            track_max: control.stops.contains(&Stop::FallingBack),
            theta_max: f64::NEG_INFINITY,
            fall_margin,
            energy_margin,
            targets: energy_targets(&control.stops),
            left_distance,
            start,
            forcing_end,
        });
        sampler.sample(self, &mut records);
        let last = end - 0.5 * dt;
        let result = loop {
            if self.time >= last {
                break Ok(StopReason::TimeLimit);
            }
            if let Err(e) = self.step() {
                break Err(e);
            }
            if rec.contacts && !self.contacts.events.is_empty() {
                for mut ev in self.contacts.events.drain(..) {
                    ev.time -= start;
                    records.contacts.push(ev);
                }
            }
            if self.time >= sampler.next {
                sampler.sample(self, &mut records);
            }
            if let Some(f) = &mut follow
                && let Some(reason) = self.watch_step(f, &control.stops, &mut out)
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
        self.contacts.record_events(false);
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
            .all(|i| below(b.velocity[i], speed) && below(b.angular_velocity[i], spin));
        if quiet {
            let since = *quiet_since.get_or_insert(self.time);
            self.time - since >= hold
        } else {
            *quiet_since = None;
            false
        }
    }

    /// Follows the watched grain one step; returns a stop reason when one holds.
    #[inline]
    fn watch_step(
        &self,
        f: &mut Follow<'_>,
        stops: &[Stop],
        out: &mut Outcome,
    ) -> Option<StopReason> {
        let w = f.watch;
        let p = self.bodies.position[w.body];
        // The pivot angle's plane coordinates, as `Watch::theta` takes them; the angle itself
        // (an atan2) only while something needs it.
        let (x, y) = w.plane(p);
        let before_crest = out.crest_time.is_none();
        let theta = if before_crest && f.track_max {
            let theta = y.atan2(x);
            f.theta_max = f.theta_max.max(theta);
            Some(theta)
        } else {
            None
        };
        let lambda = w.lambda(p, f.mass, self.gravity);
        if lambda > out.lambda_max {
            out.lambda_max = lambda;
            // The kinetic energy left at the highest point so far: how far above what the
            // grain has climbed its energy goes (a continuous margin for searches).
            let v = self.bodies.velocity[w.body];
            let spin = self.bodies.angular_velocity[w.body];
            out.peak_reserve = 0.5
                * (f.mass * v.length_squared() + f.inertia * spin.length_squared())
                / w.climb_energy;
        }
        if before_crest && f.past_crest(x, y, theta) {
            out.crest_time = Some(self.time - f.start);
        }
        let s = (p - w.rest).dot(w.flow);
        out.max_displacement = out.max_displacement.max(s);
        // Pockets passed is a step function of the largest displacement: count the midpoints
        // it has passed since the last step.
        while out.pockets < f.midpoints.len() && out.max_displacement >= f.midpoints[out.pockets] {
            out.pockets += 1;
        }
        if let Some(d) = f.left_distance
            && out.left_pocket_time.is_none()
            && (p - w.rest).length() > d
        {
            out.left_pocket_time = Some(self.time - f.start);
        }
        for stop in stops {
            match *stop {
                Stop::Reached(goal) if out.reached(goal) => return Some(StopReason::Reached(goal)),
                Stop::OutOfEnergy
                    if self.time > f.forcing_end && (out.crest_time.is_none() || w.level_chain) =>
                {
                    let target = if out.crest_time.is_some() {
                        f.targets.1
                    } else {
                        f.targets.0
                    };
                    if target.is_finite() {
                        let bound = target - f.energy_margin;
                        // The kinetic energy alone first: the energy stored in contacts is never
                        // negative, and adding it, dividing by the climb and adding λ all keep the
                        // order in floating point, so when λ plus the kinetic part reaches the
                        // bound the whole reserve does too, and the contacts need not be visited.
                        let m = self.mechanics();
                        if lambda + m.body_kinetic(w.body) / w.climb_energy < bound {
                            let reserve = m.body_energy(w.body) / w.climb_energy;
                            if lambda + reserve < bound {
                                out.energy_left = Some(lambda + reserve);
                                return Some(StopReason::OutOfEnergy);
                            }
                        }
                    }
                }
                Stop::FallingBack
                    if self.time > f.forcing_end
                        && out.crest_time.is_none()
                        && theta.is_some_and(|t| t < f.theta_max - f.fall_margin) =>
                {
                    return Some(StopReason::FallingBack);
                }
                _ => {}
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use entrain_base::random::{SplitMix64, Stream};
    use glam::DVec3;

    /// The shortcuts of the run loop give the answers of the forms they stand for: the crest
    /// test without the angle (away from the crest) against `atan2(y, x) ≥ θ_c`, and `below`
    /// against `length() < limit`, on random points and on points within a few roundings of
    /// the boundaries.
    #[test]
    fn the_run_loop_shortcuts_answer_as_the_exact_forms() {
        let mut rng = SplitMix64(7);
        let mut u = move || rng.uniform() * 2.0 - 1.0;
        let watch = Watch {
            body: 0,
            rest: DVec3::ZERO,
            axis_point: DVec3::ZERO,
            axis: DVec3::Y,
            downstream: DVec3::X,
            up: DVec3::Z,
            theta_crest: 0.0,
            climb_energy: 1.0,
            flow: DVec3::X,
            chain: vec![],
            fall_margin: 1e-6,
            pivot_radius: 1.0,
            level_chain: false,
        };
        for crest in [0.3, std::f64::consts::FRAC_PI_2, 1.9, 3.0] {
            let w = Watch {
                theta_crest: crest,
                ..watch.clone()
            };
            let f = Follow {
                watch: &w,
                mass: 1.0,
                inertia: 1.0,
                crest: (crest.cos(), crest.sin()),
                midpoints: vec![],
                track_max: false,
                theta_max: f64::NEG_INFINITY,
                fall_margin: 0.0,
                energy_margin: 0.0,
                targets: (f64::INFINITY, f64::INFINITY),
                left_distance: None,
                start: 0.0,
                forcing_end: 0.0,
            };
            for k in 0..20_000 {
                let (x, y) = if k % 2 == 0 {
                    (u(), u())
                } else {
                    // Within ~1e-12 rad of the crest, on either side.
                    let t = crest + 1e-12 * u();
                    let r = 0.5 + u().abs();
                    (r * t.cos(), r * t.sin())
                };
                assert_eq!(
                    f.past_crest(x, y, None),
                    y.atan2(x) >= crest,
                    "{x} {y} {crest}"
                );
            }
        }
        for _ in 0..20_000 {
            let v = DVec3::new(u(), u(), u());
            let l = v.length();
            for limit in [
                0.5 * u().abs(),
                l,
                l * (1.0 + 1e-15),
                l * (1.0 - 1e-15),
                2.0 * l,
            ] {
                assert_eq!(below(v, limit), v.length() < limit, "{v} {limit}");
            }
        }
    }

    /// Pockets counted from the largest displacement are those `Watch::pockets_at` counts.
    #[test]
    fn midpoints_count_the_pockets_as_the_watch_does() {
        let w = Watch {
            body: 0,
            rest: DVec3::ZERO,
            axis_point: DVec3::ZERO,
            axis: DVec3::Y,
            downstream: DVec3::X,
            up: DVec3::Z,
            theta_crest: 1.0,
            climb_energy: 1.0,
            flow: DVec3::X,
            chain: vec![0.0046, 0.0092, 0.0139, 0.0185],
            fall_margin: 1e-6,
            pivot_radius: 1.0,
            level_chain: false,
        };
        let m = w.midpoints();
        for k in 0..2000 {
            let s = -0.001 + 0.025 * f64::from(k) / 2000.0;
            assert_eq!(m.iter().take_while(|&&x| s >= x).count(), w.pockets_at(s));
        }
    }
}
