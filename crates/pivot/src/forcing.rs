//! Force histories: pulses of standard shapes and tabulated series.

use crate::error::{PivotError, Result, non_negative, positive};

/// A force record sampled at strictly increasing times, linearly interpolated, zero outside.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Series {
    times: Vec<f64>,
    forces: Vec<f64>,
}

impl Series {
    /// Checks the samples: at least two, same length, finite, times strictly increasing.
    pub fn new(times: Vec<f64>, forces: Vec<f64>) -> Result<Self> {
        if times.len() != forces.len() {
            return Err(PivotError::BadInput {
                what: "tabulated series: times and forces differ in length",
            });
        }
        if times.len() < 2 {
            return Err(PivotError::BadInput {
                what: "tabulated series: at least two samples are needed",
            });
        }
        for (i, (&t, &f)) in times.iter().zip(&forces).enumerate() {
            if !t.is_finite() {
                return Err(PivotError::BadSeries {
                    index: i,
                    what: "time is not finite",
                });
            }
            if !f.is_finite() {
                return Err(PivotError::BadSeries {
                    index: i,
                    what: "force is not finite",
                });
            }
            if i > 0 && t <= times[i - 1] {
                return Err(PivotError::BadSeries {
                    index: i,
                    what: "times are not strictly increasing",
                });
            }
        }
        Ok(Self { times, forces })
    }

    /// Sample times (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Sample forces (N).
    pub fn forces(&self) -> &[f64] {
        &self.forces
    }

    /// Linear interpolation; zero before the first and after the last sample.
    pub fn at(&self, t: f64) -> f64 {
        let n = self.times.len();
        if t < self.times[0] || t > self.times[n - 1] {
            return 0.0;
        }
        let i = self.times.partition_point(|&x| x <= t).clamp(1, n - 1);
        let (t0, t1) = (self.times[i - 1], self.times[i]);
        let s = (t - t0) / (t1 - t0);
        self.forces[i - 1] + s * (self.forces[i] - self.forces[i - 1])
    }
}

/// The shape of a pulse of given amplitude and duration starting at t = 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Shape {
    /// Constant amplitude over the duration (the paper's pulses).
    #[default]
    Rectangular,
    /// amplitude · sin(π t / T).
    HalfSine,
    /// Linear rise to the amplitude at `peak_at`·T, linear fall to zero at T.
    Triangular {
        /// Where the peak sits, as a fraction of the duration in [0, 1].
        peak_at: f64,
    },
}

/// A force history F(t) along the flow direction (N).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Forcing {
    /// A pulse of a standard shape.
    Pulse {
        /// Shape.
        shape: Shape,
        /// Peak (or constant) force (N), ≥ 0.
        amplitude: f64,
        /// Duration T (s), > 0.
        duration: f64,
    },
    /// A tabulated record.
    Tabulated(Series),
}

impl Forcing {
    /// A checked pulse.
    pub fn pulse(shape: Shape, amplitude: f64, duration: f64) -> Result<Self> {
        non_negative("amplitude", amplitude)?;
        positive("duration", duration)?;
        if let Shape::Triangular { peak_at } = shape {
            if !(0.0..=1.0).contains(&peak_at) {
                return Err(PivotError::OutOfRange {
                    parameter: "peak_at",
                    value: peak_at,
                    valid: "in [0, 1]",
                });
            }
        }
        Ok(Self::Pulse {
            shape,
            amplitude,
            duration,
        })
    }

    /// A rectangular pulse.
    pub fn rectangular(force: f64, duration: f64) -> Result<Self> {
        Self::pulse(Shape::Rectangular, force, duration)
    }

