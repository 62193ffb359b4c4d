//! The one threshold search: the smallest duration (at a given force) or force (at a given
//! duration) at which a model's response reaches a level. A model with a precise solver of its
//! own answers directly; any other is searched on its trials: each says whether the level was
//! reached and, when the model can, how high the grain's energy took it — a continuous
//! response the search interpolates, so a point takes a few runs instead of a bisection's ten.
//!
//! The answer is always the geometric mean of a bracket [lo, hi] with lo not reaching the level,
//! hi reaching it and hi/lo − 1 ≤ tolerance, exactly as bisection's: the two methods differ only
//! in where they probe, so for a response monotone in the searched value both answers lie within
//! the tolerance of the threshold, and of each other.

use entrain_base::search::{Bisection, SearchError, bisect, grow_down, grow_up};
use entrain_dem::FrictionUse;
use entrain_pivot::Shape;

use crate::RunnerError;
use crate::level::Level;
use crate::response::{Given, Response, Trial};

/// A threshold found by one model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Threshold {
    /// The searched value: a duration (s) or a force (N).
    pub value: f64,
    /// Simulations it took (1 for a model's own solver).
    pub runs: u64,
    /// Whether the bracket closed to the tolerance.
    pub converged: bool,
    /// How far the tangential forces went past μ |F_n| in the trial at the upper end of the
    /// final bracket (the shortest pulse found to reach the level), for a model that watches
    /// its friction (the DEM scene with `friction` on); `None` otherwise.
    pub friction: Option<FrictionUse>,
}

/// Factor by which the bracket widens, and how often at most (bisection).
const WIDEN: f64 = 1.5;
const MAX_WIDEN: u32 = 40;
/// The first bracket of bisection: the guess ± 5 %.
const FIRST: f64 = 1.05;
/// Most trials of the interpolating search before it gives up (and, before the threshold is
/// bracketed, as many as bisection's widening allows, 41): a bisection from a guess 40
/// widenings off would take about 100.
const MAX_TRIALS: u64 = 100;
/// The largest factor one step of the interpolating search moves from the nearest trial while
/// the threshold is not bracketed: a continuous response extrapolated far is not to be trusted.
const MAX_STEP: f64 = 3.0;
/// How far above the highest trial that fell short the search puts a bar it does not know yet
/// (pockets, before a trial reached them): a guess of the order of the gap between the crests
/// such trials reach and the one they miss (1e-3 of λ on the paper's bed: 3.7009 against 3.7050).
const BAR_ABOVE: f64 = 1e-3;
/// The exponent of the power law the first estimate assumes between the searched value and the
/// height reached: 2 in the short-pulse limit, where the grain's energy is (F T)²/(2 m_mod).
const FIRST_POWER: f64 = 2.0;

/// The threshold of `model` for `level` with `given` held fixed. `guess` (s or N) is where the
/// search starts: the exact model's answer for the DEM, which is within a few 1e-4 of it for
/// λ ≤ 1, so that two trials at guess × (1 ± tolerance/2) usually close the bracket. Closed
/// to `tolerance` relative.
pub fn threshold(
    model: &dyn Response,
    shape: Shape,
    level: &Level,
    given: Given,
    guess: f64,
    tolerance: f64,
) -> Result<Threshold, RunnerError> {
    if let Some(value) = model.solve(shape, level, given) {
        return Ok(Threshold {
            value: value?,
            runs: 1,
            converged: true,
            friction: None,
        });
    }
    search(guess, tolerance, bar(level), |x| {
        model.probe(&given.pulse(shape, x), level)
    })
}

/// The height (λ) a trial must reach, as a search starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bar {
    /// Known: the level's λ, or the crest's 1.
    Known(f64),
    /// A first guess, corrected by the trials: the highest crest a trial that reaches pockets
    /// reports clearing replaces it, and a trial that falls short above it raises it.
    Guessed(f64),
}

/// The bar of `level`: λ itself, 1 for the crest, and for pockets a guess, the analytic
/// engines' λ.
pub fn bar(level: &Level) -> Bar {
    match level {
        Level::Lambda(l) => Bar::Known(*l),
        Level::Crest => Bar::Known(1.0),
        Level::Pockets { theory_lambda, .. } => Bar::Guessed(*theory_lambda),
    }
}

