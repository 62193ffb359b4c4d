//! The electromagnet experiment (paper §3): the forward model of a sweep over voltages and
//! durations with the paper's classification, and the two inverse problems of §3.2 — the force
//! that best fits a tracked trajectory, and the constant c of F_e = c V² from (V², F) pairs.
//!
//! The paper does not report c. The examples use c = 1.2e-3 N/V², an illustrative value for
//! which 2.5 V (the paper's lowest voltage) gives just above the static threshold of the 8 mm
//! steel grain (F/W ≈ 0.36 against 0.354) and 15 V about 13 W.
//!
//! ```
//! use entrain_pivot::electromagnet::{Class, Electromagnet, Grid, sweep};
//! use entrain_pivot::{Pivot, Pocket, Setting};
//!
//! let pocket = Pocket::tetrahedral(0.008, 0.008)?;
//! let pivot = Pivot::from_pocket(&pocket, &Setting::horizontal(0.0, 7850.0)?)?;
//! let magnet = Electromagnet::new(1.2e-3)?; // illustrative: the paper does not give c
//! let grid = Grid::new(vec![5.0, 10.0], vec![0.003, 0.075])?;
//! let responses = sweep(&pivot, &magnet, &grid)?;
//! assert_eq!(responses.len(), 4);
//! assert_eq!(responses[0].class, Class::Below); // 5 V for 3 ms
//! assert_eq!(responses[3].class, Class::Moved); // 10 V for 75 ms
//! # Ok::<(), entrain_pivot::PivotError>(())
//! ```

use entrain_base::search::brent_min;

use crate::error::{PivotError, Result, finite, positive};
use crate::exact::{End, Options, Outcome, simulate};
use crate::forcing::Forcing;
use crate::geometry::Pivot;
use crate::reference::rectangular_mobility;
// Reachable from here too, beside the fits whose intervals they give.
pub use crate::stats::{regularized_incomplete_beta, student_t_cdf, student_t_quantile};

/// The electromagnet's force law F_e = c V² (paper §3.1).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Electromagnet {
    /// c (N/V²), set by the magnet and its distance from the grain; the paper does not give it.
    pub c: f64,
}

impl Electromagnet {
    /// A checked magnet: c finite and > 0.
    pub fn new(c: f64) -> Result<Self> {
        Ok(Self {
            c: positive("c", c)?,
        })
    }

    /// F_e = c V² (N) for a voltage V (V) (paper §3.1).
    pub fn force(&self, voltage: f64) -> f64 {
        self.c * voltage * voltage
    }
}

/// The voltages (V) and durations (s) of a sweep: every combination is one pulse.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Grid {
    /// Voltages (V), finite.
    pub voltages: Vec<f64>,
    /// Pulse durations (s), finite and > 0.
    pub durations: Vec<f64>,
}

impl Grid {
    /// A checked grid: voltages finite, durations finite and > 0, neither empty.
    pub fn new(voltages: Vec<f64>, durations: Vec<f64>) -> Result<Self> {
        let grid = Self {
            voltages,
            durations,
        };
        grid.check()?;
        Ok(grid)
    }

    fn check(&self) -> Result<()> {
        if self.voltages.is_empty() || self.durations.is_empty() {
            return Err(PivotError::BadInput {
                what: "electromagnet grid: no voltages or no durations",
            });
        }
        for &v in &self.voltages {
            finite("voltage", v)?;
        }
        for &t in &self.durations {
            positive("duration", t)?;
        }
        Ok(())
    }

    /// The paper's sweep (§3.1): 2.5 to 15 V in 0.25 V steps; 3 to 75 ms in 2–4 ms steps, taken
    /// as 3, 5, …, 21 ms, then 25, 29, …, 73 ms, and 75 ms.
    pub fn paper() -> Self {
        let voltages = (0..=50).map(|i| 2.5 + 0.25 * i as f64).collect();
        let mut ms: Vec<f64> = (0..10).map(|i| 3.0 + 2.0 * i as f64).collect();
        ms.extend((0..13).map(|i| 25.0 + 4.0 * i as f64));
        ms.push(75.0);
        Self {
            voltages,
            durations: ms.into_iter().map(|m| m * 1e-3).collect(),
        }
    }
}

/// The paper's classification of a response by its mobility λ (§3.1, Fig. 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Class {
    /// λ < 0.5: well below the threshold.
    Below,
    /// 0.5 ≤ λ < 1: just prior to movement.
    Near,
    /// λ ≥ 1: moved out of the pocket.
    Moved,
}

