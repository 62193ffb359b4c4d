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
pub(crate) struct Follow {
    /// The watch, the run's own copy (a lane's run outlives its caller's borrow).
    watch: Watch,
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
    /// The largest pivot angle so far, kept without an angle per step.
    peak: Peak,
    fall_margin: f64,
    /// The crest test's side as one dot product with the centre's offset from the axis, and
    /// the scale of its rounding ([`Follow::clear_of_crest`]); `None` when the crest angle is
    /// outside (0, π), where the test always takes the exact form.
    crest_side: Option<(glam::DVec3, f64)>,
    /// Whether any stop is judged here (a goal, [`Stop::OutOfEnergy`], [`Stop::FallingBack`]):
    /// a run that only waits for rest skips the loop over its stops.
    judged: bool,
    energy_margin: f64,
    /// [`energy_targets`].
    targets: (f64, f64),
    left_distance: Option<f64>,
    /// When the run started and when its forcing is over (s, engine time).
    start: f64,
    forcing_end: f64,
    /// The calm region now, and what it is made of; `None` where the run may not skip the
    /// watch's tests ([`Calm`]).
    calm: Option<Calm>,
}

/// How much, relative to the scales involved, the calm region keeps clear of each test's
/// boundary: 1e-9, about 10⁷ times the rounding (~1e-16) of the tests and of the region's own
/// arithmetic, so that inside the region every test takes the same branch in floating point
/// as its exact form says.
const CALM_SLACK: f64 = 1e-9;

/// A ball of centre positions of the watched grain in which none of [`Engine::watch_step`]'s
/// tests can change what the run has noted: λ stays at or below λ_max, the displacement along
/// the flow at or below its largest, the crest test clears the centre by its dot product, and
/// the centre stays within the distance that counts as leaving the pocket. While the grain is
/// inside it a step needs one distance test instead of the watch's ~100 instructions (a grain
/// settling after its push spends most of its run there). All four are bounded by linear (or
/// Lipschitz) forms of the centre, so the ball's radius is each test's margin at the centre
/// over the gradient's norm, less [`CALM_SLACK`].
///
/// Used only when the run's stops depend on nothing but the centre and what the run has
/// noted: no [`Stop::OutOfEnergy`] (which reads the energies) and no [`Stop::FallingBack`]
/// (which follows the pivot angle at every step).
#[derive(Debug, Clone, Copy)]
struct Calm {
    centre: glam::DVec3,
    /// Squared radius (m²); negative for an empty ball.
    r2: f64,
    /// |∇λ| = m |g| / climb energy (1/m).
    lambda_gradient: f64,
    /// |flow|.
    flow_norm: f64,
    /// How far a ball may reach (m): it bounds the slack's scales.
    reach: f64,
}

impl Calm {
    /// The constants of a watch's calm region; `None` where a gradient is not finite and
    /// positive or the pivot radius is not (the run then makes every test at every step).
    fn new(w: &Watch, mass: f64, gravity: glam::DVec3) -> Option<Self> {
        let lambda_gradient = mass * gravity.length() / w.climb_energy;
        let flow_norm = w.flow.length();
        let reach = 0.1 * w.pivot_radius;
        let fine = |x: f64| x.is_finite() && x > 0.0;
        (fine(lambda_gradient) && fine(flow_norm) && fine(reach)).then_some(Self {
            centre: glam::DVec3::ZERO,
            r2: -1.0,
            lambda_gradient,
            flow_norm,
            reach,
        })
    }

    /// Whether the centre `p` is inside the ball (false for a NaN `p`).
    #[inline(always)]
    fn holds(&self, p: glam::DVec3) -> bool {
        (p - self.centre).length_squared() < self.r2
    }
}

/// How far from the crest angle, as a fraction of the distance from the axis, the cross product
/// decides the crest test without the angle: 1e-9 rad, far beyond the rounding of either
/// (~1e-16), so the answer is the one the angle gives.
const CREST_SLACK: f64 = 1e-9;

impl Follow {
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

