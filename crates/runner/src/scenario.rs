//! The RON scenario: materials, contact law, bed, forcing, run control, studies, outputs — read,
//! resolved (law and bed files, the pocket's rolling model built once) and checked. Every field,
//! its unit, default and valid range is in `docs/scenarios.md`.

use std::path::{Path, PathBuf};

use entrain_bed::BedSpec;
use entrain_contact::LawSpec;
use entrain_dem::TimeStep;
use entrain_pivot::Shape;
use serde::{Deserialize, Serialize};

use crate::RunnerError;
use crate::context::{Context, Control, locate_error};
use crate::studies::Study;
use crate::units::Units;

/// A scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name, used for the default output folder and in `summary.json`.
    pub name: String,
    /// Grain density (kg/m³), > 0. Default 7850 (steel; the paper gives none).
    #[serde(default = "default_density")]
    pub density: f64,
    /// Gravitational acceleration (m/s²), > 0. Default 9.81.
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    /// The contact law: inline, or a path to a law file (relative to the scenario).
    pub law: Source<LawSpec>,
    /// The bed, with the grain's placement: inline, or a path to a bed file.
    pub bed: Source<BedSpec>,
    /// Shape of the force pulses. Default rectangular (the paper's).
    #[serde(default)]
    pub pulse: Shape,
    /// How the DEM runs.
    #[serde(default)]
    pub control: Control,
    /// The studies: run side by side on the thread pool, their rows written in this order.
    pub studies: Vec<Study>,
    /// What to write.
    #[serde(default)]
    pub outputs: Outputs,
}

/// A part given inline or by a path relative to the scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Source<T> {
    /// The value itself.
    Inline(T),
    /// A file holding it.
    Path(String),
}

/// What to write.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Outputs {
    /// Output folder, relative to the scenario file's folder like every path in a scenario;
    /// default `out/<name>` in the working directory.
    pub dir: Option<String>,
    /// Write the figures (SVG and PNG).
    pub plots: bool,
}

impl Default for Outputs {
    fn default() -> Self {
        Self {
            dir: None,
            plots: true,
        }
    }
}

fn default_density() -> f64 {
    7850.0
}
fn default_gravity() -> f64 {
    9.81
}

/// A scenario read from a file, with its parts resolved.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The scenario as written.
    pub scenario: Scenario,
    /// What its studies are given: law, bed, pocket, units, control.
    pub context: Context,
}

impl Loaded {
    /// An error about `field`, located in the scenario text.
    pub fn error(&self, field: &str, message: impl Into<String>) -> RunnerError {
        self.context.error(field, message)
    }
}

/// Reads a RON file of `what` (the scenario, a law): a syntax error names the file, line and
/// column.
fn read_ron<T: serde::de::DeserializeOwned>(
    path: &Path,
    field: &str,
) -> Result<(T, String), RunnerError> {
    let text = std::fs::read_to_string(path).map_err(|source| RunnerError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let value = entrain_base::ron::parse(&text).map_err(|e| RunnerError::Scenario {
        file: path.display().to_string(),
        location: Some((e.line, e.column)),
        field: field.into(),
        message: e.message,
    })?;
    Ok((value, text))
}

/// Reads, parses, resolves and validates a scenario file (nothing is run).
pub fn load(path: &Path) -> Result<Loaded, RunnerError> {
    load_with(path, &[])
}

/// A value of the scenario set from outside the file: `path=value` as the command line's
/// `--set control.step=Auto(safety: 0.5)` gives it (paths as in error messages:
/// `studies[1].tolerance`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Override {
    /// The field.
    pub path: String,
    /// Its value, RON text.
    pub value: String,
}

impl std::str::FromStr for Override {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s.split_once('=') {
            Some((path, value)) if !path.trim().is_empty() && !value.trim().is_empty() => {
                Ok(Override {
                    path: path.trim().into(),
                    value: value.trim().into(),
                })
            }
            _ => Err(format!(
                "`{s}`: write PATH=VALUE, e.g. control.step=Auto(safety: 0.5) or studies[1].tolerance=1e-4"
            )),
        }
    }
}

