//! The rolling-pivot model from Python: a pocket's geometry from sphere positions, the closed
//! form (paper Eqs. 2–6) and the exact model's thresholds over numpy arrays, impulse events.

use std::path::PathBuf;

use entrain_pivot::exact::{self, Options};
use entrain_pivot::{
    ClosedForm, MassModel, Pivot as Model, PivotError, Pivoting, Pocket as PocketModel, Series,
    Setting, Shape, Sphere,
};
use glam::DVec3;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{Floats, Input, OnError, map, output};
use crate::errors;

/// A vector argument: three floats.
fn vec3(v: [f64; 3]) -> DVec3 {
    DVec3::from_array(v)
}

/// A pulse shape by name: ``"rectangular"`` (the paper's), ``"half_sine"``, ``"triangular"``
/// (with ``peak_at`` in [0, 1], default 0.5).
pub fn shape(py: Python<'_>, name: &str, peak_at: Option<f64>) -> PyResult<Shape> {
    match (name, peak_at) {
        ("rectangular", None) => Ok(Shape::Rectangular),
        ("half_sine", None) => Ok(Shape::HalfSine),
        ("triangular", p) => {
            let p = p.unwrap_or(0.5);
            if (0.0..=1.0).contains(&p) {
                Ok(Shape::Triangular { peak_at: p })
            } else {
                Err(errors::parameter(
                    py,
                    "peak_at",
                    None,
                    &format!("{p}: must be in [0, 1]"),
                ))
            }
        }
        ("rectangular" | "half_sine", Some(_)) => Err(errors::parameter(
            py,
            "peak_at",
            None,
            "only a triangular pulse has a peak position",
        )),
        _ => Err(errors::parameter(
            py,
            "shape",
            None,
            &format!("`{name}`: must be \"rectangular\", \"half_sine\" or \"triangular\""),
        )),
    }
}

fn mass_model(py: Python<'_>, name: &str) -> PyResult<MassModel> {
    match name {
        "rolling" => Ok(MassModel::Rolling),
        "sliding" => Ok(MassModel::Sliding),
        _ => Err(errors::parameter(
            py,
            "mass_model",
            None,
            &format!(
                "`{name}`: must be \"rolling\" (m_mod = m(1 + 2/5 (r/L)²)) or \"sliding\" (m_mod = m)"
            ),
        )),
    }
}

/// The rolling motion of a grain out of its pocket (θ0, R, L, m_mod, the pivot supports), and
/// the model's answers over numpy arrays.
///
/// Forces are given as F/W and durations in seconds. Every array method takes a scalar, a list
/// or an array of any shape and answers in that shape (a float for a scalar); ``threads=0``
/// uses all cores (the answers are the same), ``errors="nan"`` puts NaN where there is no
/// answer (below the static threshold, λ out of reach) instead of raising ``ParameterError``.
#[pyclass(name = "Pivot", module = "entrain", frozen)]
#[derive(Clone)]
pub struct Pivot {
    /// The model.
    pub inner: Model,
}

fn closed_err(py: Python<'_>, name: &str, i: usize, e: PivotError) -> PyErr {
    errors::pivot_at(py, e, name, i)
}

#[pymethods]
impl Pivot {
    /// The paper's pocket: a grain of diameter ``d_grain`` on three mutually touching spheres
    /// of diameter ``d_bed`` (m), flow at ``angle`` (rad from +x, 0 is across an edge), gravity
    /// ``gravity`` (m/s²) on a bed sloping down by ``slope`` (rad) along the flow.
    #[staticmethod]
    #[pyo3(signature = (d_grain, d_bed, density=7850.0, angle=0.0, gravity=9.81, slope=0.0, mass_model="rolling"))]
    #[allow(clippy::too_many_arguments)]
    fn tetrahedral(
        py: Python<'_>,
        d_grain: f64,
        d_bed: f64,
        density: f64,
        angle: f64,
        gravity: f64,
        slope: f64,
        mass_model: &str,
    ) -> PyResult<Self> {
        let pocket = PocketModel::tetrahedral(d_grain, d_bed).map_err(|e| errors::pivot(py, e))?;
        let mut setting = Setting::horizontal(angle, density)
            .and_then(|s| s.with_slope(slope))
            .map_err(|e| errors::pivot(py, e))?
            .with_mass_model(self::mass_model(py, mass_model)?);
        if !(gravity.is_finite() && gravity > 0.0) {
            return Err(errors::parameter(
                py,
                "gravity",
                None,
                &format!("{gravity}: must be finite and > 0"),
            ));
        }
        setting.gravity *= gravity / 9.81;
        let inner = Model::from_pocket(&pocket, &setting).map_err(|e| errors::pivot(py, e))?;
        Ok(Self { inner })
    }

