//! Searches on one variable: growing a bracket, bisection, Brent's root finder and Brent's
//! minimiser. Every threshold, inversion and fit of the project runs on these.
//!
//! The function searched may fail (a simulation that refuses its input): each search takes an
//! `FnMut(f64) -> Result<_, E>` and passes the first error through, wrapped in
//! [`SearchError::Eval`]; with an infallible function use [`std::convert::Infallible`].

use std::fmt;

/// Why a search ended without an answer.
#[derive(Debug, Clone, PartialEq)]
pub enum SearchError<E> {
    /// The function failed at some point.
    Eval(E),
    /// The ends do not bracket a sign change, or a bracket could not be grown within its limit.
    NoBracket {
        /// Lower end when the search gave up.
        lo: f64,
        /// Upper end when the search gave up.
        hi: f64,
    },
}

impl<E: fmt::Display> fmt::Display for SearchError<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SearchError::Eval(e) => e.fmt(f),
            SearchError::NoBracket { lo, hi } => write!(f, "no bracket in [{lo:e}, {hi:e}]"),
        }
    }
}

impl<E> From<E> for SearchError<E> {
    fn from(e: E) -> Self {
        SearchError::Eval(e)
    }
}

/// Where a bisection splits its interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mid {
    /// (lo + hi) / 2.
    Arithmetic,
    /// √(lo · hi): equal relative steps, for positive scales (durations, forces).
    Geometric,
}

/// When a bisection stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Width {
    /// Never by width: only after [`Bisection::max_iterations`] halvings.
    Never,
    /// hi − lo ≤ tol · hi.
    Relative(f64),
    /// hi / lo − 1 ≤ tol (for 0 < lo < hi).
    Ratio(f64),
}

/// A bisection rule: the split point, the stopping width and a cap on the halvings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bisection {
    /// Split point.
    pub mid: Mid,
    /// Stopping width, tested before every halving.
    pub width: Width,
    /// Most halvings.
    pub max_iterations: usize,
}

impl Bisection {
    /// Arithmetic halvings until hi − lo ≤ `tol` · hi (at most 2,000).
    pub fn relative(tol: f64) -> Self {
        Self {
            mid: Mid::Arithmetic,
            width: Width::Relative(tol),
            max_iterations: 2000,
        }
    }

    /// Geometric halvings until hi / lo − 1 ≤ `tol` (at most 2,000).
    pub fn ratio(tol: f64) -> Self {
        Self {
            mid: Mid::Geometric,
            width: Width::Ratio(tol),
            max_iterations: 2000,
        }
    }

    /// Exactly `n` arithmetic halvings.
    pub fn halvings(n: usize) -> Self {
        Self {
            mid: Mid::Arithmetic,
            width: Width::Never,
            max_iterations: n,
        }
    }

    /// The same rule with at most `n` halvings.
    pub fn at_most(self, n: usize) -> Self {
        Self {
            max_iterations: n,
            ..self
        }
    }

    fn done(&self, lo: f64, hi: f64) -> bool {
        match self.width {
            Width::Never => false,
            Width::Relative(tol) => hi - lo <= tol * hi,
            Width::Ratio(tol) => hi / lo - 1.0 <= tol,
        }
    }

    fn split(&self, lo: f64, hi: f64) -> f64 {
        match self.mid {
            Mid::Arithmetic => 0.5 * (lo + hi),
            Mid::Geometric => (lo * hi).sqrt(),
        }
    }
}

