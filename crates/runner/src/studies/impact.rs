//! Single-impact studies (the Chung & Ooi 2011 set-ups): a Hertz–Mindlin sphere against a rigid
//! plane, an equal sphere, or an immobile sphere, through the DEM engine, reporting the rebound
//! quantities and, where there is one, the error against the analytic reference (Hertz for an
//! elastic head-on impact, the input restitution, the rigid-body sliding limit). The checks with
//! their tolerances are `crates/dem/tests/chung_ooi.rs`; this is the same physics as a scenario.

use std::time::Instant;

use entrain_contact::params::{
    Elastic, effective_modulus, effective_modulus_rigid, effective_shear_modulus,
    effective_shear_modulus_rigid,
};
use entrain_contact::{
    HertzDamping, HertzMindlin, HertzNormal, Law, MindlinTangential, NoRolling, Plane, Tension,
};
use entrain_dem::{Engine, FixedSpheres, TimeStep, Wall};
use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::{Output, StudySpec};
use crate::RunnerError;
use crate::context::Context;
use crate::level::Engine as Model;
use crate::limits::Plan;
use crate::results::{Case, Id, Kind, Measured};
use crate::sink::{Sink, since};

/// An elastic material with a density.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Young's modulus (Pa), > 0.
    pub youngs: f64,
    /// Poisson's ratio, in (−1, 0.5).
    pub poisson: f64,
    /// Density (kg/m³), > 0.
    pub density: f64,
}

/// What the sphere hits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Target {
    /// A rigid plane (or one of `partner` material).
    Plane,
    /// An equal mobile sphere coming the other way with the opposite velocity and the same spin
    /// vector (so the surfaces rub).
    Twin,
    /// An immobile sphere of this radius (m).
    Fixed(f64),
}

/// One impact study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpactSpec {
    /// Name.
    pub name: String,
    /// The sphere's material.
    pub material: Material,
    /// The partner's material (default: rigid for a plane, the same for a sphere).
    #[serde(default)]
    pub partner: Option<Material>,
    /// The sphere's radius (m), > 0.
    pub radius: f64,
    /// What it hits.
    pub target: Target,
    /// Normal restitution set in the Hertz–Tsuji dashpot, in [0.05, 1]. Default 1 (elastic).
    #[serde(default = "one")]
    pub restitution: f64,
    /// Coulomb friction μ ≥ 0. Default 0.
    #[serde(default)]
    pub friction: f64,
    /// Approach speed along the normal (m/s), > 0; each body's for `Twin`.
    pub normal_speed: f64,
    /// Tangential speeds (m/s) to sweep. Default `[0]`.
    #[serde(default = "zero_list")]
    pub tangential_speeds: Vec<f64>,
    /// Spins about the axis normal to the plane of motion (rad/s) to sweep. Default `[0]`.
    #[serde(default = "zero_list")]
    pub spins: Vec<f64>,
    /// Steps per Hertz contact time, in [50, 1e5]. Default 1000.
    #[serde(default = "thousand")]
    pub steps_per_contact: f64,
}

fn one() -> f64 {
    1.0
}
fn zero_list() -> Vec<f64> {
    vec![0.0]
}
fn thousand() -> f64 {
    1000.0
}

/// Checks every field; the message names the field and the valid range.
fn validate(s: &ImpactSpec) -> Result<(), String> {
    let pos = |x: f64| x.is_finite() && x > 0.0;
    let mat = |m: &Material, f: &str| -> Result<(), String> {
        if !(pos(m.youngs) && pos(m.density) && m.poisson > -1.0 && m.poisson < 0.5) {
            return Err(format!(
                "{f}: youngs > 0 Pa, density > 0 kg/m³, poisson in (−1, 0.5)"
            ));
        }
        Ok(())
    };
    mat(&s.material, "material")?;
    if let Some(p) = &s.partner {
        mat(p, "partner")?;
    }
    let checks = [
        (pos(s.radius), "radius: must be > 0 m"),
        (
            (0.05..=1.0).contains(&s.restitution),
            "restitution: must be in [0.05, 1]",
        ),
        (
            s.friction.is_finite() && s.friction >= 0.0,
            "friction: must be ≥ 0",
        ),
        (pos(s.normal_speed), "normal_speed: must be > 0 m/s"),
        (
            !s.tangential_speeds.is_empty() && s.tangential_speeds.iter().all(|v| v.is_finite()),
            "tangential_speeds: give finite speeds",
        ),
        (
            !s.spins.is_empty() && s.spins.iter().all(|v| v.is_finite()),
            "spins: give finite spins",
        ),
        (
            (50.0..=1e5).contains(&s.steps_per_contact),
            "steps_per_contact: must be in [50, 1e5]",
        ),
        (
            !matches!(s.target, Target::Fixed(r) if !pos(r)),
            "target: Fixed(radius > 0 m)",
        ),
    ];
    for (ok, message) in checks {
        if !ok {
            return Err(message.to_string());
        }
    }
    Ok(())
}

