//! The DEM from Python: an engine built from a scenario's bed and law (or from arrays), grains
//! added, forces applied, runs stepped, and the state read as numpy arrays.
//!
//! The engine is generic over its contact law (the law is inlined into the step loop); Python
//! holds one behind the object-safe [`Scene`], so the dynamic call happens once per Python
//! call, never per contact.

use std::path::PathBuf;
use std::time::Instant;

use entrain_contact::{ContactLaw, LawVisitor, Plane};
use entrain_dem::{
    DemError, EnergyMode, Engine as DemEngine, ExternalForce, FixedSpheres, TimeStep, Wall,
};
use entrain_pivot::{Forcing, Series};
use glam::DVec3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;
use crate::law::Law;

/// How long one call keeps the GIL released before Python's signals are looked at (s of wall
/// time): short enough that Ctrl-C answers at once, long enough to cost nothing.
const SLICE_S: f64 = 0.05;

/// Why a stepping call returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Reason {
    Done,
    Displacement,
    AtRest,
    TimeLimit,
}

impl Reason {
    fn name(self) -> &'static str {
        match self {
            Reason::Done => "done",
            Reason::Displacement => "displacement",
            Reason::AtRest => "at_rest",
            Reason::TimeLimit => "time_limit",
        }
    }
}

/// What ends a run besides its time limit.
#[derive(Debug, Clone, Copy, Default)]
struct Until {
    /// Body `.0` moved farther than `.1` (m) from where it was when the run started.
    displacement: Option<(usize, f64, DVec3)>,
    /// Every body slower than (speed m/s, spin rad/s) for a duration (s), after all forcing.
    rest: Option<(f64, f64, f64)>,
}

/// An engine whatever its law.
trait Scene: Send + Sync {
    fn add_sphere(&mut self, p: DVec3, r: f64, rho: f64) -> usize;
    fn add_wall(&mut self, w: Wall);
    fn set_velocity(&mut self, i: usize, v: DVec3);
    fn set_angular_velocity(&mut self, i: usize, w: DVec3);
    fn set_position(&mut self, i: usize, p: DVec3);
    fn add_force(&mut self, f: ExternalForce);
    fn clear_forces(&mut self);
    fn resolve(&mut self) -> Result<f64, DemError>;
    /// Steps until `steps` steps were taken, engine time `end`, a stop condition, or `slice`
    /// seconds of wall time; returns the steps taken and why it stopped (`None`: the slice).
    fn advance(
        &mut self,
        steps: u64,
        end: f64,
        until: Until,
        rest_since: &mut Option<f64>,
        slice: f64,
    ) -> Result<(u64, Option<Reason>), DemError>;
    fn len(&self) -> usize;
    fn time(&self) -> f64;
    fn dt(&self) -> f64;
    fn steps(&self) -> u64;
    fn position(&self, i: usize) -> DVec3;
    fn velocity(&self, i: usize) -> DVec3;
    fn angular_velocity(&self, i: usize) -> DVec3;
    fn force(&self, i: usize) -> DVec3;
    fn external_force(&self, i: usize) -> DVec3;
    fn radius(&self, i: usize) -> f64;
    fn mass(&self, i: usize) -> f64;
    fn track_energy(&mut self, on: bool);
    fn set_energy(&mut self, mode: EnergyMode);
    fn energy(&self) -> (f64, f64, f64, f64, f64, f64, f64);
    fn law_name(&self) -> String;
    fn fixed(&self) -> (Vec<DVec3>, Vec<f64>);
    fn boxed_clone(&self) -> Box<dyn Scene>;
}

