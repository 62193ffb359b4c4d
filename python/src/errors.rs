//! Rust errors as the Python exceptions of `entrain.errors`, with the attributes that say where
//! an input is wrong. The classes are written in Python (they need multiple inheritance:
//! `ScenarioError` is both an `EntrainError` and a `ValueError`), so they are looked up here.

use entrain_runner::RunnerError;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError};
use pyo3::prelude::*;

/// An instance of `entrain.errors.<class>` with `message`, its attributes set by `attrs`.
fn make<'py>(
    py: Python<'py>,
    class: &str,
    message: &str,
    attrs: impl FnOnce(&Bound<'py, PyAny>) -> PyResult<()>,
) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let cls = py.import("entrain.errors")?.getattr(class)?;
        let exc = cls.call1((message,))?;
        exc.setattr("message", message)?;
        attrs(&exc)?;
        Ok(PyErr::from_value(exc))
    };
    // A failure to build the exception (the package half installed) is itself the error to see.
    build().unwrap_or_else(|e| e)
}

/// A runner error as the exception the CLI's message corresponds to.
pub fn runner(py: Python<'_>, e: RunnerError) -> PyErr {
    let text = e.to_string();
    match e {
        RunnerError::Scenario {
            file,
            location,
            field,
            message,
        } => make(py, "ScenarioError", &text, |x| {
            x.setattr("file", file)?;
            x.setattr("line", location.map(|l| l.0))?;
            x.setattr("column", location.map(|l| l.1))?;
            x.setattr("field", field)?;
            x.setattr("message", message)
        }),
        RunnerError::Record {
            file,
            line,
            column,
            message,
        } => make(py, "RecordError", &text, |x| {
            x.setattr("file", file.display().to_string())?;
            x.setattr("line", line)?;
            x.setattr("column", column)?;
            x.setattr("message", message)
        }),
        RunnerError::OutputExists { path } => make(py, "OutputExistsError", &text, |x| {
            x.setattr("path", path.display().to_string())
        }),
        RunnerError::Interrupted => PyKeyboardInterrupt::new_err(text),
        RunnerError::Pivot(p) => pivot(py, p),
        RunnerError::Contact(c) => contact(py, c),
        RunnerError::Dem(_) => make(py, "SimulationError", &text, |_| Ok(())),
        _ => make(py, "EntrainError", &text, |_| Ok(())),
    }
}

/// A parameter out of range, naming it (and the array element, when it is one).
pub fn parameter(py: Python<'_>, name: &str, index: Option<usize>, message: &str) -> PyErr {
    let text = match index {
        Some(i) => format!("{name}[{i}]: {message}"),
        None => format!("{name}: {message}"),
    };
    make(py, "ParameterError", &text, |x| {
        x.setattr("parameter", name)?;
        x.setattr("index", index)
    })
}

/// An error of the rolling model.
pub fn pivot(py: Python<'_>, e: entrain_pivot::PivotError) -> PyErr {
    use entrain_pivot::PivotError as E;
    let text = e.to_string();
    let name = match &e {
        E::OutOfRange { parameter, .. } => Some(*parameter),
        // A search that found no bracket is the model's failure, not the caller's input.
        E::NoBracket { .. } => None,
        _ => Some("input"),
    };
    match name {
        Some(p) => make(py, "ParameterError", &text, |x| {
            x.setattr("parameter", p)?;
            x.setattr("index", None::<usize>)
        }),
        None => make(py, "SimulationError", &text, |_| Ok(())),
    }
}

/// An error of the rolling model at element `index` of an array argument.
pub fn pivot_at(py: Python<'_>, e: entrain_pivot::PivotError, name: &str, index: usize) -> PyErr {
    let text = format!("{name}[{index}]: {e}");
    let class = match e {
        entrain_pivot::PivotError::NoBracket { .. } => "SimulationError",
        _ => "ParameterError",
    };
    make(py, class, &text, |x| {
        if class == "ParameterError" {
            x.setattr("parameter", name)?;
            x.setattr("index", index)?;
        }
        Ok(())
    })
}

/// An error of a contact law.
pub fn contact(py: Python<'_>, e: entrain_contact::ContactError) -> PyErr {
    let text = e.to_string();
    make(py, "ParameterError", &text, |x| {
        x.setattr("parameter", "law")?;
        x.setattr("index", None::<usize>)
    })
}

/// An error of the DEM engine.
pub fn dem(py: Python<'_>, e: entrain_dem::DemError) -> PyErr {
    make(py, "SimulationError", &e.to_string(), |_| Ok(()))
}

/// A failure that is the binding's own (a thread that panicked).
pub fn internal(message: &str) -> PyErr {
    PyRuntimeError::new_err(message.to_string())
}
