//! The Tracked study: the electromagnet's trajectory analysis (paper §3.2, Figs. 5–7) on user
//! data — CSV files of tracked grain centres, one file a shot.
//!
//! 1. **Input** ([`input`]): each file gives the centre's position over time, in metres in the
//!    scenario's axes (`Metres`) or in image pixels with a scale and the image axes' directions
//!    in the rolling plane (`Pixels`); time from a column, from frame numbers and the frame rate,
//!    or from the rows at a frame rate. Positions are taken from the grain at rest in the
//!    scenario's pocket (`Rest`) or from the track's first frames (`FirstFrame`), and projected
//!    on the pocket's rolling plane: x along `downstream`, z along `up` of the scenario's pivot,
//!    θ from them. Unsorted times, gaps, non-numbers, missing columns, positions far beyond the
//!    grain's reach (a unit mistake) and too few samples are refused with the file, line and
//!    column, before anything is written.
//! 2. **Fit** ([`fit`]): the rectangular pulse starting at the shot's `start` whose exact
//!    trajectory best fits the samples from the pulse start to the landing in the next pocket:
//!    the force when the duration is given ([`entrain_pivot::electromagnet::fit_force`]), the
//!    force and the duration when it is not ([`entrain_pivot::pulse_fit::fit_pulse`]), with
//!    standard errors from the fit's Jacobian ([`entrain_pivot::pulse_fit::fit_errors`]). The
//!    response is classified by λ as the electromagnet study does (`below` λ < 0.5, `near`
//!    0.5 ≤ λ < 1, `moved` λ ≥ 1), by the fitted model's λ and by the largest θ observed.
//! 3. **c**: with voltages on two or more shots, c of F = c V² by the relative fit
//!    ([`entrain_pivot::electromagnet::fit_constant_relative`]) with its 95 % interval.
//! 4. **Outputs**: rows in `results.csv` (one per shot, `case` track; one `fit_c`), each shot's
//!    full fit in `tracked_<name>.csv`, and the figures `tracked_<name>_fit` (θ(t), Fig. 5),
//!    `tracked_<name>_c` (F against V², Fig. 6) and `tracked_<name>_phase` (Fig. 7).
//!
//! Shots are resumed by key (the shot's name and a fingerprint of its file's bytes, so an
//! edited file is fitted again); everything else is derived from the stored force and duration.
//! The fits assume rectangular pulses, whatever the scenario's `pulse` (the electromagnet's
//! pulses are). `docs/records.md` (its "Tracked trajectories") explains the study; its fields are in
//! `docs/scenarios.md`.

mod figures;
mod fit;
pub mod input;

use serde::{Deserialize, Serialize};

use super::{Output, StudySpec};
use crate::RunnerError;
use crate::context::Context;
use crate::limits::Plan;
use crate::sink::Sink;

/// Most shots in one study.
pub const MAX_SHOTS: usize = 1000;
/// Most shots drawn in each figure (one palette colour each).
const MAX_FIGURE_SHOTS: usize = 8;
/// Range of the frame rate (frames/s): from a fast consumer camera's to beyond the paper's
/// Phantom at its smallest frames (30,000).
pub const FRAME_RATE_RANGE: (f64, f64) = (100.0, 1e6);
/// Range of a pixel's size (m): from 1 µm (a microscope) to 1 mm (a grain a few pixels wide).
pub const SCALE_RANGE: (f64, f64) = (1e-6, 1e-3);
/// Range of the gap factor: a step this many times off the median is a gap.
pub const GAP_FACTOR_RANGE: (f64, f64) = (1.05, 100.0);

