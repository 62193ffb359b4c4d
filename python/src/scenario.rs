//! Scenarios from Python: `check`, `run` and reading a `results.csv` back as columns.

use std::path::{Path, PathBuf};
use std::time::Duration;

use entrain_runner::RunnerError;
use entrain_runner::run::{RunOptions, Summary, run as run_scenario};
use entrain_runner::scenario::{Loaded, Override, load_with};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors;

/// The `set=` overrides, `PATH=VALUE` strings as the command line's `--set` takes them.
fn overrides(py: Python<'_>, set: Option<Vec<String>>) -> PyResult<Vec<Override>> {
    set.unwrap_or_default()
        .iter()
        .map(|s| {
            s.parse::<Override>()
                .map_err(|m| errors::parameter(py, "set", None, &m))
        })
        .collect()
}

/// Loads and validates a scenario with the GIL released (a bed file can take a while).
pub fn load(py: Python<'_>, path: &Path, set: Option<Vec<String>>) -> PyResult<Loaded> {
    let o = overrides(py, set)?;
    py.detach(|| load_with(path, &o))
        .map_err(|e| errors::runner(py, e))
}

/// Checks a scenario (law, bed, placement, every study) without running it.
///
/// Returns a dict: ``name``, ``file``, ``description`` (the text ``entrain check`` prints), the
/// pocket's ``theta0`` (rad), ``path_radius`` (m), ``mass`` and ``modified_mass`` (kg),
/// ``weight`` (N), ``t_ff`` (s), ``static_threshold`` (F/W), the DEM step ``dt`` (s), ``law``
/// (its name) and ``studies`` (a list of (name, kind)). Raises ``ScenarioError`` with the file,
/// line, column and field of the first mistake.
#[pyfunction]
#[pyo3(signature = (path, set=None, allow_large=false))]
pub fn check<'py>(
    py: Python<'py>,
    path: PathBuf,
    set: Option<Vec<String>>,
    allow_large: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let loaded = load(py, &path, set)?;
    let text = py
        .detach(|| entrain_runner::cli::describe(&loaded, allow_large))
        .map_err(|e| errors::runner(py, e))?;
    let c = &loaded.context;
    let p = &c.pivot;
    let d = PyDict::new(py);
    d.set_item("name", &loaded.scenario.name)?;
    d.set_item("file", c.file.display().to_string())?;
    d.set_item("description", text)?;
    d.set_item("law", c.law.name())?;
    d.set_item("theta0", p.theta0)?;
    d.set_item("path_radius", p.path_radius)?;
    d.set_item("mass", p.mass)?;
    d.set_item("modified_mass", p.modified_mass)?;
    d.set_item("weight", c.units.weight)?;
    d.set_item("t_ff", c.units.t_ff)?;
    d.set_item("static_threshold", p.static_threshold())?;
    let dt = match c.step {
        Some(s) => s.dt,
        None => {
            py.detach(|| entrain_runner::dem::step_info(c))
                .map_err(|e| errors::runner(py, e))?
                .dt
        }
    };
    d.set_item("dt", dt)?;
    let studies = PyList::empty(py);
    for s in &loaded.scenario.studies {
        studies.append((s.name(), s.kind_name()))?;
    }
    d.set_item("studies", studies)?;
    Ok(d)
}

/// Runs a scenario as ``entrain run`` does, with the GIL released, and returns what it wrote:
/// a dict with ``out`` (the folder), ``files``, ``rows`` and ``wall_s``. Ctrl-C stops the run
/// between units of work (those under way finish and are written; ``resume=True`` continues)
/// and raises ``KeyboardInterrupt``.
#[pyfunction]
#[pyo3(signature = (path, out=None, threads=None, force=false, resume=false, quiet=true, set=None, allow_large=false))]
#[allow(clippy::too_many_arguments)]
pub fn run<'py>(
    py: Python<'py>,
    path: PathBuf,
    out: Option<PathBuf>,
    threads: Option<usize>,
    force: bool,
    resume: bool,
    quiet: bool,
    set: Option<Vec<String>>,
    allow_large: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let overrides_text = set.clone().unwrap_or_default();
    let loaded = load(py, &path, set)?;
    let options = RunOptions {
        out,
        force,
        resume,
        quiet,
        threads: threads.unwrap_or(0),
        allow_large,
        shard: None,
        overrides: overrides_text,
    };
    let summary = interruptible(py, move || run_scenario(&loaded, &options))?;
    let d = PyDict::new(py);
    d.set_item("out", summary.out.display().to_string())?;
    d.set_item(
        "files",
        summary
            .files
            .iter()
            .map(|f| f.display().to_string())
            .collect::<Vec<_>>(),
    )?;
    d.set_item("rows", summary.rows)?;
    d.set_item("wall_s", summary.wall_s)?;
    Ok(d)
}

