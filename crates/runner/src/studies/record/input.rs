//! The record a Record study drives the pocket with: read from a CSV file (time, then F/W,
//! force components in N, or flow-velocity components in m/s), or made (the pivot crate's
//! seeded Ornstein–Uhlenbeck record, or a sum of pulses); velocity becomes force through a
//! stated drag-and-lift model.

use std::path::{Path, PathBuf};

use entrain_pivot::{Series, TurbulentRecord};
use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::RunnerError;
use crate::context::Context;

/// Where the record comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Source {
    /// A CSV file.
    Csv(CsvRecord),
    /// A seeded synthetic turbulent record.
    Synthetic(Synthetic),
    /// A sum of rectangular pulses.
    Pulses(PulseTrain),
}

/// A CSV record: a time column and value columns, named in its header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CsvRecord {
    /// The file, relative to the scenario's folder.
    pub file: String,
    /// The time column (s). Default `t_s`.
    #[serde(default = "default_time")]
    pub time: String,
    /// What the other columns hold.
    pub values: Values,
}

fn default_time() -> String {
    "t_s".into()
}

/// The values of a CSV record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Values {
    /// The force along the pocket's flow over the grain's weight, F/W (one column).
    FOverW(String),
    /// The force on the grain (N): three columns, its components along the pocket's flow,
    /// across it (to the left looking downstream, z × flow) and up.
    Force(String, String, String),
    /// The flow velocity at the grain (m/s): three columns, streamwise (along the pocket's
    /// flow), spanwise (z × flow) and vertical, as a velocimeter reports them; force by
    /// [`FlowForce`].
    Velocity(String, String, String),
}

/// A seeded synthetic record (`entrain_pivot::TurbulentRecord`): the streamwise velocity
/// u = 1 + intensity · X with X an Ornstein–Uhlenbeck process, and F ∝ u|u| with mean
/// `mean_f_over_w` · W.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Synthetic {
    /// Mean force over the weight, in [0, 1e3].
    pub mean_f_over_w: f64,
    /// Turbulence intensity (std of u over its mean), in [0, 10].
    pub intensity: f64,
    /// Integral time scale of the fluctuations (s), > 0.
    pub integral_time_s: f64,
    /// Length of the record (s), > 0.
    pub duration_s: f64,
    /// Sampling interval (s), > 0, at most a tenth of the integral time.
    pub dt_s: f64,
    /// Seed.
    #[serde(default)]
    pub seed: u64,
}

/// A sum of rectangular pulses, sampled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PulseTrain {
    /// The pulses: (start s, F/W, duration s).
    pub pulses: Vec<(f64, f64, f64)>,
    /// Length of the record (s), ≥ the last pulse's end.
    pub duration_s: f64,
    /// Sampling interval (s), > 0: each pulse edge is a ramp of one interval.
    pub dt_s: f64,
}

/// How a flow velocity u becomes a force on the exposed grain: drag F_D = ½ ρ_f C_D A |u| u
/// along u, lift F_L = ½ ρ_f C_L A u_s² up (u_s the streamwise component, along the pocket's
/// flow), and with `buoyancy` the fluid's upthrust ρ_f V g. A = `area` (m²), default the
/// grain's whole frontal area π d²/4 times `exposure` (the convention: the fraction of it that
/// stands above its neighbours into the flow).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FlowForce {
    /// ρ_f (kg/m³), in (0, 2e4]. Default 1.20 (air at 20 °C).
    pub fluid_density: f64,
    /// C_D, in [0, 10]. Default 0.44 (a sphere, 10³ < Re < 2·10⁵).
    pub drag: f64,
    /// C_L, in [0, 10]. Default 0 (drag only, as the paper's pushes).
    pub lift: f64,
    /// A (m²); default the frontal area times `exposure`.
    pub area: Option<f64>,
    /// The exposed fraction of the frontal area, in (0, 1]. Default 1.
    pub exposure: f64,
    /// Add the fluid's upthrust ρ_f V g (for water). Default false.
    pub buoyancy: bool,
}

impl Default for FlowForce {
    fn default() -> Self {
        Self {
            fluid_density: 1.20,
            drag: 0.44,
            lift: 0.0,
            area: None,
            exposure: 1.0,
            buoyancy: false,
        }
    }
}

