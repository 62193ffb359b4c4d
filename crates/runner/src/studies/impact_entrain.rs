//! The Impact-entrainment study (issue 12, part 2): a second, mobile grain — a saltating grain —
//! arrives at a given speed and angle below the horizontal, along the pocket's flow, and hits the
//! resting grain (or the bed just upstream of it) in the scenario's settled DEM scene. For each
//! level and angle the critical impact speed is found by the runner's threshold search on the
//! DEM's answer (interpolating the height the grain reached, with bisection as its safeguard),
//! and at that speed the impulse the contact delivered to the grain is recorded next to the
//! exact rolling model's critical impulse of a rectangular pulse of the contact's duration.
//! `docs/records.md` ("A saltating grain's impact") states the conventions.

mod figures;
mod trial;

use std::time::Instant;

use entrain_contact::ContactLaw;
use glam::DVec3;
use serde::{Deserialize, Serialize};

pub use trial::{Aim, Approach, Contact, Geometry, Hit, Impactor, hit};

use super::{Output, StudySpec, lambda_ok, positive, require};
use crate::RunnerError;
use crate::context::Context;
use crate::dem::{DemScene, SceneUser, with_scene};
use crate::level::{Engine, Level};
use crate::limits::Plan;
use crate::response::{Exact, Given, Response, SEARCH_TRIALS, Trial};
use crate::results::{Case, Id, Kind, Measured, Observed, Row};
use crate::search::{bar, search};
use crate::sink::{Sink, since};

/// The impact-entrainment study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpactEntrainmentSpec {
    /// Name (unique in the scenario).
    pub name: String,
    /// Responses of the watched grain (body 0), as in the Threshold study; λ ≤ 1 or pockets.
    pub levels: Vec<Level>,
    /// Impact angles below the horizontal (degrees, each in [1, 90]).
    pub angles_deg: Vec<f64>,
    /// The impactor's diameter (m), within [0.1, 10] of the grain's; default the grain's.
    #[serde(default)]
    pub impactor_diameter: Option<f64>,
    /// The impactor's density (kg/m³, in [1, 1e5]); default the scenario's.
    #[serde(default)]
    pub impactor_density: Option<f64>,
    /// Where the path is aimed; default `Centre`.
    #[serde(default = "default_aim")]
    pub aim: Aim,
    /// Relative tolerance of the speed bisection, in [1e-7, 0.1]. Default 1e-3.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Fastest impact tried (m/s, in (0, 1000]); a level not reached below it is reported
    /// unconverged. Default 20.
    #[serde(default = "default_max_speed")]
    pub max_speed: f64,
}

fn default_aim() -> Aim {
    Aim::Centre
}

fn default_tolerance() -> f64 {
    1e-3
}

fn default_max_speed() -> f64 {
    20.0
}

/// One critical point: a level and an angle (degrees).
#[derive(Debug, Clone, Copy)]
struct Point {
    level: Level,
    angle_deg: f64,
}

/// The critical impulse of a pulse this short (in t_ff) stands for the short-pulse limit in the
/// first guess of the speed: the exact model's impulse is within 1e-3 of its limit there.
const SHORT_PULSE_TFF: f64 = 1e-4;