    /// A pocket from sphere positions: the grain (centre, radius) resting on three supports
    /// (a 3×3 array of centres, three radii), pushed along ``flow`` under ``gravity`` (vectors,
    /// m/s²). The grain must touch each support to within ``contact_tolerance`` of the sum of
    /// radii. Which supports it rolls over follows from statics (``pivoting``).
    #[staticmethod]
    #[pyo3(signature = (grain_centre, grain_radius, support_centres, support_radii, density=7850.0, flow=[1.0, 0.0, 0.0], gravity=[0.0, 0.0, -9.81], mass_model="rolling", contact_tolerance=1e-9))]
    #[allow(clippy::too_many_arguments)]
    fn from_spheres(
        py: Python<'_>,
        grain_centre: [f64; 3],
        grain_radius: f64,
        support_centres: [[f64; 3]; 3],
        support_radii: [f64; 3],
        density: f64,
        flow: [f64; 3],
        gravity: [f64; 3],
        mass_model: &str,
        contact_tolerance: f64,
    ) -> PyResult<Self> {
        let sphere =
            |c: [f64; 3], r: f64| Sphere::new(vec3(c), r).map_err(|e| errors::pivot(py, e));
        let pocket = PocketModel {
            grain: sphere(grain_centre, grain_radius)?,
            supports: [
                sphere(support_centres[0], support_radii[0])?,
                sphere(support_centres[1], support_radii[1])?,
                sphere(support_centres[2], support_radii[2])?,
            ],
        };
        let setting = Setting {
            flow: vec3(flow),
            gravity: vec3(gravity),
            density,
            mass_model: self::mass_model(py, mass_model)?,
            contact_tolerance,
        };
        let inner = Model::from_pocket(&pocket, &setting).map_err(|e| errors::pivot(py, e))?;
        Ok(Self { inner })
    }

    /// The pocket of a scenario (its bed, placement, density and gravity), as its studies see it.
    #[staticmethod]
    #[pyo3(signature = (path, set=None))]
    fn from_scenario(py: Python<'_>, path: PathBuf, set: Option<Vec<String>>) -> PyResult<Self> {
        let loaded = crate::scenario::load(py, &path, set)?;
        Ok(Self {
            inner: loaded.context.pivot,
        })
    }

