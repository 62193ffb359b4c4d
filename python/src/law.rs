//! Contact laws from Python: a law from RON (text, a file, a scenario) or keyword arguments,
//! evaluated on arrays of overlaps and relative velocities.

use std::path::PathBuf;

use entrain_contact::{
    Body, CapNormal, ContactLaw, Elastic, FixedPartnerMass, HertzDamping, Kinematics, LawSpec,
    LawVisitor, LinearDamping, NormalSpec, RollingSpec, Sliding, TangentialSpec, Tension, Touch,
};
use glam::DVec3;
use numpy::IntoPyArray;
use numpy::ndarray::{ArrayD, IxDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{Floats, Input};
use crate::errors;

/// A contact law (normal, tangential and rolling models), as a scenario's `law` names it.
#[pyclass(name = "Law", module = "entrain", frozen)]
#[derive(Clone)]
pub struct Law {
    /// The law as data.
    pub spec: LawSpec,
}

/// A RON syntax or field error as a `ScenarioError` of `file` at its line and column.
fn ron_error(py: Python<'_>, file: &str, text: &str, e: ron::error::SpannedError) -> PyErr {
    let s = entrain_base::ron::Syntax::in_text(e, text);
    errors::runner(
        py,
        entrain_runner::RunnerError::Scenario {
            file: file.to_string(),
            location: Some((s.line, s.column)),
            field: "law".into(),
            message: s.message,
        },
    )
}

fn tension(py: Python<'_>, name: &str) -> PyResult<Tension> {
    match name {
        "allowed" => Ok(Tension::Allowed),
        "cut_off" => Ok(Tension::CutOff),
        _ => Err(errors::parameter(
            py,
            "tension",
            None,
            &format!("`{name}`: must be \"allowed\" (the dashpot may pull) or \"cut_off\""),
        )),
    }
}

fn sliding(py: Python<'_>, name: &str) -> PyResult<Sliding> {
    match name {
        "full_dashpot" => Ok(Sliding::FullDashpot),
        "no_dashpot" => Ok(Sliding::NoDashpot),
        "cap_sum" => Ok(Sliding::CapSum),
        _ => Err(errors::parameter(
            py,
            "sliding",
            None,
            &format!(
                "`{name}`: must be \"full_dashpot\" (PFC3D), \"no_dashpot\" (LIGGGHTS, YADE) or \"cap_sum\" (LAMMPS)"
            ),
        )),
    }
}

impl Law {
    fn checked(py: Python<'_>, spec: LawSpec) -> PyResult<Self> {
        spec.validate().map_err(|e| errors::contact(py, e))?;
        Ok(Self { spec })
    }

    fn parse(py: Python<'_>, file: &str, text: &str) -> PyResult<Self> {
        let spec: LawSpec = ron::from_str(text).map_err(|e| ron_error(py, file, text, e))?;
        Self::checked(py, spec)
    }
}

#[pymethods]
impl Law {
    /// A law from RON text, as in a scenario's ``law:`` field, e.g.
    /// ``(normal: Linear(stiffness: 1e8, damping: CriticalRatio(0.5)))``.
    #[staticmethod]
    fn from_ron(py: Python<'_>, text: &str) -> PyResult<Self> {
        Self::parse(py, "<text>", text)
    }

    /// A law from a RON file.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path).map_err(|source| {
            errors::runner(
                py,
                entrain_runner::RunnerError::Io {
                    path: path.clone(),
                    source,
                },
            )
        })?;
        Self::parse(py, &path.display().to_string(), &text)
    }

    /// The law of a scenario.
    #[staticmethod]
    #[pyo3(signature = (path, set=None))]
    fn from_scenario(py: Python<'_>, path: PathBuf, set: Option<Vec<String>>) -> PyResult<Self> {
        let loaded = crate::scenario::load(py, &path, set)?;
        Ok(Self {
            spec: loaded.context.law,
        })
    }

    /// The linear spring–dashpot (PFC3D's linear model): normal stiffness ``stiffness`` (N/m)
    /// with a dashpot given by ``damping_ratio`` β or ``restitution`` e; with ``friction`` μ, a
    /// shear spring ``shear_stiffness`` (default: the normal one) capped at μ times the normal
    /// force, its dashpot ``shear_damping_ratio``, the sliding convention ``sliding``.
    #[staticmethod]
    #[pyo3(signature = (stiffness, damping_ratio=None, restitution=None, friction=None, shear_stiffness=None, shear_damping_ratio=0.0, sliding="full_dashpot", tension="allowed"))]
    #[allow(clippy::too_many_arguments)]
    fn linear(
        py: Python<'_>,
        stiffness: f64,
        damping_ratio: Option<f64>,
        restitution: Option<f64>,
        friction: Option<f64>,
        shear_stiffness: Option<f64>,
        shear_damping_ratio: f64,
        sliding: &str,
        tension: &str,
    ) -> PyResult<Self> {
        let damping = match (damping_ratio, restitution) {
            (Some(b), None) => LinearDamping::CriticalRatio(b),
            (None, Some(e)) => LinearDamping::Restitution(e),
            (None, None) => LinearDamping::CriticalRatio(0.0),
            (Some(_), Some(_)) => {
                return Err(errors::parameter(
                    py,
                    "restitution",
                    None,
                    "give damping_ratio or restitution, not both",
                ));
            }
        };
        let tangential = match friction {
            None => TangentialSpec::None,
            Some(mu) => TangentialSpec::Linear {
                stiffness: shear_stiffness.unwrap_or(stiffness),
                friction: mu,
                damping_ratio: shear_damping_ratio,
                dashpot_while_sliding: true,
                sliding: Some(self::sliding(py, sliding)?),
                cap_normal: CapNormal::Spring,
                fixed_partner_mass: FixedPartnerMass::default(),
            },
        };
        let spec = LawSpec {
            normal: NormalSpec::Linear {
                stiffness,
                damping,
                tension: self::tension(py, tension)?,
                fixed_partner_mass: FixedPartnerMass::default(),
            },
            tangential,
            rolling: RollingSpec::None,
        };
        Self::checked(py, spec)
    }

    /// Hertz contact of spheres of Young's modulus ``youngs_modulus`` (Pa) and Poisson ratio
    /// ``poisson_ratio`` with Tsuji's dashpot for restitution ``restitution``; with
    /// ``friction`` μ, Mindlin's tangential stiffness capped at μ times the normal force.
    #[staticmethod]
    #[pyo3(signature = (youngs_modulus, poisson_ratio, restitution, friction=None, shear_damping_ratio=0.0, sliding="full_dashpot", tension="allowed"))]
    #[allow(clippy::too_many_arguments)]
    fn hertz(
        py: Python<'_>,
        youngs_modulus: f64,
        poisson_ratio: f64,
        restitution: f64,
        friction: Option<f64>,
        shear_damping_ratio: f64,
        sliding: &str,
        tension: &str,
    ) -> PyResult<Self> {
        let material =
            Elastic::new(youngs_modulus, poisson_ratio).map_err(|e| errors::contact(py, e))?;
        let tangential = match friction {
            None => TangentialSpec::None,
            Some(mu) => TangentialSpec::Mindlin {
                friction: mu,
                damping_ratio: shear_damping_ratio,
                dashpot_while_sliding: true,
                sliding: Some(self::sliding(py, sliding)?),
                cap_normal: CapNormal::Spring,
            },
        };
        let spec = LawSpec {
            normal: NormalSpec::Hertz {
                material,
                partner: None,
                damping: HertzDamping::Restitution(restitution),
                tension: self::tension(py, tension)?,
            },
            tangential,
            rolling: RollingSpec::None,
        };
        Self::checked(py, spec)
    }

    /// The law's name, e.g. ``linear+linear+none``.
    #[getter]
    fn name(&self) -> String {
        self.spec.name()
    }

    /// The law as RON text (what ``from_ron`` reads back).
    #[getter]
    fn ron(&self) -> String {
        ron::to_string(&self.spec).unwrap_or_default()
    }

    fn __repr__(&self) -> String {
        format!("Law({})", self.ron())
    }

    /// The forces of one contact between a sphere of ``radius`` and ``density`` and a partner
    /// (fixed, or mobile and at rest with ``partner_density``) at ``overlap`` (m), approaching
    /// at ``normal_velocity`` (m/s, > 0 closing) and sliding at ``tangential_velocity`` (m/s).
    ///
    /// With ``history=False`` every element is a fresh contact evaluated for one step ``dt``;
    /// with ``history=True`` the arrays (1-D) are one contact's path sampled every ``dt`` (s),
    /// the tangential spring carried from each element to the next. Returns a dict of arrays
    /// in the inputs' shape: ``normal_force`` (N, > 0 repulsive, dashpot included),
    /// ``elastic_normal_force``, ``tangential_force`` (N, along the sliding direction, < 0
    /// resisting it), ``sliding`` (bool) and ``stored_energy`` (J).
    #[pyo3(signature = (overlap, normal_velocity=None, tangential_velocity=None, radius=0.004, partner_radius=None, density=7850.0, partner_density=None, dt=1e-6, history=false))]
    #[allow(clippy::too_many_arguments)]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        overlap: Floats<'py>,
        normal_velocity: Option<Floats<'py>>,
        tangential_velocity: Option<Floats<'py>>,
        radius: f64,
        partner_radius: Option<f64>,
        density: f64,
        partner_density: Option<f64>,
        dt: f64,
        history: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let zero = || Input {
            values: vec![0.0],
            shape: vec![],
        };
        let delta = Input::of(&overlap);
        let vn = normal_velocity.as_ref().map(Input::of).unwrap_or_else(zero);
        let vt = tangential_velocity
            .as_ref()
            .map(Input::of)
            .unwrap_or_else(zero);
        let shape = [&delta, &vn, &vt]
            .iter()
            .find(|i| !i.shape.is_empty())
            .map(|i| i.shape.clone())
            .unwrap_or_default();
        let n: usize = shape.iter().product();
        let spread = |name: &str, i: &Input| -> PyResult<Vec<f64>> {
            if i.shape == shape {
                Ok(i.values.clone())
            } else if i.values.len() == 1 {
                Ok(vec![i.values[0]; n])
            } else {
                Err(errors::parameter(
                    py,
                    name,
                    None,
                    &format!("shape {:?} does not match {shape:?}", i.shape),
                ))
            }
        };
        let (delta, vn, vt) = (
            spread("overlap", &delta)?,
            spread("normal_velocity", &vn)?,
            spread("tangential_velocity", &vt)?,
        );
        if history && shape.len() > 1 {
            return Err(errors::parameter(
                py,
                "history",
                None,
                "a contact's path is 1-D: give 1-D arrays",
            ));
        }
        for (name, v) in [
            ("overlap", &delta),
            ("normal_velocity", &vn),
            ("tangential_velocity", &vt),
        ] {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(errors::parameter(py, name, Some(i), "must be finite"));
            }
        }
        if let Some(i) = delta.iter().position(|x| *x <= 0.0) {
            return Err(errors::parameter(
                py,
                "overlap",
                Some(i),
                "must be > 0 (a contact)",
            ));
        }
        let r2 = partner_radius.unwrap_or(radius);
        for (name, v) in [
            ("radius", radius),
            ("partner_radius", r2),
            ("density", density),
            ("dt", dt),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(errors::parameter(
                    py,
                    name,
                    None,
                    &format!("{v}: must be finite and > 0"),
                ));
            }
        }
        if let Some(i) = delta.iter().position(|x| *x >= radius.min(r2)) {
            return Err(errors::parameter(
                py,
                "overlap",
                Some(i),
                "must be below the smaller radius",
            ));
        }
        let volume = |r: f64| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        let visitor = Evaluate {
            delta: &delta,
            vn: &vn,
            vt: &vt,
            radius,
            partner_radius: r2,
            mass: density * volume(radius),
            partner_mass: partner_density.map(|rho| rho * volume(r2)),
            dt,
            history,
        };
        let out = py
            .detach(|| self.spec.build(visitor))
            .map_err(|e| errors::contact(py, e))?
            .map_err(|e| errors::contact(py, e))?;
        let d = PyDict::new(py);
        let arr = |v: Vec<f64>| -> PyResult<Bound<'py, numpy::PyArrayDyn<f64>>> {
            Ok(ArrayD::from_shape_vec(IxDyn(&shape), v)
                .map_err(|e| errors::internal(&e.to_string()))?
                .into_pyarray(py))
        };
        d.set_item("normal_force", arr(out.normal)?)?;
        d.set_item("elastic_normal_force", arr(out.elastic)?)?;
        d.set_item("tangential_force", arr(out.tangential)?)?;
        d.set_item(
            "sliding",
            ArrayD::from_shape_vec(IxDyn(&shape), out.sliding)
                .map_err(|e| errors::internal(&e.to_string()))?
                .into_pyarray(py),
        )?;
        d.set_item("stored_energy", arr(out.stored)?)?;
        Ok(d)
    }
}

