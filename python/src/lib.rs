//! The Python package `entrain`, built from the project's crates (PyO3 and rust-numpy, built
//! with maturin): no second implementation of anything. `pip install ./python` from a clone
//! installs it; `python/entrain/__init__.py` is its Python face and `python/tests` its tests.
//!
//! What it offers, each a thin layer over one crate:
//! - scenarios ([`scenario`]): `check`, `run` (the runner, GIL released, Ctrl-C answered),
//!   results read back as columns;
//! - the rolling model ([`rolling`]): a pocket from sphere positions, the closed form and the
//!   exact thresholds over numpy arrays, impulse events of a record;
//! - contact laws ([`law`]) evaluated on arrays of overlaps and velocities;
//! - the DEM ([`engine`]): build, add grains, push, step or run, read the state.
//!
//! ```python
//! import entrain
//! pivot = entrain.Pivot.tetrahedral(0.008, 0.008)
//! t = pivot.critical_duration([2.0, 4.0, 8.0], 1.0)   # s, exact model, full entrainment
//! ```

use pyo3::prelude::*;

mod arrays;
mod engine;
mod errors;
mod law;
mod rolling;
mod scenario;

/// The native module; `entrain/__init__.py` re-exports it.
#[pymodule]
fn _entrain(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(scenario::check, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::run, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::read_columns, m)?)?;
    m.add_function(wrap_pyfunction!(rolling::impulse_events, m)?)?;
    m.add_function(wrap_pyfunction!(rolling::pockets, m)?)?;
    m.add_class::<rolling::Pivot>()?;
    m.add_class::<law::Law>()?;
    m.add_class::<engine::Engine>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
