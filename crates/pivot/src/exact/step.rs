//! The time stepping of the exact model: one RK4 or Dormand–Prince step of the rolling equation,
//! the step-size control, and the cubic Hermite interpolant that places events inside a step.

use std::convert::Infallible;

use entrain_base::search::{Bisection, bisect, golden_max};

use super::Integrator;
use crate::error::{Result, positive};
use crate::forcing::Forcing;
use crate::geometry::Pivot;

/// The rolling equation of one run, for the steppers.
struct Model<'a> {
    pivot: &'a Pivot,
    forcing: &'a Forcing,
    /// A lift (N, against gravity), when there is one.
    lift: Option<&'a Forcing>,
    inv_inertia: f64,
    /// A time inside the current smooth piece of the forcing (steps never cross a breakpoint).
    piece: f64,
}

impl Model<'_> {
    /// (θ', θ''), with the pocket holding the grain at θ0 while the net force pushes it back.
    #[inline]
    fn rhs(&self, t: f64, theta: f64, rate: f64) -> (f64, f64) {
        let force = self.forcing.on_piece(t, self.piece);
        let net = match self.lift {
            None => self.pivot.tangential_force(force, theta),
            Some(lift) => self
                .pivot
                .tangential_load(force, lift.on_piece(t, self.piece), theta),
        };
        let accel = net * self.inv_inertia;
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

/// The steps of one run: fixed for RK4, error-controlled for Dormand–Prince.
pub(super) struct Stepper<'a> {
    model: Model<'a>,
    /// (rtol, atol) of the error control; `None` for fixed RK4 steps.
    tolerance: Option<(f64, f64)>,
    /// √(m_mod R / (F_peak + W)) (s): θ' times it is comparable with θ in the error test.
    scale: f64,
    /// The next step to try (s).
    h: f64,
}

impl<'a> Stepper<'a> {
    /// The stepper of `integrator` for a pocket and a forcing; refuses a tolerance or a step
    /// count that is not finite and > 0.
    pub(super) fn new(
        pivot: &'a Pivot,
        forcing: &'a Forcing,
        lift: Option<&'a Forcing>,
        integrator: Integrator,
    ) -> Result<Self> {
        let scale = time_scale(pivot, forcing.peak());
        let (h, tolerance) = match integrator {
            Integrator::Rk4 { steps_per_scale } => {
                (scale / positive("steps_per_scale", steps_per_scale)?, None)
            }
            Integrator::Dopri5 { rtol, atol } => (
                scale * 0.05,
                Some((positive("rtol", rtol)?, positive("atol", atol)?)),
            ),
        };
        let model = Model {
            pivot,
            forcing,
            lift,
            inv_inertia: 1.0 / (pivot.modified_mass * pivot.path_radius),
            piece: 0.0,
        };
        Ok(Self {
            model,
            tolerance,
            scale,
            h,
        })
    }

    /// Steps from now on lie in the smooth piece of the forcing that contains `t`: the forcing is
    /// evaluated on that piece even at its ends, so a step never sees the jump of the next one.
    pub(super) fn enter_piece(&mut self, t: f64) {
        self.model.piece = t;
    }

    /// One step from (t, y) towards `stop`, never past it: its length and the new (θ, θ'), or
    /// `None` when the error control rejects it (the next try is then shorter).
    pub(super) fn step(&mut self, t: f64, y: (f64, f64), stop: f64) -> (f64, Option<(f64, f64)>) {
        let step = self.h.min(stop - t);
        let Some((rtol, atol)) = self.tolerance else {
            return (step, Some(self.model.rk4(t, y, step)));
        };
        let (y5, e) = self.model.dopri(t, y, step);
        let sc0 = atol + rtol * y.0.abs().max(y5.0.abs());
        let sc1 = atol / self.scale + rtol * y.1.abs().max(y5.1.abs());
        let err = (e.0 / sc0).abs().max((e.1 / sc1).abs());
        let factor = if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        };
        self.h = step * factor;
        (step, (err <= 1.0).then_some(y5))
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
pub(super) fn hermite_crossing(
    t0: f64,
    h: f64,
    y0: (f64, f64),
    y1: (f64, f64),
    target: f64,
) -> f64 {
    let rising = y1.0 >= y0.0;
    let before = |s: f64| Ok::<_, Infallible>((hermite(h, y0, y1, s) < target) == rising);
    let Ok((lo, hi)) = bisect(0.0, 1.0, &Bisection::halvings(60), before);
    t0 + 0.5 * (lo + hi) * h
}

/// Largest θ of a step where θ' changes sign from + to −: the Hermite cubic's maximum by 80
/// golden-section steps, never below either end.
pub(super) fn hermite_max(h: f64, y0: (f64, f64), y1: (f64, f64)) -> f64 {
    let at = |s: f64| hermite(h, y0, y1, s);
    let (a, b) = golden_max(at, 0.0, 1.0, 80);
    at(0.5 * (a + b)).max(y0.0).max(y1.0)
}