/// The Tracked study as written in a RON scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackedSpec {
    /// Name (unique in the scenario; it names the output files `tracked_<name>*`).
    pub name: String,
    /// The tracked shots, one CSV file each: 1 to 1000.
    pub shots: Vec<Shot>,
    /// How positions are written (shared by every file). Default `Metres()`: columns `x_m`,
    /// `y_m`, `z_m` (the Run study's trajectory files read as they are).
    #[serde(default)]
    pub positions: Positions,
    /// Where the time comes from. Default `Time()`: a column `t_s` in seconds.
    #[serde(default)]
    pub clock: Clock,
    /// What the positions are measured from. Default `Rest`.
    #[serde(default)]
    pub origin: Origin,
    /// A time step more than this factor above or below the median step is a gap (missing
    /// frames, a stray time), refused; in [1.05, 100], default 1.5. With frame numbers every
    /// missing frame is a gap.
    #[serde(default = "default_gap_factor")]
    pub gap_factor: f64,
    /// Only samples up to this long after each shot's pulse start are fitted (s), in (0, 100];
    /// default `None`: all, up to the landing in the next pocket.
    #[serde(default)]
    pub window: Option<f64>,
    /// The durations searched when a shot's duration is not given (s): (lo, hi) with
    /// 0 < lo < hi ≤ 10. Default `None`: from two frame intervals to the last sample fitted.
    #[serde(default)]
    pub duration_range: Option<(f64, f64)>,
    /// Shots drawn in each figure, spread evenly over them: 1 to 8 (default 4).
    #[serde(default = "default_figure_shots")]
    pub figure_shots: usize,
}

fn default_gap_factor() -> f64 {
    1.5
}

fn default_figure_shots() -> usize {
    4
}

/// One tracked shot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shot {
    /// The CSV file, relative to the scenario's folder.
    pub file: String,
    /// The shot's name in rows, keys and legends (a plain name, unique in the study). Default:
    /// the file's name without its extension.
    #[serde(default)]
    pub name: Option<String>,
    /// The voltage of the shot (V), in (0, 1e4]: shots with one enter the fit of c.
    #[serde(default)]
    pub voltage: Option<f64>,
    /// The pulse's duration (s), in (0, 10]; `None`: fitted with the force.
    #[serde(default)]
    pub duration: Option<f64>,
    /// When the pulse starts, on the file's clock (s), finite; default 0. Samples before it are
    /// not fitted (with `FirstFrame` they give the origin).
    #[serde(default)]
    pub start: f64,
}

/// How the files give the grain's centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Positions {
    /// The centre in metres, in the scenario's axes (those of its bed).
    Metres {
        /// Column of x (m). Default `x_m`.
        #[serde(default = "col_x")]
        x: String,
        /// Column of y (m). Default `y_m`.
        #[serde(default = "col_y")]
        y: String,
        /// Column of z (m). Default `z_m`.
        #[serde(default = "col_z")]
        z: String,
    },
    /// The centre in image pixels, the camera looking along the rolling axis: both image axes
    /// in the rolling plane, one along the flow and one vertical.
    Pixels {
        /// Column of the horizontal image coordinate u (px). Default `u`.
        #[serde(default = "col_u")]
        u: String,
        /// Column of the vertical image coordinate v (px). Default `v`.
        #[serde(default = "col_v")]
        v: String,
        /// Size of a pixel in the rolling plane (m/px), in [1e-6, 1e-3].
        scale: f64,
        /// Where +u points: `Downstream`, `Upstream`, `Up` or `Down`.
        u_axis: ImageAxis,
        /// Where +v points (most image tools count v downwards: `Down`).
        v_axis: ImageAxis,
    },
}

impl Default for Positions {
    fn default() -> Self {
        Positions::Metres {
            x: col_x(),
            y: col_y(),
            z: col_z(),
        }
    }
}

fn col_x() -> String {
    "x_m".into()
}
fn col_y() -> String {
    "y_m".into()
}
fn col_z() -> String {
    "z_m".into()
}
fn col_u() -> String {
    "u".into()
}
fn col_v() -> String {
    "v".into()
}
fn col_t() -> String {
    "t_s".into()
}
fn col_frame() -> String {
    "frame".into()
}

/// A direction of an image axis in the pocket's rolling plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ImageAxis {
    /// Along the pivot's `downstream`.
    Downstream,
    /// Against it.
    Upstream,
    /// Along the pivot's `up`.
    Up,
    /// Against it.
    Down,
}

impl ImageAxis {
    /// The (downstream, up) components of one unit along this axis.
    pub fn components(self) -> (f64, f64) {
        match self {
            ImageAxis::Downstream => (1.0, 0.0),
            ImageAxis::Upstream => (-1.0, 0.0),
            ImageAxis::Up => (0.0, 1.0),
            ImageAxis::Down => (0.0, -1.0),
        }
    }