    /// Force at time t (N).
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        self.on_piece(t, t)
    }

    /// The force at t on the smooth piece of the record that contains `inside` (a time strictly
    /// between two breakpoints): the one-sided value at a breakpoint, so that a step ending or
    /// starting on a jump sees the force of its own piece only.
    #[inline]
    pub fn on_piece(&self, t: f64, inside: f64) -> f64 {
        match self {
            Self::Pulse {
                shape,
                amplitude,
                duration,
            } => {
                if inside < 0.0 || inside > *duration {
                    return 0.0;
                }
                let s = t / duration;
                amplitude
                    * match shape {
                        Shape::Rectangular => 1.0,
                        Shape::HalfSine => (std::f64::consts::PI * s).sin(),
                        Shape::Triangular { peak_at } => {
                            if inside <= peak_at * duration {
                                if *peak_at > 0.0 { s / peak_at } else { 1.0 }
                            } else if *peak_at < 1.0 {
                                (1.0 - s) / (1.0 - peak_at)
                            } else {
                                1.0
                            }
                        }
                    }
            }
            Self::Tabulated(series) => {
                let n = series.times.len();
                if inside < series.times[0] || inside > series.times[n - 1] {
                    return 0.0;
                }
                let i = series
                    .times
                    .partition_point(|&x| x <= inside)
                    .clamp(1, n - 1);
                let (t0, t1) = (series.times[i - 1], series.times[i]);
                let s = (t - t0) / (t1 - t0);
                series.forces[i - 1] + s * (series.forces[i] - series.forces[i - 1])
            }
        }
    }

    /// Mean force over [a, b] (N): the integral of the record, split at its breakpoints and
    /// taken piece by piece with 3-point Gauss–Legendre (exact for the linear pieces of
    /// rectangular, triangular and tabulated records; error ~((b − a)/T)⁶ for a half-sine),
    /// over b − a. An engine that kicks with this instead of a point value delivers the exact
    /// impulse of a pulse whatever the step, so thresholds do not jump in steps of dt.
    pub fn mean_over(&self, a: f64, b: f64) -> f64 {
        if b.partial_cmp(&a) != Some(std::cmp::Ordering::Greater) {
            return self.at(a);
        }
        if let Self::Pulse {
            shape: Shape::Rectangular,
            amplitude,
            duration,
        } = *self
        {
            // Within one piece of a rectangular pulse (no cut inside, as the general form
            // below finds none): its one quadrature, operation for operation, without the
            // loop over the cuts and the three evaluations of the piece, which cost a DEM
            // step about a hundred instructions (`crates/dem/examples/lane_steps.rs`).
            let mid = 0.5 * (a + b);
            let clear = |cut: f64| !(cut > a && cut < b);
            if clear(0.0) && clear(duration) && !(mid < 0.0 || mid > duration) {
                let half = 0.5 * (b - a);
                let f = amplitude * 1.0;
                let total = 0.0 + half * (5.0 / 9.0 * f + 8.0 / 9.0 * f + 5.0 / 9.0 * f);
                return total / (b - a);
            }
        }
        self.mean_over_pieces(a, b)
    }

    /// [`Forcing::mean_over`] piece by piece, for b > a: each piece between the cuts by
    /// three-point Gauss–Legendre.
    fn mean_over_pieces(&self, a: f64, b: f64) -> f64 {
        let mut total = 0.0;
        let mut lo = a;
        let mut piece = |lo: f64, hi: f64| {
            if hi <= lo {
                return;
            }
            let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            let x = half * (0.6f64).sqrt();
            let inside = mid;
            total += half
                * (5.0 / 9.0 * self.on_piece(mid - x, inside)
                    + 8.0 / 9.0 * self.on_piece(mid, inside)
                    + 5.0 / 9.0 * self.on_piece(mid + x, inside));
        };
        match self {
            Self::Pulse {
                shape, duration, ..
            } => {
                let peak = match shape {
                    Shape::Triangular { peak_at } => peak_at * duration,
                    _ => 0.0,
                };
                for cut in [0.0, peak, *duration] {
                    if cut > lo && cut < b {
                        piece(lo, cut);
                        lo = cut;
                    }
                }
            }
            Self::Tabulated(series) => {
                let first = series.times.partition_point(|&x| x <= a);
                for &cut in &series.times[first..] {
                    if cut >= b {
                        break;
                    }
                    piece(lo, cut);
                    lo = cut;
                }
            }
        }
        piece(lo, b);
        total / (b - a)
    }

    /// The mean force over [a, b] as [`Forcing::mean_over`] gives it, for a caller whose
    /// intervals move forward in time (an engine's steps): `hint`, kept by the caller from one
    /// call to the next, is where the last interval's samples were, so a tabulated record's
    /// samples are found by a step or two forward instead of a bisection, and its pieces —
    /// linear — are integrated by the trapezoid rule, exactly. A long record then costs a step
    /// what a pulse does. Any `hint` gives the right answer (a stale one costs a bisection).
    #[inline]
    pub fn mean_over_hinted(&self, a: f64, b: f64, hint: &mut usize) -> f64 {
        let Self::Tabulated(series) = self else {
            return self.mean_over(a, b);
        };
        if b.partial_cmp(&a) != Some(std::cmp::Ordering::Greater) {
            return self.at(a);
        }
        let (times, forces) = (&series.times, &series.forces);
        let n = times.len();
        // The first sample after a.
        let mut j = (*hint).min(n);
        if j > 0 && times[j - 1] > a {
            j = times.partition_point(|&x| x <= a);
        } else {
            let mut walked = 0;
            while j < n && times[j] <= a {
                j += 1;
                walked += 1;
                if walked == 8 {
                    j += times[j..].partition_point(|&x| x <= a);
                    break;
                }
            }
        }
        *hint = j;
        let value = |k: usize, t: f64| {
            let (t0, t1) = (times[k - 1], times[k]);
            forces[k - 1] + (t - t0) / (t1 - t0) * (forces[k] - forces[k - 1])
        };
        let (mut total, mut lo) = (0.0, a);
        while lo < b {
            let hi = if j < n { times[j].min(b) } else { b };
            // Before the first sample and after the last the record is zero.
            if j > 0 && j < n {
                total += 0.5 * (hi - lo) * (value(j, lo) + value(j, hi));
            }
            lo = hi;
            j += 1;
        }
        total / (b - a)
    }

    /// When the force is last non-zero (s).
    pub fn end(&self) -> f64 {
        match self {
            Self::Pulse { duration, .. } => *duration,
            Self::Tabulated(series) => *series.times.last().unwrap_or(&0.0),
        }
    }

    /// Times where the force or its slope jumps: steps must end there to keep their order.
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Self::Pulse {
                shape, duration, ..
            } => match shape {
                Shape::Triangular { peak_at } if *peak_at > 0.0 && *peak_at < 1.0 => {
                    vec![0.0, peak_at * duration, *duration]
                }
                _ => vec![0.0, *duration],
            },
            Self::Tabulated(series) => {
                let mut b = series.times.clone();
                if b[0] > 0.0 {
                    b.insert(0, 0.0);
                }
                b.retain(|&t| t >= 0.0);
                b
            }
        }
    }

    /// The breakpoints strictly between `a` and `b` (s), in order: those of
    /// [`Forcing::breakpoints`], found by bisection in a tabulated record, so that a long record
    /// cut into many spans costs each span only its own samples.
    pub fn breakpoints_between(&self, a: f64, b: f64) -> Vec<f64> {
        match self {
            Self::Tabulated(series) => {
                let t = &series.times;
                let lo = t.partition_point(|&x| x <= a);
                let hi = t.partition_point(|&x| x < b);
                let mut out = Vec::with_capacity(hi.saturating_sub(lo) + 1);
                if t[0] > 0.0 && a < 0.0 && b > 0.0 {
                    out.push(0.0);
                }
                out.extend(t[lo..hi.max(lo)].iter().copied().filter(|&x| x >= 0.0));
                out
            }
            Self::Pulse { .. } => self
                .breakpoints()
                .into_iter()
                .filter(|&x| x > a && x < b)
                .collect(),
        }
    }

    /// Largest force of the record (N).
    pub fn peak(&self) -> f64 {
        match self {
            Self::Pulse { amplitude, .. } => *amplitude,
            Self::Tabulated(series) => series.forces.iter().fold(0.0_f64, |m, &f| m.max(f)),
        }
    }
}

