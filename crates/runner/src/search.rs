//! The one threshold search: the smallest duration (at a given force) or force (at a given
//! duration) at which a model's response reaches a level. A model with a precise solver of its
//! own answers directly; any other is bracketed around a guess and bisected on its yes/no
//! answers.

use entrain_base::search::{Bisection, SearchError, bisect, grow_down, grow_up};
use entrain_pivot::Shape;

use crate::RunnerError;
use crate::level::Level;
use crate::response::{Given, Response};

/// A threshold found by one model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Threshold {
    /// The searched value: a duration (s) or a force (N).
    pub value: f64,
    /// Simulations it took (1 for a model's own solver).
    pub runs: u64,
    /// Whether the bracket closed to the tolerance.
    pub converged: bool,
}

/// Factor by which the bracket widens, and how often at most.
const WIDEN: f64 = 1.5;
const MAX_WIDEN: u32 = 40;
/// The first bracket: the guess ± 5 %.
const FIRST: f64 = 1.05;

/// The threshold of `model` for `level` with `given` held fixed. `guess` (s or N) centres the
/// first bracket of a search by bisection, closed to `tolerance` relative (geometric halvings).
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
        });
    }
    bracket_and_bisect(guess, tolerance, |x| {
        Ok(model
            .respond(&given.pulse(shape, x), Some(level))?
            .reached(level))
    })
}

/// The smallest x for which `reaches(x)` holds, for a response monotone in x: bracket around
/// `guess` (widening by 1.5 at most 40 times each way), then bisect geometrically to
/// `tolerance` relative; the answer is the bracket's geometric mean.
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
    })
}

fn unconverged(value: f64, runs: u64) -> Result<Threshold, RunnerError> {
    Ok(Threshold {
        value,
        runs,
        converged: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::level::{Answer, Engine};
    use crate::response::Closed;
    use crate::units::Pulse;

    /// A model that hides its solver, so the search must bisect its answers.
    struct Blind<'a>(&'a dyn Response);

    impl Response for Blind<'_> {
        fn engine(&self) -> Engine {
            self.0.engine()
        }
        fn respond(&self, pulse: &Pulse, decide: Option<&Level>) -> Result<Answer, RunnerError> {
            self.0.respond(pulse, decide)
        }
    }

    fn paper() -> entrain_pivot::Pivot {
        let pocket = entrain_pivot::Pocket::tetrahedral(0.008, 0.008).unwrap();
        let setting = entrain_pivot::Setting::horizontal(0.0, 7850.0).unwrap();
        entrain_pivot::Pivot::from_pocket(&pocket, &setting).unwrap()
    }

    /// The search bisecting a model's answers lands within its tolerance of the model's own
    /// solver, by duration and by force, from a guess 30 % off either way (so the bracket must
    /// grow both ways); the solver itself takes one run.
    #[test]
    fn bisection_on_answers_agrees_with_the_model_solver() {
        let pivot = paper();
        let closed = Closed::new(&pivot);
        let shape = Shape::Rectangular;
        let tol = 1e-6;
        for (level, given) in [
            (Level::Lambda(0.27), Given::Force(2.0 * pivot.weight)),
            (Level::Crest, Given::Force(0.6 * pivot.weight)),
            (Level::Lambda(3.7), Given::Duration(0.01)),
        ] {
            let direct = threshold(&closed, shape, &level, given, f64::NAN, tol).unwrap();
            assert_eq!((direct.runs, direct.converged), (1, true));
            for off in [0.7, 1.3] {
                let searched = threshold(
                    &Blind(&closed),
                    shape,
                    &level,
                    given,
                    off * direct.value,
                    tol,
                )
                .unwrap();
                assert!(searched.converged && searched.runs > 5);
                let gap = searched.value / direct.value - 1.0;
                assert!(gap.abs() < tol, "{level:?} {given:?} off {off}: {gap:e}");
            }
        }
    }

    /// A response that never reaches gives up after the widening limit, not converged.
    #[test]
    fn an_unreachable_level_is_reported_unconverged() {
        let t = bracket_and_bisect(1.0, 1e-3, |_| Ok(false)).unwrap();
        // One test of the lower end, 41 of the upper one as it widens.
        assert!(!t.converged && t.runs == 42, "{t:?}");
        assert!((t.value / (1.05 * 1.5f64.powi(41)) - 1.0).abs() < 1e-12);
    }
}