impl StudySpec for ImpactEntrainmentSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn uses_dem(&self) -> bool {
        true
    }

    fn plan(&self, ctx: &Context) -> Plan {
        let points = (self.levels.len() * self.angles_deg.len()) as f64;
        // A smaller impactor shortens the step as the square root of the mass ratio (the
        // contact's frequency); the run's bound is the approach and the longest wait after.
        let ratio = (ctx.pivot.mass / self.impactor_mass(ctx)).max(1.0).sqrt();
        let steps = ratio * ctx.trial_steps(0.0);
        let runs = points * (SEARCH_TRIALS + 1.0);
        Plan {
            units: 2.0 * points,
            dem_runs: runs,
            dem_steps: runs * steps + ctx.settle_steps(),
            longest_run: steps,
            files: 4.0,
        }
    }

    fn check(&self, ctx: &Context) -> Result<(), RunnerError> {
        self.check_levels(ctx)?;
        let d0 = ctx.placement().grain_diameter();
        if let Some(d) = self.impactor_diameter {
            require(
                d.is_finite() && d >= 0.1 * d0 && d <= 10.0 * d0,
                ctx,
                "impactor_diameter",
                &format!(
                    "must be within [0.1, 10] of the grain's diameter {d0} m: [{:e}, {:e}] m",
                    0.1 * d0,
                    10.0 * d0
                ),
            )?;
        }
        if let Some(rho) = self.impactor_density {
            let (lo, hi) = crate::limits::DENSITY_RANGE;
            require(
                rho.is_finite() && (lo..=hi).contains(&rho),
                ctx,
                "impactor_density",
                "must be in [1, 1e5] kg/m³",
            )?;
        }
        let aim_ok = match self.aim {
            Aim::Centre => true,
            Aim::Offset(h) => h.is_finite() && h.abs() < 1.0,
            Aim::Bed(x) => x.is_finite() && x > 0.0 && x <= 10.0,
        };
        require(
            aim_ok,
            ctx,
            "aim",
            "Centre, Offset(h) with h in (−1, 1), or Bed(x) with x in (0, 10] grain diameters",
        )?;
        require(
            (1e-7..=0.1).contains(&self.tolerance),
            ctx,
            "tolerance",
            "must be in [1e-7, 0.1]",
        )?;
        require(
            positive(self.max_speed) && self.max_speed <= 1000.0,
            ctx,
            "max_speed",
            "must be in (0, 1000] m/s",
        )?;
        self.check_angles(ctx)
    }

    fn run(&self, ctx: &Context, sink: &Sink) -> Result<Output, RunnerError> {
        let mut rows = with_scene(
            ctx,
            &ctx.law,
            &ctx.control,
            WithDem {
                spec: self,
                ctx,
                sink,
            },
        )?;
        let criteria = self.criteria(ctx, sink, &rows)?;
        rows.extend(criteria);
        if sink.plots() {
            let files = figures::write(self, ctx, sink.out(), &rows)?;
            sink.wrote(files);
        }
        Ok(Output {
            rows,
            ..Output::default()
        })
    }
}

impl ImpactEntrainmentSpec {
    fn check_levels(&self, ctx: &Context) -> Result<(), RunnerError> {
        require(
            !self.levels.is_empty(),
            ctx,
            "levels",
            "name at least one level",
        )?;
        for lv in &self.levels {
            let ok = match lv {
                Level::Lambda(x) => lambda_ok(*x) && *x <= 1.0,
                Level::Crest => true,
                Level::Pockets { k, theory_lambda } => {
                    (1..=1000).contains(k) && lambda_ok(*theory_lambda)
                }
            };
            require(
                ok,
                ctx,
                "levels",
                "λ must be in [1e-6, 1] (the DEM reaches λ > 1 only as Pockets(k: …, \
                 theory_lambda: …)); pockets k in [1, 1000] with theory_lambda in [1e-6, 1e3]",
            )?;
        }
        Ok(())
    }

    /// Every angle in [1, 90] degrees, and a path the impactor can take to its aim.
    fn check_angles(&self, ctx: &Context) -> Result<(), RunnerError> {
        require(
            !self.angles_deg.is_empty(),
            ctx,
            "angles_deg",
            "give at least one angle",
        )?;
        let geometry = self.geometry(ctx, ctx.placement().grain_centre());
        let bed = bed_spheres(ctx);
        for &a in &self.angles_deg {
            require(
                a.is_finite() && (1.0..=90.0).contains(&a),
                ctx,
                "angles_deg",
                &format!(
                    "{} is out of range: angles below the horizontal in [1, 90] degrees",
                    crate::limits::short(a)
                ),
            )?;
            if let Some(why) = geometry.obstruction(self.aim, a.to_radians(), &bed) {
                return Err(ctx.error(
                    "angles_deg",
                    format!("at {a}° with aim {:?}: {why}", self.aim),
                ));
            }
        }
        Ok(())
    }

    fn impactor_radius(&self, ctx: &Context) -> f64 {
        0.5 * self
            .impactor_diameter
            .unwrap_or(ctx.placement().grain_diameter())
    }

