//! Reading the tracked shots: a CSV file each (the `csv` crate: a header line, comma-separated,
//! `#` comment lines, spaces around values ignored), turned into displacements in the pocket's
//! rolling plane and checked. Every refusal names the file, the line and the column (counted in
//! fields from 1) and what is wrong: a missing column, a field that is empty, not a number or
//! not finite, times not increasing, a gap, positions beyond the grain's reach (a unit mistake),
//! too few samples to fit.

use std::path::{Path, PathBuf};

use entrain_pivot::electromagnet::theta_of_position;
use glam::DVec3;

use super::{Clock, Origin, Positions, TrackedSpec, shot_name};
use crate::RunnerError;
use crate::context::Context;

/// Most data rows of one file: far beyond any high-speed video (30,000 frames/s for 30 s);
/// more is a mistake, and would hold the fits for hours.
pub const MAX_ROWS: usize = 1_000_000;
/// Largest displacement from the origin, in grain diameters. A grain leaving its pocket rolls
/// a few pockets (the paper's most energetic case, three, is ≈ 1.7 d); positions in mm read as
/// m are 1000 times too far and are refused unless the grain moved less than 0.02 d.
pub const MAX_TRAVEL_DIAMETERS: f64 = 20.0;
/// Largest distance of a fitted sample from the rolling circle, in path radii R: a rolling
/// centre stays at R from the axis, and tracking noise moves it a few per cent of d (1 % of d
/// is 1.2 % of R on the paper's pocket). A pixel scale k times too large (k ≫ 1) stretches the
/// start of the roll along the tangent at rest: a sample that appears to have turned by Δθ
/// is then R/cos Δθ from the axis, off by 0.29 R at the paper's landing (Δθ = 39°), so 0.2 R
/// catches it before the landing ends the fitted samples while leaving 17 % of d for noise.
pub const MAX_OFF_CIRCLE: f64 = 0.2;
/// Largest median time step, in free-fall times t_ff = √(2 d/g): the rolling out of a pocket
/// takes about a t_ff, so coarser frames cannot resolve it (and times in ms read as s are far
/// beyond).
pub const MAX_STEP_TFF: f64 = 0.2;
/// Samples needed per fitted parameter (force; and duration when it is not given).
pub const SAMPLES_PER_PARAMETER: usize = 5;

/// One tracked sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Its line in the file (1-based).
    pub line: u64,
    /// Time on the file's clock (s).
    pub t: f64,
    /// Displacement from the origin along the pivot's `downstream` (m).
    pub x: f64,
    /// Displacement from the origin along the pivot's `up` (m).
    pub z: f64,
    /// Displacement along the rolling axis, out of the rolling plane (m; 0 for pixels).
    pub off: f64,
    /// The pivot angle of the nearest point of the rolling circle (rad).
    pub theta: f64,
}

/// One shot's file, read and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// The shot's name.
    pub name: String,
    /// The file as resolved from the scenario's folder.
    pub file: PathBuf,
    /// Every data row, in order.
    pub frames: Vec<Frame>,
    /// The rows fitted: from the first (those before the pulse are the grain at rest) to the
    /// window's end or the landing.
    pub fitted: std::ops::Range<usize>,
    /// The first row at or after the pulse start.
    pub after: usize,
    /// Whether the fitted rows stop at the landing in the next pocket (later rows are not
    /// fitted: the rolling model ends there).
    pub landed: bool,
    /// The median time step (s).
    pub step: f64,
    /// FNV-1a of the file's bytes: part of the shot's resume key.
    pub fingerprint: u64,
}

impl Track {
    /// The fitted samples as the pivot crate's fits take them: (time from the pulse start, x, z);
    /// negative times before the pulse.
    pub fn samples(&self, start: f64) -> Vec<(f64, f64, f64)> {
        self.frames[self.fitted.clone()]
            .iter()
            .map(|f| (f.t - start, f.x, f.z))
            .collect()
    }
}

/// An error at `line`, `column` (1-based fields) of a data file.
fn at(file: &Path, line: u64, column: usize, name: &str, message: String) -> RunnerError {
    RunnerError::Scenario {
        file: file.display().to_string(),
        location: Some((line as usize, column)),
        field: name.to_string(),
        message,
    }
}