impl StudySpec for ImpactSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn uses_dem(&self) -> bool {
        // Its own engine and step, not the scenario's.
        false
    }

    fn plan(&self, _ctx: &Context) -> Plan {
        let units = (self.tangential_speeds.len() * self.spins.len()) as f64;
        let steps = 50.0 * self.steps_per_contact;
        Plan {
            units,
            dem_runs: units,
            dem_steps: units * steps,
            longest_run: steps,
            files: 0.0,
        }
    }

    fn check(&self, ctx: &Context) -> Result<(), RunnerError> {
        validate(self).map_err(|m| ctx.error("Impact", m))
    }

    fn run(&self, _ctx: &Context, sink: &Sink) -> Result<Output, RunnerError> {
        let setup = Setup::new(self)?;
        let cases: Vec<(f64, f64)> = self
            .tangential_speeds
            .iter()
            .flat_map(|&vt| self.spins.iter().map(move |&w| (vt, w)))
            .collect();
        let rows = sink.units(
            &self.name,
            &cases,
            |&(vt, w)| Id {
                study: self.name.clone(),
                kind: Kind::Impact,
                engine: Model::Dem,
                target: None,
                case: Some(Case::Impact {
                    tangential: vt,
                    spin: w,
                }),
                key: format!("impact:{vt}:{w}"),
            },
            |_| 1.0,
            |&(vt, w)| setup.impact(self, vt, w),
        )?;
        Ok(Output {
            rows,
            ..Output::default()
        })
    }
}

/// The law and the Hertz scales of a study's impacts, made once for all of its cases.
struct Setup {
    law: HertzMindlin,
    /// Relative approach speed (m/s).
    v_rel: f64,
    /// Hertz's peak overlap (m), force (N) and contact time (s) of the elastic head-on impact.
    delta: f64,
    f_max: f64,
    t_c: f64,
    /// The step (s).
    dt: f64,
}

impl Setup {
    fn new(spec: &ImpactSpec) -> Result<Self, RunnerError> {
        let invalid = |e: entrain_contact::ContactError| RunnerError::Contact(e);
        let s = Elastic::new(spec.material.youngs, spec.material.poisson).map_err(invalid)?;
        let p = match spec.partner {
            Some(m) => Some(Elastic::new(m.youngs, m.poisson).map_err(invalid)?),
            None => None,
        };
        let (e_star, g_star) = match (spec.target, p) {
            (Target::Plane, None) => (
                effective_modulus_rigid(s).map_err(invalid)?,
                effective_shear_modulus_rigid(s).map_err(invalid)?,
            ),
            (_, p) => {
                let p = p.unwrap_or(s);
                (
                    effective_modulus(s, p).map_err(invalid)?,
                    effective_shear_modulus(s, p).map_err(invalid)?,
                )
            }
        };
        let damping = if spec.restitution < 1.0 {
            HertzDamping::Restitution(spec.restitution)
        } else {
            HertzDamping::Coefficient(0.0)
        };
        let law: HertzMindlin = Law::new(
            HertzNormal::new(e_star, damping, Tension::Allowed).map_err(invalid)?,
            MindlinTangential::new(g_star, spec.friction, 0.0, false).map_err(invalid)?,
            NoRolling,
        );
        let r = spec.radius;
        let mass = spec.material.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        let (r_star, m_star, v_rel) = match spec.target {
            Target::Plane => (r, mass, spec.normal_speed),
            Target::Twin => (0.5 * r, 0.5 * mass, 2.0 * spec.normal_speed),
            Target::Fixed(r2) => (r * r2 / (r + r2), mass, spec.normal_speed),
        };
        // Hertz (Johnson 1985): the elastic impact's peak overlap, force and duration.
        let delta = (15.0 * m_star * v_rel * v_rel / (16.0 * e_star * r_star.sqrt())).powf(0.4);
        let f_max = 4.0 / 3.0 * e_star * r_star.sqrt() * delta.powf(1.5);
        let t_c = 2.9433 * delta / v_rel;
        Ok(Self {
            law,
            v_rel,
            delta,
            f_max,
            t_c,
            dt: t_c / spec.steps_per_contact,
        })
    }

    /// The engine with the sphere (and its partner) just apart, moving as the case says.
    fn engine(
        &self,
        spec: &ImpactSpec,
        vt: f64,
        w: f64,
    ) -> Result<Engine<HertzMindlin>, RunnerError> {
        let (law, dt, r, rho) = (self.law, self.dt, spec.radius, spec.material.density);
        let step = TimeStep::Fixed(dt);
        let mut e = Engine::new(law, FixedSpheres::new(vec![], vec![]), DVec3::ZERO, step);
        let gap = 3.0 * dt * self.v_rel;
        let v = DVec3::new(vt, 0.0, -spec.normal_speed);
        let spin = DVec3::new(0.0, w, 0.0);
        match spec.target {
            Target::Plane => {
                e.add_wall(Wall::Plane(Plane::new(DVec3::ZERO, DVec3::Z)?));
                e.add_sphere(DVec3::new(0.0, 0.0, r + gap), r, rho);
            }
            Target::Twin => {
                e.add_sphere(DVec3::new(0.0, 0.0, r + 0.5 * gap), r, rho);
                let b = e.add_sphere(DVec3::new(0.0, 0.0, -r - 0.5 * gap), r, rho);
                e.set_velocity(b, -v);
                e.set_angular_velocity(b, spin);
            }
            Target::Fixed(r2) => {
                e = Engine::new(
                    law,
                    FixedSpheres::new(vec![DVec3::ZERO], vec![r2]),
                    DVec3::ZERO,
                    step,
                );
                e.add_sphere(DVec3::new(0.0, 0.0, r + r2 + gap), r, rho);
            }
        }
        e.set_velocity(0, v);
        e.set_angular_velocity(0, spin);
        e.resolve()?;
        Ok(e)
    }

