//! Normalised values at the edge, in one place: forces over the grain's weight W, durations over
//! the free-fall time t_ff = √(2 d/g) (the paper's Figs. 9–11), impulses over W t_ff. Studies
//! take their inputs normalised, compute in SI (N, s) and write rows normalised again; every
//! conversion goes through [`Units`].

use entrain_pivot::{Pivot, Shape};

/// The scales of one pocket.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Units {
    /// The grain's weight W (N).
    pub weight: f64,
    /// The free-fall time over one diameter, t_ff = √(2 d/g) (s).
    pub t_ff: f64,
    /// m g d (J), the scale of the energies in Fig. 11.
    pub energy: f64,
}

impl Units {
    /// The scales of a pocket.
    pub fn of(pivot: &Pivot) -> Self {
        Self {
            weight: pivot.weight,
            t_ff: pivot.free_fall_time(),
            energy: pivot.mass * pivot.gravity * pivot.diameter,
        }
    }

    /// F (N) from F/W.
    #[inline]
    pub fn force(&self, f_over_w: f64) -> f64 {
        f_over_w * self.weight
    }

    /// T (s) from T/t_ff.
    #[inline]
    pub fn duration(&self, t_norm: f64) -> f64 {
        t_norm * self.t_ff
    }

    /// F/W from F (N).
    #[inline]
    pub fn f_over_w(&self, force: f64) -> f64 {
        force / self.weight
    }

    /// T/t_ff from T (s).
    #[inline]
    pub fn t_norm(&self, duration: f64) -> f64 {
        duration / self.t_ff
    }
}

/// The impulse of a pulse over its peak force times its duration: ∫F dt / (F_peak T) — 1 for
/// the paper's rectangular pulses, 2/π for a half sine, ½ for a triangle.
pub fn impulse_fraction(shape: Shape) -> f64 {
    match shape {
        Shape::Rectangular => 1.0,
        Shape::HalfSine => std::f64::consts::FRAC_2_PI,
        Shape::Triangular { .. } => 0.5,
    }
}

/// The normalised impulse I_norm = ∫F dt / (W t_ff) of a pulse of peak F/W and duration T/t_ff.
#[inline]
pub fn impulse_norm(shape: Shape, f_over_w: f64, t_norm: f64) -> f64 {
    f_over_w * t_norm * impulse_fraction(shape)
}

/// One pulse in SI: its shape, peak force (N) and duration (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulse {
    /// Shape.
    pub shape: Shape,
    /// Peak (or constant) force (N).
    pub force: f64,
    /// Duration (s).
    pub duration: f64,
}

impl Pulse {
    /// Its impulse ∫F dt (N s).
    pub fn impulse(&self) -> f64 {
        self.force * self.duration * impulse_fraction(self.shape)
    }

    /// The force history the models take.
    pub fn forcing(&self) -> Result<entrain_pivot::Forcing, entrain_pivot::PivotError> {
        entrain_pivot::Forcing::pulse(self.shape, self.force, self.duration)
    }
}
