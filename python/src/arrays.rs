//! Element-wise evaluation over numpy arrays: the inputs copied out (so the GIL can be
//! released while the model runs), the outputs in the inputs' shape, a scalar for a scalar.

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{AllowTypeChange, IntoPyArray, PyArrayLikeDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::{IntoPyObjectExt, Py, PyAny};

use crate::errors;

/// Anything numpy can turn into an array of float64: a scalar, a list, an array.
pub type Floats<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

/// Pairs of values and the shape they come in.
pub type Pairs = (Vec<(f64, f64)>, Vec<usize>);

/// An input's values and shape.
pub struct Input {
    /// The values in C order.
    pub values: Vec<f64>,
    /// The shape (empty for a scalar).
    pub shape: Vec<usize>,
}

impl Input {
    /// Copies an array-like argument out.
    pub fn of(a: &Floats<'_>) -> Self {
        let view = a.as_array();
        Self {
            values: view.iter().copied().collect(),
            shape: a.shape().to_vec(),
        }
    }

    /// Two inputs broadcast against each other as numpy does for equal shapes or a single
    /// value: the pairs and the shape of the result.
    pub fn pair(py: Python<'_>, names: (&str, &str), a: Input, b: Input) -> PyResult<Pairs> {
        let (na, nb) = (a.values.len(), b.values.len());
        if a.shape == b.shape {
            return Ok((a.values.into_iter().zip(b.values).collect(), a.shape));
        }
        if nb == 1 {
            let v = b.values[0];
            return Ok((a.values.into_iter().map(|x| (x, v)).collect(), a.shape));
        }
        if na == 1 {
            let v = a.values[0];
            return Ok((b.values.into_iter().map(|y| (v, y)).collect(), b.shape));
        }
        Err(errors::parameter(
            py,
            names.1,
            None,
            &format!(
                "shape {:?} does not match {} of shape {:?} (give equal shapes or one value)",
                b.shape, names.0, a.shape
            ),
        ))
    }
}

/// What to do with an element the model has no answer for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnError {
    /// Raise, naming the element.
    Raise,
    /// Put NaN there and go on (for masks over sweeps that cross the static threshold).
    Nan,
}

impl OnError {
    /// From the `errors=` argument.
    pub fn parse(py: Python<'_>, s: &str) -> PyResult<Self> {
        match s {
            "raise" => Ok(Self::Raise),
            "nan" => Ok(Self::Nan),
            _ => Err(errors::parameter(
                py,
                "errors",
                None,
                &format!("`{s}`: must be \"raise\" or \"nan\""),
            )),
        }
    }
}

/// The outputs in `shape`: a numpy array, or a float for a scalar input.
pub fn output(py: Python<'_>, values: Vec<f64>, shape: &[usize]) -> PyResult<Py<PyAny>> {
    if shape.is_empty() {
        return values[0].into_py_any(py);
    }
    let array = ArrayD::from_shape_vec(IxDyn(shape), values)
        .map_err(|e| errors::internal(&e.to_string()))?;
    Ok(array.into_pyarray(py).into_any().unbind())
}

/// Evaluates `f` on every element with the GIL released, on `threads` threads (1: this one;
/// 0: all cores), in order; the first failing element (by index) is the error with
/// [`OnError::Raise`].
pub fn map<X: Copy + Send + Sync, E: Send>(
    py: Python<'_>,
    inputs: &[X],
    threads: usize,
    on_error: OnError,
    f: impl Fn(X) -> Result<f64, E> + Send + Sync,
) -> PyResult<Result<Vec<f64>, (usize, E)>> {
    use rayon::prelude::*;
    let run = || -> Result<Vec<f64>, (usize, E)> {
        let one = |(i, x): (usize, &X)| match f(*x) {
            Ok(v) => Ok(v),
            Err(_) if on_error == OnError::Nan => Ok(f64::NAN),
            Err(e) => Err((i, e)),
        };
        if threads == 1 {
            inputs.iter().enumerate().map(one).collect()
        } else {
            // `collect` into a Result keeps the order and, of several failures, stops at one;
            // the lowest index among them is reported so the message does not depend on timing.
            let all: Vec<Result<f64, (usize, E)>> =
                inputs.par_iter().enumerate().map(one).collect();
            all.into_iter().collect()
        }
    };
    if threads == 1 {
        return Ok(py.detach(run));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| errors::internal(&e.to_string()))?;
    Ok(py.detach(|| pool.install(run)))
}