    /// Pivot angle θ0 (rad).
    #[getter]
    fn theta0(&self) -> f64 {
        self.inner.theta0
    }
    /// Radius of the centre's path about the pivot axis, R (m).
    #[getter]
    fn path_radius(&self) -> f64 {
        self.inner.path_radius
    }
    /// Distance from the grain centre to the axis through the contact points, L (m).
    #[getter]
    fn contact_axis_distance(&self) -> f64 {
        self.inner.contact_axis_distance
    }
    /// Grain diameter d (m).
    #[getter]
    fn diameter(&self) -> f64 {
        self.inner.diameter
    }
    /// Grain mass m (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.mass
    }
    /// Modified mass m_mod (kg).
    #[getter]
    fn modified_mass(&self) -> f64 {
        self.inner.modified_mass
    }
    /// Weight W = m g (N).
    #[getter]
    fn weight(&self) -> f64 {
        self.inner.weight
    }
    /// Free-fall time over one diameter, t_ff = √(2d/g) (s): the paper's time scale.
    #[getter]
    fn t_ff(&self) -> f64 {
        self.inner.free_fall_time()
    }
    /// The smallest steady F/W that moves the grain (the static threshold).
    #[getter]
    fn static_threshold(&self) -> f64 {
        self.inner.static_threshold()
    }
    /// The climb to the crest, R (1 − cos(θ_crest − θ0)) on a level bed (m).
    #[getter]
    fn climb(&self) -> f64 {
        self.inner.climb()
    }
    /// The supports the grain rolls over: indices into the pocket's supports (one or two).
    #[getter]
    fn pivoting(&self) -> Vec<usize> {
        match self.inner.pivoting {
            Pivoting::Pair(i, j) => vec![i, j],
            Pivoting::Single(i) => vec![i],
        }
    }
    /// Unit vector along the pivot axis.
    #[getter]
    fn axis(&self) -> [f64; 3] {
        self.inner.axis.to_array()
    }
    /// Unit vector in the rolling plane, horizontal-most, pointing downstream: the direction a
    /// horizontal push along the flow takes the grain.
    #[getter]
    fn downstream(&self) -> [f64; 3] {
        self.inner.downstream.to_array()
    }
    /// Foot of the perpendicular from the grain centre on the pivot axis (m).
    #[getter]
    fn axis_point(&self) -> [f64; 3] {
        self.inner.axis_point.to_array()
    }

    fn __repr__(&self) -> String {
        let p = &self.inner;
        format!(
            "Pivot(theta0={:.6} rad, path_radius={:.6e} m, modified_mass/mass={:.6}, static_threshold={:.6})",
            p.theta0,
            p.path_radius,
            p.modified_mass / p.mass,
            p.static_threshold()
        )
    }

    /// Critical duration T (s) of a rectangular pulse of F/W ``f_over_w`` for mobility
    /// ``lam``, by the closed form (paper Eq. 5).
    #[pyo3(signature = (f_over_w, lam, errors="raise", threads=1))]
    fn closed_duration(
        &self,
        py: Python<'_>,
        f_over_w: Floats<'_>,
        lam: f64,
        errors: &str,
        threads: usize,
    ) -> PyResult<Py<PyAny>> {
        let on = OnError::parse(py, errors)?;
        let x = Input::of(&f_over_w);
        let (c, w) = (ClosedForm::new(self.inner), self.inner.weight);
        let r = map(py, &x.values, threads, on, |f| c.duration(f * w, lam))?;
        output(
            py,
            r.map_err(|(i, e)| closed_err(py, "f_over_w", i, e))?,
            &x.shape,
        )
    }

    /// The smallest F/W whose rectangular pulse of duration ``duration`` (s) reaches ``lam``,
    /// by the closed form (Eq. 5 inverted).
    #[pyo3(signature = (duration, lam, errors="raise", threads=1))]
    fn closed_force(
        &self,
        py: Python<'_>,
        duration: Floats<'_>,
        lam: f64,
        errors: &str,
        threads: usize,
    ) -> PyResult<Py<PyAny>> {
        let on = OnError::parse(py, errors)?;
        let x = Input::of(&duration);
        let (c, w) = (ClosedForm::new(self.inner), self.inner.weight);
        let r = map(py, &x.values, threads, on, |t| {
            Ok::<_, PivotError>(c.force(t, lam)? / w)
        })?;
        output(
            py,
            r.map_err(|(i, e)| closed_err(py, "duration", i, e))?,
            &x.shape,
        )
    }

    /// The mobility λ a rectangular pulse of F/W ``f_over_w`` and duration ``duration`` (s)
    /// reaches by the closed form (0 at or below the static threshold).
    #[pyo3(signature = (f_over_w, duration, errors="raise", threads=1))]
    fn closed_mobility(
        &self,
        py: Python<'_>,
        f_over_w: Floats<'_>,
        duration: Floats<'_>,
        errors: &str,
        threads: usize,
    ) -> PyResult<Py<PyAny>> {
        let on = OnError::parse(py, errors)?;
        let (pairs, shape) = Input::pair(
            py,
            ("f_over_w", "duration"),
            Input::of(&f_over_w),
            Input::of(&duration),
        )?;
        let (c, w) = (ClosedForm::new(self.inner), self.inner.weight);
        let r = map(py, &pairs, threads, on, |(f, t)| c.mobility(f * w, t))?;
        output(
            py,
            r.map_err(|(i, e)| closed_err(py, "f_over_w", i, e))?,
            &shape,
        )
    }

    /// The shortest duration (s) for which a pulse of ``shape`` and F/W ``f_over_w`` reaches
    /// mobility ``lam``, by the exact rolling model (the equation of motion integrated; to
    /// ``rtol`` relative).
    #[pyo3(signature = (f_over_w, lam, shape="rectangular", peak_at=None, rtol=1e-9, errors="raise", threads=1))]
    #[allow(clippy::too_many_arguments)]
    fn critical_duration(
        &self,
        py: Python<'_>,
        f_over_w: Floats<'_>,
        lam: f64,
        shape: &str,
        peak_at: Option<f64>,
        rtol: f64,
        errors: &str,
        threads: usize,
    ) -> PyResult<Py<PyAny>> {
        let on = OnError::parse(py, errors)?;
        let s = self::shape(py, shape, peak_at)?;
        let x = Input::of(&f_over_w);
        let (p, w, o) = (self.inner, self.inner.weight, Options::decide_only());
        let r = map(py, &x.values, threads, on, |f| {
            exact::critical_duration(&p, s, f * w, lam, &o, rtol)
        })?;
        output(
            py,
            r.map_err(|(i, e)| closed_err(py, "f_over_w", i, e))?,
            &x.shape,
        )
    }

    /// The smallest F/W for which a pulse of ``shape`` and duration ``duration`` (s) reaches
    /// ``lam``, by the exact rolling model.
    #[pyo3(signature = (duration, lam, shape="rectangular", peak_at=None, rtol=1e-9, errors="raise", threads=1))]
    #[allow(clippy::too_many_arguments)]
    fn critical_force(
        &self,
        py: Python<'_>,
        duration: Floats<'_>,
        lam: f64,
        shape: &str,
        peak_at: Option<f64>,
        rtol: f64,
        errors: &str,
        threads: usize,
    ) -> PyResult<Py<PyAny>> {
        let on = OnError::parse(py, errors)?;
        let s = self::shape(py, shape, peak_at)?;
        let x = Input::of(&duration);
        let (p, w, o) = (self.inner, self.inner.weight, Options::decide_only());
        let r = map(py, &x.values, threads, on, |t| {
            Ok::<_, PivotError>(exact::critical_force(&p, s, t, lam, &o, rtol)? / w)
        })?;
        output(
            py,
            r.map_err(|(i, e)| closed_err(py, "duration", i, e))?,
            &x.shape,
        )
    }

    /// The mobility λ that a pulse of ``shape``, F/W ``f_over_w`` and duration ``duration``
    /// (s) reaches by the exact model (λ ≥ 1: the grain passed the crest).
    #[pyo3(signature = (f_over_w, duration, shape="rectangular", peak_at=None, errors="raise", threads=1))]
    #[allow(clippy::too_many_arguments)]
    fn mobility(
        &self,
        py: Python<'_>,
        f_over_w: Floats<'_>,
        duration: Floats<'_>,
        shape: &str,
        peak_at: Option<f64>,
        errors: &str,
        threads: usize,
    ) -> PyResult<Py<PyAny>> {
        let on = OnError::parse(py, errors)?;
        let s = self::shape(py, shape, peak_at)?;
        let (pairs, out_shape) = Input::pair(
            py,
            ("f_over_w", "duration"),
            Input::of(&f_over_w),
            Input::of(&duration),
        )?;
        let (p, w, o) = (self.inner, self.inner.weight, Options::decide_only());
        let r = map(py, &pairs, threads, on, |(f, t)| {
            exact::mobility(&p, s, f * w, t, &o)
        })?;
        output(
            py,
            r.map_err(|(i, e)| closed_err(py, "f_over_w", i, e))?,
            &out_shape,
        )
    }

    /// The pure-Rust loop behind ``critical_duration`` on one thread, for measuring what the
    /// binding costs: returns (the durations, the loop's wall time in s).
    #[pyo3(signature = (f_over_w, lam))]
    fn _rust_loop_critical_duration(
        &self,
        py: Python<'_>,
        f_over_w: Vec<f64>,
        lam: f64,
    ) -> PyResult<(Vec<f64>, f64)> {
        let (p, w, o) = (self.inner, self.inner.weight, Options::decide_only());
        py.detach(|| {
            let clock = std::time::Instant::now();
            let mut out = Vec::with_capacity(f_over_w.len());
            for &f in &f_over_w {
                out.push(exact::critical_duration(
                    &p,
                    Shape::Rectangular,
                    f * w,
                    lam,
                    &o,
                    1e-9,
                )?);
            }
            Ok::<_, PivotError>((out, clock.elapsed().as_secs_f64()))
        })
        .map_err(|e| errors::pivot(py, e))
    }
}

