//! The exact rolling model: m_mod R θ'' = F(t) (a_f sin θ + b_f cos θ) + W (a_g sin θ + b_g cos θ)
//! (m_mod R θ'' = F sin θ − W cos θ on a level bed with the force normal to the rolling axis),
//! integrated for any forcing, with the thresholds found by bracketing root search.

mod step;

use entrain_base::search::{Bisection, bisect, brent_root, grow_down, grow_up};

use crate::error::{PivotError, Result, positive};
use crate::forcing::{Forcing, Shape};
use crate::geometry::Pivot;
use step::{Stepper, hermite_crossing, hermite_max};

/// How the equation of motion is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Integrator {
    /// Classical RK4 with steps ending on every breakpoint of the forcing; `steps_per_scale` steps
    /// per time scale √(m_mod R / (F_peak + W)).
    Rk4 {
        /// Steps per time scale (≥ 1).
        steps_per_scale: f64,
    },
    /// Dormand–Prince 5(4) with adaptive steps, restarted at every breakpoint.
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance on θ (rad) and on θ' scaled by the time scale.
        atol: f64,
    },
}

impl Default for Integrator {
    fn default() -> Self {
        // Measured (docs/theory.md): the cheapest setting that keeps critical durations within
        // 1e-9 of the quadrature reference with margin (worst 3.5e-11 over F/W 0.36–100).
        Self::Dopri5 {
            rtol: 1e-10,
            atol: 1e-12,
        }
    }
}

/// What to compute besides λ.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Options {
    /// The integrator.
    pub integrator: Integrator,
    /// Keep every step's state in the outcome.
    pub record: bool,
    /// Stop as soon as the forcing ends (λ is then known from the energy; no crest time after it).
    pub stop_after_forcing: bool,
    /// Flag where the rolling needs more friction than this coefficient offers.
    pub friction: Option<f64>,
    /// Give up this long after the forcing ends (s); `None`: 100 free-fall times.
    pub time_limit: Option<f64>,
}

impl Options {
    /// The fastest options for a threshold search: stop when the forcing ends, record nothing.
    pub fn decide_only() -> Self {
        Self {
            stop_after_forcing: true,
            ..Self::default()
        }
    }
}

/// One recorded state.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// θ (rad).
    pub theta: f64,
    /// θ' (rad/s).
    pub theta_rate: f64,
    /// Kinetic energy ½ m_mod R² θ'² (J).
    pub kinetic: f64,
    /// Potential energy relative to rest (J).
    pub potential: f64,
    /// Applied force (N).
    pub force: f64,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum End {
    /// The grain fell back into its pocket.
    Returned,
    /// The grain reached the next pocket (θ = θ_landing).
    Landed,
    /// Stopped when the forcing ended, as asked.
    ForcingEnded,
    /// The time limit was reached first.
    TimeLimit,
}

/// The result of one run of the exact model.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Outcome {
    /// Mobility reached: the largest fraction of the climb, or, once the crest is crossed, the
    /// energy after the forcing over the climb energy (λ > 1: energetic).
    pub lambda: f64,
    /// Largest θ reached (rad).
    pub theta_max: f64,
    /// When the centre crossed the crest (s).
    pub crest_time: Option<f64>,
    /// When it reached the next pocket (s).
    pub landing_time: Option<f64>,
    /// Kinetic plus potential energy above rest when the forcing ended (J).
    pub energy_after_forcing: f64,
    /// First time the pivot contacts would have to pull (rolling assumption broken) (s).
    pub contact_lost_at: Option<f64>,
    /// First time the rolling needed more friction than offered (s).
    pub slip_at: Option<f64>,
    /// How the run ended.
    pub end: End,
    /// Time the run ended (s).
    pub end_time: f64,
    /// Steps taken.
    pub steps: usize,
    /// Recorded states, if asked for.
    pub trajectory: Vec<Sample>,
}

/// One run's bookkeeping: the state, what has been seen so far, and the outcome being filled.
struct Run<'a> {
    pivot: &'a Pivot,
    forcing: &'a Forcing,
    lift: Option<&'a Forcing>,
    options: &'a Options,
    forcing_end: f64,
    t: f64,
    y: (f64, f64),
    /// θ' when the forcing ended (or at landing during it), once it has: rising then means the
    /// energy alone decides how high the grain gets.
    rate_at_end: Option<f64>,
    out: Outcome,
}