impl<L: ContactLaw> Scene for DemEngine<L> {
    fn add_sphere(&mut self, p: DVec3, r: f64, rho: f64) -> usize {
        DemEngine::add_sphere(self, p, r, rho)
    }
    fn add_wall(&mut self, w: Wall) {
        DemEngine::add_wall(self, w);
    }
    fn set_velocity(&mut self, i: usize, v: DVec3) {
        DemEngine::set_velocity(self, i, v)
    }
    fn set_angular_velocity(&mut self, i: usize, w: DVec3) {
        DemEngine::set_angular_velocity(self, i, w)
    }
    fn set_position(&mut self, i: usize, p: DVec3) {
        DemEngine::set_position(self, i, p)
    }
    fn add_force(&mut self, f: ExternalForce) {
        DemEngine::add_force(self, f)
    }
    fn clear_forces(&mut self) {
        DemEngine::clear_forces(self)
    }
    fn resolve(&mut self) -> Result<f64, DemError> {
        DemEngine::resolve(self)
    }
    fn advance(
        &mut self,
        steps: u64,
        end: f64,
        until: Until,
        rest_since: &mut Option<f64>,
        slice: f64,
    ) -> Result<(u64, Option<Reason>), DemError> {
        let dt = DemEngine::resolve(self)?;
        let clock = Instant::now();
        let mut taken = 0;
        while taken < steps {
            if self.time() >= end - 0.5 * dt {
                return Ok((taken, Some(Reason::TimeLimit)));
            }
            self.step()?;
            taken += 1;
            if let Some((b, d, from)) = until.displacement
                && (self.position(b) - from).length() > d
            {
                return Ok((taken, Some(Reason::Displacement)));
            }
            if let Some((speed, spin, duration)) = until.rest {
                let t = self.time();
                let still = t >= DemEngine::forcing_end(self)
                    && (0..DemEngine::len(self)).all(|i| {
                        self.velocity(i).length() < speed
                            && self.angular_velocity(i).length() < spin
                    });
                match (still, *rest_since) {
                    (false, _) => *rest_since = None,
                    (true, None) => *rest_since = Some(t),
                    (true, Some(t0)) if t - t0 >= duration => {
                        return Ok((taken, Some(Reason::AtRest)));
                    }
                    (true, Some(_)) => {}
                }
            }
            // The clock is read every 256 steps: a read costs about as much as a light step.
            if taken % 256 == 0 && clock.elapsed().as_secs_f64() > slice {
                return Ok((taken, None));
            }
        }
        Ok((taken, Some(Reason::Done)))
    }
    fn len(&self) -> usize {
        DemEngine::len(self)
    }
    fn time(&self) -> f64 {
        DemEngine::time(self)
    }
    fn dt(&self) -> f64 {
        DemEngine::dt(self)
    }
    fn steps(&self) -> u64 {
        DemEngine::steps(self)
    }
    fn position(&self, i: usize) -> DVec3 {
        DemEngine::position(self, i)
    }
    fn velocity(&self, i: usize) -> DVec3 {
        DemEngine::velocity(self, i)
    }
    fn angular_velocity(&self, i: usize) -> DVec3 {
        DemEngine::angular_velocity(self, i)
    }
    fn force(&self, i: usize) -> DVec3 {
        DemEngine::force(self, i)
    }
    fn external_force(&self, i: usize) -> DVec3 {
        DemEngine::external_force(self, i)
    }
    fn radius(&self, i: usize) -> f64 {
        DemEngine::radius(self, i)
    }
    fn mass(&self, i: usize) -> f64 {
        DemEngine::mass(self, i)
    }
    fn track_energy(&mut self, on: bool) {
        DemEngine::track_energy(self, on)
    }
    fn set_energy(&mut self, mode: EnergyMode) {
        DemEngine::set_energy(self, mode)
    }
    fn energy(&self) -> (f64, f64, f64, f64, f64, f64, f64) {
        let (kt, kr, pot, stored) = self.energy_parts();
        let a = DemEngine::energy(self);
        (kt, kr, pot, stored, a.external_work, a.viscous, a.slip)
    }
    fn law_name(&self) -> String {
        self.law().name()
    }
    fn fixed(&self) -> (Vec<DVec3>, Vec<f64>) {
        let f = self.fixed_spheres();
        (f.centres().to_vec(), f.radii().to_vec())
    }
    fn boxed_clone(&self) -> Box<dyn Scene> {
        Box::new(self.clone())
    }
}

/// Builds an engine for the law a spec names.
struct Build {
    bed: FixedSpheres,
    gravity: DVec3,
    step: TimeStep,
    coordination: usize,
}

impl LawVisitor for Build {
    type Output = Box<dyn Scene>;
    fn visit<L: ContactLaw>(self, law: L) -> Box<dyn Scene> {
        Box::new(
            DemEngine::new(law, self.bed, self.gravity, self.step)
                .with_coordination(self.coordination),
        )
    }
}

/// A discrete-element engine: fixed bed spheres, mobile spheres, walls, external forces.
///
/// Indices of mobile spheres count from 0 in the order they were added. Vectors are 3-element
/// sequences; the state is read as ``(n, 3)`` float64 arrays. ``run_for`` and ``run_until``
/// step in Rust with the GIL released and answer Ctrl-C within about 50 ms
/// (``KeyboardInterrupt``; the engine keeps the state reached).
#[pyclass(name = "Engine", module = "entrain")]
pub struct Engine {
    scene: Box<dyn Scene>,
}

