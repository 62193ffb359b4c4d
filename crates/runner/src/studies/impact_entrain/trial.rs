//! One impact on the settled grain: where the impactor starts so that it arrives with the stated
//! velocity ([`Approach`]), the contact integrated step by step (the impulse on the grain, the
//! impactor's momentum budget), then the grain followed until its level is decided.

use entrain_contact::ContactLaw;
use entrain_dem::{Goal, Partner, Recorders, RunControl, Stop, TimeStep};
use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::RunnerError;
use crate::dem::DemScene;
use crate::level::Level;

/// Where the impactor's path is aimed, in the vertical plane along the flow through the grain's
/// centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Aim {
    /// At the grain's centre: a head-on impact along the path.
    Centre,
    /// The path passes this fraction of the contact distance r₀ + r₁ above the grain's centre
    /// (the impact parameter over r₀ + r₁, in (−1, 1); 0 is `Centre`, positive hits the upper
    /// face, more glancing).
    Offset(f64),
    /// At the bed just upstream: the impactor's path reaches the height where its lowest point
    /// is level with the top of the pocket's supports this many grain diameters upstream of the
    /// grain's centre (in (0, 10]); what it does after hitting the bed is the DEM's.
    Bed(f64),
}

/// The impactor's start, chosen so that under gravity it passes the aim point with the stated
/// velocity (its path before is the exact parabola back from there, which velocity Verlet
/// integrates exactly).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    /// Centre at the start (m).
    pub start: DVec3,
    /// Velocity at the start (m/s).
    pub start_velocity: DVec3,
    /// The aim point the centre passes with the stated velocity (m).
    pub touch: DVec3,
    /// The stated velocity there (m/s).
    pub velocity: DVec3,
    /// Flight time from the start to the aim point (s).
    pub flight: f64,
}

/// The geometry of one impact: the grain (centre, radius), the impactor's radius, the flow,
/// gravity and the top of the pocket's supports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// The grain's centre (m).
    pub grain: DVec3,
    /// The grain's radius r₀ (m).
    pub r0: f64,
    /// The impactor's radius r₁ (m).
    pub r1: f64,
    /// Horizontal unit flow direction.
    pub flow: DVec3,
    /// Gravity (m/s², along −z).
    pub gravity: f64,
    /// Height of the highest point of the pocket's supports (m).
    pub bed_top: f64,
    /// A point on the grain's pivot axis (m), and the axis (unit): the moments of the contact
    /// force are taken about it.
    pub pivot: (DVec3, DVec3),
}

/// How far back along its path the impactor starts, over r₁: short, so that gravity bends the
/// path little and the run spends few steps in flight, long enough that the start is clear.
const START_BACK: f64 = 0.1;

impl Geometry {
    /// The path's unit direction at `angle` (rad) below the horizontal, along the flow.
    pub fn direction(&self, angle: f64) -> DVec3 {
        angle.cos() * self.flow - angle.sin() * DVec3::Z
    }

    /// The aim point of `aim` at `angle` (rad), and how far back along the path the start is (m).
    fn aim_point(&self, aim: Aim, angle: f64) -> (DVec3, f64) {
        let u = self.direction(angle);
        let reach = self.r0 + self.r1;
        match aim {
            Aim::Centre | Aim::Offset(_) => {
                let h = if let Aim::Offset(h) = aim { h } else { 0.0 };
                // Up and normal to the path, in the flow's vertical plane.
                let n = angle.sin() * self.flow + angle.cos() * DVec3::Z;
                let b = h * reach;
                let along = (reach * reach - b * b).max(0.0).sqrt();
                (self.grain + b * n - along * u, START_BACK * self.r1)
            }
            Aim::Bed(x) => {
                let mut p = self.grain - x * 2.0 * self.r0 * self.flow;
                p.z = self.bed_top + self.r1;
                // Back until the centre is 0.1 r₁ above the height where it touches the top.
                (p, START_BACK * self.r1 / angle.sin().max(1e-3))
            }
        }
    }

    /// Where the impactor starts so that it passes the aim point at `speed` (m/s) and `angle`
    /// (rad): x_s = x_a − v τ + ½ g τ², u = v − g τ with τ the flight over the straight distance.
    pub fn approach(&self, aim: Aim, angle: f64, speed: f64) -> Approach {
        let (touch, back) = self.aim_point(aim, angle);
        let velocity = speed * self.direction(angle);
        let flight = back / speed;
        let g = DVec3::new(0.0, 0.0, -self.gravity);
        Approach {
            start: touch - velocity * flight + 0.5 * g * flight * flight,
            start_velocity: velocity - g * flight,
            touch,
            velocity,
            flight,
        }
    }