impl Class {
    /// The class of a mobility λ.
    pub fn of(lambda: f64) -> Self {
        if lambda >= 1.0 {
            Self::Moved
        } else if lambda >= 0.5 {
            Self::Near
        } else {
            Self::Below
        }
    }
}

/// The response of the grain to one pulse of the sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Response {
    /// Voltage (V).
    pub voltage: f64,
    /// Pulse duration (s).
    pub duration: f64,
    /// Force c V² (N).
    pub force: f64,
    /// Mobility reached (exact, by quadrature); 0 at or below the static threshold.
    pub lambda: f64,
    /// The paper's class of λ.
    pub class: Class,
}

/// The forward model of a sweep: for every voltage (outer) and duration (inner), the exact
/// mobility of the rectangular pulse F = c V² ([`rectangular_mobility`]) and its class.
pub fn sweep(pivot: &Pivot, magnet: &Electromagnet, grid: &Grid) -> Result<Vec<Response>> {
    positive("c", magnet.c)?;
    grid.check()?;
    let threshold = pivot.static_threshold() * pivot.weight;
    let mut out = Vec::with_capacity(grid.voltages.len() * grid.durations.len());
    for &voltage in &grid.voltages {
        let force = magnet.force(voltage);
        for &duration in &grid.durations {
            let lambda = if force <= threshold {
                0.0
            } else {
                rectangular_mobility(pivot, force, duration)?
            };
            out.push(Response {
                voltage,
                duration,
                force,
                lambda,
                class: Class::of(lambda),
            });
        }
    }
    Ok(out)
}

/// The best-fit force of a tracked trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ForceFit {
    /// The force (N) whose rectangular pulse best predicts the tracked positions.
    pub force: f64,
    /// Root-mean-square distance between tracked and predicted centres, √(Σ|Δ|²/n) (m).
    pub rms: f64,
}

/// Positions (x along `pivot.downstream`, z along `pivot.up`, relative to rest) of the centre at
/// angle θ: x = R (cos θ0 − cos θ), z = R (sin θ − sin θ0), without cancellation near θ0.
pub fn position_at(pivot: &Pivot, theta: f64) -> (f64, f64) {
    let half = 0.5 * (theta - pivot.theta0);
    let mid = pivot.theta0 + half;
    let s = 2.0 * half.sin() * pivot.path_radius;
    (mid.sin() * s, mid.cos() * s)
}

/// The pivot angle θ (rad) of a tracked centre displaced (x, z) from rest (m, along
/// `pivot.downstream` and `pivot.up`): the angle of the point of the rolling circle nearest to
/// it, θ = atan2(z + R sin θ0, R cos θ0 − x), the inverse of [`position_at`] on the circle
/// (x = R (cos θ0 − cos θ), z = R (sin θ − sin θ0)) and well defined for a noisy point, even at
/// rest.
pub fn theta_of_position(pivot: &Pivot, x: f64, z: f64) -> f64 {
    let r = pivot.path_radius;
    let (s, c) = pivot.theta0.sin_cos();
    (z + r * s).atan2(r * c - x)
}

fn check_samples(samples: &[(f64, f64, f64)]) -> Result<()> {
    if samples.len() < 3 {
        return Err(PivotError::BadInput {
            what: "trajectory fit: at least three tracked samples are needed",
        });
    }
    for (i, &(t, x, z)) in samples.iter().enumerate() {
        if !(t.is_finite() && x.is_finite() && z.is_finite()) {
            return Err(PivotError::BadSeries {
                index: i,
                what: "time or position is not finite",
            });
        }
        if t < 0.0 {
            return Err(PivotError::BadSeries {
                index: i,
                what: "time is before the pulse start (t < 0)",
            });
        }
        if i > 0 && t <= samples[i - 1].0 {
            return Err(PivotError::BadSeries {
                index: i,
                what: "times are not strictly increasing",
            });
        }
    }
    Ok(())
}