struct Evaluate<'a> {
    delta: &'a [f64],
    vn: &'a [f64],
    vt: &'a [f64],
    radius: f64,
    partner_radius: f64,
    mass: f64,
    partner_mass: Option<f64>,
    dt: f64,
    history: bool,
}

#[derive(Default)]
struct Evaluated {
    normal: Vec<f64>,
    elastic: Vec<f64>,
    tangential: Vec<f64>,
    sliding: Vec<bool>,
    stored: Vec<f64>,
}

impl LawVisitor for Evaluate<'_> {
    type Output = Result<Evaluated, entrain_contact::ContactError>;

    fn visit<L: ContactLaw>(self, law: L) -> Self::Output {
        // The sphere sits above its partner (at the origin) along +z, so the contact normal
        // is +z and sliding is along +x: the law sees exactly the given overlap and velocities.
        let mut out = Evaluated::default();
        let mut state = L::State::default();
        let partner = match self.partner_mass {
            None => Body::fixed(DVec3::ZERO, self.partner_radius)?,
            Some(m) => Body::mobile(
                DVec3::ZERO,
                DVec3::ZERO,
                DVec3::ZERO,
                self.partner_radius,
                m,
            )?,
        };
        for i in 0..self.delta.len() {
            if !self.history {
                state = L::State::default();
            }
            let z = self.radius + self.partner_radius - self.delta[i];
            let grain = Body::mobile(
                DVec3::new(0.0, 0.0, z),
                DVec3::new(self.vt[i], 0.0, -self.vn[i]),
                DVec3::ZERO,
                self.radius,
                self.mass,
            )?;
            // The overlap as given, not recomputed from the centres: that would round it to
            // ε (r1 + r2), a relative 1e-11 at δ = 1e-7 m.
            let touch = Touch {
                overlap: self.delta[i],
                normal: DVec3::Z,
            };
            let kin = Kinematics::sphere_sphere_at(&grain, &partner, &touch);
            let o = law.evaluate(&kin, &mut state, self.dt);
            out.normal.push(o.normal.magnitude);
            out.elastic.push(o.normal.elastic);
            out.tangential.push(o.tangential.x);
            out.sliding.push(o.sliding);
            out.stored.push(law.stored_energy(&kin, &state));
        }
        Ok(out)
    }
}
