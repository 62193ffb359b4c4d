//! An independent exact solution for rectangular pulses, by energy and quadrature instead of
//! time stepping: the reference the integrator and the DEM are checked against.
//!
//! While a constant force F acts, work and energy give the rate along the path,
//! ½ m_mod R² θ'² = W_F(θ) − V(θ), and after it the energy is conserved, so the mobility reached
//! is λ = W_F(θ_T)/V_crest, with θ_T where the pulse ends. The critical duration for λ is then
//! T = ∫_{θ0}^{θ_T} dθ/θ', θ_T solving W_F(θ_T) = λ V_crest. The 1/√(θ − θ0) singularity at the
//! start is removed by θ = θ0 + (θ_T − θ0) s², and the integral taken by adaptive Gauss–Legendre.

use entrain_base::search::{Bisection, bisect};

use crate::error::{PivotError, Result, positive};
use crate::geometry::Pivot;

/// Nodes and weights of n-point Gauss–Legendre on [−1, 1], by Newton on P_n.
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut rule = Vec::with_capacity(n);
    for i in 0..n {
        // Tricomi's initial guess, then Newton on the three-term recurrence.
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let k = k as f64;
                let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        rule.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    rule
}

/// Adaptive composite Gauss–Legendre: a panel is split until its two halves agree with it to
/// `tol` (absolute), the tolerance halving with each split so the total error stays below it.
fn integrate(
    f: &impl Fn(f64) -> f64,
    a: f64,
    b: f64,
    tol: f64,
    rule: &[(f64, f64)],
    depth: u32,
) -> f64 {
    let panel = |a: f64, b: f64| {
        let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
        rule.iter().map(|&(x, w)| w * f(m + h * x)).sum::<f64>() * h
    };
    let whole = panel(a, b);
    let mid = 0.5 * (a + b);
    let halves = panel(a, mid) + panel(mid, b);
    if (whole - halves).abs() <= tol || depth >= 30 {
        halves
    } else {
        integrate(f, a, mid, 0.5 * tol, rule, depth + 1)
            + integrate(f, mid, b, 0.5 * tol, rule, depth + 1)
    }
}

/// Where a constant force F has done the work λ V_crest: θ_T (rad).
pub fn release_angle(pivot: &Pivot, force: f64, lambda: f64) -> Result<f64> {
    positive("force", force)?;
    positive("lambda", lambda)?;
    let target = lambda * pivot.climb_energy();
    let end = pivot.theta_landing;
    let max_work = pivot.work(force, end);
    if max_work < target {
        return Err(PivotError::BeyondPath {
            lambda,
            max: max_work / pivot.climb_energy(),
        });
    }
    // The work grows monotonically along the path while the force has a forward component.
    let (mut lo, mut hi) = (pivot.theta0, end);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if pivot.work(force, mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * hi.abs() {
            break;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// The exact critical duration (s) of a rectangular pulse of force F (N) for mobility λ, to
/// about 1e-13 relative.
pub fn rectangular_duration(pivot: &Pivot, force: f64, lambda: f64) -> Result<f64> {
    if force <= pivot.static_threshold() * pivot.weight {
        return Err(PivotError::BelowStaticThreshold {
            f_over_w: force / pivot.weight,
            threshold: pivot.static_threshold(),
        });
    }
    let theta_t = release_angle(pivot, force, lambda)?;
    let span = theta_t - pivot.theta0;
    let inertia = pivot.modified_mass * pivot.path_radius * pivot.path_radius;
    let integrand = |s: f64| {
        if s <= 0.0 {
            // Limit s → 0: θ' ≈ √(2 ΣF_θ R span s²/I), so 2 span s/θ' → 2 span/√(2 ΣF_θ R span/I).
            let drive = pivot.tangential_force(force, pivot.theta0) * pivot.path_radius;
            return 2.0 * span / (2.0 * drive * span / inertia).sqrt();
        }
        let delta = span * s * s;
        let kinetic = pivot.work_by(force, delta) - pivot.potential_by(delta);
        let rate = (2.0 * kinetic.max(0.0) / inertia).sqrt();
        2.0 * span * s / rate
    };
    // The nodes are the same for every call: computed once (Newton on P_20 cost about half of
    // a call before), so a study of thousands of pockets pays for the integral alone.
    static RULE: std::sync::OnceLock<Vec<(f64, f64)>> = std::sync::OnceLock::new();
    let rule = RULE.get_or_init(|| gauss_legendre(20));
    let rough = rule
        .iter()
        .map(|&(x, w)| w * integrand(0.5 + 0.5 * x))
        .sum::<f64>()
        * 0.5;
    Ok(integrate(
        &integrand,
        0.0,
        1.0,
        1e-14 * rough.abs(),
        rule,
        0,
    ))
}

/// The exact mobility of a rectangular pulse (F, T): the λ whose critical duration is T, by
/// bisection on λ (monotone), to 1e-12 relative.
pub fn rectangular_mobility(pivot: &Pivot, force: f64, duration: f64) -> Result<f64> {
    positive("duration", duration)?;
    let max = pivot.work(force, pivot.theta_landing) / pivot.climb_energy();
    // Just inside the path: at exactly λ_max rounding can put the release angle past the landing.
    let hi = max * (1.0 - 1e-12);
    if rectangular_duration(pivot, force, hi)? <= duration {
        return Ok(max);
    }
    let rule = Bisection::relative(1e-12).at_most(200);
    let (lo, hi) = bisect(0.0, hi, &rule, |lambda| -> Result<bool> {
        Ok(rectangular_duration(pivot, force, lambda)? < duration)
    })?;
    Ok(0.5 * (lo + hi))
}