/// The impulse events of a force record (paper Eq. 1): the intervals where the linearly
/// interpolated force ``force`` (N, at increasing times ``time``, s) exceeds ``critical`` (N),
/// crossings interpolated. Returns a dict of arrays ``start``, ``duration``, ``peak``,
/// ``impulse`` (N s, exact for the interpolated record) and ``mean_force``; an event open at
/// either end of the record is clipped to it.
#[pyfunction]
pub fn impulse_events<'py>(
    py: Python<'py>,
    time: Vec<f64>,
    force: Vec<f64>,
    critical: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let events = py
        .detach(|| {
            let series = Series::new(time, force)?;
            entrain_pivot::impulse_events(&series, critical)
        })
        .map_err(|e| errors::pivot(py, e))?;
    let d = PyDict::new(py);
    let col = |f: fn(&entrain_pivot::ImpulseEvent) -> f64| events.iter().map(f).collect::<Vec<_>>();
    d.set_item("start", col(|e| e.start).into_pyarray(py))?;
    d.set_item("duration", col(|e| e.duration).into_pyarray(py))?;
    d.set_item("peak", col(|e| e.peak).into_pyarray(py))?;
    d.set_item("impulse", col(|e| e.impulse).into_pyarray(py))?;
    d.set_item("mean_force", col(|e| e.mean_force()).into_pyarray(py))?;
    Ok(d)
}