/// A trial of the search, at value `x`.
#[derive(Debug, Clone, Copy)]
struct Point {
    x: f64,
    trial: Trial,
}

/// What the search knows: every trial, and the bar the height must reach.
struct Known {
    points: Vec<Point>,
    /// The height (λ) a trial must reach: the level's, or the lowest a reaching trial of the
    /// DEM reported clearing (the highest crest on its way).
    bar: f64,
}

impl Known {
    /// The largest value known not to reach, and the smallest known to reach.
    fn ends(&self) -> (Option<Point>, Option<Point>) {
        let lo = self
            .points
            .iter()
            .filter(|p| !p.trial.reached)
            .max_by(|a, b| a.x.total_cmp(&b.x))
            .copied();
        let hi = self
            .points
            .iter()
            .filter(|p| p.trial.reached)
            .min_by(|a, b| a.x.total_cmp(&b.x))
            .copied();
        (lo, hi)
    }

    /// A trial's height when it is usable for interpolation: positive, and on the side of the
    /// bar its answer says (a height that contradicts the answer says nothing about distance).
    fn height(&self, p: &Point) -> Option<f64> {
        let h = p.trial.height.filter(|h| h.is_finite() && *h > 0.0)?;
        let consistent = if p.trial.reached {
            h >= self.bar
        } else {
            h < self.bar
        };
        consistent.then_some(h)
    }

    /// Where the height reaches the bar, from two trials: linear in (ln x, ln height) — exact
    /// for a power law of any exponent — or `None` without two usable, distinct heights.
    fn interpolate(&self, a: &Point, b: &Point) -> Option<f64> {
        let (ha, hb) = (self.height(a)?, self.height(b)?);
        let (la, lb) = (ha.ln(), hb.ln());
        if (lb - la).abs() < 1e-14 || a.x == b.x {
            return None;
        }
        let t = (self.bar.ln() - la) / (lb - la);
        let x = (a.x.ln() + t * (b.x.ln() - a.x.ln())).exp();
        x.is_finite().then_some(x)
    }

    /// Where the height reaches the bar from one trial, by the first power law.
    fn extrapolate(&self, a: &Point) -> Option<f64> {
        let h = self.height(a)?;
        Some(a.x * (self.bar / h).powf(1.0 / FIRST_POWER))
    }

    /// The two trials nearest `x` on one side (reaching or not), nearest first.
    fn nearest_two(&self, reached: bool, x: f64) -> Option<(Point, Point)> {
        let mut side: Vec<Point> = self
            .points
            .iter()
            .filter(|p| p.trial.reached == reached)
            .copied()
            .collect();
        side.sort_by(|a, b| (a.x / x).ln().abs().total_cmp(&(b.x / x).ln().abs()));
        (side.len() >= 2).then(|| (side[0], side[1]))
    }
}