/// Reads a scenario file with `overrides` applied to its text, then resolves and validates it
/// as [`load`] does. Errors point into the text as overridden.
pub fn load_with(path: &Path, overrides: &[Override]) -> Result<Loaded, RunnerError> {
    let mut text = std::fs::read_to_string(path).map_err(|source| RunnerError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    for o in overrides {
        text = entrain_base::ron::set(&text, &o.path, &o.value).map_err(|message| {
            RunnerError::Scenario {
                file: path.display().to_string(),
                location: None,
                field: o.path.clone(),
                message: format!("--set {}={}: {message}", o.path, o.value),
            }
        })?;
    }
    let scenario: Scenario =
        entrain_base::ron::parse(&text).map_err(|e| RunnerError::Scenario {
            file: path.display().to_string(),
            location: Some((e.line, e.column)),
            field: "scenario".into(),
            message: e.message,
        })?;
    let base = path.parent().unwrap_or(Path::new("."));
    let err = |field: &str, message: String| locate_error(path, &text, field, message);
    // A part in a file of its own: a file that cannot be read is the scenario's error, at the
    // line that names it, with the path it resolved to.
    let unreadable = |field: &str, file: &Path, e: &dyn std::fmt::Display| {
        err(
            field,
            format!(
                "cannot read {} (resolved from the scenario's folder): {e}",
                file.display()
            ),
        )
    };
    let law = match &scenario.law {
        Source::Inline(l) => *l,
        Source::Path(p) => {
            let file = base.join(p);
            if let Err(e) = std::fs::metadata(&file) {
                return Err(unreadable("law", &file, &e));
            }
            read_ron(&file, "law")?.0
        }
    };
    law.validate().map_err(|e| err("law", format!("{e}")))?;
    // A poured piece is poured here, by the DEM, before the bed is built.
    let (bed, pours) = match &scenario.bed {
        Source::Inline(spec) => {
            crate::poured::build(spec, base).map_err(|e| err("bed", format!("{e}")))?
        }
        Source::Path(p) => {
            let file = base.join(p);
            if let Err(e) = std::fs::metadata(&file) {
                return Err(unreadable("bed", &file, &e));
            }
            crate::poured::load(&file)?
        }
    };
    let Some(placement) = bed.placement.as_ref() else {
        return Err(err(
            "bed",
            "the bed has no placement: add `placement: (...)` to place the grain".into(),
        ));
    };
    common(&scenario, path, &text)?;
    let pivot = placement.pivot(scenario.density, scenario.gravity)?;
    let context = Context {
        file: PathBuf::from(path),
        text,
        law,
        bed,
        pours,
        pivot,
        units: Units::of(&pivot),
        density: scenario.density,
        gravity: scenario.gravity,
        pulse: scenario.pulse,
        control: scenario.control,
        step: None,
    };
    let mut loaded = Loaded { scenario, context };
    studies(&loaded)?;
    if loaded.scenario.studies.iter().any(|s| s.spec().uses_dem()) {
        let step = crate::dem::step_info(&loaded.context).map_err(|e| step_error(&loaded, e))?;
        loaded.context.step = Some(step);
    }
    Ok(loaded)
}

/// What a scenario's and a study's name may be: they name files and folders.
const NAME_RULE: &str = "a name is 1 to 100 letters, digits, '_', '-' or '.', not starting with '.' (it names files and folders)";

/// The largest `control.coordination` a scenario may ask.
pub const MAX_COORDINATION: usize = 1000;

/// Whether `name` is a plain file name: no separator, no `..`, nothing a shell or a file
/// system treats specially.
pub fn plain_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 100
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

/// The scenario-wide fields.
fn common(s: &Scenario, file: &Path, text: &str) -> Result<(), RunnerError> {
    let check = |ok: bool, field: &str, message: &str| {
        if ok {
            Ok(())
        } else {
            Err(locate_error(file, text, field, message))
        }
    };
    let pos = crate::studies::positive;
    let within = |x: f64, (lo, hi): (f64, f64)| x.is_finite() && x >= lo && x <= hi;
    check(plain_name(&s.name), "name", NAME_RULE)?;
    check(
        within(s.density, crate::limits::DENSITY_RANGE),
        "density",
        "must be in [1, 1e5] kg/m³",
    )?;
    check(
        within(s.gravity, crate::limits::GRAVITY_RANGE),
        "gravity",
        "must be in [1e-3, 1e3] m/s²",
    )?;
    if let Some(dir) = &s.outputs.dir {
        check(
            !dir.trim().is_empty(),
            "outputs.dir",
            "must name a folder (leave it out for out/<name> in the working directory)",
        )?;
    }
    let c = &s.control;
    if let TimeStep::Auto { safety } = c.step {
        check(safety > 0.0 && safety <= 1.0, "safety", "must be in (0, 1]")?;
    }
    if let TimeStep::Fixed(dt) | TimeStep::Unchecked(dt) = c.step {
        check(pos(dt), "step", "the step must be finite and > 0 s")?;
    }
    // The stability limit adds one assumed contact per missing neighbour, so the bound keeps a
    // check from looping 2³² times as well as stating the physics: 12 equal spheres touch one at
    // most; more only for a large grain among small ones.
    check(
        (1..=MAX_COORDINATION).contains(&c.coordination),
        "coordination",
        "must be in [1, 1000] (12 equal neighbours at most; more only for a large grain among small ones)",
    )?;
    check(
        c.settle_s.is_finite() && c.settle_s >= 0.0,
        "settle_s",
        "must be finite and ≥ 0 s",
    )?;
    check(
        pos(c.max_time_tff),
        "max_time_tff",
        "must be finite and > 0",
    )?;
    check(!s.studies.is_empty(), "studies", "give at least one study")
}

/// A DEM step that cannot be taken, in the scenario's spelling, at its `control.step`.
fn step_error(l: &Loaded, e: RunnerError) -> RunnerError {
    let step = l.scenario.control.step;
    let spelled = match step {
        TimeStep::Auto { safety } => format!("Auto(safety: {safety})"),
        TimeStep::Fixed(dt) => format!("Fixed({dt:e})"),
        TimeStep::Unchecked(dt) => format!("Unchecked({dt:e})"),
    };
    match e {
        RunnerError::Dem(entrain_dem::DemError::StepAboveLimit {
            dt,
            limit,
            mode,
            contacts,
            ..
        }) => l.error(
            "control.step",
            format!(
                "{spelled}: {dt:e} s is above the stability limit {limit:.4e} s of this scene (its {mode} mode, {contacts} contacts); use Fixed(dt) with dt ≤ {limit:.4e}, Auto(safety: 0.5) for a fraction of the limit, or Unchecked({dt:e}) to take it anyway"
            ),
        ),
        RunnerError::Dem(d) => l.error("control.step", format!("{spelled}: {d}")),
        other => other,
    }
}

/// A study's error about one of its fields, located under the study's own entry
/// (`studies[i].field`): field names repeat from study to study.
fn scoped(e: RunnerError, l: &Loaded, i: usize) -> RunnerError {
    match e {
        RunnerError::Scenario {
            file,
            field,
            message,
            ..
        } if file == l.context.file.display().to_string() => {
            let field = format!("studies[{i}].{field}");
            RunnerError::Scenario {
                location: entrain_base::ron::FieldMap::new(&l.context.text).locate(&field),
                file,
                field,
                message,
            }
        }
        other => other,
    }
}

/// Each study's own fields, and the names of all.
fn studies(l: &Loaded) -> Result<(), RunnerError> {
    let mut names = std::collections::HashSet::new();
    for (i, study) in l.scenario.studies.iter().enumerate() {
        let name = study.name();
        if !plain_name(name) {
            return Err(scoped(
                l.error("name", format!("{name:?}: {NAME_RULE}")),
                l,
                i,
            ));
        }
        if !names.insert(name.to_string()) {
            return Err(l.error("studies", format!("two studies are named {name:?}")));
        }
        study
            .spec()
            .check(&l.context)
            .map_err(|e| scoped(e, l, i))?;
    }
    Ok(())
}