/// The rolling geometry of many pockets at once, from sphere positions: grain ``i`` (centre
/// ``grain_centres[i]``, radius ``grain_radii[i]``) resting on the three supports
/// ``support_centres[i]`` (3 × 3) with radii ``support_radii[i]`` (3), all pushed along
/// ``flow`` under ``gravity``.
///
/// A pocket the model refuses (the grain does not touch a support, it would not rest, the
/// flow cannot dislodge it) is not dropped: ``valid[i]`` is False, ``reason[i]`` says why and
/// its numbers are NaN. Returns a dict of arrays: ``theta0`` (rad), ``path_radius`` (m),
/// ``contact_axis_distance`` (m), ``mass`` and ``modified_mass`` (kg), ``static_threshold``
/// (F/W), ``pivot`` ((n, 2) support indices, −1 in the second column for a single support),
/// ``valid`` and ``reason``.
#[pyfunction]
#[pyo3(signature = (grain_centres, grain_radii, support_centres, support_radii, density=7850.0, flow=[1.0, 0.0, 0.0], gravity=[0.0, 0.0, -9.81], mass_model="rolling", contact_tolerance=1e-9, threads=1))]
#[allow(clippy::too_many_arguments)]
pub fn pockets<'py>(
    py: Python<'py>,
    grain_centres: numpy::PyArrayLike2<'py, f64, numpy::AllowTypeChange>,
    grain_radii: numpy::PyArrayLike1<'py, f64, numpy::AllowTypeChange>,
    support_centres: numpy::PyArrayLike3<'py, f64, numpy::AllowTypeChange>,
    support_radii: numpy::PyArrayLike2<'py, f64, numpy::AllowTypeChange>,
    density: f64,
    flow: [f64; 3],
    gravity: [f64; 3],
    mass_model: &str,
    contact_tolerance: f64,
    threads: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let (gc, gr, sc, sr) = (
        grain_centres.as_array(),
        grain_radii.as_array(),
        support_centres.as_array(),
        support_radii.as_array(),
    );
    let n = gc.shape()[0];
    let bad = |name: &str, want: String, got: &[usize]| {
        errors::parameter(py, name, None, &format!("shape {got:?}: must be {want}"))
    };
    if gc.shape() != [n, 3] {
        return Err(bad("grain_centres", "(n, 3)".into(), gc.shape()));
    }
    if gr.shape() != [n] {
        return Err(bad("grain_radii", format!("({n},)"), gr.shape()));
    }
    if sc.shape() != [n, 3, 3] {
        return Err(bad("support_centres", format!("({n}, 3, 3)"), sc.shape()));
    }
    if sr.shape() != [n, 3] {
        return Err(bad("support_radii", format!("({n}, 3)"), sr.shape()));
    }
    let setting = Setting {
        flow: vec3(flow),
        gravity: vec3(gravity),
        density,
        mass_model: self::mass_model(py, mass_model)?,
        contact_tolerance,
    };
    let p3 = |a: [f64; 3]| DVec3::from_array(a);
    let input: Vec<([f64; 4], [[f64; 4]; 3])> = (0..n)
        .map(|i| {
            let s = |k: usize| [sc[[i, k, 0]], sc[[i, k, 1]], sc[[i, k, 2]], sr[[i, k]]];
            (
                [gc[[i, 0]], gc[[i, 1]], gc[[i, 2]], gr[i]],
                [s(0), s(1), s(2)],
            )
        })
        .collect();
    let one = |(g, s): &([f64; 4], [[f64; 4]; 3])| -> Result<Model, PivotError> {
        let sphere = |a: &[f64; 4]| Sphere::new(p3([a[0], a[1], a[2]]), a[3]);
        let pocket = PocketModel {
            grain: sphere(g)?,
            supports: [sphere(&s[0])?, sphere(&s[1])?, sphere(&s[2])?],
        };
        Model::from_pocket(&pocket, &setting)
    };
    let solved: Vec<Result<Model, PivotError>> = if threads == 1 {
        py.detach(|| input.iter().map(one).collect())
    } else {
        use rayon::prelude::*;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| errors::internal(&e.to_string()))?;
        py.detach(|| pool.install(|| input.par_iter().map(one).collect()))
    };
    let field = |f: &dyn Fn(&Model) -> f64| -> Vec<f64> {
        solved
            .iter()
            .map(|r| r.as_ref().map(f).unwrap_or(f64::NAN))
            .collect()
    };
    let d = PyDict::new(py);
    d.set_item("theta0", field(&|m| m.theta0).into_pyarray(py))?;
    d.set_item("path_radius", field(&|m| m.path_radius).into_pyarray(py))?;
    d.set_item(
        "contact_axis_distance",
        field(&|m| m.contact_axis_distance).into_pyarray(py),
    )?;
    d.set_item("mass", field(&|m| m.mass).into_pyarray(py))?;
    d.set_item(
        "modified_mass",
        field(&|m| m.modified_mass).into_pyarray(py),
    )?;
    d.set_item(
        "static_threshold",
        field(&|m| m.static_threshold()).into_pyarray(py),
    )?;
    let mut pivot = numpy::ndarray::Array2::<i64>::from_elem((n, 2), -1);
    for (i, r) in solved.iter().enumerate() {
        if let Ok(m) = r {
            match m.pivoting {
                Pivoting::Pair(a, b) => {
                    pivot[[i, 0]] = a as i64;
                    pivot[[i, 1]] = b as i64;
                }
                Pivoting::Single(a) => pivot[[i, 0]] = a as i64,
            }
        }
    }
    d.set_item("pivot", pivot.into_pyarray(py))?;
    d.set_item(
        "valid",
        solved
            .iter()
            .map(Result::is_ok)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "reason",
        solved
            .iter()
            .map(|r| {
                r.as_ref()
                    .err()
                    .map(ToString::to_string)
                    .unwrap_or_default()
            })
            .collect::<Vec<_>>(),
    )?;
    Ok(d)
}