/// The smallest x for which a trial reaches the level, for a response monotone in x: trials
/// placed by interpolating their heights (see the module), each kept inside what is known, with
/// bisection whenever interpolation stops shrinking the bracket, closed to `tolerance` relative;
/// the answer is the bracket's geometric mean. `bar` is the height the level asks; a reaching
/// trial that reports the height it cleared lowers it to that.
pub fn search(
    guess: f64,
    tolerance: f64,
    bar: Bar,
    mut probe: impl FnMut(f64) -> Result<Trial, RunnerError>,
) -> Result<Threshold, RunnerError> {
    let (bar, guessed) = match bar {
        Bar::Known(b) => (b, false),
        Bar::Guessed(b) => (b, true),
    };
    // Two trials this far either side of an estimate close the bracket: (1 + tol/2)² ≤ 1 + tol
    // fails only above tol = 8, and the tolerance is at most 0.1.
    let half = (1.0 + 0.98 * tolerance).sqrt();
    let close = 1.0 + 0.98 * tolerance;
    let mut known = Known {
        points: vec![],
        bar,
    };
    // Whether a reaching trial has said which crest it cleared: the bar is then known.
    let mut cleared: Option<f64> = None;
    let mut run = |x: f64, known: &mut Known| -> Result<(), RunnerError> {
        let trial = probe(x)?;
        known.points.push(Point { x, trial });
        if trial.reached
            && let Some(c) = trial.cleared.filter(|c| c.is_finite() && *c > 0.0)
        {
            // The lowest crest a reaching trial cleared is the bar the others fell short of.
            let c = cleared.map_or(c, |b: f64| b.min(c));
            cleared = Some(c);
            known.bar = c;
        } else if guessed && cleared.is_none() && !trial.reached {
            // A trial that fell short went higher than the bar was thought to be: the bar is
            // above it (by a little, a guess the next trials correct; only the interpolation
            // uses it).
            if let Some(h) = trial.height.filter(|h| h.is_finite() && *h >= known.bar) {
                known.bar = h * (1.0 + BAR_ABOVE);
            }
        }
        Ok(())
    };
    // The log-width of the bracket over the last steps, for the bisection safeguard.
    let mut widths: Vec<f64> = vec![];
    run(guess / half, &mut known)?;
    loop {
        let (lo, hi) = known.ends();
        if let (Some(lo), Some(hi)) = (lo, hi)
            && hi.x / lo.x - 1.0 <= tolerance
        {
            return Ok(Threshold {
                value: (lo.x * hi.x).sqrt(),
                runs: known.points.len() as u64,
                converged: true,
                friction: hi.trial.friction,
            });
        }
        let unbracketed = lo.is_none() || hi.is_none();
        if known.points.len() as u64 >= MAX_TRIALS
            || unbracketed && known.points.len() as u64 > u64::from(MAX_WIDEN) + 1
        {
            let last = known.points.last().expect("one trial at least").x;
            let value = match (lo, hi) {
                (Some(lo), Some(hi)) => (lo.x * hi.x).sqrt(),
                _ => last,
            };
            return Ok(Threshold {
                value,
                runs: known.points.len() as u64,
                converged: false,
                friction: hi.and_then(|h| h.trial.friction),
            });
        }
        let x = match (lo, hi) {
            (Some(lo), Some(hi)) => {
                let ratio = hi.x / lo.x;
                let mid = (lo.x * hi.x).sqrt();
                widths.push(ratio.ln());
                // Interpolation that has not halved the bracket in two steps gives way to a
                // bisection step: the search never takes much more than bisection's runs.
                let stalled =
                    widths.len() >= 3 && widths[widths.len() - 1] > 0.5 * widths[widths.len() - 3];
                if ratio <= close * close || stalled {
                    // One bisection closes a bracket this narrow.
                    mid
                } else {
                    match known.interpolate(&lo, &hi) {
                        // Near an end, one trial a tolerance from it closes the bracket if the
                        // estimate is right, and moves that end if not.
                        Some(e) if e <= lo.x * close => lo.x * close,
                        Some(e) if e >= hi.x / close => hi.x / close,
                        Some(e) => e,
                        None => mid,
                    }
                }
            }
            (Some(lo), None) => {
                // Nothing reaches yet: estimate from the nearest trials (two if there are), then
                // go a little past the estimate so the next trial likely reaches.
                let estimate = known
                    .nearest_two(false, lo.x)
                    .and_then(|(a, b)| known.interpolate(&a, &b))
                    .filter(|e| *e > lo.x)
                    .or_else(|| known.extrapolate(&lo));
                match estimate {
                    Some(e) if e <= lo.x * close => lo.x * close,
                    Some(e) => (e * half).min(lo.x * MAX_STEP),
                    None => lo.x * WIDEN,
                }
            }
            (None, Some(hi)) => {
                let estimate = known
                    .nearest_two(true, hi.x)
                    .and_then(|(a, b)| known.interpolate(&a, &b))
                    .filter(|e| *e < hi.x)
                    .or_else(|| known.extrapolate(&hi));
                match estimate {
                    Some(e) if e >= hi.x / close => hi.x / close,
                    Some(e) => (e / half).max(hi.x / MAX_STEP),
                    None => hi.x / WIDEN,
                }
            }
            (None, None) => unreachable!("one trial at least"),
        };
        run(x, &mut known)?;
    }
}