/// Runs `work` on its own thread with the GIL released, looking at Python's signals every
/// 50 ms: Python runs its signal handlers only on the main thread and only when it holds the
/// GIL, so a run held in one `detach` call could not be stopped. On Ctrl-C the runner is asked
/// to stop ([`entrain_runner::interrupt`]), the units under way finish, and the
/// `KeyboardInterrupt` is raised.
fn interruptible(
    py: Python<'_>,
    work: impl FnOnce() -> Result<Summary, RunnerError> + Send + 'static,
) -> PyResult<Summary> {
    entrain_runner::clear_interrupt();
    let main = std::thread::current();
    let handle = std::thread::spawn(move || {
        let r = work();
        main.unpark();
        r
    });
    while !handle.is_finished() {
        py.detach(|| std::thread::park_timeout(Duration::from_millis(50)));
        if let Err(signal) = py.check_signals() {
            entrain_runner::interrupt();
            let _ = py.detach(|| handle.join());
            entrain_runner::clear_interrupt();
            return Err(signal);
        }
    }
    let result = py
        .detach(|| handle.join())
        .map_err(|_| errors::internal("the run's thread panicked"))?;
    result.map_err(|e| errors::runner(py, e))
}

/// One column of a results file, typed by its cells.
enum Column {
    Bool(Vec<bool>),
    Int(Vec<i64>),
    Float(Vec<f64>),
    Text(Vec<String>),
}

/// The type of a column: booleans, integers (no empty cell), numbers (empty cells are NaN, as
/// pandas reads them), or text.
fn column(cells: Vec<String>) -> Column {
    if !cells.is_empty() && cells.iter().all(|c| c == "true" || c == "false") {
        return Column::Bool(cells.iter().map(|c| c == "true").collect());
    }
    if !cells.is_empty() && cells.iter().all(|c| c.parse::<i64>().is_ok()) {
        return Column::Int(cells.iter().map(|c| c.parse().unwrap_or(0)).collect());
    }
    let numbers: Option<Vec<f64>> = cells
        .iter()
        .map(|c| {
            if c.is_empty() {
                Some(f64::NAN)
            } else {
                c.parse::<f64>().ok()
            }
        })
        .collect();
    match numbers {
        Some(v) if cells.iter().any(|c| !c.is_empty()) => Column::Float(v),
        _ => Column::Text(cells),
    }
}

/// Reads a ``results.csv`` (or any CSV with a header) into a dict of column name → numpy array
/// (``bool``, ``int64`` or ``float64``; NaN where a number column's cell is empty) or list of
/// str, in the file's column order.
#[pyfunction]
pub fn read_columns<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let columns = py
        .detach(|| read(&path))
        .map_err(|e| errors::runner(py, e))?;
    let d = PyDict::new(py);
    for (name, col) in columns {
        match col {
            Column::Bool(v) => d.set_item(name, v.into_pyarray(py))?,
            Column::Int(v) => d.set_item(name, v.into_pyarray(py))?,
            Column::Float(v) => d.set_item(name, v.into_pyarray(py))?,
            Column::Text(v) => d.set_item(name, v)?,
        }
    }
    Ok(d)
}

fn read(path: &Path) -> Result<Vec<(String, Column)>, RunnerError> {
    let bad = |line: usize, message: String| RunnerError::Record {
        file: path.to_path_buf(),
        line,
        column: String::new(),
        message,
    };
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(path)
        .map_err(|e| bad(0, e.to_string()))?;
    let names: Vec<String> = reader
        .headers()
        .map_err(|e| bad(1, e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut cells: Vec<Vec<String>> = vec![Vec::new(); names.len()];
    for (i, record) in reader.records().enumerate() {
        let record = record.map_err(|e| bad(i + 2, e.to_string()))?;
        if record.len() != names.len() {
            return Err(bad(
                i + 2,
                format!("{} cells, the header has {}", record.len(), names.len()),
            ));
        }
        for (c, cell) in cells.iter_mut().zip(record.iter()) {
            c.push(cell.to_string());
        }
    }
    Ok(names
        .into_iter()
        .zip(cells)
        .map(|(n, c)| (n, column(c)))
        .collect())
}