/// Reads and checks every shot of `spec` (files relative to the scenario's folder).
pub fn read_all(spec: &TrackedSpec, ctx: &Context) -> Result<Vec<Track>, RunnerError> {
    let base = ctx.file.parent().unwrap_or(Path::new("."));
    spec.shots
        .iter()
        .enumerate()
        .map(|(i, shot)| {
            let file = base.join(&shot.file);
            let bytes = std::fs::read(&file).map_err(|e| {
                ctx.error(
                    &format!("shots[{i}].file"),
                    format!(
                        "cannot read {} (resolved from the scenario's folder): {e}",
                        file.display()
                    ),
                )
            })?;
            let params = if shot.duration.is_some() { 1 } else { 2 };
            read(spec, ctx, &file, &bytes, shot.start, params).map(|mut t| {
                t.name = shot_name(shot);
                t
            })
        })
        .collect()
}

/// The columns a file must have, by their position in the header.
struct Columns {
    /// The time or frame column, if the clock has one.
    time: Option<(usize, String)>,
    /// The position columns: x, y, z or u, v.
    position: Vec<(usize, String)>,
}

fn columns(
    spec: &TrackedSpec,
    file: &Path,
    headers: &csv::StringRecord,
) -> Result<Columns, RunnerError> {
    let line = headers.position().map_or(1, |p| p.line());
    let find = |name: &str| -> Result<(usize, String), RunnerError> {
        headers
            .iter()
            .position(|h| h == name)
            .map(|i| (i, name.to_string()))
            .ok_or_else(|| {
                let have: Vec<&str> = headers.iter().collect();
                at(
                    file,
                    line,
                    have.len().max(1),
                    name,
                    format!(
                        "no column named `{name}` in the header (it has: {}); name the columns in the study's `positions` and `clock`",
                        have.join(", ")
                    ),
                )
            })
    };
    let time = match &spec.clock {
        Clock::Time { column } | Clock::Frames { column, .. } => Some(find(column)?),
        Clock::Rows { .. } => None,
    };
    let position = match &spec.positions {
        Positions::Metres { x, y, z } => vec![find(x)?, find(y)?, find(z)?],
        Positions::Pixels { u, v, .. } => vec![find(u)?, find(v)?],
    };
    Ok(Columns { time, position })
}

/// A csv reader's error at its position.
fn csv_error(file: &Path, e: &csv::Error) -> RunnerError {
    let (line, message) = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            pos,
            expected_len,
            len,
        } => (
            pos.as_ref().map_or(1, |p| p.line()),
            format!("this line has {len} fields, the header {expected_len}"),
        ),
        csv::ErrorKind::Utf8 { pos, .. } => (
            pos.as_ref().map_or(1, |p| p.line()),
            "not UTF-8 text".to_string(),
        ),
        _ => (e.position().map_or(1, |p| p.line()), e.to_string()),
    };
    at(file, line, 1, "line", message)
}

/// A raw row: its line, time and position values.
struct Raw {
    line: u64,
    t: f64,
    p: [f64; 3],
}

/// The rows of the file, each value parsed and finite.
fn rows(
    spec: &TrackedSpec,
    file: &Path,
    reader: &mut csv::Reader<&[u8]>,
    cols: &Columns,
) -> Result<Vec<Raw>, RunnerError> {
    let mut out = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| csv_error(file, &e))?;
        let line = record.position().map_or(0, |p| p.line());
        if out.len() == MAX_ROWS {
            return Err(at(
                file,
                line,
                1,
                "line",
                format!("more than {MAX_ROWS} data rows"),
            ));
        }
        let value = |(i, name): &(usize, String)| -> Result<f64, RunnerError> {
            let text = record.get(*i).unwrap_or("");
            let bad = |what: &str| at(file, line, i + 1, name, format!("{text:?} {what}"));
            if text.is_empty() {
                return Err(at(file, line, i + 1, name, "the field is empty".into()));
            }
            let x: f64 = text.parse().map_err(|_| bad("is not a number"))?;
            if !x.is_finite() {
                return Err(bad("is not finite (NaN or infinite)"));
            }
            Ok(x)
        };
        let t = match (&spec.clock, &cols.time) {
            (Clock::Rows { rate }, _) => out.len() as f64 / rate,
            (Clock::Frames { rate, .. }, Some(c)) => {
                let frame = value(c)?;
                if frame.fract() != 0.0 || frame.abs() > 2f64.powi(53) {
                    return Err(at(
                        file,
                        line,
                        c.0 + 1,
                        &c.1,
                        format!("frame numbers must be integers; got {frame}"),
                    ));
                }
                frame / rate
            }
            (_, Some(c)) => value(c)?,
            (_, None) => f64::NAN,
        };
        let mut p = [0.0; 3];
        for (k, c) in cols.position.iter().enumerate() {
            p[k] = value(c)?;
        }
        out.push(Raw { line, t, p });
    }
    Ok(out)
}