/// A record as the models take it: the force along the pocket's flow (N), the lift (N, up) and
/// the whole force vector (N), at each sample time (s).
#[derive(Debug, Clone, PartialEq)]
pub struct Loads {
    /// Sample times (s), strictly increasing.
    pub times: Vec<f64>,
    /// The force along the flow (N).
    pub along: Vec<f64>,
    /// The vertical force (N, up): lift and upthrust; all zero for an F/W record.
    pub up: Vec<f64>,
    /// The whole force (N).
    pub vector: Vec<DVec3>,
}

impl Loads {
    /// The force along the flow as a record of the rolling model.
    pub fn along_series(&self) -> Result<Series, RunnerError> {
        Ok(Series::new(self.times.clone(), self.along.clone())?)
    }

    /// Whether there is a vertical force at all.
    pub fn has_up(&self) -> bool {
        self.up.iter().any(|&u| u != 0.0)
    }

    /// When the record ends (s).
    pub fn end(&self) -> f64 {
        *self.times.last().unwrap_or(&0.0)
    }

    /// How many samples lie inside (start, end) (s).
    pub fn samples_within(&self, start: f64, end: f64) -> usize {
        let lo = self.times.partition_point(|&t| t <= start);
        let hi = self.times.partition_point(|&t| t < end);
        hi.saturating_sub(lo)
    }
}

/// A bad record: the file, the line (1-based, the header is line 1) and column, and what.
fn bad(file: &Path, line: usize, column: &str, what: String) -> RunnerError {
    RunnerError::Record {
        file: file.to_path_buf(),
        line,
        column: column.into(),
        message: what,
    }
}

/// Largest time step over the median one before the record is said to have a gap.
const GAP: f64 = 10.0;
/// The fewest samples a record may have.
const MIN_SAMPLES: usize = 3;

/// Reads a CSV record: the header names the columns; every value finite; times strictly
/// increasing without gaps (no step more than ten times the median).
fn read_csv(path: &Path, spec: &CsvRecord) -> Result<(Vec<f64>, Vec<Vec<f64>>), RunnerError> {
    let names: Vec<&str> = match &spec.values {
        Values::FOverW(a) => vec![a],
        Values::Force(a, b, c) | Values::Velocity(a, b, c) => vec![a, b, c],
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| bad(path, 0, "", format!("cannot read: {e}")))?;
    let header = reader
        .headers()
        .map_err(|e| bad(path, 1, "", format!("no header: {e}")))?
        .clone();
    let index = |name: &str| {
        header.iter().position(|h| h == name).ok_or_else(|| {
            bad(
                path,
                1,
                name,
                format!(
                    "no column `{name}` (the header has: {})",
                    header.iter().collect::<Vec<_>>().join(", ")
                ),
            )
        })
    };
    let it = index(&spec.time)?;
    let iv: Vec<usize> = names.iter().map(|n| index(n)).collect::<Result<_, _>>()?;
    let (mut times, mut values) = (vec![], vec![vec![]; names.len()]);
    for (k, record) in reader.records().enumerate() {
        let line = k + 2;
        let record = record.map_err(|e| bad(path, line, "", format!("{e}")))?;
        let cell = |i: usize, name: &str| -> Result<f64, RunnerError> {
            let text = record.get(i).unwrap_or("");
            let x: f64 = text
                .parse()
                .map_err(|_| bad(path, line, name, format!("`{text}` is not a number")))?;
            if x.is_finite() {
                Ok(x)
            } else {
                Err(bad(path, line, name, format!("{text} is not finite")))
            }
        };
        let t = cell(it, &spec.time)?;
        if let Some(&before) = times.last()
            && t <= before
        {
            return Err(bad(
                path,
                line,
                &spec.time,
                format!(
                    "time {t} is not after the one before ({before}): the record must be sorted in time"
                ),
            ));
        }
        times.push(t);
        for (j, (&i, name)) in iv.iter().zip(&names).enumerate() {
            values[j].push(cell(i, name)?);
        }
    }
    if times.len() < MIN_SAMPLES {
        return Err(bad(
            path,
            times.len() + 1,
            &spec.time,
            format!(
                "{} samples: a record needs at least {MIN_SAMPLES}",
                times.len()
            ),
        ));
    }
    let mut steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let gaps = steps.clone();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    if let Some(k) = gaps.iter().position(|&d| d > GAP * median) {
        return Err(bad(
            path,
            k + 3,
            &spec.time,
            format!(
                "a gap: {:e} s from the sample before, {GAP} times the record's median step {median:e} s (resample it, or split the record)",
                gaps[k]
            ),
        ));
    }
    Ok((times, values))
}

