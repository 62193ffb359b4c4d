//! The exact rolling model: m_mod R θ'' = F(t) (a_f sin θ + b_f cos θ) + W (a_g sin θ + b_g cos θ)
//! (m_mod R θ'' = F sin θ − W cos θ on a level bed with the force normal to the rolling axis),
//! integrated for any forcing, with the thresholds found by bracketing root search.

use std::convert::Infallible;

use entrain_base::search::{Bisection, bisect, brent_root, golden_max, grow_up};

use crate::error::{PivotError, Result, positive};
use crate::forcing::{Forcing, Shape};
use crate::geometry::Pivot;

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

struct Model<'a> {
    pivot: &'a Pivot,
    forcing: &'a Forcing,
    inv_inertia: f64,
    /// A time inside the current smooth piece of the forcing (steps never cross a breakpoint).
    piece: f64,
}

impl Model<'_> {
    /// (θ', θ''), with the pocket holding the grain at θ0 while the net force pushes it back.
    #[inline]
    fn rhs(&self, t: f64, theta: f64, rate: f64) -> (f64, f64) {
        let force = self.forcing.on_piece(t, self.piece);
        let accel = self.pivot.tangential_force(force, theta) * self.inv_inertia;
        if theta <= self.pivot.theta0 && rate <= 0.0 && accel <= 0.0 {
            (0.0, 0.0)
        } else {
            (rate, accel)
        }
    }

    fn rk4(&self, t: f64, y: (f64, f64), h: f64) -> (f64, f64) {
        let k1 = self.rhs(t, y.0, y.1);
        let k2 = self.rhs(t + 0.5 * h, y.0 + 0.5 * h * k1.0, y.1 + 0.5 * h * k1.1);
        let k3 = self.rhs(t + 0.5 * h, y.0 + 0.5 * h * k2.0, y.1 + 0.5 * h * k2.1);
        let k4 = self.rhs(t + h, y.0 + h * k3.0, y.1 + h * k3.1);
        (
            y.0 + h / 6.0 * (k1.0 + 2.0 * (k2.0 + k3.0) + k4.0),
            y.1 + h / 6.0 * (k1.1 + 2.0 * (k2.1 + k3.1) + k4.1),
        )
    }

    /// One Dormand–Prince 5(4) step (Dormand & Prince 1980): the 5th-order solution and the
    /// difference to the embedded 4th-order one.
    fn dopri(&self, t: f64, y: (f64, f64), h: f64) -> ((f64, f64), (f64, f64)) {
        const C: [f64; 6] = [1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
        const A: [[f64; 6]; 6] = [
            [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
            [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
            [
                19372.0 / 6561.0,
                -25360.0 / 2187.0,
                64448.0 / 6561.0,
                -212.0 / 729.0,
                0.0,
                0.0,
            ],
            [
                9017.0 / 3168.0,
                -355.0 / 33.0,
                46732.0 / 5247.0,
                49.0 / 176.0,
                -5103.0 / 18656.0,
                0.0,
            ],
            [
                35.0 / 384.0,
                0.0,
                500.0 / 1113.0,
                125.0 / 192.0,
                -2187.0 / 6784.0,
                11.0 / 84.0,
            ],
        ];
        const B5: [f64; 7] = [
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
            0.0,
        ];
        const B4: [f64; 7] = [
            5179.0 / 57600.0,
            0.0,
            7571.0 / 16695.0,
            393.0 / 640.0,
            -92097.0 / 339200.0,
            187.0 / 2100.0,
            1.0 / 40.0,
        ];
        let mut k = [(0.0, 0.0); 7];
        k[0] = self.rhs(t, y.0, y.1);
        for s in 0..6 {
            let (mut a, mut b) = (y.0, y.1);
            for (j, kj) in k.iter().enumerate().take(s + 1) {
                a += h * A[s][j] * kj.0;
                b += h * A[s][j] * kj.1;
            }
            k[s + 1] = self.rhs(t + C[s] * h, a, b);
        }
        let (mut y5, mut e) = (y, (0.0, 0.0));
        for s in 0..7 {
            y5.0 += h * B5[s] * k[s].0;
            y5.1 += h * B5[s] * k[s].1;
            e.0 += h * (B5[s] - B4[s]) * k[s].0;
            e.1 += h * (B5[s] - B4[s]) * k[s].1;
        }
        (y5, e)
    }
}

/// The time scale √(m_mod R / (F + W)) of the motion under a force F (s).
fn time_scale(pivot: &Pivot, force: f64) -> f64 {
    (pivot.modified_mass * pivot.path_radius / (force.abs() + pivot.weight)).sqrt()
}

/// θ at the fraction s of a step of length h, by the cubic Hermite interpolant of (θ, θ') at
/// its ends.
#[inline]
fn hermite(h: f64, y0: (f64, f64), y1: (f64, f64), s: f64) -> f64 {
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * y0.0
        + (s3 - 2.0 * s2 + s) * h * y0.1
        + (-2.0 * s3 + 3.0 * s2) * y1.0
        + (s3 - s2) * h * y1.1
}

/// When θ reaches `target` within the step (t0, t0 + h) from y0 to y1: the Hermite cubic solved
/// by 60 halvings of the step fraction (below the resolution of f64, whatever the step).
fn hermite_crossing(t0: f64, h: f64, y0: (f64, f64), y1: (f64, f64), target: f64) -> f64 {
    let rising = y1.0 >= y0.0;
    let before = |s: f64| Ok::<_, Infallible>((hermite(h, y0, y1, s) < target) == rising);
    let Ok((lo, hi)) = bisect(0.0, 1.0, &Bisection::halvings(60), before);
    t0 + 0.5 * (lo + hi) * h
}

/// Largest θ of a step where θ' changes sign from + to −: the Hermite cubic's maximum by 80
/// golden-section steps, never below either end.
fn hermite_max(h: f64, y0: (f64, f64), y1: (f64, f64)) -> f64 {
    let at = |s: f64| hermite(h, y0, y1, s);
    let (a, b) = golden_max(at, 0.0, 1.0, 80);
    at(0.5 * (a + b)).max(y0.0).max(y1.0)
}

/// Where the potential takes all of `energy` below the crest (rad): the turning point of a grain
/// still rising when the force stopped, exact where the steps would only interpolate it.
fn turning_point(pivot: &Pivot, energy: f64) -> f64 {
    let rule = Bisection::relative(4.0 * f64::EPSILON).at_most(200);
    let below = |theta: f64| Ok::<_, Infallible>(pivot.potential(theta) < energy);
    let Ok((lo, hi)) = bisect(pivot.theta0, pivot.theta_crest, &rule, below);
    0.5 * (lo + hi)
}

/// Runs the exact model for a forcing from rest at θ0.
pub fn simulate(pivot: &Pivot, forcing: &Forcing, options: &Options) -> Result<Outcome> {
    let mut model = Model {
        pivot,
        forcing,
        inv_inertia: 1.0 / (pivot.modified_mass * pivot.path_radius),
        piece: 0.0,
    };
    let climb = pivot.climb_energy();
    let scale = time_scale(pivot, forcing.peak());
    let forcing_end = forcing.end();
    let limit = forcing_end + options.time_limit.unwrap_or(100.0 * pivot.free_fall_time());
    let (h_nominal, rtol, atol) = match options.integrator {
        Integrator::Rk4 { steps_per_scale } => (
            scale / positive("steps_per_scale", steps_per_scale)?,
            0.0,
            0.0,
        ),
        Integrator::Dopri5 { rtol, atol } => (
            scale * 0.05,
            positive("rtol", rtol)?,
            positive("atol", atol)?,
        ),
    };
    let adaptive = matches!(options.integrator, Integrator::Dopri5 { .. });
    let energy = |y: (f64, f64)| {
        0.5 * pivot.modified_mass * (pivot.path_radius * y.1).powi(2) + pivot.potential(y.0)
    };
    let mut out = Outcome {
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
    };
    let record = |out: &mut Outcome, t: f64, y: (f64, f64)| {
        let force = forcing.at(t);
        if out.contact_lost_at.is_none() && pivot.radial_support(force, y.0, y.1) < 0.0 {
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
    };
    // Segments between breakpoints of the forcing, then free motion after it.
    let mut stops: Vec<f64> = forcing
        .breakpoints()
        .into_iter()
        .filter(|&b| b > 0.0)
        .collect();
    stops.push(limit);
    let mut y = (pivot.theta0, 0.0);
    let mut t = 0.0;
    let mut h = h_nominal;
    let mut energy_taken = false;
    // θ' when the forcing ended (or at landing during it): rising then means the energy alone
    // decides how high the grain gets.
    let mut rate_at_end = 0.0;
    record(&mut out, t, y);
    'segments: for &stop in &stops {
        model.piece = 0.5 * (t + stop);
        while t < stop {
            let step = h.min(stop - t);
            let (y_new, accepted) = if adaptive {
                let (y5, e) = model.dopri(t, y, step);
                let sc0 = atol + rtol * y.0.abs().max(y5.0.abs());
                let sc1 = atol / scale + rtol * y.1.abs().max(y5.1.abs());
                let err = (e.0 / sc0).abs().max((e.1 / sc1).abs());
                let factor = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                h = step * factor;
                (y5, err <= 1.0)
            } else {
                (model.rk4(t, y, step), true)
            };
            if !accepted {
                continue;
            }
            let mut y_new = y_new;
            if y_new.0 <= pivot.theta0 && y_new.1 < 0.0 {
                // Back in the pocket: the supports stop it (the seating impact is taken as
                // perfectly inelastic; Table 1's contact returns 16 % of the speed), so a later
                // pulse starts again from rest.
                y_new = (pivot.theta0, 0.0);
            }
            if !(y_new.0.is_finite() && y_new.1.is_finite()) {
                return Err(PivotError::BadInput {
                    what: "the rolling equation produced a non-finite state (force record too large?)",
                });
            }
            let t_new = t + step;
            out.steps += 1;
            if y_new.0 > out.theta_max {
                out.theta_max = y_new.0;
            }
            if y.1 > 0.0 && y_new.1 <= 0.0 {
                out.theta_max = out.theta_max.max(hermite_max(step, y, y_new));
            }
            if out.crest_time.is_none() && y.0 < pivot.theta_crest && y_new.0 >= pivot.theta_crest {
                out.crest_time = Some(hermite_crossing(t, step, y, y_new, pivot.theta_crest));
            }
            if y_new.0 >= pivot.theta_landing {
                let tl = hermite_crossing(t, step, y, y_new, pivot.theta_landing);
                out.landing_time = Some(tl);
                if !energy_taken {
                    out.energy_after_forcing = energy(y_new);
                    rate_at_end = y_new.1;
                    energy_taken = true;
                }
                t = t_new;
                y = y_new;
                record(&mut out, t, y);
                out.end = End::Landed;
                break 'segments;
            }
            t = t_new;
            y = y_new;
            record(&mut out, t, y);
            if !energy_taken && t >= forcing_end {
                out.energy_after_forcing = energy(y);
                rate_at_end = y.1;
                energy_taken = true;
                if options.stop_after_forcing {
                    out.end = End::ForcingEnded;
                    break 'segments;
                }
            }
            if t >= forcing_end && y.0 <= pivot.theta0 && y.1 <= 0.0 {
                out.end = End::Returned;
                break 'segments;
            }
        }
    }
    out.end_time = t;
    if !energy_taken {
        out.energy_after_forcing = energy(y);
        rate_at_end = y.1;
    }
    // Over the crest, or still rising when the forcing ended: the energy left decides (λ > 1 is
    // energetic entrainment), exactly, with no interpolation of the turning point. Otherwise the
    // largest height reached while the force still acted.
    let crossed = out.crest_time.is_some() || out.landing_time.is_some();
    if crossed || rate_at_end > 0.0 {
        out.lambda = out.energy_after_forcing / climb;
        if !crossed && out.lambda < 1.0 {
            // Still rising when the force stopped: the turning point is where the potential takes
            // all the energy (exact, unlike the interpolated turn of the steps).
            out.theta_max = turning_point(pivot, out.energy_after_forcing);
        }
    } else {
        out.lambda = pivot.mobility_at(out.theta_max);
    }
    Ok(out)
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
    let hi = crate::closed_form::ClosedForm::new(*pivot)
        .duration(amplitude, lambda)
        .unwrap_or(pivot.free_fall_time());
    let (mut lo, hi, _) = grow_up(0.0, hi, 2.0, 60, |t| -> Result<bool> { Ok(g(t)? < 0.0) })
        .map_err(PivotError::searching("duration"))?;
    if lo == 0.0 {
        // Down from far below the upper end, which stays where it is: Brent then starts from the
        // whole bracket, not from the last halving (as `grow_down` would leave it).
        lo = hi * 1e-6;
        while g(lo)? > 0.0 {
            lo *= 0.5;
            if lo < 1e-300 {
                return Err(PivotError::NoBracket {
                    what: "duration",
                    lo,
                    hi,
                });
            }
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
        .unwrap_or(2.0 * threshold);
    let (lo, hi, _) = grow_up(threshold, guess, 2.0, 80, |f| -> Result<bool> {
        Ok(g(f)? < 0.0)
    })
    .map_err(PivotError::searching("force"))?;
    brent_root(g, lo, hi, rtol).map_err(PivotError::searching("root"))
}