fn finite3(py: Python<'_>, name: &str, v: [f64; 3]) -> PyResult<DVec3> {
    let d = DVec3::from_array(v);
    if d.is_finite() {
        Ok(d)
    } else {
        Err(errors::parameter(
            py,
            name,
            None,
            &format!("{v:?}: must be finite"),
        ))
    }
}

fn positive(py: Python<'_>, name: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(errors::parameter(
            py,
            name,
            None,
            &format!("{v}: must be finite and > 0"),
        ))
    }
}

fn step_policy(py: Python<'_>, dt: Option<f64>, safety: f64) -> PyResult<TimeStep> {
    match dt {
        Some(dt) => Ok(TimeStep::Fixed(positive(py, "dt", dt)?)),
        None if safety > 0.0 && safety <= 1.0 => Ok(TimeStep::Auto { safety }),
        None => Err(errors::parameter(
            py,
            "safety",
            None,
            &format!("{safety}: must be in (0, 1]"),
        )),
    }
}

impl Engine {
    fn body(&self, py: Python<'_>, i: usize) -> PyResult<usize> {
        if i < self.scene.len() {
            Ok(i)
        } else {
            Err(errors::parameter(
                py,
                "body",
                None,
                &format!("{i}: the engine has {} mobile bodies", self.scene.len()),
            ))
        }
    }

    fn rows<'py>(&self, py: Python<'py>, f: impl Fn(usize) -> DVec3) -> Bound<'py, PyArray2<f64>> {
        let n = self.scene.len();
        let mut a = Array2::<f64>::zeros((n, 3));
        for i in 0..n {
            let v = f(i);
            a[[i, 0]] = v.x;
            a[[i, 1]] = v.y;
            a[[i, 2]] = v.z;
        }
        a.into_pyarray(py)
    }

    /// Steps in slices with the GIL released until `steps`, `end` or a stop condition.
    fn drive(&mut self, py: Python<'_>, steps: u64, end: f64, until: Until) -> PyResult<Reason> {
        let mut left = steps;
        let mut rest_since = None;
        loop {
            let scene = &mut self.scene;
            let (taken, reason) = py
                .detach(|| scene.advance(left, end, until, &mut rest_since, SLICE_S))
                .map_err(|e| errors::dem(py, e))?;
            left -= taken;
            if let Some(r) = reason {
                return Ok(r);
            }
            py.check_signals()?;
        }
    }
}