    fn horizontal(self) -> bool {
        matches!(self, ImageAxis::Downstream | ImageAxis::Upstream)
    }
}

/// Where the time of a sample comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Clock {
    /// A time column in seconds.
    Time {
        /// Its name. Default `t_s`.
        #[serde(default = "col_t")]
        column: String,
    },
    /// A column of integer frame numbers (a camera's, negative before its trigger), t = frame /
    /// rate; every missing frame is a gap.
    Frames {
        /// Its name. Default `frame`.
        #[serde(default = "col_frame")]
        column: String,
        /// The frame rate (frames/s), in [100, 1e6].
        rate: f64,
    },
    /// One row per frame, consecutive from t = 0 at the first row (gaps cannot be seen).
    Rows {
        /// The frame rate (frames/s), in [100, 1e6].
        rate: f64,
    },
}

impl Default for Clock {
    fn default() -> Self {
        Clock::Time { column: col_t() }
    }
}

/// What the tracked positions are measured from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Origin {
    /// Positions are the centre in the scenario's frame: displacements are from the grain at
    /// rest in the scenario's pocket (`Metres` only: pixels have no such origin).
    #[default]
    Rest,
    /// Displacements are from the grain's position before the pulse: the mean of the samples
    /// before the shot's `start`, or the first sample when there are none.
    FirstFrame,
}

/// A field that is wrong, and why (with its valid range).
type Invalid = (String, String);

fn within(x: f64, (lo, hi): (f64, f64)) -> bool {
    x.is_finite() && x >= lo && x <= hi
}

fn bad(field: impl Into<String>, message: impl Into<String>) -> Invalid {
    (field.into(), message.into())
}

/// The shot's name: given, or its file's stem.
pub fn shot_name(shot: &Shot) -> String {
    shot.name.clone().unwrap_or_else(|| {
        std::path::Path::new(&shot.file)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    })
}

fn check_shot(i: usize, shot: &Shot) -> Result<(), Invalid> {
    let at = |f: &str| format!("shots[{i}].{f}");
    if shot.file.trim().is_empty() {
        return Err(bad(at("file"), "must name a CSV file"));
    }
    let name = shot_name(shot);
    if !crate::scenario::plain_name(&name) {
        return Err(bad(
            at(if shot.name.is_some() { "name" } else { "file" }),
            format!(
                "the shot's name {name:?} must be 1 to 100 letters, digits, '_', '-' or '.', not starting with '.' (give `name` when the file's name is not one)"
            ),
        ));
    }
    if let Some(v) = shot.voltage {
        if !(v.is_finite() && v > 0.0 && v <= 1e4) {
            return Err(bad(
                at("voltage"),
                format!("must be in (0, 1e4] V; got {v}"),
            ));
        }
    }
    if let Some(t) = shot.duration {
        if !(t.is_finite() && t > 0.0 && t <= 10.0) {
            return Err(bad(
                at("duration"),
                format!("must be in (0, 10] s; got {t}"),
            ));
        }
    }
    if !(shot.start.is_finite() && shot.start.abs() <= 1e6) {
        return Err(bad(
            at("start"),
            format!("must be finite, within ±1e6 s; got {}", shot.start),
        ));
    }
    Ok(())
}

fn check_positions(spec: &TrackedSpec) -> Result<(), Invalid> {
    if let Positions::Pixels {
        scale,
        u_axis,
        v_axis,
        ..
    } = &spec.positions
    {
        if !within(*scale, SCALE_RANGE) {
            return Err(bad(
                "positions.Pixels.scale",
                format!("must be in [1e-6, 1e-3] m per pixel; got {scale}"),
            ));
        }
        if u_axis.horizontal() == v_axis.horizontal() {
            return Err(bad(
                "positions.Pixels.v_axis",
                format!(
                    "the image axes must be one along the flow (Downstream/Upstream) and one vertical (Up/Down); got u {u_axis:?}, v {v_axis:?}"
                ),
            ));
        }
        if spec.origin == Origin::Rest {
            return Err(bad(
                "origin",
                "pixel coordinates have no origin in the scenario's frame: use `origin: FirstFrame`",
            ));
        }
    }
    let (variant, rate) = match &spec.clock {
        Clock::Frames { rate, .. } => ("Frames", *rate),
        Clock::Rows { rate } => ("Rows", *rate),
        Clock::Time { .. } => return Ok(()),
    };
    if within(rate, FRAME_RATE_RANGE) {
        Ok(())
    } else {
        Err(bad(
            format!("clock.{variant}.rate"),
            format!("must be in [100, 1e6] frames/s; got {rate}"),
        ))
    }
}