impl<'a> Run<'a> {
    /// At rest at θ0 at t = 0.
    fn new(
        pivot: &'a Pivot,
        forcing: &'a Forcing,
        lift: Option<&'a Forcing>,
        options: &'a Options,
    ) -> Self {
        Self {
            pivot,
            forcing,
            lift,
            options,
            forcing_end: lift.map_or(forcing.end(), |l| forcing.end().max(l.end())),
            t: 0.0,
            y: (pivot.theta0, 0.0),
            rate_at_end: None,
            out: Outcome {
                lambda: 0.0,
                theta_max: pivot.theta0,
                crest_time: None,
                landing_time: None,
                energy_after_forcing: 0.0,
                contact_lost_at: None,
                slip_at: None,
                end: End::TimeLimit,
                end_time: 0.0,
                steps: 0,
                trajectory: Vec::new(),
            },
        }
    }

    /// Kinetic plus potential energy above rest at (θ, θ') (J).
    fn energy(&self, y: (f64, f64)) -> f64 {
        let pivot = self.pivot;
        0.5 * pivot.modified_mass * (pivot.path_radius * y.1).powi(2) + pivot.potential(y.0)
    }

    /// Keeps the energy and θ' of `y` as those of the end of the forcing.
    fn take_energy(&mut self, y: (f64, f64)) {
        self.out.energy_after_forcing = self.energy(y);
        self.rate_at_end = Some(y.1);
    }

    /// Checks the rolling assumptions at the current state, and records it if asked.
    fn record(&mut self) {
        let (pivot, options, out) = (self.pivot, self.options, &mut self.out);
        let (t, y) = (self.t, self.y);
        let force = self.forcing.at(t);
        // A lift takes weight off the supports: the rolling assumption checked with it.
        let lifted = self.lift.map_or(0.0, |l| l.at(t));
        let support = pivot.radial_support(force, y.0, y.1)
            - lifted * pivot.radial_support(0.0, y.0, 0.0) / pivot.weight;
        if out.contact_lost_at.is_none() && support < 0.0 {
            out.contact_lost_at = Some(t);
        }
        if let Some(mu) = options.friction {
            // At rest the demand only means something once the force can move the grain.
            let moving = y.0 > pivot.theta0 || pivot.tangential_force(force, y.0) > 0.0;
            if out.slip_at.is_none() && moving && pivot.friction_demand(force, y.0, y.1) > mu {
                out.slip_at = Some(t);
            }
        }
        if options.record {
            out.trajectory.push(Sample {
                t,
                theta: y.0,
                theta_rate: y.1,
                kinetic: 0.5 * pivot.modified_mass * (pivot.path_radius * y.1).powi(2),
                potential: pivot.potential(y.0),
                force,
            });
        }
    }

    /// The highest point and the crest crossing within the step of length h from y0 to y1.
    fn watch_heights(&mut self, h: f64, y0: (f64, f64), y1: (f64, f64)) {
        let (pivot, out) = (self.pivot, &mut self.out);
        if y1.0 > out.theta_max {
            out.theta_max = y1.0;
        }
        if y0.1 > 0.0 && y1.1 <= 0.0 {
            out.theta_max = out.theta_max.max(hermite_max(h, y0, y1));
        }
        if out.crest_time.is_none() && y0.0 < pivot.theta_crest && y1.0 >= pivot.theta_crest {
            out.crest_time = Some(hermite_crossing(self.t, h, y0, y1, pivot.theta_crest));
        }
    }