/// Today's bisection, kept as the reference the interpolating search is tested against: the
/// smallest x for which `reaches(x)` holds, for a response monotone in x: bracket around `guess`
/// (widening by 1.5 at most 40 times each way), then bisect geometrically to `tolerance`
/// relative; the answer is the bracket's geometric mean.
pub fn bracket_and_bisect(
    guess: f64,
    tolerance: f64,
    mut reaches: impl FnMut(f64) -> Result<bool, RunnerError>,
) -> Result<Threshold, RunnerError> {
    let mut runs = 0u64;
    let mut below = |x: f64| {
        runs += 1;
        reaches(x).map(|r| !r)
    };
    let unbracketed = |e: SearchError<RunnerError>, up: bool| match e {
        SearchError::Eval(e) => Err(e),
        SearchError::NoBracket { lo, hi } => Ok(if up { hi } else { lo }),
    };
    let (lo, hi) = (guess / FIRST, guess * FIRST);
    // Widen down while the lower end still reaches; the old lower end is then a known upper one.
    let (lo, hi) = match grow_down(lo, hi, WIDEN, MAX_WIDEN, &mut below) {
        Ok((lo, hi, 0)) => match grow_up(lo, hi, WIDEN, MAX_WIDEN, &mut below) {
            Ok((lo, hi, _)) => (lo, hi),
            Err(e) => return unconverged(unbracketed(e, true)?, runs),
        },
        Ok((lo, hi, _)) => (lo, hi),
        Err(e) => return unconverged(unbracketed(e, false)?, runs),
    };
    let (lo, hi) = bisect(lo, hi, &Bisection::ratio(tolerance), &mut below)?;
    Ok(Threshold {
        value: (lo * hi).sqrt(),
        runs,
        converged: true,
        friction: None,
    })
}