    fn impactor_density(&self, ctx: &Context) -> f64 {
        self.impactor_density.unwrap_or(ctx.density)
    }

    fn impactor_mass(&self, ctx: &Context) -> f64 {
        let r = self.impactor_radius(ctx);
        self.impactor_density(ctx) * 4.0 / 3.0 * std::f64::consts::PI * r * r * r
    }

    /// The impact's geometry with the grain at `grain` (m).
    pub fn geometry(&self, ctx: &Context, grain: DVec3) -> Geometry {
        let pocket = &ctx.placement().pocket;
        let bed_top = (0..3)
            .map(|k| pocket.centres[k].z + pocket.radii[k])
            .fold(f64::NEG_INFINITY, f64::max);
        Geometry {
            grain,
            r0: 0.5 * ctx.placement().grain_diameter(),
            r1: self.impactor_radius(ctx),
            flow: ctx.placement().flow,
            gravity: ctx.gravity,
            bed_top,
            pivot: (ctx.pivot.axis_point, ctx.pivot.axis),
        }
    }

    fn points(&self) -> Vec<Point> {
        let mut points = vec![];
        for &level in &self.levels {
            for &angle_deg in &self.angles_deg {
                points.push(Point { level, angle_deg });
            }
        }
        points
    }

    fn id(&self, engine: Engine, p: &Point) -> Id {
        Id {
            study: self.name.clone(),
            kind: Kind::ImpactEntrainment,
            engine,
            target: Some(p.level),
            case: Some(Case::ImpactAngle {
                angle_deg: p.angle_deg,
            }),
            key: format!(
                "{}:{}:angle={}",
                engine.name(),
                p.level.label(),
                p.angle_deg
            ),
        }
    }

    /// The exact model's rows: for each DEM point, the rectangular pulse of the contact's
    /// duration at its critical force for the level (the impulse criterion's reference).
    fn criteria(&self, ctx: &Context, sink: &Sink, dem: &[Row]) -> Result<Vec<Row>, RunnerError> {
        let exact = Exact { pivot: &ctx.pivot };
        let pairs: Vec<(Point, Option<f64>)> = self
            .points()
            .into_iter()
            .zip(dem.iter().map(|r| r.m.t_s))
            .collect();
        sink.units(
            &self.name,
            &pairs,
            |(p, _)| self.id(Engine::Pivot, p),
            |_| 1.0,
            |(p, t_s)| {
                let t0 = Instant::now();
                let Some(t) = *t_s else {
                    return Ok(Measured {
                        note: "no contact duration: the DEM point was not found".into(),
                        wall_s: since(t0),
                        ..Measured::default()
                    });
                };
                let (f, u) = (critical_force(&exact, &p.level, t)?, &ctx.units);
                Ok(Measured {
                    f_over_w: Some(u.f_over_w(f)),
                    t_s: Some(t),
                    t_norm: Some(u.t_norm(t)),
                    i_norm: Some(u.f_over_w(f) * u.t_norm(t)),
                    converged: true,
                    runs: 1,
                    wall_s: since(t0),
                    note: "rectangular pulse of the impact's contact time at its critical force"
                        .into(),
                    ..Measured::default()
                })
            },
        )
    }
}

/// The bed's fixed spheres as (centre, radius).
pub fn bed_spheres(ctx: &Context) -> Vec<(DVec3, f64)> {
    let fixed = &ctx.bed.fixed;
    fixed
        .centres()
        .iter()
        .copied()
        .zip(fixed.radii().iter().copied())
        .collect()
}

/// The exact model's critical force (N) of a rectangular pulse of `duration` (s) for `level`.
fn critical_force(exact: &Exact<'_>, level: &Level, duration: f64) -> Result<f64, RunnerError> {
    let shape = entrain_pivot::Shape::Rectangular;
    exact
        .solve(shape, level, Given::Duration(duration))
        .unwrap_or_else(|| Err(RunnerError::Unsupported("no exact solver".into())))
}