    /// Takes an accepted step of length h to `y_new`; returns how the run ends, if it ends here.
    fn advance(&mut self, h: f64, y_new: (f64, f64)) -> Result<Option<End>> {
        let pivot = self.pivot;
        let y0 = self.y;
        let y1 = if y_new.0 <= pivot.theta0 && y_new.1 < 0.0 {
            // Back in the pocket: the supports stop it (the seating impact is taken as perfectly
            // inelastic; Table 1's contact returns 16 % of the speed), so a later pulse starts
            // again from rest.
            (pivot.theta0, 0.0)
        } else {
            y_new
        };
        if !(y1.0.is_finite() && y1.1.is_finite()) {
            return Err(PivotError::BadInput {
                what: "the rolling equation produced a non-finite state (force record too large?)",
            });
        }
        self.out.steps += 1;
        self.watch_heights(h, y0, y1);
        let landed = y1.0 >= pivot.theta_landing;
        if landed {
            let tl = hermite_crossing(self.t, h, y0, y1, pivot.theta_landing);
            self.out.landing_time = Some(tl);
            if self.rate_at_end.is_none() {
                self.take_energy(y1);
            }
        }
        self.t += h;
        self.y = y1;
        self.record();
        if landed {
            return Ok(Some(End::Landed));
        }
        if self.rate_at_end.is_none() && self.t >= self.forcing_end {
            self.take_energy(y1);
            if self.options.stop_after_forcing {
                return Ok(Some(End::ForcingEnded));
            }
        }
        if self.t >= self.forcing_end && y1.0 <= pivot.theta0 && y1.1 <= 0.0 {
            return Ok(Some(End::Returned));
        }
        Ok(None)
    }

    /// The outcome, with λ from the height reached or from the energy left.
    fn finish(mut self) -> Outcome {
        self.out.end_time = self.t;
        let rate_at_end = match self.rate_at_end {
            Some(rate) => rate,
            None => {
                self.out.energy_after_forcing = self.energy(self.y);
                self.y.1
            }
        };
        let (pivot, out) = (self.pivot, &mut self.out);
        // Over the crest, or still rising when the forcing ended: the energy left decides (λ > 1
        // is energetic entrainment), exactly, with no interpolation of the turning point.
        // Otherwise the largest height reached while the force still acted.
        let crossed = out.crest_time.is_some() || out.landing_time.is_some();
        if crossed || rate_at_end > 0.0 {
            out.lambda = out.energy_after_forcing / pivot.climb_energy();
            if !crossed && out.lambda < 1.0 {
                out.theta_max = turning_point(pivot, out.energy_after_forcing);
            }
        } else {
            out.lambda = pivot.mobility_at(out.theta_max);
        }
        self.out
    }
}

/// Where the potential takes all of `energy` below the crest (rad): the turning point of a grain
/// still rising when the force stopped, exact where the steps would only interpolate it.
fn turning_point(pivot: &Pivot, energy: f64) -> f64 {
    let rule = Bisection::relative(4.0 * f64::EPSILON).at_most(200);
    let below = |theta: f64| Ok::<_, std::convert::Infallible>(pivot.potential(theta) < energy);
    let Ok((lo, hi)) = bisect(pivot.theta0, pivot.theta_crest, &rule, below);
    0.5 * (lo + hi)
}

/// The state of the rolling grain at a time: what one span of a long record hands the next.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct State {
    /// Time (s, the forcing's clock).
    pub t: f64,
    /// θ (rad).
    pub theta: f64,
    /// θ' (rad/s).
    pub theta_rate: f64,
}

impl State {
    /// At rest in the pocket (θ0) at time `t`.
    pub fn at_rest(pivot: &Pivot, t: f64) -> Self {
        Self {
            t,
            theta: pivot.theta0,
            theta_rate: 0.0,
        }
    }
}

/// What one span of a forcing did to the grain ([`simulate_span`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Span {
    /// Largest θ reached in the span (rad), between steps by the Hermite cubic.
    pub theta_max: f64,
    /// When the centre crossed the crest (s, the forcing's clock), if it did in the span.
    pub crest_time: Option<f64>,
    /// When it reached the next pocket (s): the span then ends, at the end of that step.
    pub landing_time: Option<f64>,
    /// First time in the span the pivot contacts would have to pull (s).
    pub contact_lost_at: Option<f64>,
    /// The state at the span's end (its `until`, or the landing).
    pub end: State,
    /// Steps taken.
    pub steps: usize,
}