    /// Why the impactor cannot take its path at `angle` (rad), if it cannot: it would start
    /// overlapping a bed sphere or the grain, or (aimed at the grain) meet the bed on its
    /// straight path first, or (aimed at the bed) meet the grain first. `bed` lists the fixed
    /// spheres as (centre, radius).
    pub fn obstruction(&self, aim: Aim, angle: f64, bed: &[(DVec3, f64)]) -> Option<String> {
        let (touch, back) = self.aim_point(aim, angle);
        let start = touch - back * self.direction(angle);
        // A hair of slack so that a path that only grazes counts as clear.
        let slack = 1e-9 * self.r1;
        if bed
            .iter()
            .any(|&(c, r)| (start - c).length() < r + self.r1 - slack)
        {
            return Some("the impactor would start inside the bed".into());
        }
        let to_grain = segment_distance(start, touch, self.grain);
        match aim {
            Aim::Bed(_) if to_grain < self.r0 + self.r1 - slack => {
                Some("the path meets the grain before the bed: aim further upstream".into())
            }
            Aim::Bed(_) => None,
            _ if bed
                .iter()
                .any(|&(c, r)| segment_distance(start, touch, c) < r + self.r1 - slack) =>
            {
                Some(
                    "the impactor would hit the bed before the grain: aim higher or steeper".into(),
                )
            }
            _ => None,
        }
    }
}

/// Distance from `p` to the segment from `a` to `b` (m).
fn segment_distance(a: DVec3, b: DVec3, p: DVec3) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
    (a + t * ab - p).length()
}

/// The impactor of a study: its size and material, its path, and the step policy to resolve
/// once it is in the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impactor {
    /// Radius r₁ (m).
    pub radius: f64,
    /// Density (kg/m³).
    pub density: f64,
    /// The aim.
    pub aim: Aim,
    /// Angle below the horizontal (rad).
    pub angle: f64,
    /// The scenario's step policy.
    pub step: TimeStep,
    /// The contacts per body the step limit assumes.
    pub coordination: usize,
}

/// The first contact of the impactor with the grain, integrated over its steps.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Contact {
    /// ∫ F dt on the grain from the impactor (N s).
    pub impulse: DVec3,
    /// Steps with a contact force times the step (s): the duration the sum of forces stands for.
    pub duration: f64,
    /// Largest |F| (N).
    pub peak: f64,
    /// ∫ ((x_c − a) × F) · axis dt: the angular impulse about the pivot axis of the force at
    /// the contact point x_c (the middle of the overlap), a on the axis (N m s).
    pub moment: f64,
    /// The impactor's momentum change over the contact window (kg m/s).
    pub impactor_dp: DVec3,
    /// Gravity's impulse on the impactor over the window (N s).
    pub gravity: DVec3,
    /// The bed's (and walls') impulse on the impactor over the window (N s).
    pub bed: DVec3,
    /// Whether the contact had closed when the run ended.
    pub closed: bool,
}

impl Contact {
    /// The momentum budget's residual, over |Δp| of the impactor: Δp₁ − (−J + J_g + J_bed).
    /// Velocity Verlet's kicks are the trapezoid of the loads, so it is zero up to rounding.
    pub fn residual(&self) -> f64 {
        let budget = -self.impulse + self.gravity + self.bed;
        (self.impactor_dp - budget).length() / self.impactor_dp.length().max(f64::MIN_POSITIVE)
    }
}

/// What one impact did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Whether the grain reached the level.
    pub reached: bool,
    /// Whether it crossed the crest.
    pub crossed: bool,
    /// Largest λ.
    pub lambda: f64,
    /// How high the grain's energy took it, as λ, for the threshold search (continuous
    /// through the threshold, as [`crate::response::Trial::height`]): its highest λ plus the
    /// kinetic energy it still had there over the climb energy.
    pub height: f64,
    /// Pockets passed.
    pub pockets: usize,
    /// The first contact with the grain, if the impactor touched it.
    pub contact: Option<Contact>,
    /// Contacts the impactor opened with the grain after the first, before the decision.
    pub later_contacts: usize,
    /// The step (s).
    pub dt: f64,
}

/// Sums over the contact window: the trapezoid of each load over each step, as the kicks take them.
#[derive(Default)]
struct Window {
    open: bool,
    steps: u64,
    start_velocity: DVec3,
    c: Contact,
}