/// Bisects `[lo, hi]` for the boundary of a monotone yes/no answer: `low_side(x)` is true on the
/// lower side of the boundary (x becomes the new `lo`) and false on the upper side (the new
/// `hi`). Returns the final `(lo, hi)`.
pub fn bisect<E>(
    mut lo: f64,
    mut hi: f64,
    rule: &Bisection,
    mut low_side: impl FnMut(f64) -> Result<bool, E>,
) -> Result<(f64, f64), E> {
    for _ in 0..rule.max_iterations {
        if rule.done(lo, hi) {
            break;
        }
        let mid = rule.split(lo, hi);
        if low_side(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((lo, hi))
}

/// Grows an upper end: while `low_side(hi)` holds, the old `hi` becomes `lo` and `hi` is
/// multiplied by `factor` (> 1), at most `max` times. Returns the bracket `(lo, hi)` with
/// `low_side(hi)` false and the number of growths, or [`SearchError::NoBracket`] after `max`.
pub fn grow_up<E>(
    lo: f64,
    hi: f64,
    factor: f64,
    max: u32,
    low_side: impl FnMut(f64) -> Result<bool, E>,
) -> Result<(f64, f64, u32), SearchError<E>> {
    grow(lo, hi, |x| x * factor, max, low_side)
}

/// Grows a lower end: while `low_side(lo)` is false, the old `lo` becomes `hi` and `lo` is
/// divided by `factor` (> 1), at most `max` times. Returns `(lo, hi)` with `low_side(lo)` true,
/// `hi` the last point found on the upper side (the given, untested `hi` when `lo` was already
/// low), and the number of growths.
pub fn grow_down<E>(
    lo: f64,
    hi: f64,
    factor: f64,
    max: u32,
    mut low_side: impl FnMut(f64) -> Result<bool, E>,
) -> Result<(f64, f64, u32), SearchError<E>> {
    let (kept, moved, grown) = grow(hi, lo, |x| x / factor, max, |x| low_side(x).map(|b| !b))
        .map_err(|e| match e {
            SearchError::NoBracket {
                lo: kept,
                hi: moved,
            } => SearchError::NoBracket {
                lo: moved,
                hi: kept,
            },
            e => e,
        })?;
    Ok((moved, kept, grown))
}

/// Moves one end of a bracket (`moving`) by `step` while `wrong_side(moving)` holds, the end
/// it leaves becoming the other (`kept`); at most `max` times. Returns (kept, moving, growths).
fn grow<E>(
    mut kept: f64,
    mut moving: f64,
    step: impl Fn(f64) -> f64,
    max: u32,
    mut wrong_side: impl FnMut(f64) -> Result<bool, E>,
) -> Result<(f64, f64, u32), SearchError<E>> {
    let mut grown = 0;
    while wrong_side(moving)? {
        kept = moving;
        moving = step(moving);
        grown += 1;
        if grown > max {
            return Err(SearchError::NoBracket {
                lo: kept,
                hi: moving,
            });
        }
    }
    Ok((kept, moving, grown))
}

/// Brent's root finder (Brent 1973, "Algorithms for minimization without derivatives", ch. 4)
/// on `[a, b]` with f(a) and f(b) of opposite signs: inverse quadratic interpolation, secant
/// and bisection steps, to `rtol` relative in x.
pub fn brent_root<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    mut a: f64,
    mut b: f64,
    rtol: f64,
) -> Result<f64, SearchError<E>> {
    let (mut fa, mut fb) = (f(a)?, f(b)?);
    if fa == 0.0 {
        return Ok(a);
    }
    if fb == 0.0 {
        return Ok(b);
    }
    if fa.signum() == fb.signum() {
        return Err(SearchError::NoBracket { lo: a, hi: b });
    }
    let (mut c, mut fc) = (a, fa);
    let (mut d, mut e) = (b - a, b - a);
    for _ in 0..200 {
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * rtol * b.abs();
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return Ok(b);
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation, or secant when only two points differ.
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b)?;
    }
    Ok(b)
}