/// Runs the exact model over one span of a long forcing, from `start` (any state) until `until`
/// (s, the forcing's clock) or the landing in the next pocket, whichever comes first; the next
/// span goes on from [`Span::end`]. A record cut into spans gives the same motion as one run
/// over it, up to the integrator's tolerance (the steps restart at each cut), and tells what
/// each span did: a grain still rocking from one event meets the next one.
pub fn simulate_span(
    pivot: &Pivot,
    forcing: &Forcing,
    lift: Option<&Forcing>,
    start: State,
    until: f64,
    options: &Options,
) -> Result<Span> {
    if !(start.t.is_finite() && start.theta.is_finite() && start.theta_rate.is_finite()) {
        return Err(PivotError::BadInput {
            what: "span: the start state is not finite",
        });
    }
    if !(until.is_finite() && until > start.t) {
        return Err(PivotError::BadInput {
            what: "span: `until` must be finite and after the start",
        });
    }
    let opts = Options {
        record: false,
        stop_after_forcing: false,
        ..*options
    };
    let mut stepper = Stepper::new(pivot, forcing, lift, options.integrator)?;
    let mut run = Run::new(pivot, forcing, lift, &opts);
    run.t = start.t;
    run.y = (start.theta.max(pivot.theta0), start.theta_rate);
    run.out.theta_max = run.y.0;
    // No "returned" or "forcing ended" inside a span: only `until` and the landing end it.
    run.forcing_end = f64::INFINITY;
    run.rate_at_end = Some(0.0);
    let mut stops = forcing.breakpoints_between(start.t, until);
    if let Some(lift) = lift {
        stops.extend(lift.breakpoints_between(start.t, until));
        stops.sort_by(f64::total_cmp);
        stops.dedup();
    }
    stops.push(until);
    run.record();
    'segments: for &stop in &stops {
        stepper.enter_piece(0.5 * (run.t + stop));
        while run.t < stop {
            let (h, Some(y_new)) = stepper.step(run.t, run.y, stop) else {
                continue;
            };
            if run.advance(h, y_new)?.is_some() {
                break 'segments;
            }
        }
    }
    Ok(Span {
        theta_max: run.out.theta_max,
        crest_time: run.out.crest_time,
        landing_time: run.out.landing_time,
        contact_lost_at: run.out.contact_lost_at,
        end: State {
            t: run.t,
            theta: run.y.0,
            theta_rate: run.y.1,
        },
        steps: run.out.steps,
    })
}

/// Runs the exact model for a forcing from rest at θ0.
pub fn simulate(pivot: &Pivot, forcing: &Forcing, options: &Options) -> Result<Outcome> {
    simulate_with_lift(pivot, forcing, None, options)
}

/// Runs the exact model from rest at θ0 for a force along the flow and, if given, a lift (N,
/// straight up, against gravity: the flow's lift on the grain, or a buoyancy): the rolling
/// equation with the weight less the lift, m_mod R θ'' = F (a_f sin θ + b_f cos θ) +
/// (W − L)(a_g sin θ + b_g cos θ).
pub fn simulate_with_lift(
    pivot: &Pivot,
    forcing: &Forcing,
    lift: Option<&Forcing>,
    options: &Options,
) -> Result<Outcome> {
    let end = lift.map_or(forcing.end(), |l| forcing.end().max(l.end()));
    let limit = end + options.time_limit.unwrap_or(100.0 * pivot.free_fall_time());
    let mut stepper = Stepper::new(pivot, forcing, lift, options.integrator)?;
    let mut run = Run::new(pivot, forcing, lift, options);
    // Segments between breakpoints of the forcing (and the lift), then free motion after it.
    let mut stops: Vec<f64> = forcing
        .breakpoints()
        .into_iter()
        .chain(lift.map(Forcing::breakpoints).unwrap_or_default())
        .filter(|&b| b > 0.0)
        .collect();
    if lift.is_some() {
        stops.sort_by(f64::total_cmp);
        stops.dedup();
    }
    stops.push(limit);
    run.record();
    'segments: for &stop in &stops {
        stepper.enter_piece(0.5 * (run.t + stop));
        while run.t < stop {
            let (h, Some(y_new)) = stepper.step(run.t, run.y, stop) else {
                continue;
            };
            if let Some(end) = run.advance(h, y_new)? {
                run.out.end = end;
                break 'segments;
            }
        }
    }
    Ok(run.finish())
}