/// Times strictly increasing, and no gap: with frame numbers no missing frame, with a time
/// column no step more than `gap_factor` off the median. Returns the median step (s).
fn check_times(
    spec: &TrackedSpec,
    ctx: &Context,
    file: &Path,
    raw: &[Raw],
    cols: &Columns,
) -> Result<f64, RunnerError> {
    let (col, name) = cols
        .time
        .as_ref()
        .map_or((1, "line".to_string()), |(i, n)| (i + 1, n.clone()));
    for w in raw.windows(2) {
        if w[1].t <= w[0].t {
            return Err(at(
                file,
                w[1].line,
                col,
                &name,
                format!(
                    "not sorted in time: t = {} s is not after t = {} s of line {}",
                    w[1].t, w[0].t, w[0].line
                ),
            ));
        }
    }
    let mut steps: Vec<f64> = raw.windows(2).map(|w| w[1].t - w[0].t).collect();
    if steps.is_empty() {
        return Ok(f64::NAN);
    }
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    let limit = MAX_STEP_TFF * ctx.units.t_ff;
    if median > limit {
        return Err(at(
            file,
            raw[1].line,
            col,
            &name,
            format!(
                "the median time step {median:e} s is more than {MAX_STEP_TFF} t_ff = {limit:e} s: such frames cannot resolve the rolling (is the time in ms, or the frame rate wrong?)"
            ),
        ));
    }
    for w in raw.windows(2) {
        let step = w[1].t - w[0].t;
        let message = match &spec.clock {
            Clock::Frames { rate, .. } => {
                let (a, b) = ((w[0].t * rate).round(), (w[1].t * rate).round());
                (b - a > 1.0).then(|| {
                    format!(
                        "a gap: frames {} to {} are missing ({} frames after line {})",
                        a + 1.0,
                        b - 1.0,
                        b - a - 1.0,
                        w[0].line
                    )
                })
            }
            Clock::Time { .. } => {
                let ratio = step / median;
                (ratio > spec.gap_factor || ratio < 1.0 / spec.gap_factor).then(|| {
                    format!(
                        "a gap: the step {step:e} s from line {} is {ratio:.3} times the median step {median:e} s (more than gap_factor = {} off it): missing frames or a stray time",
                        w[0].line, spec.gap_factor
                    )
                })
            }
            Clock::Rows { .. } => None,
        };
        if let Some(m) = message {
            return Err(at(file, w[1].line, col, &name, m));
        }
    }
    Ok(median)
}

/// The displacements of the rows in the rolling plane, from the study's origin.
fn displacements(
    spec: &TrackedSpec,
    ctx: &Context,
    raw: &[Raw],
    start: f64,
) -> Vec<(f64, f64, f64, DVec3)> {
    let p = &ctx.pivot;
    let before: Vec<&Raw> = raw.iter().filter(|r| r.t < start).collect();
    let reference = |k: usize| -> f64 {
        match spec.origin {
            Origin::Rest => ctx.placement().pocket.rest.to_array()[k],
            Origin::FirstFrame if before.is_empty() => raw.first().map_or(0.0, |r| r.p[k]),
            Origin::FirstFrame => before.iter().map(|r| r.p[k]).sum::<f64>() / before.len() as f64,
        }
    };
    let origin = [reference(0), reference(1), reference(2)];
    raw.iter()
        .map(|r| match &spec.positions {
            Positions::Metres { .. } => {
                let d = DVec3::from_array(r.p) - DVec3::from_array(origin);
                (d.dot(p.downstream), d.dot(p.up), d.dot(p.axis), d)
            }
            Positions::Pixels {
                scale,
                u_axis,
                v_axis,
                ..
            } => {
                let (du, dv) = ((r.p[0] - origin[0]) * scale, (r.p[1] - origin[1]) * scale);
                let (a, b) = (u_axis.components(), v_axis.components());
                let (x, z) = (du * a.0 + dv * b.0, du * a.1 + dv * b.1);
                (x, z, 0.0, DVec3::new(du, dv, 0.0))
            }
        })
        .collect()
}