#[cfg(test)]
mod mean_tests {
    use super::*;

    /// The rectangular pulse's shortcut gives the general form's bits, on intervals inside,
    /// across either edge, straddling the pulse, outside it, and at the edges' neighbours.
    #[test]
    fn the_rectangular_shortcut_is_the_general_form_to_the_bit() {
        let mut x = 0x9e37_79b9_7f4a_7c15_u64;
        let mut u = move || {
            // SplitMix64, in [0, 1).
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            (z ^ (z >> 31)) as f64 / 2f64.powi(64)
        };
        let f = Forcing::rectangular(0.0371, 2.9e-3).unwrap();
        let d = f.end();
        let mut shortcut = 0;
        for k in 0..200_000 {
            let a = match k % 4 {
                0 => (u() * 1.4 - 0.2) * d,
                1 => d * (1.0 + (u() - 0.5) * 1e-12),
                2 => (u() - 0.5) * 1e-12 * d,
                _ => d - 2e-7 * u(),
            };
            let b = a + [2e-7, 1e-7 * u(), 3e-4 * u(), 1e-15][k % 4];
            if b > a {
                let (m, g) = (f.mean_over(a, b), f.mean_over_pieces(a, b));
                assert_eq!(
                    m.to_bits(),
                    g.to_bits(),
                    "[{a:e}, {b:e}]: {m:e} against {g:e}"
                );
                shortcut += usize::from(a > 0.0 && b < d);
            }
        }
        assert!(shortcut > 10_000);
    }