/// θ at each time of `times` (sorted) from a recorded run: cubic Hermite on (θ, θ') between the
/// recorded steps; at rest in the pocket after a return, in the next pocket after landing.
fn theta_at_times(pivot: &Pivot, outcome: &Outcome, times: &[f64]) -> Vec<f64> {
    let traj = &outcome.trajectory;
    let (lo, hi) = (pivot.theta0, pivot.theta_landing);
    let after_end = match outcome.end {
        End::Returned => lo,
        End::Landed => hi,
        _ => traj.last().map_or(lo, |s| s.theta),
    };
    let mut j = 1;
    times
        .iter()
        .map(|&t| {
            if let Some(tl) = outcome.landing_time {
                if t >= tl {
                    return hi;
                }
            }
            if traj.len() < 2 || t >= outcome.end_time {
                return after_end;
            }
            while j < traj.len() - 1 && traj[j].t < t {
                j += 1;
            }
            let (a, b) = (&traj[j - 1], &traj[j]);
            let h = b.t - a.t;
            if h <= 0.0 {
                return b.theta.clamp(lo, hi);
            }
            let s = ((t - a.t) / h).clamp(0.0, 1.0);
            let (s2, s3) = (s * s, s * s * s);
            let theta = (2.0 * s3 - 3.0 * s2 + 1.0) * a.theta
                + (s3 - 2.0 * s2 + s) * h * a.theta_rate
                + (-2.0 * s3 + 3.0 * s2) * b.theta
                + (s3 - s2) * h * b.theta_rate;
            theta.clamp(lo, hi)
        })
        .collect()
}

/// The predicted centre positions (x, z) (m, relative to rest) at the sorted times `times` (s,
/// ≥ 0) under a rectangular pulse of force F (N) and duration T (s) starting at t = 0, by the
/// exact model (default integrator) interpolated with cubic Hermite on (θ, θ').
pub fn predicted_positions(
    pivot: &Pivot,
    force: f64,
    duration: f64,
    times: &[f64],
) -> Result<Vec<(f64, f64)>> {
    let forcing = Forcing::rectangular(force, duration)?;
    let last = times.last().copied().unwrap_or(0.0);
    for (i, &t) in times.iter().enumerate() {
        if !(t.is_finite() && t >= 0.0) || (i > 0 && t <= times[i - 1]) {
            return Err(PivotError::BadSeries {
                index: i,
                what: "times must be finite, >= 0 and strictly increasing",
            });
        }
    }
    let options = Options {
        record: true,
        time_limit: Some((last - duration).max(0.0) + 1e-3 * pivot.free_fall_time()),
        ..Options::default()
    };
    let outcome = simulate(pivot, &forcing, &options)?;
    Ok(theta_at_times(pivot, &outcome, times)
        .into_iter()
        .map(|theta| position_at(pivot, theta))
        .collect())
}

/// Points of the coarse scan of [`fit_force`].
const SCAN_POINTS: usize = 80;
/// Smallest excess over the static threshold scanned, F/F_s − 1.
const SCAN_LOW_EXCESS: f64 = 1e-4;
/// Largest force scanned, in weights: far beyond what the paper's magnet gives (~13 W).
const SCAN_HIGH_WEIGHTS: f64 = 1000.0;

/// The force (N) of a rectangular pulse of known duration T (s) whose predicted trajectory best
/// fits tracked centre positions in least squares (paper §3.2).
///
/// `samples` are (t, x, z): time from the pulse start (s, ≥ 0, strictly increasing) and the
/// centre's displacement from rest along `pivot.downstream` and `pivot.up` (m). The sum of the
/// squared 2-D distances to the exact model's prediction is scanned over F/F_s − 1 from 1e-4 to
/// 1000 W/F_s on a logarithmic grid, and the best scan point's neighbours bracket Brent's
/// minimiser, run to 1e-10 relative in F.
pub fn fit_force(pivot: &Pivot, samples: &[(f64, f64, f64)], duration: f64) -> Result<ForceFit> {
    check_samples(samples)?;
    positive("duration", duration)?;
    let threshold = pivot.static_threshold() * pivot.weight;
    positive("static threshold force", threshold)?;
    let times: Vec<f64> = samples.iter().map(|s| s.0).collect();
    let cost = |force: f64| -> Result<f64> {
        let predicted = predicted_positions(pivot, force, duration, &times)?;
        Ok(samples
            .iter()
            .zip(&predicted)
            .map(|(&(_, x, z), &(px, pz))| (x - px).powi(2) + (z - pz).powi(2))
            .sum())
    };
    let (lo, hi) = (
        SCAN_LOW_EXCESS.ln(),
        (SCAN_HIGH_WEIGHTS * pivot.weight / threshold - 1.0).ln(),
    );
    let force_at = |i: usize| {
        let u = lo + (hi - lo) * i as f64 / (SCAN_POINTS - 1) as f64;
        threshold * (1.0 + u.exp())
    };
    let mut best = (0, f64::INFINITY);
    for i in 0..SCAN_POINTS {
        let c = cost(force_at(i))?;
        if c < best.1 {
            best = (i, c);
        }
    }
    if best.0 == SCAN_POINTS - 1 {
        return Err(PivotError::NoBracket {
            what: "force fitting the trajectory",
            lo: force_at(0),
            hi: force_at(SCAN_POINTS - 1),
        });
    }
    let a = if best.0 == 0 {
        threshold
    } else {
        force_at(best.0 - 1)
    };
    let b = force_at(best.0 + 1);
    let (force, sum) = brent_min(cost, a, b, 1e-10)?;
    let (force, sum) = if sum <= best.1 {
        (force, sum)
    } else {
        (force_at(best.0), best.1)
    };
    Ok(ForceFit {
        force,
        rms: (sum / samples.len() as f64).sqrt(),
    })
}

