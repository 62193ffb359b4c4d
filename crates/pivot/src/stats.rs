//! The statistics behind the confidence intervals of the electromagnet fits: ln Γ, the
//! regularised incomplete beta function, and Student's t distribution and its quantiles.

use entrain_base::search::{Bisection, bisect, grow_up};

use crate::error::{PivotError, Result, positive, within};

/// ln Γ(x) for x > 0 by the Lanczos approximation (g = 7, 9 terms; ~1e-15 relative).
fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const COEF: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut sum = COEF[0];
    for (i, &c) in COEF.iter().enumerate().skip(1) {
        sum += c / (x + i as f64);
    }
    let t = x + G + 0.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// The continued fraction of the incomplete beta function by the modified Lentz method
/// (Numerical Recipes §6.4), converging fast for x < (a + 1)/(a + b + 2).
fn beta_continued_fraction(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    // One modified-Lentz update of (c, d) for a partial numerator aa; returns the factor for h.
    let lentz = |aa: f64, c: &mut f64, d: &mut f64| {
        *d = 1.0 + aa * *d;
        if d.abs() < TINY {
            *d = TINY;
        }
        *c = 1.0 + aa / *c;
        if c.abs() < TINY {
            *c = TINY;
        }
        *d = 1.0 / *d;
        *d * *c
    };
    for m in 1..=1000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        h *= lentz(m * (b - m) * x / ((qam + m2) * (a + m2)), &mut c, &mut d);
        let delta = lentz(
            -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2)),
            &mut c,
            &mut d,
        );
        h *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    h
}

/// The regularised incomplete beta function I_x(a, b) for a, b > 0 and x in [0, 1].
pub fn regularized_incomplete_beta(a: f64, b: f64, x: f64) -> Result<f64> {
    positive("a", a)?;
    positive("b", b)?;
    within("x", x, (0.0, 1.0), (false, false), "in [0, 1]")?;
    if x == 0.0 || x == 1.0 {
        return Ok(x);
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (-x).ln_1p();
    let front = ln_front.exp();
    // Use the fraction where it converges quickly, the symmetry I_x(a,b) = 1 − I_{1−x}(b,a) else.
    Ok(if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_continued_fraction(a, b, x) / a
    } else {
        1.0 - front * beta_continued_fraction(b, a, 1.0 - x) / b
    })
}

/// The cumulative distribution of Student's t with ν > 0 degrees of freedom at t:
/// 1 − ½ I_{ν/(ν+t²)}(ν/2, ½) for t ≥ 0, symmetric for t < 0.
pub fn student_t_cdf(t: f64, dof: f64) -> Result<f64> {
    positive("degrees of freedom", dof)?;
    if t.is_nan() {
        return Err(PivotError::OutOfRange {
            parameter: "t",
            value: t,
            valid: "not NaN",
        });
    }
    if t.is_infinite() {
        return Ok(if t > 0.0 { 1.0 } else { 0.0 });
    }
    let tail = 0.5 * regularized_incomplete_beta(0.5 * dof, 0.5, dof / (dof + t * t))?;
    Ok(if t >= 0.0 { 1.0 - tail } else { tail })
}

/// The quantile t_{p, ν} of Student's t (p in (0, 1), ν > 0), by bisection on the CDF to 1e-12
/// relative.
pub fn student_t_quantile(p: f64, dof: f64) -> Result<f64> {
    positive("degrees of freedom", dof)?;
    within("p", p, (0.0, 1.0), (true, true), "in (0, 1)")?;
    if p < 0.5 {
        return Ok(-student_t_quantile(1.0 - p, dof)?);
    }
    let below = |t: f64| -> Result<bool> { Ok(student_t_cdf(t, dof)? < p) };
    // Doubling from 1 until the CDF reaches p, giving up past 1e300; the bisection then starts
    // from 0, where the CDF is ½ ≤ p.
    let (_, hi, _) = grow_up(0.0, 1.0, 2.0, u32::MAX, |t| {
        if t > 1e300 {
            return Err(PivotError::NoBracket {
                what: "t quantile",
                lo: 0.0,
                hi: t,
            });
        }
        below(t)
    })
    .map_err(PivotError::searching("t quantile"))?;
    let (lo, hi) = bisect(0.0, hi, &Bisection::relative(1e-12), below)?;
    Ok(0.5 * (lo + hi))
}