#[pymethods]
impl Engine {
    /// An engine with ``law`` on a bed of fixed spheres (``bed_centres``: (n, 3) m,
    /// ``bed_radii``: n m; none for an empty bed), gravity (m/s²), and a step: ``dt`` (s,
    /// refused above the stability limit) or ``safety`` times that limit, resolved when the
    /// first step is taken (``coordination``: the contacts per body the limit assumes).
    #[new]
    #[pyo3(signature = (law, bed_centres=None, bed_radii=None, gravity=[0.0, 0.0, -9.81], dt=None, safety=0.5, coordination=3))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        law: &Law,
        bed_centres: Option<Vec<[f64; 3]>>,
        bed_radii: Option<Vec<f64>>,
        gravity: [f64; 3],
        dt: Option<f64>,
        safety: f64,
        coordination: usize,
    ) -> PyResult<Self> {
        let centres = bed_centres.unwrap_or_default();
        let radii = bed_radii.unwrap_or_default();
        if centres.len() != radii.len() {
            return Err(errors::parameter(
                py,
                "bed_radii",
                None,
                &format!("{} radii for {} centres", radii.len(), centres.len()),
            ));
        }
        let mut c = Vec::with_capacity(centres.len());
        for (i, (p, r)) in centres.iter().zip(&radii).enumerate() {
            let p = DVec3::from_array(*p);
            if !p.is_finite() {
                return Err(errors::parameter(
                    py,
                    "bed_centres",
                    Some(i),
                    "must be finite",
                ));
            }
            if !(r.is_finite() && *r > 0.0) {
                return Err(errors::parameter(
                    py,
                    "bed_radii",
                    Some(i),
                    "must be finite and > 0",
                ));
            }
            c.push(p);
        }
        if !(1..=entrain_runner::scenario::MAX_COORDINATION).contains(&coordination) {
            return Err(errors::parameter(
                py,
                "coordination",
                None,
                &format!("{coordination}: must be in [1, 1000]"),
            ));
        }
        let build = Build {
            bed: FixedSpheres::new(c, radii),
            gravity: finite3(py, "gravity", gravity)?,
            step: step_policy(py, dt, safety)?,
            coordination,
        };
        let scene = law.spec.build(build).map_err(|e| errors::contact(py, e))?;
        Ok(Self { scene })
    }

    /// The DEM scene of a scenario as its studies build it: its bed (fixed spheres and walls),
    /// law, gravity and step policy, and — with ``grain=True`` — the grain at rest in its
    /// pocket as body 0, settled for the scenario's settling time when ``settle=True``.
    #[staticmethod]
    #[pyo3(signature = (path, set=None, grain=true, settle=true))]
    fn from_scenario(
        py: Python<'_>,
        path: PathBuf,
        set: Option<Vec<String>>,
        grain: bool,
        settle: bool,
    ) -> PyResult<Self> {
        let loaded = crate::scenario::load(py, &path, set)?;
        let c = &loaded.context;
        let build = Build {
            bed: FixedSpheres::from_bed(&c.bed),
            gravity: DVec3::new(0.0, 0.0, -c.gravity),
            step: c.control.step,
            coordination: c.control.coordination,
        };
        let mut scene = c.law.build(build).map_err(|e| errors::contact(py, e))?;
        for w in Wall::from_bed(&c.bed) {
            scene.add_wall(w);
        }
        let mut engine = Self { scene };
        if grain {
            let pl = c.placement();
            engine
                .scene
                .add_sphere(pl.pocket.rest, 0.5 * pl.grain_diameter(), c.density);
            if settle {
                let end = c.control.settle_s;
                engine.drive(py, u64::MAX, end, Until::default())?;
            }
        }
        Ok(engine)
    }

    /// A copy of the engine (state, contacts' history, forces): trials from one settled state.
    fn copy(&self) -> Self {
        Self {
            scene: self.scene.boxed_clone(),
        }
    }

    /// Adds a solid sphere at rest at ``position`` (m) with ``radius`` (m) and ``density``
    /// (kg/m³); returns its index.
    fn add_sphere(
        &mut self,
        py: Python<'_>,
        position: [f64; 3],
        radius: f64,
        density: f64,
    ) -> PyResult<usize> {
        let p = finite3(py, "position", position)?;
        let r = positive(py, "radius", radius)?;
        let rho = positive(py, "density", density)?;
        Ok(self.scene.add_sphere(p, r, rho))
    }

    /// Adds a fixed plane through ``point`` with the spheres on the side ``normal`` points to.
    fn add_plane(&mut self, py: Python<'_>, point: [f64; 3], normal: [f64; 3]) -> PyResult<()> {
        let plane = Plane::new(finite3(py, "point", point)?, finite3(py, "normal", normal)?)
            .map_err(|e| errors::contact(py, e))?;
        self.scene.add_wall(Wall::Plane(plane));
        Ok(())
    }

    /// Sets body ``body``'s velocity (m/s).
    fn set_velocity(&mut self, py: Python<'_>, body: usize, velocity: [f64; 3]) -> PyResult<()> {
        let (i, v) = (self.body(py, body)?, finite3(py, "velocity", velocity)?);
        self.scene.set_velocity(i, v);
        Ok(())
    }

    /// Sets body ``body``'s angular velocity (rad/s).
    fn set_angular_velocity(
        &mut self,
        py: Python<'_>,
        body: usize,
        angular_velocity: [f64; 3],
    ) -> PyResult<()> {
        let (i, w) = (
            self.body(py, body)?,
            finite3(py, "angular_velocity", angular_velocity)?,
        );
        self.scene.set_angular_velocity(i, w);
        Ok(())
    }

    /// Moves body ``body`` to ``position`` (m).
    fn set_position(&mut self, py: Python<'_>, body: usize, position: [f64; 3]) -> PyResult<()> {
        let (i, p) = (self.body(py, body)?, finite3(py, "position", position)?);
        self.scene.set_position(i, p);
        Ok(())
    }

    /// A force pulse on ``body`` along ``direction``: ``amplitude`` (N) for ``duration`` (s)
    /// with ``shape`` (see ``Pivot.critical_duration``), starting ``start`` s from now.
    #[pyo3(signature = (body, direction, amplitude, duration, start=0.0, shape="rectangular", peak_at=None))]
    #[allow(clippy::too_many_arguments)]
    fn add_pulse(
        &mut self,
        py: Python<'_>,
        body: usize,
        direction: [f64; 3],
        amplitude: f64,
        duration: f64,
        start: f64,
        shape: &str,
        peak_at: Option<f64>,
    ) -> PyResult<()> {
        let s = crate::rolling::shape(py, shape, peak_at)?;
        let history = Forcing::pulse(s, amplitude, duration).map_err(|e| errors::pivot(py, e))?;
        self.force(py, body, direction, history, start)
    }

    /// A tabulated force on ``body`` along ``direction``: ``force`` (N) at ``time`` (s,
    /// increasing, counted from ``start`` s from now), linear between samples, zero after.
    #[pyo3(signature = (body, direction, time, force, start=0.0))]
    fn add_record(
        &mut self,
        py: Python<'_>,
        body: usize,
        direction: [f64; 3],
        time: Vec<f64>,
        force: Vec<f64>,
        start: f64,
    ) -> PyResult<()> {
        let series = Series::new(time, force).map_err(|e| errors::pivot(py, e))?;
        self.force(py, body, direction, Forcing::Tabulated(series), start)
    }

    /// Removes every external force.
    fn clear_forces(&mut self) {
        self.scene.clear_forces();
    }

    /// Resolves the step policy now (it is otherwise resolved at the first step); returns dt (s).
    fn resolve(&mut self, py: Python<'_>) -> PyResult<f64> {
        self.scene.resolve().map_err(|e| errors::dem(py, e))
    }

    /// Takes ``n`` steps.
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        self.drive(py, n, f64::INFINITY, Until::default())?;
        Ok(())
    }

    /// Runs for ``duration`` (s).
    fn run_for(&mut self, py: Python<'_>, duration: f64) -> PyResult<()> {
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(errors::parameter(
                py,
                "duration",
                None,
                "must be finite and ≥ 0",
            ));
        }
        let end = self.scene.time() + duration;
        self.drive(py, u64::MAX, end, Until::default())?;
        Ok(())
    }

    /// Runs until body ``body`` has moved more than ``displacement`` (m) from where it is now,
    /// or — with ``rest_speed`` — until every body stays slower than ``rest_speed`` (m/s) and
    /// ``rest_spin`` (rad/s) for ``rest_duration`` (s) after all forcing ended, or for at most
    /// ``limit`` (s). Returns why it stopped: ``"displacement"``, ``"at_rest"`` or
    /// ``"time_limit"``.
    #[pyo3(signature = (limit, body=0, displacement=None, rest_speed=None, rest_spin=f64::INFINITY, rest_duration=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn run_until(
        &mut self,
        py: Python<'_>,
        limit: f64,
        body: usize,
        displacement: Option<f64>,
        rest_speed: Option<f64>,
        rest_spin: f64,
        rest_duration: f64,
    ) -> PyResult<&'static str> {
        let limit = positive(py, "limit", limit)?;
        let mut until = Until::default();
        if let Some(d) = displacement {
            let b = self.body(py, body)?;
            until.displacement =
                Some((b, positive(py, "displacement", d)?, self.scene.position(b)));
        }
        if let Some(s) = rest_speed {
            let spin_ok = rest_spin > 0.0;
            let duration_ok = rest_duration >= 0.0 && rest_duration.is_finite();
            if !(spin_ok && duration_ok) {
                return Err(errors::parameter(
                    py,
                    "rest_spin",
                    None,
                    "rest_spin must be > 0 and rest_duration finite and ≥ 0",
                ));
            }
            until.rest = Some((positive(py, "rest_speed", s)?, rest_spin, rest_duration));
        }
        let end = self.scene.time() + limit;
        Ok(self.drive(py, u64::MAX, end, until)?.name())
    }

    /// Mobile bodies.
    fn __len__(&self) -> usize {
        self.scene.len()
    }
    /// Engine time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.scene.time()
    }
    /// The step (s); 0 before it is resolved.
    #[getter]
    fn dt(&self) -> f64 {
        self.scene.dt()
    }
    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.scene.steps()
    }
    /// The law's name.
    #[getter]
    fn law(&self) -> String {
        self.scene.law_name()
    }
    /// Positions of the mobile bodies, (n, 3) m.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |i| self.scene.position(i))
    }
    /// Velocities, (n, 3) m/s.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |i| self.scene.velocity(i))
    }
    /// Angular velocities, (n, 3) rad/s.
    #[getter]
    fn angular_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |i| self.scene.angular_velocity(i))
    }
    /// The contact force on each body at the last evaluation (bed, walls and other bodies,
    /// dashpots and friction included; neither gravity nor external forces), (n, 3) N.
    #[getter]
    fn contact_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |i| self.scene.force(i) - self.scene.external_force(i))
    }
    /// The external force on each body at the last evaluation (its mean over the kick), (n, 3) N.
    #[getter]
    fn external_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |i| self.scene.external_force(i))
    }
    /// Radii of the mobile bodies (m).
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        (0..self.scene.len())
            .map(|i| self.scene.radius(i))
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }
    /// Masses of the mobile bodies (kg).
    #[getter]
    fn masses<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        (0..self.scene.len())
            .map(|i| self.scene.mass(i))
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }
    /// The fixed bed: (centres (m, 3) m, radii (m,) m).
    #[getter]
    fn bed<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray2<f64>>, Bound<'py, numpy::PyArray1<f64>>) {
        let (c, r) = self.scene.fixed();
        let mut a = Array2::<f64>::zeros((c.len(), 3));
        for (i, p) in c.iter().enumerate() {
            a[[i, 0]] = p.x;
            a[[i, 1]] = p.y;
            a[[i, 2]] = p.z;
        }
        (a.into_pyarray(py), r.into_pyarray(py))
    }

    /// Keeps the energy account (external work, dashpot and slip losses) from now on; off by
    /// default because it costs the step a few per cent.
    fn track_energy(&mut self, on: bool) {
        self.scene.track_energy(on);
    }

    /// How much of the energy account a step keeps from now on: ``"account"`` (what
    /// ``track_energy(True)`` keeps: external work, dashpot and slip losses, and the check that
    /// stops a run whose energy grows), ``"guard"`` (the external work and that check alone —
    /// what a threshold search's trials keep: a blow-up still stops the run, for a few per cent
    /// over ``"off"``) or ``"off"`` (the default here). The motion is the same in every mode.
    fn set_energy(&mut self, py: Python<'_>, mode: &str) -> PyResult<()> {
        let mode = match mode {
            "account" => EnergyMode::Account,
            "guard" => EnergyMode::Guard,
            "off" => EnergyMode::Off,
            other => {
                return Err(errors::parameter(
                    py,
                    "mode",
                    None,
                    &format!("{other:?}: must be \"account\", \"guard\" or \"off\""),
                ));
            }
        };
        self.scene.set_energy(mode);
        Ok(())
    }

    /// The energies (J): ``kinetic`` (translational), ``rotational``, ``potential``
    /// (−m g·x), ``stored`` (in contacts), and, while the account is kept, the cumulative
    /// ``external_work``, ``viscous`` and ``slip`` losses (0 while it is not kept; under
    /// ``set_energy("guard")`` only ``external_work`` grows).
    fn energies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (kt, kr, pot, stored, work, viscous, slip) = self.scene.energy();
        let d = PyDict::new(py);
        d.set_item("kinetic", kt)?;
        d.set_item("rotational", kr)?;
        d.set_item("potential", pot)?;
        d.set_item("stored", stored)?;
        d.set_item("mechanical", kt + kr + pot + stored)?;
        d.set_item("external_work", work)?;
        d.set_item("viscous", viscous)?;
        d.set_item("slip", slip)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Engine(law={}, bodies={}, t={:e} s, steps={}, dt={:e} s)",
            self.scene.law_name(),
            self.scene.len(),
            self.scene.time(),
            self.scene.steps(),
            self.scene.dt()
        )
    }
}

impl Engine {
    fn force(
        &mut self,
        py: Python<'_>,
        body: usize,
        direction: [f64; 3],
        history: Forcing,
        start: f64,
    ) -> PyResult<()> {
        let i = self.body(py, body)?;
        let d = finite3(py, "direction", direction)?;
        if d.length() == 0.0 {
            return Err(errors::parameter(py, "direction", None, "must not be zero"));
        }
        if !(start.is_finite() && start >= 0.0) {
            return Err(errors::parameter(
                py,
                "start",
                None,
                "must be finite and ≥ 0",
            ));
        }
        self.scene.add_force(ExternalForce {
            body: i,
            direction: d.normalize(),
            history,
            start: self.scene.time() + start,
        });
        Ok(())
    }
}