    /// The hinted mean is the quadrature's, to rounding, on intervals inside a piece, across
    /// samples, before, over and after the record, with fresh, carried and stale hints.
    #[test]
    fn the_hinted_mean_is_the_mean() {
        let times: Vec<f64> = (0..200)
            .map(|k| 0.5 + k as f64 * 1e-2 + 1e-4 * (k % 7) as f64)
            .collect();
        let forces: Vec<f64> = (0..200).map(|k| ((k as f64) * 0.37).sin() + 1.5).collect();
        let f = Forcing::Tabulated(Series::new(times, forces).unwrap());
        let mut hint = 0;
        let mut a = 0.0;
        while a < 3.0 {
            for width in [1e-5, 3e-3, 2.5e-2] {
                let (m, h) = (
                    f.mean_over(a, a + width),
                    f.mean_over_hinted(a, a + width, &mut hint),
                );
                assert!(
                    (m - h).abs() <= 1e-13 * m.abs().max(1.0),
                    "[{a}, +{width}]: {m} vs {h}"
                );
                let mut stale = 150;
                let s = f.mean_over_hinted(a, a + width, &mut stale);
                assert!((m - s).abs() <= 1e-13 * m.abs().max(1.0));
            }
            a += 7.3e-4;
        }
        let p = Forcing::rectangular(2.0, 1e-3).unwrap();
        assert_eq!(
            p.mean_over_hinted(0.0, 5e-4, &mut hint),
            p.mean_over(0.0, 5e-4)
        );
    }

    /// Summed over steps that straddle the pulse's ends, the step means give the exact impulse:
    /// rounding only for the linear records, (dt/T)⁶ for the half-sine.
    #[test]
    fn step_means_add_up_to_the_exact_impulse() {
        let (f, t) = (2.5, 1e-3);
        let dt = 3.7e-5;
        let cases = [
            (Forcing::rectangular(f, t).unwrap(), f * t, 1e-12),
            (
                Forcing::pulse(Shape::HalfSine, f, t).unwrap(),
                2.0 * f * t / std::f64::consts::PI,
                1e-9,
            ),
            (
                Forcing::pulse(Shape::Triangular { peak_at: 0.3 }, f, t).unwrap(),
                0.5 * f * t,
                1e-12,
            ),
            (
                Forcing::Tabulated(
                    Series::new(vec![1e-4, 4e-4, 9e-4], vec![1.0, 3.0, 0.5]).unwrap(),
                ),
                0.5 * (1.0 + 3.0) * 3e-4 + 0.5 * (3.0 + 0.5) * 5e-4,
                1e-12,
            ),
        ];
        for (forcing, exact, tol) in cases {
            let mut sum = 0.0;
            let mut a = -0.5 * dt;
            while a < 2e-3 {
                sum += forcing.mean_over(a, a + dt) * dt;
                a += dt;
            }
            assert!(
                (sum / exact - 1.0).abs() < tol,
                "{forcing:?}: {sum} vs {exact}"
            );
        }
    }
}