/// The most a value of a record may be: F/W 1e6, a force 1e6 W, a speed 340 m/s (subsonic, the
/// drag law's range): beyond, the units are taken to be wrong.
const MAX_F_OVER_W: f64 = 1e6;
const MAX_SPEED: f64 = 340.0;

/// Loads the record of `source` for the pocket of `ctx`, checked.
pub fn load(ctx: &Context, source: &Source, flow: &FlowForce) -> Result<Loads, RunnerError> {
    let w = ctx.units.weight;
    let along_dir = ctx.placement().flow.normalize_or_zero();
    match source {
        Source::Synthetic(s) => {
            let series = TurbulentRecord {
                mean_force: s.mean_f_over_w * w,
                intensity: s.intensity,
                integral_time: s.integral_time_s,
                dt: s.dt_s,
                duration: s.duration_s,
                seed: s.seed,
            }
            .generate()?;
            Ok(from_along(
                series.times().to_vec(),
                series.forces().to_vec(),
                along_dir,
            ))
        }
        Source::Pulses(p) => {
            let n = (p.duration_s / p.dt_s).floor() as usize + 1;
            let times: Vec<f64> = (0..n).map(|k| k as f64 * p.dt_s).collect();
            let along = times
                .iter()
                .map(|&t| {
                    p.pulses
                        .iter()
                        .filter(|&&(start, _, d)| t >= start && t < start + d)
                        .map(|&(_, f, _)| f * w)
                        .sum()
                })
                .collect();
            Ok(from_along(times, along, along_dir))
        }
        Source::Csv(c) => {
            let path = resolve(ctx, &c.file);
            let (times, v) = read_csv(&path, c)?;
            let too_big = |vals: &[f64], max: f64| vals.iter().position(|x| x.abs() > max);
            match &c.values {
                Values::FOverW(name) => {
                    if let Some(k) = too_big(&v[0], MAX_F_OVER_W) {
                        return Err(bad(
                            &path,
                            k + 2,
                            name,
                            format!(
                                "F/W = {} is beyond 1e6: is the column a force in N, or in other units?",
                                v[0][k]
                            ),
                        ));
                    }
                    let along = v[0].iter().map(|f| f * w).collect();
                    Ok(from_along(times, along, along_dir))
                }
                Values::Force(a, b, cz) => {
                    for (col, vals) in [a, b, cz].iter().zip(&v) {
                        if let Some(k) = too_big(vals, MAX_F_OVER_W * w) {
                            return Err(bad(
                                &path,
                                k + 2,
                                col,
                                format!(
                                    "{} N is beyond 1e6 times the grain's weight ({w:e} N): are the units N?",
                                    vals[k]
                                ),
                            ));
                        }
                    }
                    let vector: Vec<DVec3> = (0..times.len())
                        .map(|k| world(v[0][k], v[1][k], v[2][k], along_dir))
                        .collect();
                    Ok(from_vectors(times, vector, along_dir))
                }
                Values::Velocity(a, b, cz) => {
                    for (col, vals) in [a, b, cz].iter().zip(&v) {
                        if let Some(k) = too_big(vals, MAX_SPEED) {
                            return Err(bad(
                                &path,
                                k + 2,
                                col,
                                format!(
                                    "{} m/s is beyond the speed of sound: are the units m/s?",
                                    vals[k]
                                ),
                            ));
                        }
                    }
                    let vector = (0..times.len())
                        .map(|k| {
                            flow_force(
                                ctx,
                                flow,
                                world(v[0][k], v[1][k], v[2][k], along_dir),
                                along_dir,
                            )
                        })
                        .collect();
                    Ok(from_vectors(times, vector, along_dir))
                }
            }
        }
    }
}

/// A path of the scenario, relative to its folder.
pub fn resolve(ctx: &Context, file: &str) -> PathBuf {
    ctx.file.parent().unwrap_or(Path::new(".")).join(file)
}