/// The mobility a pulse of `shape`, amplitude F and duration T reaches (threshold-search options).
pub fn mobility(
    pivot: &Pivot,
    shape: Shape,
    amplitude: f64,
    duration: f64,
    options: &Options,
) -> Result<f64> {
    Ok(simulate(pivot, &Forcing::pulse(shape, amplitude, duration)?, options)?.lambda)
}

/// The shortest duration (s) for which a pulse of `shape` and amplitude F (N) reaches mobility λ,
/// to `rtol` relative (1e-9 asks for the project's standard).
pub fn critical_duration(
    pivot: &Pivot,
    shape: Shape,
    amplitude: f64,
    lambda: f64,
    options: &Options,
    rtol: f64,
) -> Result<f64> {
    positive("lambda", lambda)?;
    positive("amplitude", amplitude)?;
    positive("rtol", rtol)?;
    let threshold = pivot.static_threshold() * pivot.weight;
    if amplitude <= threshold {
        return Err(PivotError::BelowStaticThreshold {
            f_over_w: amplitude / pivot.weight,
            threshold: pivot.static_threshold(),
        });
    }
    let opts = Options {
        stop_after_forcing: true,
        record: false,
        ..*options
    };
    let g = |t: f64| -> Result<f64> { Ok(mobility(pivot, shape, amplitude, t, &opts)? - lambda) };
    // Bracket from the closed form's scale: grow the upper end until λ is reached.
    // The closed form can answer NaN where its linearisation does not hold (a poured bed's
    // pocket with θ0 = 86° on a steeply tilted pivot axis did): then start from t_ff.
    let hi = crate::closed_form::ClosedForm::new(*pivot)
        .duration(amplitude, lambda)
        .ok()
        .filter(|t| t.is_finite() && *t > 0.0)
        .unwrap_or(pivot.free_fall_time());
    let (mut lo, hi, _) = grow_up(0.0, hi, 2.0, 60, |t| -> Result<bool> { Ok(g(t)? < 0.0) })
        .map_err(PivotError::searching("duration"))?;
    if lo == 0.0 {
        // Down from far below the upper end, which stays where it is: Brent then starts from the
        // whole bracket, not from the last halving (the upper end `grow_down` gives is dropped).
        let below = |t: f64| -> Result<bool> { Ok(g(t)? <= 0.0) };
        (lo, _, _) = grow_down(hi * 1e-6, hi, 2.0, 2100, below)
            .map_err(PivotError::searching("duration"))?;
        if lo < 1e-300 {
            return Err(PivotError::NoBracket {
                what: "duration",
                lo,
                hi,
            });
        }
    }
    brent_root(g, lo, hi, rtol).map_err(PivotError::searching("root"))
}

/// The smallest amplitude (N) for which a pulse of `shape` and duration T (s) reaches λ.
pub fn critical_force(
    pivot: &Pivot,
    shape: Shape,
    duration: f64,
    lambda: f64,
    options: &Options,
    rtol: f64,
) -> Result<f64> {
    positive("lambda", lambda)?;
    positive("duration", duration)?;
    positive("rtol", rtol)?;
    let opts = Options {
        stop_after_forcing: true,
        record: false,
        ..*options
    };
    let g = |f: f64| -> Result<f64> { Ok(mobility(pivot, shape, f, duration, &opts)? - lambda) };
    let threshold = pivot.static_threshold() * pivot.weight;
    let guess = crate::closed_form::ClosedForm::new(*pivot)
        .force(duration, lambda)
        .ok()
        .filter(|f| f.is_finite() && *f > 0.0)
        .unwrap_or(2.0 * threshold);
    let (lo, hi, _) = grow_up(threshold, guess, 2.0, 80, |f| -> Result<bool> {
        Ok(g(f)? < 0.0)
    })
    .map_err(PivotError::searching("force"))?;
    brent_root(g, lo, hi, rtol).map_err(PivotError::searching("root"))
}