/// Reads one shot's file (`bytes`), fitted with `params` parameters from the pulse `start`.
pub fn read(
    spec: &TrackedSpec,
    ctx: &Context,
    file: &Path,
    bytes: &[u8],
    start: f64,
    params: usize,
) -> Result<Track, RunnerError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(bytes);
    let headers = reader.headers().map_err(|e| csv_error(file, &e))?.clone();
    let cols = columns(spec, file, &headers)?;
    let raw = rows(spec, file, &mut reader, &cols)?;
    let step = check_times(spec, ctx, file, &raw, &cols)?;
    let moved = displacements(spec, ctx, &raw, start);
    let pivot = &ctx.pivot;
    let reach = MAX_TRAVEL_DIAMETERS * pivot.diameter;
    for (r, &(_, _, _, d)) in raw.iter().zip(&moved) {
        if d.length() > reach {
            // The column of the largest component: the one most likely in the wrong unit.
            let k = (0..cols.position.len())
                .max_by(|&a, &b| d[a].abs().total_cmp(&d[b].abs()))
                .unwrap_or(0);
            let (i, name) = &cols.position[k];
            return Err(at(
                file,
                r.line,
                i + 1,
                name,
                format!(
                    "the centre is {:.4e} m = {:.0} grain diameters from the origin, more than {MAX_TRAVEL_DIAMETERS}: the units do not fit (mm given for m? the pixel scale? the origin?)",
                    d.length(),
                    d.length() / pivot.diameter
                ),
            ));
        }
    }
    let frames: Vec<Frame> = raw
        .iter()
        .zip(&moved)
        .map(|(r, &(x, z, off, _))| Frame {
            line: r.line,
            t: r.t,
            x,
            z,
            off,
            theta: theta_of_position(pivot, x, z),
        })
        .collect();
    let (after, end, landed) = fitted_range(spec, ctx, file, &frames, &cols, start, params)?;
    Ok(Track {
        name: String::new(),
        file: file.to_path_buf(),
        frames,
        fitted: 0..end,
        after,
        landed,
        step,
        fingerprint: crate::outdir::fnv1a(bytes.iter().copied()),
    })
}

/// The first row after the pulse start, the end of the rows fitted (the end of the window or
/// the first at the landing angle) and whether it is the landing; every row fitted on the
/// rolling circle within [`MAX_OFF_CIRCLE`] R, and enough of them after the pulse start.
fn fitted_range(
    spec: &TrackedSpec,
    ctx: &Context,
    file: &Path,
    frames: &[Frame],
    cols: &Columns,
    start: f64,
    params: usize,
) -> Result<(usize, usize, bool), RunnerError> {
    let pivot = &ctx.pivot;
    let first = frames
        .iter()
        .position(|f| f.t >= start)
        .unwrap_or(frames.len());
    let end_time = spec.window.map_or(f64::INFINITY, |w| start + w);
    let mut end = first;
    let mut landed = false;
    while end < frames.len() && frames[end].t <= end_time {
        end += 1;
        if frames[end - 1].theta >= pivot.theta_landing {
            landed = true;
            break;
        }
    }
    let r = pivot.path_radius;
    // The centre is at Q + R(−cos θ ŝ + sin θ û), so the axis Q is at (R cos θ0, −R sin θ0)
    // from the resting centre in the plane's (x, z).
    let (s0, c0) = pivot.theta0.sin_cos();
    let axis = (r * c0, -r * s0);
    let (t_col, t_name) = cols
        .time
        .as_ref()
        .map_or((1, "line".to_string()), |(i, n)| (i + 1, n.clone()));
    for f in &frames[..end] {
        let distance = (f.x - axis.0).hypot(f.z - axis.1);
        if (distance / r - 1.0).abs() > MAX_OFF_CIRCLE {
            let (i, name) = &cols.position[0];
            return Err(at(
                file,
                f.line,
                i + 1,
                name,
                format!(
                    "the centre is {distance:.4e} m from the rolling axis, which a rolling grain keeps at R = {r:.4e} m (more than {MAX_OFF_CIRCLE} R off): the units, the scale, the image axes or the origin do not fit this pocket"
                ),
            ));
        }
    }
    let need = SAMPLES_PER_PARAMETER * params;
    if end - first < need {
        let line = frames.last().map_or(1, |f| f.line);
        let what = if params == 1 {
            "the force"
        } else {
            "the force and the duration"
        };
        return Err(at(
            file,
            line,
            t_col,
            &t_name,
            format!(
                "too few samples: {} from the pulse start (t = {start} s){} to the landing; fitting {what} needs at least {need}",
                end - first,
                spec.window
                    .map(|w| format!(" within the window of {w} s"))
                    .unwrap_or_default()
            ),
        ));
    }
    Ok((first, end, landed))
}
