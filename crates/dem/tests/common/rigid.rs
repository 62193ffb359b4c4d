//! An independent rigid-body reference for the pocket: a sphere rolling over two fixed spheres
//! with Coulomb friction enforced exactly at both contacts, sticking or slipping
//! (docs/dem.md, "A rigid reference with slip", has the derivation). It shares nothing with
//! the engine or the rolling model but the pocket's geometry.
//!
//! The grain's centre P stays on the circle of radius R about the axis B1B2 while it touches
//! both supports: one angle θ (`atan2` of its height and its distance upstream of the axis, as
//! `Watch::theta`), and a spin ω about the axis. By symmetry the two normal forces are equal,
//! their sum N, and the contact points slip only along e_θ, at u = R θ' − L ω (L: the centre's
//! distance to the line through the contact points). With f the sum of the friction forces
//! along e_θ and Q, P the components of the push and the weight along e_θ and e_r:
//!
//!   m R θ'' = Q + f,   I ω' = −L f,   N c = −P − m R θ'²   (c = R/(r1 + r2)).
//!
//! Sticking (u = 0, ω = R θ'/L) needs f = −(I R/L²) θ'', so θ'' = Q/((m + I/L²) R), and holds
//! while |f| ≤ μ N; slipping, f = −μ N sign(u).

use entrain_pivot::Pivot;
use glam::DVec3;

/// The sphere on its two supports.
pub struct Rigid {
    mass: f64,
    inertia: f64,
    radius: f64,
    arm: f64,
    cosine: f64,
    mu: f64,
    /// Upstream and up in the plane of the motion (θ = atan2 of the components along them).
    ex: DVec3,
    ey: DVec3,
    flow: DVec3,
    gravity: DVec3,
    theta0: f64,
    crest: f64,
    /// A time scale of the rolling, √(R/g) (s).
    scale: f64,
}

/// The state: θ (rad), θ' (rad/s), ω (rad/s, positive in the sense of rolling downstream).
#[derive(Debug, Clone, Copy)]
struct State {
    theta: f64,
    rate: f64,
    spin: f64,
}

/// How the contacts move.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Stick,
    /// Slipping with u of this sign (+1: the contacts slide downstream).
    Slip(f64),
}

/// What one push did.
#[derive(Debug, Clone, Copy)]
pub struct Push {
    /// Whether the centre reached the crest.
    pub crossed: bool,
    /// Time spent slipping (s).
    pub slipping: f64,
    /// The smallest sum of normal forces met over N at rest (supports kept under 0 mean lost).
    pub least_support: f64,
}

impl Rigid {
    /// The pocket of `pivot` with friction μ, pushed along `flow`.
    pub fn new(pivot: &Pivot, flow: DVec3, mu: f64) -> Self {
        let r1 = 0.5 * pivot.diameter;
        Self {
            mass: pivot.mass,
            inertia: 0.4 * pivot.mass * r1 * r1,
            radius: pivot.path_radius,
            arm: pivot.contact_axis_distance,
            cosine: pivot.contact_cosine,
            mu,
            ex: -pivot.downstream,
            ey: pivot.up,
            flow: flow.normalize(),
            gravity: -pivot.gravity * pivot.up,
            theta0: pivot.theta0,
            crest: pivot.theta_crest,
            scale: (pivot.path_radius / pivot.gravity).sqrt(),
        }
    }

    /// Q and P: the push `force` (N) along the flow and the weight, along e_θ and e_r.
    fn loads(&self, theta: f64, force: f64) -> (f64, f64) {
        let (s, c) = theta.sin_cos();
        let er = c * self.ex + s * self.ey;
        let et = -s * self.ex + c * self.ey;
        let total = force * self.flow + self.mass * self.gravity;
        (total.dot(et), total.dot(er))
    }

    /// The sum of the normal forces (N).
    fn support(&self, st: &State, force: f64) -> f64 {
        let (_, p) = self.loads(st.theta, force);
        (-p - self.mass * self.radius * st.rate * st.rate) / self.cosine
    }

    /// θ'' sticking, and the friction it needs.
    fn stick(&self, st: &State, force: f64) -> (f64, f64) {
        let (q, _) = self.loads(st.theta, force);
        let modified = self.mass + self.inertia / (self.arm * self.arm);
        let accel = q / (modified * self.radius);
        (
            accel,
            -self.inertia * self.radius / (self.arm * self.arm) * accel,
        )
    }

    /// The rates of the state in a mode.
    fn rates(&self, st: &State, force: f64, mode: Mode) -> State {
        match mode {
            Mode::Stick => {
                let (accel, _) = self.stick(st, force);
                State {
                    theta: st.rate,
                    rate: accel,
                    spin: self.radius / self.arm * accel,
                }
            }
            Mode::Slip(sign) => {
                let (q, _) = self.loads(st.theta, force);
                let f = -self.mu * self.support(st, force).max(0.0) * sign;
                State {
                    theta: st.rate,
                    rate: (q + f) / (self.mass * self.radius),
                    spin: -self.arm * f / self.inertia,
                }
            }
        }
    }