/// The unit direction in which the grain's centre starts to roll over its pivot: normal to the
/// arm from the pivot axis, in the downstream sense.
fn rolling_direction(ctx: &Context, grain: DVec3) -> DVec3 {
    let p = &ctx.pivot;
    let mut arm = grain - p.axis_point;
    arm -= arm.dot(p.axis) * p.axis;
    let t = p.axis.cross(arm).normalize_or_zero();
    if t.dot(p.downstream) < 0.0 { -t } else { t }
}

struct WithDem<'a> {
    spec: &'a ImpactEntrainmentSpec,
    ctx: &'a Context,
    sink: &'a Sink,
}

impl SceneUser for WithDem<'_> {
    type Output = Vec<Row>;

    fn with<L: ContactLaw>(self, scene: DemScene<L>) -> Result<Vec<Row>, RunnerError> {
        let (spec, ctx) = (self.spec, self.ctx);
        let t_ff = ctx.units.t_ff;
        self.sink.units(
            &spec.name,
            &spec.points(),
            |p| spec.id(Engine::Dem, p),
            |p| {
                let bound = scene.trial_cost(&unit_pulse(t_ff), Some(&p.level));
                (SEARCH_TRIALS + 1.0) * bound
            },
            |p| spec.point(ctx, &scene, p),
        )
    }
}

/// A nominal pulse for the cost estimate: an impact's time is its wait, not its contact.
fn unit_pulse(t_ff: f64) -> crate::units::Pulse {
    crate::units::Pulse {
        shape: entrain_pivot::Shape::Rectangular,
        force: 0.0,
        duration: 1e-3 * t_ff,
    }
}

impl ImpactEntrainmentSpec {
    /// One critical point: the search on the speed, the impact at the speed found, and its
    /// impulse against the criterion.
    fn point<L: ContactLaw>(
        &self,
        ctx: &Context,
        scene: &DemScene<L>,
        p: &Point,
    ) -> Result<Measured, RunnerError> {
        let t0 = Instant::now();
        let grain = scene.engine.position(0);
        let geometry = self.geometry(ctx, grain);
        let impactor = Impactor {
            radius: self.impactor_radius(ctx),
            density: self.impactor_density(ctx),
            aim: self.aim,
            angle: p.angle_deg.to_radians(),
            step: ctx.control.step,
            coordination: ctx.control.coordination,
        };
        let e_t = rolling_direction(ctx, grain);
        let bed = bed_spheres(ctx);
        let guess = self.guess(ctx, &geometry, &impactor, &p.level, e_t)?;
        let pockets = matches!(p.level, Level::Pockets { .. });
        let found = search(guess, self.tolerance, bar(&p.level), |v| {
            if v > self.max_speed {
                // Not tried: reported as out of reach below max_speed.
                return Ok(Trial {
                    reached: false,
                    height: None,
                    cleared: None,
                    friction: None,
                });
            }
            let h = hit(scene, &geometry, &bed, &impactor, &p.level, v)?;
            Ok(Trial {
                reached: h.reached,
                height: Some(h.height),
                // Pockets: the highest crest on the way is the bar the other trials must clear.
                cleared: (h.reached && pockets).then_some(h.lambda),
                friction: None,
            })
        })?;
        if !found.converged || found.value > self.max_speed {
            return Ok(Measured {
                converged: false,
                runs: found.runs,
                wall_s: since(t0),
                note: format!(
                    "angle {}°: {} not reached below max_speed {} m/s",
                    p.angle_deg,
                    p.level.label(),
                    self.max_speed
                ),
                ..Measured::default()
            });
        }
        let v_c = found.value;
        let h = hit(scene, &geometry, &bed, &impactor, &p.level, v_c)?;
        let exact = Exact { pivot: &ctx.pivot };
        self.measured(ctx, &exact, p, v_c, &h, grain, found.runs + 1, t0)
    }