/// The least-squares fit of F = c V² through the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ConstantFit {
    /// c = Σxy/Σx² (N/V²).
    pub c: f64,
    /// Standard error of c, s/√Σx² with s² = Σ(y − c x)²/(n − 1) (N/V²).
    pub standard_error: f64,
    /// 95 % confidence interval of c, c ∓ t_{0.975, n−1} · se (N/V²).
    pub ci95: (f64, f64),
    /// Number of pairs.
    pub n: usize,
}

/// Fits c of F_e = c V² (paper §3.2, Fig. 6) to (V², F) pairs by least squares through the
/// origin, with a Student-t 95 % confidence interval; needs at least two pairs and some V² ≠ 0.
pub fn fit_constant(pairs: &[(f64, f64)]) -> Result<ConstantFit> {
    let n = pairs.len();
    if n < 2 {
        return Err(PivotError::BadInput {
            what: "constant fit: at least two (V², F) pairs are needed",
        });
    }
    for (i, &(x, y)) in pairs.iter().enumerate() {
        if !(x.is_finite() && y.is_finite()) {
            return Err(PivotError::BadSeries {
                index: i,
                what: "V² or force is not finite",
            });
        }
    }
    let sxx: f64 = pairs.iter().map(|p| p.0 * p.0).sum();
    let sxy: f64 = pairs.iter().map(|p| p.0 * p.1).sum();
    if !(sxx > 0.0 && sxx.is_finite() && sxy.is_finite()) {
        return Err(PivotError::BadInput {
            what: "constant fit: Σ(V²)² must be finite and > 0",
        });
    }
    let c = sxy / sxx;
    let ss: f64 = pairs.iter().map(|p| (p.1 - c * p.0).powi(2)).sum();
    let se = (ss / (n - 1) as f64 / sxx).sqrt();
    let t = student_t_quantile(0.975, (n - 1) as f64)?;
    Ok(ConstantFit {
        c,
        standard_error: se,
        ci95: (c - t * se, c + t * se),
        n,
    })
}

/// Fits c of F_e = c V² when the force errors grow in proportion to the force (as fitted forces
/// do, docs/theory.md): weighted least squares with σ_i ∝ V_i², i.e. c = mean(F/V²), with its
/// Student-t 95 % interval. Needs at least two pairs, every V² > 0.
pub fn fit_constant_relative(pairs: &[(f64, f64)]) -> Result<ConstantFit> {
    let n = pairs.len();
    if n < 2 {
        return Err(PivotError::BadInput {
            what: "constant fit: at least two (V², F) pairs are needed",
        });
    }
    let mut ratios = Vec::with_capacity(n);
    for (i, &(x, y)) in pairs.iter().enumerate() {
        if !(x.is_finite() && y.is_finite() && x > 0.0) {
            return Err(PivotError::BadSeries {
                index: i,
                what: "V² must be finite and > 0 and the force finite",
            });
        }
        ratios.push(y / x);
    }
    let c = ratios.iter().sum::<f64>() / n as f64;
    let var = ratios.iter().map(|r| (r - c).powi(2)).sum::<f64>() / (n - 1) as f64;
    let se = (var / n as f64).sqrt();
    let t = student_t_quantile(0.975, (n - 1) as f64)?;
    Ok(ConstantFit {
        c,
        standard_error: se,
        ci95: (c - t * se, c + t * se),
        n,
    })
}