/// Brent's minimiser (Brent 1973, ch. 5) of f on `[a, b]`: golden section with parabolic
/// steps, to `rtol` relative in x. Returns (x, f(x)).
pub fn brent_min<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    mut a: f64,
    mut b: f64,
    rtol: f64,
) -> Result<(f64, f64), E> {
    const GOLD: f64 = 0.381_966_011_250_105_1; // (3 − √5)/2
    let mut x = a + GOLD * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = f(x)?;
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e) = (0.0_f64, 0.0_f64);
    for _ in 0..500 {
        let m = 0.5 * (a + b);
        let tol = rtol * x.abs() + 1e-300;
        let t2 = 2.0 * tol;
        if (x - m).abs() <= t2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol {
            // Parabola through (v, w, x).
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            if p.abs() < (0.5 * q * e).abs() && p > q * (a - x) && p < q * (b - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < t2 || b - u < t2 {
                    d = tol.copysign(m - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x < m { b - x } else { a - x };
            d = GOLD * e;
        }
        let u = if d.abs() >= tol {
            x + d
        } else {
            x + tol.copysign(d)
        };
        let fu = f(u)?;
        if fu <= fx {
            if u < x {
                b = x;
            } else {
                a = x;
            }
            v = w;
            fv = fw;
            w = x;
            fw = fx;
            x = u;
            fx = fu;
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                v = w;
                fv = fw;
                w = u;
                fw = fu;
            } else if fu <= fv || v == x || v == w {
                v = u;
                fv = fu;
            }
        }
    }
    Ok((x, fx))
}

/// Golden-section search for the maximum of a unimodal f on `[a, b]`, `iterations` times;
/// returns the final interval.
pub fn golden_max(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, iterations: usize) -> (f64, f64) {
    let g = 0.618_033_988_749_894_9;
    for _ in 0..iterations {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if f(c) > f(d) {
            b = d;
        } else {
            a = c;
        }
    }
    (a, b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    fn ok<T>(x: T) -> Result<T, Infallible> {
        Ok(x)
    }

    /// Each rule stops where it says: a relative width, a ratio, a count.
    #[test]
    fn bisection_rules_stop_where_they_say() {
        let f = |x: f64| ok(x * x * x < 5.0);
        let root = 5f64.cbrt();
        let (lo, hi) = bisect(0.0, 4.0, &Bisection::relative(1e-12), f).unwrap();
        assert!(lo <= root && root <= hi && hi - lo <= 1e-12 * hi);
        let (lo, hi) = bisect(0.1, 4.0, &Bisection::ratio(1e-9), f).unwrap();
        assert!(lo <= root && root <= hi && hi / lo - 1.0 <= 1e-9);
        let (lo, hi) = bisect(0.0, 1.0, &Bisection::halvings(10), |_| ok(true)).unwrap();
        assert_eq!((lo, hi), (1.0 - 2f64.powi(-10), 1.0));
    }

    /// Brackets grow by their factor, and give up after their limit.
    #[test]
    fn brackets_grow_and_give_up() {
        let (lo, hi, n) = grow_up(0.0, 1.0, 2.0, 60, |x| ok(x < 100.0)).unwrap();
        assert_eq!((lo, hi, n), (64.0, 128.0, 7));
        let (lo, hi, n) = grow_down(1.0, 2.0, 1.5, 40, |x| ok(x < 0.1)).unwrap();
        assert!(lo < 0.1 && hi >= 0.1 && (hi / lo - 1.5).abs() < 1e-12 && n == 6);
        let e = grow_up(1.0, 2.0, 2.0, 3, |_| ok(true)).unwrap_err();
        assert!(matches!(e, SearchError::NoBracket { .. }));
    }

    /// Brent's root of cos x − x (0.739085133215161) to 1e-14, and of a function with a root
    /// at an end; no bracket is an error.
    #[test]
    fn brent_root_finds_roots() {
        let r = brent_root(|x| ok(x.cos() - x), 0.0, 1.0, 1e-14).unwrap();
        assert!((r - 0.739_085_133_215_160_6).abs() < 1e-13, "{r}");
        assert_eq!(brent_root(|x| ok(x - 1.0), 1.0, 2.0, 1e-9).unwrap(), 1.0);
        assert!(brent_root(|x| ok(x * x + 1.0), -1.0, 1.0, 1e-9).is_err());
    }

    /// Brent's minimum of (x − 2)² + 1 and golden section's maximum of −(x − 0.3)².
    #[test]
    fn minimisers_find_extrema() {
        let (x, fx) = brent_min(|x| ok((x - 2.0).powi(2) + 1.0), 0.0, 5.0, 1e-10).unwrap();
        assert!((x - 2.0).abs() < 1e-8 && (fx - 1.0).abs() < 1e-15);
        let (a, b) = golden_max(|x| -(x - 0.3) * (x - 0.3), 0.0, 1.0, 80);
        assert!((0.5 * (a + b) - 0.3).abs() < 1e-12);
    }
}