/// A vector given along the flow `along` (horizontal, unit), across it (z × flow) and up, in
/// the scenario's frame.
fn world(streamwise: f64, spanwise: f64, vertical: f64, along: DVec3) -> DVec3 {
    let across = DVec3::Z.cross(along).normalize_or_zero();
    streamwise * along + spanwise * across + vertical * DVec3::Z
}

fn from_along(times: Vec<f64>, along: Vec<f64>, dir: DVec3) -> Loads {
    let vector = along.iter().map(|&f| f * dir).collect();
    Loads {
        up: vec![0.0; times.len()],
        times,
        along,
        vector,
    }
}

fn from_vectors(times: Vec<f64>, vector: Vec<DVec3>, dir: DVec3) -> Loads {
    Loads {
        along: vector.iter().map(|v| v.dot(dir)).collect(),
        up: vector.iter().map(|v| v.z).collect(),
        times,
        vector,
    }
}

/// The force of a flow velocity `u` (m/s) on the grain of `ctx` (see [`FlowForce`]).
pub fn flow_force(ctx: &Context, f: &FlowForce, u: DVec3, along: DVec3) -> DVec3 {
    let d = ctx.placement().grain_diameter();
    let area = f
        .area
        .unwrap_or(f.exposure * std::f64::consts::PI * d * d / 4.0);
    let q = 0.5 * f.fluid_density * area;
    let streamwise = u.dot(along);
    let mut force = q * f.drag * u.length() * u + DVec3::Z * q * f.lift * streamwise * streamwise;
    if f.buoyancy {
        let volume = std::f64::consts::PI * d * d * d / 6.0;
        force += DVec3::Z * f.fluid_density * volume * ctx.gravity;
    }
    force
}

/// Checks a source's and a flow model's numbers; the message names the field and the range.
pub fn check(ctx: &Context, source: &Source, flow: &FlowForce) -> Result<(), RunnerError> {
    let within = |x: f64, lo: f64, hi: f64| x.is_finite() && x >= lo && x <= hi;
    let fail = |field: &str, what: &str| Err(ctx.error(field, what.to_string()));
    match source {
        Source::Synthetic(s) => {
            if !within(s.mean_f_over_w, 0.0, 1e3) {
                return fail("record.mean_f_over_w", "must be in [0, 1e3]");
            }
            if !within(s.intensity, 0.0, 10.0) {
                return fail("record.intensity", "must be in [0, 10]");
            }
            if !(within(s.integral_time_s, 1e-9, 1e6) && within(s.duration_s, 1e-9, 1e7)) {
                return fail("record", "integral_time_s and duration_s must be > 0 s");
            }
            if !(s.dt_s > 0.0 && s.dt_s <= 0.1 * s.integral_time_s) {
                return fail(
                    "record.dt_s",
                    "must be > 0 and at most a tenth of integral_time_s (the record must resolve its own time scale)",
                );
            }
            samples(ctx, s.duration_s / s.dt_s)
        }
        Source::Pulses(p) => {
            if !(p.dt_s > 0.0 && p.dt_s.is_finite() && within(p.duration_s, p.dt_s, 1e7)) {
                return fail("record", "dt_s must be > 0 and duration_s at least dt_s");
            }
            for &(start, f, d) in &p.pulses {
                if !(within(start, 0.0, p.duration_s)
                    && within(f, 0.0, 1e6)
                    && d > 0.0
                    && start + d <= p.duration_s)
                {
                    return fail(
                        "record.pulses",
                        "each pulse (start s, F/W, duration s): start ≥ 0, F/W in [0, 1e6], duration > 0, ending within duration_s",
                    );
                }
            }
            samples(ctx, p.duration_s / p.dt_s)
        }
        Source::Csv(c) => {
            if c.file.trim().is_empty() {
                return fail("record.file", "must name a CSV file");
            }
            check_flow(ctx, flow)?;
            if buoyant(source, flow) && flow.fluid_density >= 0.99 * ctx.density {
                return Err(ctx.error(
                    "flow.fluid_density",
                    format!(
                        "{} kg/m³ with buoyancy: the grain ({} kg/m³) would float; the fluid must be less than 0.99 of the grain's density",
                        flow.fluid_density, ctx.density
                    ),
                ));
            }
            Ok(())
        }
    }
}

/// A made record must fit in memory: at most 1e8 samples.
fn samples(ctx: &Context, n: f64) -> Result<(), RunnerError> {
    if n.is_finite() && n <= 1e8 {
        Ok(())
    } else {
        Err(ctx.error(
            "record",
            format!("{n:e} samples: at most 1e8 (a longer record or a larger dt_s)"),
        ))
    }
}