    /// The first guess of the critical speed: the exact model's short-pulse critical impulse
    /// I₀ over what a binary impact gives along the rolling direction, 1.5 μ v n_t (μ the
    /// free pair's reduced mass, 1.5 the middle of 1 + e over e in [0, 1], n_t the line of
    /// centres' share along the rolling direction over the flow's, at least 0.2; 0.5 when
    /// aimed at the bed). Only the first bracket depends on it.
    fn guess(
        &self,
        ctx: &Context,
        geometry: &Geometry,
        impactor: &Impactor,
        level: &Level,
        e_t: DVec3,
    ) -> Result<f64, RunnerError> {
        let exact = Exact { pivot: &ctx.pivot };
        let t = ctx.units.duration(SHORT_PULSE_TFF);
        let i0 = critical_force(&exact, level, t)? * t;
        let (m0, m1) = (ctx.pivot.mass, self.impactor_mass(ctx));
        let mu = m0 * m1 / (m0 + m1);
        let share = match impactor.aim {
            Aim::Bed(_) => 0.5,
            _ => {
                let path = geometry.approach(impactor.aim, impactor.angle, 1.0);
                let n = (geometry.grain - path.touch).normalize_or_zero();
                (n.dot(e_t) / geometry.flow.dot(e_t)).max(0.2)
            }
        };
        Ok((i0 / (1.5 * mu * share)).min(0.5 * self.max_speed))
    }

    #[allow(clippy::too_many_arguments)]
    fn measured(
        &self,
        ctx: &Context,
        exact: &Exact<'_>,
        p: &Point,
        v_c: f64,
        h: &Hit,
        grain: DVec3,
        runs: u64,
        t0: Instant,
    ) -> Result<Measured, RunnerError> {
        let u = &ctx.units;
        let flow = ctx.placement().flow;
        let outcome = Some(if h.crossed {
            Observed::Moved
        } else {
            Observed::Rocked
        });
        let Some(c) = h.contact else {
            return Ok(Measured {
                outcome,
                converged: false,
                runs,
                dt_s: Some(h.dt),
                wall_s: since(t0),
                impact_speed: Some(v_c),
                note: format!("v_c={v_c:e} m/s; angle {}°; no contact at v_c", p.angle_deg),
                ..Measured::default()
            });
        };
        // The pivot-equivalent impulse: the push along the flow through the centre with the
        // same angular impulse about the pivot axis (the friction's moment included).
        let (a, axis) = (ctx.pivot.axis_point, ctx.pivot.axis);
        let j_eq = c.moment / (grain - a).cross(flow).dot(axis);
        let e_t = rolling_direction(ctx, grain);
        let j_centre = c.impulse.dot(e_t) / flow.dot(e_t);
        let i_crit = critical_force(exact, &p.level, c.duration)? * c.duration;
        let norm = u.weight * u.t_ff;
        let note = format!(
            "v_c={v_c:e} m/s; angle {}°; J=({:e}, {:e}, {:e}) N s; J_flow/(W t_ff)={:e}; \
             J_centre/(W t_ff)={:e}; \
             I_crit(T)/(W t_ff)={:e}; impactor dp=({:e}, {:e}, {:e}), gravity {:e}, bed \
             ({:e}, {:e}, {:e}) N s; budget residual {:e}; later contacts {}{}",
            p.angle_deg,
            c.impulse.x,
            c.impulse.y,
            c.impulse.z,
            c.impulse.dot(flow) / norm,
            j_centre / norm,
            i_crit / norm,
            c.impactor_dp.x,
            c.impactor_dp.y,
            c.impactor_dp.z,
            c.gravity.z,
            c.bed.x,
            c.bed.y,
            c.bed.z,
            c.residual(),
            h.later_contacts,
            if c.closed {
                ""
            } else {
                "; contact still open at the end"
            },
        );
        Ok(Measured {
            outcome,
            f_over_w: Some(u.f_over_w(c.peak)),
            t_s: Some(c.duration),
            t_norm: Some(u.t_norm(c.duration)),
            i_norm: Some(j_eq / norm),
            lambda_reached: Some(h.lambda),
            pockets: Some(h.pockets),
            converged: c.closed,
            runs,
            dt_s: Some(h.dt),
            error: Some(j_eq / i_crit - 1.0),
            impact_speed: Some(v_c),
            wall_s: since(t0),
            note,
            ..Measured::default()
        })
    }
}