    /// Whether a centre at `p` is clearly short of the crest, so that [`Follow::past_crest`]
    /// would say no, from one dot product instead of the plane coordinates: their side
    /// y cos θ_c − x sin θ_c is (p − axis point) · n with n = cos θ_c up + sin θ_c downstream
    /// less its part along the axis, exactly in real arithmetic for any frame. Below −1e-8
    /// |p − axis point|₁ times the frame's scale it is below −slack by far more than the
    /// rounding of either form, and with the crest in (0, π) a point below the axis is short
    /// of it too (its angle is in [−π, 0], or π only where the side is positive).
    #[inline]
    fn clear_of_crest(&self, p: glam::DVec3) -> bool {
        self.crest_side.is_some_and(|(n, scale)| {
            let v = p - self.watch.axis_point;
            v.dot(n) < -scale * (v.x.abs() + v.y.abs() + v.z.abs())
        })
    }
}

impl Follow {
    /// Makes the calm region around the centre `p`, where the watch's tests were just made
    /// with λ = `lambda` and their results are in `out` ([`Calm`]).
    fn calm_around(&mut self, p: glam::DVec3, lambda: f64, out: &Outcome) {
        let Some(calm) = &mut self.calm else {
            return;
        };
        let w = &self.watch;
        let reach = calm.reach;
        let d = p - w.rest;
        // |p − rest|₁ anywhere in the ball is at most this (|·|₁ ≤ √3 |·|₂ ≤ 2 reach).
        let d1 = d.abs().element_sum() + 2.0 * reach;
        // λ: the test `λ > λ_max` must stay false.
        let k = calm.lambda_gradient;
        let slack = CALM_SLACK * (k * d1 + out.lambda_max.abs() + lambda.abs());
        let mut r = (out.lambda_max - lambda - slack) / k;
        // The displacement along the flow must stay at or below the largest.
        let s = d.dot(w.flow);
        let fl = calm.flow_norm;
        let slack = CALM_SLACK * (fl * d1 + out.max_displacement.abs() + s.abs());
        r = r.min((out.max_displacement - s - slack) / fl);
        if out.crest_time.is_none() {
            // Short of the crest: `clear_of_crest` must stay true. Its form
            // h = v·n + scale |v|₁ (v = p − axis point) changes by at most
            // (|n| + √3 scale) per metre.
            match self.crest_side {
                None => r = -1.0,
                Some((n, scale)) => {
                    let v = p - w.axis_point;
                    let v1 = v.abs().element_sum();
                    let h = v.dot(n) + scale * v1;
                    let nn = n.length();
                    let slack = CALM_SLACK * (nn + scale) * (v1 + 2.0 * reach);
                    r = r.min((-h - slack) / (nn + 3f64.sqrt() * scale));
                }
            }
        }
        if let Some(limit) = self.left_distance
            && out.left_pocket_time.is_none()
        {
            let l = d.length();
            r = r.min(limit - l - CALM_SLACK * (limit + l + reach));
        }
        r = r.min(reach);
        calm.centre = p;
        // Shrunk by 1e-6, far beyond the rounding of r and of the distance test.
        calm.r2 = if r > 0.0 { r * r * (1.0 - 1e-6) } else { -1.0 };
    }
}

/// [`Follow::crest_side`] of a watch.
fn crest_side(w: &Watch) -> Option<(glam::DVec3, f64)> {
    let crest = w.theta_crest;
    if !(crest > 0.0 && crest < std::f64::consts::PI) {
        return None;
    }
    let n = crest.cos() * w.up + crest.sin() * w.downstream;
    let n = n - w.axis.dot(n) * w.axis;
    let l1 = |v: glam::DVec3| v.abs().element_sum();
    // The plane coordinates' magnitudes over |p − axis point|₁, bounded by the frame's norms;
    // 1e-8 of it is ten times the crest test's slack of 1e-9 (|x| + |y|).
    let scale = 1e-8 * (l1(w.up) + l1(w.downstream)) * (1.0 + l1(w.axis).powi(2));
    (scale.is_finite() && n.is_finite()).then_some((n, scale))
}

/// How far apart, as a fraction of the product of the two points' distances from the axis, a
/// cross product decides which of two pivot angles is the larger without either angle:
/// 1e-9 rad, as [`CREST_SLACK`].
const ANGLE_SLACK: f64 = 1e-9;