fn check_flow(ctx: &Context, f: &FlowForce) -> Result<(), RunnerError> {
    let within = |x: f64, lo: f64, hi: f64| x.is_finite() && x >= lo && x <= hi;
    let checks = [
        (
            within(f.fluid_density, 1e-6, 2e4),
            "flow.fluid_density",
            "must be in (0, 2e4] kg/m³",
        ),
        (
            within(f.drag, 0.0, 10.0),
            "flow.drag",
            "C_D must be in [0, 10]",
        ),
        (
            within(f.lift, 0.0, 10.0),
            "flow.lift",
            "C_L must be in [0, 10]",
        ),
        (
            within(f.exposure, 1e-6, 1.0),
            "flow.exposure",
            "must be in (0, 1]",
        ),
        (
            f.area.is_none_or(|a| within(a, 1e-12, 1e2)),
            "flow.area",
            "must be in (0, 100] m²",
        ),
    ];
    for (ok, field, what) in checks {
        if !ok {
            return Err(ctx.error(field, what.to_string()));
        }
    }
    Ok(())
}

/// The record's length (s), for the work estimate, without keeping it: the made records' own
/// length, a CSV file's time column read through (`None` if it cannot be read: the check says
/// why).
pub fn duration_hint(ctx: &Context, source: &Source) -> Option<f64> {
    match source {
        Source::Synthetic(s) => Some(s.duration_s),
        Source::Pulses(p) => Some(p.duration_s),
        Source::Csv(c) => {
            let mut reader = csv::ReaderBuilder::new()
                .trim(csv::Trim::All)
                .from_path(resolve(ctx, &c.file))
                .ok()?;
            let it = reader.headers().ok()?.iter().position(|h| h == c.time)?;
            let (mut first, mut last) = (None, None);
            for record in reader.records() {
                let t: f64 = record.ok()?.get(it)?.parse().ok()?;
                first.get_or_insert(t);
                last = Some(t);
            }
            Some(last? - first?)
        }
    }
}

/// The fewest samples an impulse event should hold for its duration and impulse to be more
/// than the interpolation's.
pub const EVENT_SAMPLES: usize = 2;

/// Checks that a CSV record resolves its events: one whose events at the static threshold
/// mostly hold fewer than [`EVENT_SAMPLES`] samples is too coarse (their durations and impulses
/// would be the linear interpolation's, not the record's) and is refused, naming the first such
/// event's line. A few short events are kept: the events file gives each event's sample count.
pub fn check_loads(
    ctx: &Context,
    frame: &super::Frame,
    source: &Source,
    loads: &Loads,
) -> Result<(), RunnerError> {
    // A made record is as fine as its dt_s asks (at most a tenth of its time scale); only a
    // measured one can be too coarse for its events.
    if !matches!(source, Source::Csv(_)) {
        return Ok(());
    }
    let series = loads.along_series()?;
    let critical = frame.pivot.static_threshold() * frame.units.weight;
    let events = entrain_pivot::impulse_events(&series, critical)?;
    let short: Vec<_> = events
        .iter()
        .filter(|e| loads.samples_within(e.start, e.end()) < EVENT_SAMPLES)
        .collect();
    if events.is_empty() || 2 * short.len() <= events.len() {
        return Ok(());
    }
    let first = short[0];
    let what = format!(
        "{} of the record's {} impulse events above the static threshold F/W = {:.4} hold fewer than {EVENT_SAMPLES} samples (the first at t = {:e} s): the record is too coarse to resolve them; sample it faster",
        short.len(),
        events.len(),
        ctx.pivot.static_threshold(),
        first.start
    );
    match source {
        Source::Csv(c) => {
            let line = loads.times.partition_point(|&t| t <= first.start) + 2;
            Err(bad(&resolve(ctx, &c.file), line, &c.time, what))
        }
        _ => Ok(()),
    }
}

/// Whether the flow model's buoyancy acts: only on a velocity record, when asked.
pub fn buoyant(source: &Source, flow: &FlowForce) -> bool {
    flow.buoyancy
        && matches!(
            source,
            Source::Csv(CsvRecord {
                values: Values::Velocity(..),
                ..
            })
        )
}