    /// One classical Runge–Kutta step of `h` in a mode.
    fn rk4(&self, st: &State, force: f64, mode: Mode, h: f64) -> State {
        let add = |a: &State, k: &State, s: f64| State {
            theta: a.theta + s * k.theta,
            rate: a.rate + s * k.rate,
            spin: a.spin + s * k.spin,
        };
        let k1 = self.rates(st, force, mode);
        let k2 = self.rates(&add(st, &k1, 0.5 * h), force, mode);
        let k3 = self.rates(&add(st, &k2, 0.5 * h), force, mode);
        let k4 = self.rates(&add(st, &k3, h), force, mode);
        State {
            theta: st.theta + h / 6.0 * (k1.theta + 2.0 * k2.theta + 2.0 * k3.theta + k4.theta),
            rate: st.rate + h / 6.0 * (k1.rate + 2.0 * k2.rate + 2.0 * k3.rate + k4.rate),
            spin: st.spin + h / 6.0 * (k1.spin + 2.0 * k2.spin + 2.0 * k3.spin + k4.spin),
        }
    }

    /// The slip velocity of the contacts (m/s).
    fn slip(&self, st: &State) -> f64 {
        self.radius * st.rate - self.arm * st.spin
    }

    /// Whether the contacts can stick here: the friction sticking needs is within μ N.
    fn can_stick(&self, st: &State, force: f64) -> bool {
        let (_, f) = self.stick(st, force);
        f.abs() <= self.mu * self.support(st, force)
    }

    /// The mode the contacts take from a state where they do not slip (u = 0): stick if the
    /// cone allows, else slip against the friction sticking would need.
    fn start_mode(&self, st: &State, force: f64) -> Mode {
        if self.can_stick(st, force) {
            Mode::Stick
        } else {
            let (_, f) = self.stick(st, force);
            Mode::Slip(-f.signum())
        }
    }

    /// Where in a step of `h` from `st` a condition first holds, by bisection on the step's
    /// length (the state is smooth within a mode): the length.
    fn locate(
        &self,
        st: &State,
        force: f64,
        mode: Mode,
        h: f64,
        holds: impl Fn(&State) -> bool,
    ) -> f64 {
        let (mut a, mut b) = (0.0, h);
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if holds(&self.rk4(st, force, mode, m)) {
                b = m
            } else {
                a = m
            }
        }
        b
    }

    /// A rectangular push of `force` (N) for `duration` (s) from rest, followed until the centre
    /// reaches the crest or turns back.
    pub fn push(&self, force: f64, duration: f64) -> Push {
        let mut st = State {
            theta: self.theta0,
            rate: 0.0,
            spin: 0.0,
        };
        let rest = self.support(&st, 0.0);
        let mut least: f64 = f64::INFINITY;
        let mut t = 0.0;
        let mut slipping = 0.0;
        let mut mode = self.start_mode(&st, force);
        let mut pushing = true;
        // Steps: 1/2000 of the rolling's time scale, and at least 200 in the pulse.
        let base = (self.scale / 2000.0).min(duration / 200.0);
        loop {
            let f = if pushing { force } else { 0.0 };
            let (mut h, mut ends) = (base, false);
            if pushing && t + h >= duration {
                (h, ends) = (duration - t, true);
            }
            let mut next = self.rk4(&st, f, mode, h);
            // Switches within the step: slip stops (u crosses 0), sticking needs too much.
            match mode {
                Mode::Slip(sign) if self.slip(&next) * sign <= 0.0 => {
                    let at = self.locate(&st, f, mode, h, |s| self.slip(s) * sign <= 0.0);
                    next = self.rk4(&st, f, mode, at);
                    ends &= at == h;
                    (h, slipping) = (at, slipping + at);
                    // Exactly where u = 0: roll with the spin the rate gives, then choose.
                    next.spin = self.radius / self.arm * next.rate;
                    mode = self.start_mode(&next, f);
                }
                Mode::Stick if !self.can_stick(&next, f) => {
                    let at = self.locate(&st, f, mode, h, |s| !self.can_stick(s, f));
                    next = self.rk4(&st, f, mode, at);
                    ends &= at == h;
                    h = at;
                    mode = self.start_mode(&next, f);
                }
                Mode::Slip(_) => slipping += h,
                Mode::Stick => {}
            }
            t += h;
            st = next;
            if ends {
                // The pulse is over: the force drops, and sticking may no longer hold.
                (pushing, t) = (false, duration);
                if mode == Mode::Stick {
                    mode = self.start_mode(&st, 0.0);
                }
            }
            least = least.min(self.support(&st, if pushing { force } else { 0.0 }) / rest);
            if st.theta >= self.crest {
                return Push {
                    crossed: true,
                    slipping,
                    least_support: least,
                };
            }
            if !pushing && st.rate <= 0.0 {
                return Push {
                    crossed: false,
                    slipping,
                    least_support: least,
                };
            }
        }
    }

    /// The shortest rectangular push of `force` (N) that carries the centre over the crest,
    /// bisected on [lo, hi] (s) to `tol` relative.
    pub fn critical_duration(&self, force: f64, lo: f64, hi: f64, tol: f64) -> f64 {
        let (mut lo, mut hi) = (lo, hi);
        assert!(!self.push(force, lo).crossed && self.push(force, hi).crossed);
        while hi / lo - 1.0 > tol {
            let mid = (lo * hi).sqrt();
            if self.push(force, mid).crossed {
                hi = mid
            } else {
                lo = mid
            }
        }
        (lo * hi).sqrt()
    }
}