fn check(spec: &TrackedSpec) -> Result<(), Invalid> {
    if spec.shots.is_empty() || spec.shots.len() > MAX_SHOTS {
        return Err(bad(
            "shots",
            format!("must hold 1 to {MAX_SHOTS} shots; got {}", spec.shots.len()),
        ));
    }
    let mut names = std::collections::HashSet::new();
    for (i, shot) in spec.shots.iter().enumerate() {
        check_shot(i, shot)?;
        let name = shot_name(shot);
        if !names.insert(name.clone()) {
            return Err(bad(
                format!("shots[{i}]"),
                format!("two shots are named {name:?}: give each a `name`"),
            ));
        }
    }
    let with_voltage: Vec<usize> = (0..spec.shots.len())
        .filter(|&i| spec.shots[i].voltage.is_some())
        .collect();
    if let [i] = with_voltage[..] {
        return Err(bad(
            format!("shots[{i}].voltage"),
            "only one shot has a voltage: c needs two or more (or none, for no fit of c)",
        ));
    }
    check_positions(spec)?;
    if !within(spec.gap_factor, GAP_FACTOR_RANGE) {
        return Err(bad(
            "gap_factor",
            format!("must be in [1.05, 100]; got {}", spec.gap_factor),
        ));
    }
    if let Some(w) = spec.window {
        if !(w.is_finite() && w > 0.0 && w <= 100.0) {
            return Err(bad("window", format!("must be in (0, 100] s; got {w}")));
        }
    }
    if let Some((lo, hi)) = spec.duration_range {
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi && hi <= 10.0) {
            return Err(bad(
                "duration_range",
                format!("must be (lo, hi) with 0 < lo < hi ≤ 10 s; got ({lo}, {hi})"),
            ));
        }
    }
    if !(1..=MAX_FIGURE_SHOTS).contains(&spec.figure_shots) {
        return Err(bad(
            "figure_shots",
            format!("must be in [1, 8]; got {}", spec.figure_shots),
        ));
    }
    Ok(())
}

/// Checks every field of `spec` (not the files); the message names the field and its range.
pub fn validate(spec: &TrackedSpec) -> Result<(), String> {
    check(spec).map_err(|(field, message)| format!("{field}: {message}"))
}

impl StudySpec for TrackedSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn plan(&self, _ctx: &Context) -> Plan {
        let shots = self.shots.len() as f64;
        let c = usize::from(self.shots.iter().any(|s| s.voltage.is_some()));
        Plan {
            units: shots + c as f64,
            // The table, and each figure as SVG and PNG.
            files: 1.0 + 2.0 * (2 + c) as f64,
            ..Plan::default()
        }
    }

    /// The fields, then every file read and checked as the run will read it: a bad file is
    /// refused by `check` with its line and column.
    fn check(&self, ctx: &Context) -> Result<(), RunnerError> {
        check(self).map_err(|(field, message)| ctx.error(&field, message))?;
        input::read_all(self, ctx).map(|_| ())
    }

    fn run(&self, ctx: &Context, sink: &Sink) -> Result<Output, RunnerError> {
        // Every file is read and checked before anything is written.
        let tracks = input::read_all(self, ctx)?;
        let fitted = fit::shots(self, ctx, sink, &tracks)?;
        let mut rows: Vec<_> = fitted.iter().map(|f| f.row.clone()).collect();
        let c = fit::constant(self, sink, &fitted)?;
        let table = fit::write_table(self, ctx, sink.out(), &fitted)?;
        sink.wrote([table]);
        if sink.plots() {
            let files = figures::write(self, ctx, sink.out(), &fitted, c.as_ref())?;
            sink.wrote(files);
        }
        rows.extend(c.map(|c| c.row));
        Ok(Output {
            rows,
            ..Output::default()
        })
    }
}

#[cfg(test)]
mod tests;