fn unconverged(value: f64, runs: u64) -> Result<Threshold, RunnerError> {
    Ok(Threshold {
        value,
        runs,
        converged: false,
        friction: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::level::{Answer, Engine};
    use crate::response::{Closed, Exact};
    use crate::units::Pulse;

    /// A model that hides its solver, so the search must use its trials.
    struct Blind<'a>(&'a dyn Response);

    impl Response for Blind<'_> {
        fn engine(&self) -> Engine {
            self.0.engine()
        }
        fn respond(&self, pulse: &Pulse, decide: Option<&Level>) -> Result<Answer, RunnerError> {
            self.0.respond(pulse, decide)
        }
    }

    /// A blind model that also hides how high the grain went: only yes or no.
    struct YesNo<'a>(&'a dyn Response);

    impl Response for YesNo<'_> {
        fn engine(&self) -> Engine {
            self.0.engine()
        }
        fn respond(&self, pulse: &Pulse, decide: Option<&Level>) -> Result<Answer, RunnerError> {
            self.0.respond(pulse, decide)
        }
        fn probe(&self, pulse: &Pulse, level: &Level) -> Result<Trial, RunnerError> {
            let reached = self.0.respond(pulse, Some(level))?.reached(level);
            Ok(Trial {
                reached,
                height: None,
                cleared: None,
                friction: None,
            })
        }
    }

    fn paper() -> entrain_pivot::Pivot {
        let pocket = entrain_pivot::Pocket::tetrahedral(0.008, 0.008).unwrap();
        let setting = entrain_pivot::Setting::horizontal(0.0, 7850.0).unwrap();
        entrain_pivot::Pivot::from_pocket(&pocket, &setting).unwrap()
    }

    /// The cases: a level and what is held fixed, on the exact model and on the closed form.
    fn cases(pivot: &entrain_pivot::Pivot) -> Vec<(Level, Given)> {
        vec![
            (Level::Lambda(0.27), Given::Force(2.0 * pivot.weight)),
            (Level::Crest, Given::Force(0.6 * pivot.weight)),
            (Level::Crest, Given::Force(20.0 * pivot.weight)),
            (Level::Lambda(3.7), Given::Duration(0.01)),
        ]
    }

    /// On its trials' heights the search lands within its tolerance of the model's own solver
    /// and of bisection on the same model, from a guess at the answer and 30 % off either way
    /// (so it must bracket first), in fewer runs than bisection: at most 4 from a good guess.
    /// Without heights it still converges, within the tolerance, in about bisection's runs.
    #[test]
    fn the_search_agrees_with_the_solver_and_with_bisection_in_fewer_runs() {
        let pivot = paper();
        let (exact, closed) = (Exact { pivot: &pivot }, Closed::new(&pivot));
        let shape = Shape::Rectangular;
        for tol in [1e-3, 1e-6] {
            for model in [&exact as &dyn Response, &closed] {
                for (level, given) in cases(&pivot) {
                    let direct = threshold(model, shape, &level, given, f64::NAN, tol).unwrap();
                    assert_eq!((direct.runs, direct.converged), (1, true));
                    for off in [1.0, 0.7, 1.3] {
                        let guess = off * direct.value;
                        let found =
                            threshold(&Blind(model), shape, &level, given, guess, tol).unwrap();
                        let bisected = bracket_and_bisect(guess, tol, |x| {
                            Ok(model
                                .respond(&given.pulse(shape, x), Some(&level))?
                                .reached(&level))
                        })
                        .unwrap();
                        let yes_no =
                            threshold(&YesNo(model), shape, &level, given, guess, tol).unwrap();
                        let what = format!(
                            "{:?} {level:?} {given:?} tol {tol:e} off {off}",
                            model.engine()
                        );
                        eprintln!(
                            "{what}: {} runs (bisection {}, yes/no {})",
                            found.runs, bisected.runs, yes_no.runs
                        );
                        for t in [&found, &bisected, &yes_no] {
                            assert!(t.converged, "{what}: {t:?}");
                            // Both ends bracket the answer: the mean is within √(1 + tol).
                            assert!(
                                (t.value / direct.value - 1.0).abs() < 0.5 * tol,
                                "{what}: {t:?}"
                            );
                        }
                        assert!((found.value / bisected.value - 1.0).abs() <= tol, "{what}");
                        assert!(
                            found.runs < bisected.runs,
                            "{what}: {found:?} vs {bisected:?}"
                        );
                        if off == 1.0 && tol == 1e-3 {
                            assert!(found.runs <= 4, "{what}: {found:?}");
                        }
                        // The safeguard: yes/no alone takes about as many runs as bisection.
                        assert!(
                            yes_no.runs <= bisected.runs + 3,
                            "{what}: {yes_no:?} vs {bisected:?}"
                        );
                    }
                }
            }
        }
    }

    /// Heights that mislead — wrong by a factor that jumps around the threshold — cost runs
    /// but never the answer: the bracket decides it.
    #[test]
    fn misleading_heights_cost_runs_not_the_answer() {
        let root = 3.0e-3;
        let tol = 1e-3;
        let found = search(1e-3, tol, Bar::Known(1.0), |x: f64| {
            let wobble = 1.0 + 0.5 * (1e4 * x).sin();
            Ok(Trial {
                reached: x >= root,
                height: Some((x / root).powi(2) * wobble),
                cleared: None,
                friction: None,
            })
        })
        .unwrap();
        assert!(found.converged, "{found:?}");
        assert!((found.value / root - 1.0).abs() < 0.5 * tol, "{found:?}");
        assert!(found.runs <= 30, "{found:?}");
    }

    /// A response that never reaches gives up after bisection's widening limit, not converged.
    #[test]
    fn an_unreachable_level_is_reported_unconverged() {
        let t = bracket_and_bisect(1.0, 1e-3, |_| Ok(false)).unwrap();
        // One test of the lower end, 41 of the upper one as it widens.
        assert!(!t.converged && t.runs == 42, "{t:?}");
        assert!((t.value / (1.05 * 1.5f64.powi(41)) - 1.0).abs() < 1e-12);
        let never = |_: f64| {
            Ok(Trial {
                reached: false,
                height: Some(0.1),
                cleared: None,
                friction: None,
            })
        };
        let t = search(1.0, 1e-3, Bar::Known(1.0), never).unwrap();
        assert!(!t.converged && t.runs == 42, "{t:?}");
    }
}