/// Which of the pivot angles θ1 = atan2(y1, x1) and θ2 = atan2(y2, x2) is the larger where a
/// cross product decides it: both points above the axis (both angles in (0, π), so their
/// difference is in (−π, π) and x1 y2 − y1 x2 = r1 r2 sin(θ2 − θ1) has its sign) and the
/// difference clear of the slack, beyond the rounding of the product (~1e-16) and of either
/// angle (1 ulp): then atan2 orders them the same way, strictly. `None` otherwise.
#[inline]
fn angle_order((x1, y1): (f64, f64), (x2, y2): (f64, f64)) -> Option<std::cmp::Ordering> {
    if !(y1 > 0.0 && y2 > 0.0) {
        return None;
    }
    let cross = x1 * y2 - y1 * x2;
    let slack = ANGLE_SLACK * (x1.abs() + y1.abs()) * (x2.abs() + y2.abs());
    if cross > slack {
        Some(std::cmp::Ordering::Greater)
    } else if cross < -slack {
        Some(std::cmp::Ordering::Less)
    } else {
        None
    }
}

/// The largest pivot angle of a run, θ_max = max atan2(y, x) over the steps noted, kept without
/// computing an angle at every step: [`Stop::FallingBack`] only compares the angle now with
/// θ_max − margin, and an atan2 per step cost a threshold run more than the rest of its checks.
///
/// The point with the largest angle so far (`best`) is replaced by a point the cross product
/// puts clearly above it ([`angle_order`]); a point clearly below it cannot raise θ_max; a point
/// too close to call has its angle computed and folded into `ties`. So θ_max is exactly
/// max(ties, atan2(best)), whose atan2 is computed when first needed.
#[derive(Debug, Clone, Copy)]
struct Peak {
    best: Option<(f64, f64)>,
    /// x² + y² of `best`.
    best_r2: f64,
    /// atan2 of `best`, once computed.
    best_theta: Option<f64>,
    ties: f64,
}

impl Default for Peak {
    fn default() -> Self {
        Self {
            best: None,
            best_r2: 0.0,
            best_theta: None,
            ties: f64::NEG_INFINITY,
        }
    }
}

impl Peak {
    /// Notes the point (x, y); returns whether it is the new `best` (its angle then within the
    /// slack of θ_max, so it cannot be falling back), and its angle when that was computed.
    #[inline]
    fn note(&mut self, x: f64, y: f64) -> (bool, Option<f64>) {
        let order = match self.best {
            None => Some(std::cmp::Ordering::Greater),
            Some(b) => angle_order(b, (x, y)),
        };
        match order {
            Some(std::cmp::Ordering::Greater) => {
                self.best = Some((x, y));
                self.best_r2 = x * x + y * y;
                self.best_theta = None;
                (true, None)
            }
            Some(_) => (false, None),
            None => {
                let theta = y.atan2(x);
                self.ties = self.ties.max(theta);
                (false, Some(theta))
            }
        }
    }

    /// θ_max (exact): the largest atan2 of the points noted (−∞ before any).
    fn theta_max(&mut self) -> f64 {
        let Some((x, y)) = self.best else {
            return self.ties;
        };
        let best = *self.best_theta.get_or_insert_with(|| y.atan2(x));
        self.ties.max(best)
    }