/// The impactor at `speed` (m/s) on the settled grain of `scene`, the grain judged for `level`;
/// `bed` lists the fixed spheres (centre, radius). An approach so slow that gravity drops its
/// start into the bed or the grain is refused, naming the speed.
pub fn hit<L: ContactLaw>(
    scene: &DemScene<L>,
    geometry: &Geometry,
    bed: &[(DVec3, f64)],
    impactor: &Impactor,
    level: &Level,
    speed: f64,
) -> Result<Hit, RunnerError> {
    let mut e = scene.engine.clone();
    let geometry = &Geometry {
        grain: e.position(0),
        ..*geometry
    };
    let path = geometry.approach(impactor.aim, impactor.angle, speed);
    let r1 = impactor.radius;
    let clear = |c: DVec3, r: f64| (path.start - c).length() >= r + r1;
    if !clear(geometry.grain, geometry.r0) || !bed.iter().all(|&(c, r)| clear(c, r)) {
        return Err(RunnerError::Unsupported(format!(
            "an impact at {speed} m/s and {:.3}° starts overlapping the bed or the grain: at \
             so slow an approach gravity bends the last {:.2e} m of the path that much",
            impactor.angle.to_degrees(),
            (path.touch - path.start).length()
        )));
    }
    let k = e.add_sphere(path.start, impactor.radius, impactor.density);
    e.set_velocity(k, path.start_velocity);
    // The step limit again, with the impactor's mass and radius in the scene.
    let dt = e.set_time_step(impactor.step, impactor.coordination)?;
    let (m1, g) = (e.mass(k), e.gravity());
    let (m0, watch) = (e.mass(0), &scene.watch);
    // Long enough to arrive (and, aimed at the bed, to bounce into the grain): ten times the
    // flight over the start distance plus two contact distances, and 0.05 t_ff.
    let t_ff = (2.0 * scene.pivot.diameter / scene.pivot.gravity).sqrt();
    let reach = 2.0 * (geometry.r0 + geometry.r1);
    let arrive = e.time() + path.flight + 10.0 * reach / speed + 0.05 * t_ff;
    let end = e.time() + scene.max_time;
    let mut w = Window::default();
    let (mut f_prev, mut bed_prev, mut moment_prev) = (DVec3::ZERO, DVec3::ZERO, 0.0);
    let (a, axis) = geometry.pivot;
    let (mut lambda, mut crossed) = (0.0f64, false);
    while e.time() < if w.open { end } else { arrive } {
        let v_prev = e.velocity(k);
        e.step()?;
        let f = e.pair_force(0, k);
        let bed = e.force(k) - e.pair_force(k, 0);
        let p = e.position(0);
        let moment =
            contact_point(p, e.position(k), geometry).map_or(0.0, |x| (x - a).cross(f).dot(axis));
        lambda = lambda.max(watch.lambda(p, m0, g));
        crossed |= watch.theta(p) >= watch.theta_crest;
        if f != DVec3::ZERO && !w.open {
            w.open = true;
            w.start_velocity = v_prev;
        }
        if w.open {
            w.steps += 1;
            w.c.impulse += 0.5 * dt * (f_prev + f);
            w.c.bed += 0.5 * dt * (bed_prev + bed);
            w.c.moment += 0.5 * dt * (moment_prev + moment);
            w.c.peak = w.c.peak.max(f.length());
            if f == DVec3::ZERO {
                w.c.closed = true;
                break;
            }
        }
        (f_prev, bed_prev, moment_prev) = (f, bed, moment);
    }
    if !w.open {
        return Ok(Hit {
            reached: false,
            crossed,
            lambda,
            height: lambda,
            pockets: 0,
            contact: None,
            later_contacts: 0,
            dt,
        });
    }
    let window = w.steps as f64 * dt;
    w.c.duration = window - if w.c.closed { dt } else { 0.0 };
    w.c.gravity = m1 * g * window;
    w.c.impactor_dp = m1 * (e.velocity(k) - w.start_velocity);
    let out = e.run(&RunControl {
        duration: (end - e.time()).max(0.0),
        stops: stops(scene, level),
        watch: Some(watch.clone()),
        record: Recorders {
            contacts: true,
            ..Recorders::default()
        },
    })?;
    let later_contacts = out
        .records
        .contacts
        .iter()
        .filter(|ev| ev.opened && ev.body == 0 && ev.partner == Partner::Mobile(k as u32))
        .count();
    crossed |= out.crest_time.is_some();
    let answer = crate::level::Answer {
        lambda: lambda.max(out.lambda_max),
        crossed,
        pockets: Some(out.pockets),
    };
    // As the DEM's own trials: a run stopped for want of energy short of the crest reports
    // what it could still reach; otherwise the highest point and the energy it had there.
    let height = match out.energy_left {
        Some(left) if !crossed => left.max(lambda),
        _ => lambda.max(out.lambda_max + out.peak_reserve),
    };
    Ok(Hit {
        reached: answer.reached(level),
        crossed,
        lambda: answer.lambda,
        height,
        pockets: out.pockets,
        contact: Some(w.c),
        later_contacts,
        dt,
    })
}

/// The middle of the overlap of the grain at `p0` and the impactor at `p1`, if they overlap.
fn contact_point(p0: DVec3, p1: DVec3, g: &Geometry) -> Option<DVec3> {
    let d = p1 - p0;
    let gap = d.length();
    let overlap = g.r0 + g.r1 - gap;
    (overlap > 0.0 && gap > 0.0).then(|| p0 + (g.r0 - 0.5 * overlap) * d / gap)
}

/// The stops after the first contact: the level reached, or the grain falling back short of
/// the crest. `OutOfEnergy` is not used: it counts the grain's energy only, and the impactor
/// may still push it. For pockets, the scene at rest as well.
fn stops<L: ContactLaw>(scene: &DemScene<L>, level: &Level) -> Vec<Stop> {
    let goal = match level {
        Level::Lambda(l) => Goal::Lambda(*l),
        Level::Crest => Goal::Crest,
        Level::Pockets { k, .. } => Goal::Pockets(*k),
    };
    let mut stops = vec![Stop::Reached(goal), Stop::FallingBack];
    if matches!(level, Level::Pockets { .. }) {
        stops.push(scene.at_rest());
    }
    stops
}