    /// One impact: its duration, peak overlap and force, rebound, and the error against the
    /// reference that applies.
    fn impact(&self, spec: &ImpactSpec, vt: f64, w: f64) -> Result<Measured, RunnerError> {
        let t0 = Instant::now();
        let (r, dt) = (spec.radius, self.dt);
        let mut e = self.engine(spec, vt, w)?;
        let centre_gap = |e: &Engine<HertzMindlin>| match spec.target {
            Target::Plane => e.position(0).z - r,
            Target::Twin => (e.position(0) - e.position(1)).length() - 2.0 * r,
            Target::Fixed(r2) => e.position(0).length() - r - r2,
        };
        let (mut touched, mut start, mut max_overlap, mut max_force) = (false, 0.0, 0.0f64, 0.0f64);
        let mut g_prev = centre_gap(&e);
        let mut duration = f64::NAN;
        for _ in 0..(50.0 * spec.steps_per_contact) as usize {
            let before = e.time();
            e.step()?;
            let g = centre_gap(&e);
            let crossing = before + dt * g_prev / (g_prev - g);
            if g < 0.0 {
                if !touched {
                    touched = true;
                    start = crossing;
                }
                max_overlap = max_overlap.max(-g);
                max_force = max_force.max(e.force(0).length());
            } else if touched {
                duration = crossing - start;
                break;
            }
            g_prev = g;
        }
        let (vo, wo) = (e.velocity(0), e.angular_velocity(0));
        let e_n = vo.z / spec.normal_speed;
        let e_t = if vt != 0.0 { vo.x / vt } else { f64::NAN };
        let error = reference_error(spec, (vt, w), (e_n, e_t, wo.y), max_overlap, self.delta);
        let (delta, f_max, t_c) = (self.delta, self.f_max, self.t_c);
        Ok(Measured {
            t_s: Some(duration),
            converged: duration.is_finite(),
            runs: 1,
            dt_s: Some(dt),
            error: Some(error),
            wall_s: since(t0),
            note: format!(
                "e_n={e_n:.6}; e_t={e_t:.6}; spin_out={:.6e} rad/s; delta_max={max_overlap:.6e} m (Hertz {delta:.6e}); F_max={max_force:.6e} N (Hertz {f_max:.6e}); t_c={duration:.6e} s (Hertz {t_c:.6e})",
                wo.y
            ),
            ..Measured::default()
        })
    }
}

/// The error against the reference that applies: Hertz's peak overlap for an elastic head-on
/// impact; the input restitution for a damped one; the rigid-body sliding limit of e_t (Chung &
/// Ooi 2011: e_t = 1 − μ (1 + e) cot θ_i, sliding when tan θ_i ≥ 3.5 μ (1 + e)) for an oblique
/// impact without spin on a plane; the sliding limit of the spin change for a spinning impact.
/// NaN where none applies.
fn reference_error(
    spec: &ImpactSpec,
    (vt, w): (f64, f64),
    (e_n, e_t, spin_out): (f64, f64, f64),
    max_overlap: f64,
    delta: f64,
) -> f64 {
    let (mu, e, vn, r) = (
        spec.friction,
        spec.restitution,
        spec.normal_speed,
        spec.radius,
    );
    if vt == 0.0 && w == 0.0 {
        if e >= 1.0 {
            (max_overlap - delta).abs() / delta
        } else {
            (e_n - e).abs() / e
        }
    } else if w == 0.0
        && matches!(spec.target, Target::Plane)
        && vt.abs() / vn >= 3.5 * mu * (1.0 + e)
    {
        let limit = 1.0 - mu * (1.0 + e) * vn / vt.abs();
        (e_t - limit).abs() / limit.abs()
    } else if vt == 0.0 && w.abs() * r >= 3.5 * mu * (1.0 + e) * vn {
        // A spinning sphere sliding throughout: the friction impulse μ m (1 + e) v_n takes
        // Δω = (5/2) μ (1 + e) v_n / R of spin (a solid sphere; per body for Twin).
        let limit = 2.5 * mu * (1.0 + e) * vn / r;
        ((w - spin_out).abs() - limit).abs() / limit
    } else {
        f64::NAN
    }
}