    /// Whether the angle of the point last noted, (x, y), is below θ_max − `margin`, as
    /// `atan2(y, x) < θ_max − margin` decides it; `(best, theta)` is what [`Peak::note`] said of
    /// it. Clear of it — the point the new best, or within 0.42 `margin` of `best` by the cross
    /// product, above the axis, less than a right angle apart — the answer is no without an
    /// angle: θ_max exceeds best's angle by at most 2e-9 (the ties' slack) and a few roundings,
    /// far below the rest of a margin of 1e-8 or more. Otherwise the angles decide.
    #[inline]
    fn below(
        &mut self,
        (x, y): (f64, f64),
        (best, theta): (bool, Option<f64>),
        margin: f64,
    ) -> bool {
        let clear = (1e-8..=1.0).contains(&margin);
        if best && clear {
            return false;
        }
        if let Some((bx, by)) = self.best
            && clear
            && by > 0.0
            && y > 0.0
            && bx * x + by * y > 0.0
        {
            let cross = bx * y - by * x;
            // |sin(θ − θ_best)| ≤ 0.4 margin ⇒ |θ − θ_best| ≤ 0.42 margin here (≤ a right angle).
            let bound = 0.4 * margin;
            if cross >= 0.0 || cross * cross <= bound * bound * self.best_r2 * (x * x + y * y) {
                return false;
            }
        }
        let theta = theta.unwrap_or_else(|| y.atan2(x));
        theta < self.theta_max() - margin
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
    ///
    /// While the watched grain stays where none of its tests can change what the run has noted
    /// (a grain settling back after its push), the tests are not made: one distance test
    /// stands for them (the calm region, used when the stops read only the grain's centre:
    /// no [`Stop::OutOfEnergy`] or [`Stop::FallingBack`]). The outcome is the one
    /// [`Engine::run_testing_every_step`] gives, bit for bit.
    pub fn run(&mut self, control: &RunControl) -> Result<Outcome, DemError> {
        self.run_with(control, true)
    }

    /// [`Engine::run`] with every test of the watched grain made at every step: the same
    /// outcome, for checking the calm region that `run` uses.
    pub fn run_testing_every_step(&mut self, control: &RunControl) -> Result<Outcome, DemError> {
        self.run_with(control, false)
    }

    /// [`Engine::run`]; `calm`: whether the calm region may stand for the watch's tests.
    fn run_with(&mut self, control: &RunControl, calm: bool) -> Result<Outcome, DemError> {
        if crate::parallel::from_outside(self.bodies.len()) {
            // The whole run on the pool, so that its steps do not hand themselves over one by
            // one (`parallel::from_outside`).
            return rayon::scope(|_| self.run_here(control, calm));
        }
        self.run_here(control, calm)
    }

    /// [`Engine::run_with`] on the thread it is called from.
    fn run_here(&mut self, control: &RunControl, calm: bool) -> Result<Outcome, DemError> {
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
        let rest_rule = rest_rule(&control.stops);
        self.friction.reset();
        let account = self.energy.account;
        let origin =
            self.mechanical_energy() + account.viscous + account.slip - account.external_work;
        let mut out = Outcome::starting(dt, account);
        let mut sampler = Sampler {
            rec,
            start,
            origin,
            next_trajectory: start,
            next_energy: start,
            next: f64::NEG_INFINITY,
        };
        let mut quiet_since: Option<f64> = None;
        let mut follow = self.follow(control, calm, start, forcing_end);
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
                && let Some(reason) = watch_step(self, f, &control.stops, &mut out)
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

    /// What a run with `control` keeps while following its watched grain (`None` without a
    /// watch), for a run that starts at `start` and whose forcing is over at `forcing_end`
    /// (s, engine time); `calm`: whether the calm region may stand for the watch's tests.
    pub(crate) fn follow(
        &self,
        control: &RunControl,
        calm: bool,
        start: f64,
        forcing_end: f64,
    ) -> Option<Follow> {
        let left_distance = control.stops.iter().find_map(|s| match s {
            Stop::Reached(Goal::LeftPocket(d)) => Some(*d),
            _ => None,
        });
        let (fall_margin, energy_margin) = self.margins(control.watch.as_ref());
        control.watch.as_ref().map(|w| Follow {
            watch: w.clone(),
            mass: self.mass(w.body),
            inertia: 1.0 / self.bodies.inv_inertia[w.body],
            crest: (w.theta_crest.cos(), w.theta_crest.sin()),
            midpoints: w.midpoints(),
            track_max: control.stops.contains(&Stop::FallingBack),
            peak: Peak::default(),
            fall_margin,
            crest_side: crest_side(w),
            judged: control
                .stops
                .iter()
                .any(|s| !matches!(s, Stop::AtRest { .. })),
            energy_margin,
            targets: energy_targets(&control.stops),
            left_distance,
            start,
            forcing_end,
            calm: (calm
                && !control.stops.contains(&Stop::OutOfEnergy)
                && !control.stops.contains(&Stop::FallingBack))
            .then(|| Calm::new(w, self.mass(w.body), self.gravity))
            .flatten(),
        })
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
        // Zipped, not indexed: no bounds check per body.
        let quiet = b
            .velocity
            .iter()
            .zip(&b.angular_velocity)
            .all(|(&v, &w)| quiet(v, w, speed, spin));
        held(quiet, self.time, hold, quiet_since)
    }
}

/// The speed, spin and hold time of the [`Stop::AtRest`] among `stops`, if one is.
pub(crate) fn rest_rule(stops: &[Stop]) -> Option<(f64, f64, f64)> {
    stops.iter().find_map(|s| match s {
        Stop::AtRest {
            speed,
            spin,
            duration,
        } => Some((*speed, *spin, *duration)),
        _ => None,
    })
}

/// Whether the bodies, `quiet` now at `time`, have been quiet for `hold` (s); `quiet_since` is
/// when they last went quiet.
#[inline]
pub(crate) fn held(quiet: bool, time: f64, hold: f64, quiet_since: &mut Option<f64>) -> bool {
    if quiet {
        let since = *quiet_since.get_or_insert(time);
        time - since >= hold
    } else {
        *quiet_since = None;
        false
    }
}

/// One body quiet: speed below `speed` and spin below `spin` (m/s, rad/s), as
/// [`Stop::AtRest`] judges each body.
#[inline]
pub(crate) fn quiet(v: glam::DVec3, w: glam::DVec3, speed: f64, spin: f64) -> bool {
    below(v, speed) && below(w, spin)
}

impl Outcome {
    /// What a run with step `dt` has noted before its first step, its account at `account`.
    pub(crate) fn starting(dt: f64, account: crate::EnergyAccount) -> Self {
        Outcome {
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
            calm_steps: 0,
        }
    }
}

/// What the watch of a run reads of the state: the engine's, or one lane's of
/// [`crate::lanes::Lanes`], so that both judge a run with the same code.
pub(crate) trait Watched {
    /// The time (s, engine time).
    fn time(&self) -> f64;
    /// Gravity (m/s²).
    fn gravity(&self) -> glam::DVec3;
    /// Body `i`'s centre (m).
    fn position(&self, i: usize) -> glam::DVec3;
    /// Body `i`'s velocity (m/s).
    fn velocity(&self, i: usize) -> glam::DVec3;
    /// Body `i`'s angular velocity (rad/s).
    fn angular_velocity(&self, i: usize) -> glam::DVec3;
    /// Body `i`'s kinetic energy (J), as [`crate::energy::Mechanics::body_kinetic`].
    fn kinetic(&self, i: usize) -> f64;
    /// Body `i`'s kinetic energy and the energy stored in its contacts (J), as
    /// [`Engine::body_energy`].
    fn kinetic_and_stored(&self, i: usize) -> f64;
}

impl<L: ContactLaw> Watched for Engine<L> {
    #[inline(always)]
    fn time(&self) -> f64 {
        self.time
    }
    #[inline(always)]
    fn gravity(&self) -> glam::DVec3 {
        self.gravity
    }
    #[inline(always)]
    fn position(&self, i: usize) -> glam::DVec3 {
        self.bodies.position[i]
    }
    #[inline(always)]
    fn velocity(&self, i: usize) -> glam::DVec3 {
        self.bodies.velocity[i]
    }
    #[inline(always)]
    fn angular_velocity(&self, i: usize) -> glam::DVec3 {
        self.bodies.angular_velocity[i]
    }
    #[inline(always)]
    fn kinetic(&self, i: usize) -> f64 {
        self.mechanics().body_kinetic(i)
    }
    fn kinetic_and_stored(&self, i: usize) -> f64 {
        self.mechanics().body_energy(i)
    }
}

/// For [`Stop::OutOfEnergy`]: λ plus the watched grain's kinetic and stored energy over the
/// climb energy when that is below the goal's λ less the margin (the most λ it can still
/// reach), `None` while the goal is within reach. Out of line: inlined, the loads it needs
/// were made at every step of every run, forcing or not (~50 instructions a step).
#[inline(never)]
fn energy_left(o: &impl Watched, f: &Follow, lambda: f64, crossed: bool) -> Option<f64> {
    let w = &f.watch;
    let target = if crossed { f.targets.1 } else { f.targets.0 };
    if !target.is_finite() {
        return None;
    }
    let bound = target - f.energy_margin;
    // The kinetic energy alone first: the energy stored in contacts is never negative, and
    // adding it, dividing by the climb and adding λ all keep the order in floating point,
    // so when λ plus the kinetic part reaches the bound the whole reserve does too, and the
    // contacts need not be visited.
    if lambda + o.kinetic(w.body) / w.climb_energy < bound {
        let reserve = o.kinetic_and_stored(w.body) / w.climb_energy;
        if lambda + reserve < bound {
            return Some(lambda + reserve);
        }
    }
    None
}

/// Follows the watched grain one step; returns a stop reason when one holds.
#[inline]
pub(crate) fn watch_step(
    o: &impl Watched,
    f: &mut Follow,
    stops: &[Stop],
    out: &mut Outcome,
) -> Option<StopReason> {
    let w = &f.watch;
    let p = o.position(w.body);
    if let Some(calm) = &f.calm
        && calm.holds(p)
    {
        // No test can change what is noted, and the stops judged here read only that.
        out.calm_steps += 1;
        return None;
    }
    let before_crest = out.crest_time.is_none();
    // The pivot angle's plane coordinates, as `Watch::theta` takes them, only while
    // something needs them: the largest angle for `FallingBack` (kept without the angle
    // itself, `Peak`), and the crest test once one dot product no longer clears it.
    let mut plane = None;
    let mut peak_now = (false, None);
    if before_crest && f.track_max {
        let (x, y) = w.plane(p);
        plane = Some((x, y));
        peak_now = f.peak.note(x, y);
    }
    let lambda = w.lambda(p, f.mass, o.gravity());
    // Whether the largest λ or displacement grew: the calm region around a centre where one
    // did is empty, so it is not worked out.
    let mut grew = false;
    if lambda > out.lambda_max {
        grew = true;
        out.lambda_max = lambda;
        // The kinetic energy left at the highest point so far: how far above what the
        // grain has climbed its energy goes (a continuous margin for searches).
        let v = o.velocity(w.body);
        let spin = o.angular_velocity(w.body);
        out.peak_reserve = 0.5 * (f.mass * v.length_squared() + f.inertia * spin.length_squared())
            / w.climb_energy;
    }
    if before_crest && (plane.is_some() || !f.clear_of_crest(p)) {
        let (x, y) = *plane.get_or_insert_with(|| w.plane(p));
        if f.past_crest(x, y, peak_now.1) {
            out.crest_time = Some(o.time() - f.start);
        }
    }
    let s = (p - w.rest).dot(w.flow);
    grew |= s > out.max_displacement;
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
        out.left_pocket_time = Some(o.time() - f.start);
    }
    let level_chain = w.level_chain;
    if f.calm.is_some() && !grew {
        f.calm_around(p, lambda, out);
    }
    if !f.judged {
        return None;
    }
    let after_forcing = o.time() > f.forcing_end;
    for stop in stops {
        match *stop {
            Stop::Reached(goal) if out.reached(goal) => return Some(StopReason::Reached(goal)),
            Stop::OutOfEnergy if after_forcing && (out.crest_time.is_none() || level_chain) => {
                if let Some(left) = energy_left(o, f, lambda, out.crest_time.is_some()) {
                    out.energy_left = Some(left);
                    return Some(StopReason::OutOfEnergy);
                }
            }
            // Tracked this step, so `plane` is set.
            Stop::FallingBack
                if after_forcing
                    && out.crest_time.is_none()
                    && f.track_max
                    && plane.is_some_and(|xy| f.peak.below(xy, peak_now, f.fall_margin)) =>
            {
                return Some(StopReason::FallingBack);
            }
            _ => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use entrain_base::random::{SplitMix64, Stream};
    use glam::DVec3;

    /// A `Follow` of `w` with unit mass and inertia and nothing judged: what the crest tests
    /// need of it.
    fn follow(w: &Watch, crest: f64) -> Follow {
        Follow {
            watch: w.clone(),
            mass: 1.0,
            inertia: 1.0,
            crest: (crest.cos(), crest.sin()),
            midpoints: vec![],
            track_max: false,
            peak: Peak::default(),
            fall_margin: 0.0,
            crest_side: crest_side(w),
            judged: false,
            energy_margin: 0.0,
            targets: (f64::INFINITY, f64::INFINITY),
            left_distance: None,
            start: 0.0,
            forcing_end: 0.0,
            calm: None,
        }
    }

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
            let f = follow(&w, crest);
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

    /// The crest test's one-dot-product shortcut never clears a centre that the exact test puts
    /// at or past the crest: random frames (axis, downstream and up neither unit nor
    /// orthogonal), centres anywhere and within ~1e-12 rad of the crest, crests across (0, π).
    #[test]
    fn clear_of_the_crest_only_where_the_angle_says_so() {
        let mut rng = SplitMix64(11);
        let mut u = move || rng.uniform() * 2.0 - 1.0;
        let mut cleared = 0;
        for frame in 0..200 {
            let mut v3 = || DVec3::new(u(), u(), u());
            let (axis, d, up, axis_point) = if frame % 2 == 0 {
                (DVec3::Y, DVec3::X, DVec3::Z, 0.01 * v3())
            } else {
                (
                    DVec3::Y + 1e-3 * v3(),
                    DVec3::X + 1e-2 * v3(),
                    DVec3::Z + 1e-2 * v3(),
                    0.01 * v3(),
                )
            };
            let crest = 0.05 + 3.0 * u().abs();
            let w = Watch {
                body: 0,
                rest: DVec3::ZERO,
                axis_point,
                axis,
                downstream: d,
                up,
                theta_crest: crest,
                climb_energy: 1.0,
                flow: DVec3::X,
                chain: vec![],
                fall_margin: 1e-6,
                pivot_radius: 1.0,
                level_chain: false,
            };
            let f = follow(&w, crest);
            for k in 0..2_000 {
                let p = if k % 2 == 0 {
                    axis_point + 0.004 * DVec3::new(u(), u(), u())
                } else {
                    // Near the crest half-plane: the angle within ~1e-12 rad of it.
                    let t = crest + 1e-12 * u();
                    let r = 0.004 * (0.5 + u().abs());
                    axis_point + r * (-t.cos() * d + t.sin() * up) + 0.001 * u() * axis
                };
                let (x, y) = w.plane(p);
                if f.clear_of_crest(p) {
                    cleared += 1;
                    assert!(!f.past_crest(x, y, None), "{p} {crest}");
                }
            }
        }
        assert!(
            cleared > 100_000,
            "the shortcut clears most points: {cleared}"
        );
    }

    /// An outcome with these running values and nothing else noted.
    fn noted(lambda_max: f64, max_displacement: f64) -> Outcome {
        Outcome {
            reason: StopReason::TimeLimit,
            time: 0.0,
            steps: 0,
            dt: 1e-7,
            lambda_max,
            peak_reserve: 0.0,
            energy_left: None,
            crest_time: None,
            pockets: 0,
            left_pocket_time: None,
            max_displacement,
            energy: Default::default(),
            friction: None,
            records: Records::default(),
            wall_seconds: 0.0,
            calm_steps: 0,
        }
    }

    /// The calm region is sound and tight. Sound: at every point inside it (random points, and
    /// points just inside its edge along each test's gradient) each test of the watch answers in
    /// floating point as it did where the region was made — λ not above λ_max, the displacement
    /// not above its largest, the crest cleared by its dot product, the pocket not left. Tight:
    /// where the region is not cut by its reach, 0.1 % beyond its edge along the gradients one
    /// of the tests does change (a region even 1.2 times too large fails here). Random frames,
    /// gravity, climb energies, margins and centres near the crest.
    #[test]
    fn the_calm_region_changes_no_test_inside_and_is_tight() {
        let mut rng = SplitMix64(23);
        let mut u = move || rng.uniform() * 2.0 - 1.0;
        let (mut tight, mut made) = (0, 0);
        for case in 0..20_000 {
            let crest = 1.0 + 0.8 * (1.0 + u());
            let axis_point = 1e-3 * DVec3::new(u(), u(), u());
            // Upstream of the axis, at a pivot angle of about 0.64 rad.
            let rest =
                axis_point + 4.6e-3 * DVec3::new(-0.8, 0.0, 0.6) + 1e-4 * DVec3::new(u(), u(), u());
            let (gravity, flow) = if case % 2 == 0 {
                (DVec3::new(0.0, 0.0, -9.81), DVec3::X)
            } else {
                (
                    DVec3::new(0.0, 0.0, -9.81) + 3.0 * DVec3::new(u(), u(), u()),
                    (DVec3::X + 0.3 * DVec3::new(u(), u(), u())).normalize(),
                )
            };
            let w = Watch {
                body: 0,
                rest,
                axis_point,
                axis: DVec3::Y,
                downstream: DVec3::X,
                up: DVec3::Z,
                theta_crest: crest,
                climb_energy: 10f64.powf(-4.0 + 2.0 * u()),
                flow,
                chain: vec![],
                fall_margin: 1e-6,
                pivot_radius: 4.6e-3,
                level_chain: false,
            };
            let mass = 2e-3 * (1.5 + u());
            let mut f = follow(&w, crest);
            f.calm = Calm::new(&w, mass, gravity);
            let left = 1e-3 * (1.5 + u());
            if case % 3 != 0 {
                f.left_distance = Some(left);
            }
            // A centre near the rest (or, every fourth case, near the crest's half-plane).
            let p = if case % 4 == 0 {
                let t = crest + 1e-3 * u();
                axis_point
                    + 4.6e-3 * (-t.cos() * DVec3::X + t.sin() * DVec3::Z)
                    + 1e-4 * DVec3::new(u(), u(), u())
            } else {
                rest + 10f64.powf(-9.0 + 5.0 * (0.5 + 0.5 * u())) * DVec3::new(u(), u(), u())
            };
            let lambda = w.lambda(p, mass, gravity);
            let s = (p - rest).dot(flow);
            let margin = |x: f64| 10f64.powf(-12.0 + 10.0 * (0.5 + 0.5 * x));
            let out = noted(lambda + margin(u()), s + margin(u()) * 1e-1);
            f.calm_around(p, lambda, &out);
            let calm = f.calm.unwrap();
            if calm.r2 <= 0.0 {
                continue;
            }
            made += 1;
            let r = calm.r2.sqrt();
            // The four tests as the run makes them (all values finite here), true where each
            // answers as at `p`.
            let same = |q: DVec3| {
                w.lambda(q, mass, gravity) <= out.lambda_max
                    && (q - rest).dot(flow) <= out.max_displacement
                    && f.clear_of_crest(q)
                    && f.left_distance.is_none_or(|d| (q - rest).length() <= d)
            };
            let (n, _) = f.crest_side.unwrap();
            let gradients = [-gravity, flow, n, p - rest].map(|g| g.normalize_or_zero());
            // Below 1e-13 m the steps to the edge are too few roundings of a coordinate
            // (~1e-18 m) to land where aimed; the random points still test such regions.
            let resolved = r > 1e-13;
            for g in gradients.iter().filter(|_| resolved) {
                let q = p + (r * (1.0 - 1e-3)) * *g;
                assert!(
                    calm.holds(q) && same(q),
                    "case {case}: edge along {g}: holds {} lambda {} s {} crest {} left {:?} r {r:e}",
                    calm.holds(q),
                    w.lambda(q, mass, gravity) - out.lambda_max,
                    (q - rest).dot(flow) - out.max_displacement,
                    f.clear_of_crest(q),
                    f.left_distance.map(|d| (q - rest).length() - d)
                );
            }
            for _ in 0..20 {
                let dir = DVec3::new(u(), u(), u()).normalize_or_zero();
                let q = p + (r * (0.5 + 0.5 * u()).cbrt()) * dir;
                if calm.holds(q) {
                    assert!(same(q), "case {case}: inside at {q}");
                }
            }
            // Tight where the slack (≲ 1e-10 m here) is well below 0.1 % of the radius.
            if r > 1e-6 && r < 0.99 * f.calm.unwrap().reach {
                tight += 1;
                let beyond = gradients.iter().any(|g| !same(p + (r * 1.001) * *g));
                assert!(
                    beyond,
                    "case {case}: r {r:e} is not the nearest test's margin"
                );
            }
        }
        eprintln!("{made} regions, {tight} tight");
        assert!(made > 8_000 && tight > 500, "{made} regions, {tight} tight");
    }

    /// θ_max kept by `Peak` decides `FallingBack` as the angle of every step does: random walks
    /// of the pivot angle (steps from 1e-13 to 1e-2 rad, so ties and clear steps both occur,
    /// some below the axis), margins from 0 to 1e-2, against `atan2(y, x) < max atan2 − margin`.
    #[test]
    fn the_peak_decides_falling_back_as_the_angles_do() {
        let mut rng = SplitMix64(5);
        let mut u = move || rng.uniform();
        for walk in 0..400 {
            let margin = [0.0, 1e-9, 1e-8, 1e-6, 1e-4, 1e-2][walk % 6];
            let mut theta = 0.2 + 2.5 * u();
            if walk % 10 == 0 {
                theta -= 2.0;
            }
            let mut peak = Peak::default();
            let mut exact = f64::NEG_INFINITY;
            let mut shortcuts = 0;
            for _ in 0..3_000 {
                let size = 10f64.powf(-13.0 + 11.0 * u());
                theta += size * (u() - 0.45);
                let r = 0.004 * (1.0 + 0.01 * u());
                let (x, y) = (r * theta.cos(), r * theta.sin());
                let now = peak.note(x, y);
                if now.1.is_none() {
                    shortcuts += 1;
                }
                let t = y.atan2(x);
                exact = exact.max(t);
                assert_eq!(
                    peak.below((x, y), now, margin),
                    t < exact - margin,
                    "{x} {y} {margin}"
                );
            }
            assert_eq!(peak.theta_max(), exact);
            if walk % 10 != 0 {
                assert!(shortcuts > 2_500, "few angles computed: {shortcuts}");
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
