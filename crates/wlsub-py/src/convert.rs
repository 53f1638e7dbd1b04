//! Conversions between numpy arrays, Python values and the core's types, and the core's errors
//! as Python exceptions.

use std::io;
use std::path::Path;

use num_bigint::BigInt;
use numpy::ndarray::{Array, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{
    PyFileNotFoundError, PyOSError, PyPermissionError, PyTypeError, PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;
use wlsub_core::exact::Rational;

/// Runs `work` on a thread of its own while this one waits for it without the GIL, looking
/// for Ctrl-C (Python's signal handlers) ten times a second: a `KeyboardInterrupt` ends the
/// call at once, in a notebook as in a script, where a call into the core would otherwise hold
/// it for as long as it runs (a robust ℓ1 refinement, minutes). `on_interrupt` tells the work
/// to wind up (a robust curve refinement finishes on its plain rules), which then ends on its
/// own thread, and what it makes is dropped.
pub fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce() -> T + Send + 'static,
    on_interrupt: impl FnOnce(),
) -> PyResult<T> {
    use std::sync::{Arc, Condvar, Mutex};
    // The result (or `None` while the work runs, `Some(None)` if it ended without one).
    type Slot<T> = (Mutex<Option<Option<T>>>, Condvar);
    let slot: Arc<Slot<T>> = Arc::new((Mutex::new(None), Condvar::new()));
    let theirs = slot.clone();
    std::thread::Builder::new()
        .name("wlsub".to_owned())
        .spawn(move || {
            // Set when the work ends, whether it returns or unwinds.
            struct Done<T>(Arc<Slot<T>>, Option<T>);
            impl<T> Drop for Done<T> {
                fn drop(&mut self) {
                    let (lock, ready) = &*self.0;
                    let mut slot = lock.lock().unwrap_or_else(|e| e.into_inner());
                    *slot = Some(self.1.take());
                    ready.notify_all();
                }
            }
            let mut done = Done(theirs, None);
            done.1 = Some(work());
        })
        .map_err(|e| PyOSError::new_err(format!("no thread for the work: {e}")))?;
    loop {
        let taken = py.detach(|| {
            let (lock, ready) = &*slot;
            let guard = lock.lock().unwrap_or_else(|e| e.into_inner());
            let (mut guard, _) = ready
                .wait_timeout_while(guard, std::time::Duration::from_millis(100), |s| {
                    s.is_none()
                })
                .unwrap_or_else(|e| e.into_inner());
            guard.take()
        });
        match taken {
            Some(Some(done)) => return Ok(done),
            Some(None) => {
                return Err(pyo3::exceptions::PyRuntimeError::new_err(
                    "the refinement ended without a result",
                ));
            }
            None => {
                if let Err(e) = py.check_signals() {
                    on_interrupt();
                    return Err(e);
                }
            }
        }
    }
}

/// A core error as the `ValueError` the command line would print as `error: …`.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A non-negative whole-number argument, with a `ValueError` that names it when it is negative
/// or too large for `T`.
pub fn whole<T: TryFrom<i64>>(name: &str, value: i64) -> PyResult<T> {
    T::try_from(value).map_err(|_| {
        value_error(if value < 0 {
            format!("{name} = {value} is negative")
        } else {
            format!("{name} = {value} is too large")
        })
    })
}

/// An I/O error on `path` as the matching `OSError` subclass, with the command line's message.
pub fn os_error(what: &str, path: &Path, e: &io::Error) -> PyErr {
    let message = format!("cannot {what} {}: {e}", path.display());
    match e.kind() {
        io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        io::ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}

/// A C-contiguous float64 view of `obj`: the array itself when it already is one (no copy),
/// else numpy's conversion. Integer, unsigned, boolean and float dtypes convert; anything else
/// is a `TypeError`.
pub fn float_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>()
        && a.is_c_contiguous()
    {
        return Ok(a.clone());
    }
    let np = obj.py().import("numpy")?;
    let array = np.call_method1("asarray", (obj,)).map_err(|e| {
        PyTypeError::new_err(format!(
            "{name} must be an array of numbers ({})",
            e.value(obj.py())
        ))
    })?;
    if array.getattr("ndim")?.extract::<usize>()? == 0 {
        // A string, a dict or another object numpy holds as one value is no array at all; a
        // number is one point's coordinate at most.
        let kind: String = array.getattr("dtype")?.getattr("kind")?.extract()?;
        if !matches!(kind.as_str(), "b" | "i" | "u" | "f") {
            return Err(PyTypeError::new_err(format!(
                "{name} must be an array of numbers, got {}",
                obj.get_type().name()?
            )));
        }
        return Err(PyValueError::new_err(format!(
            "{name} must be an array of points, got a single number"
        )));
    }
    let mut array = array;
    let mut dtype = array.getattr("dtype")?;
    let mut kind: String = dtype.getattr("kind")?.extract()?;
    // Python numbers numpy keeps as objects (`Fraction`, `Decimal`, ints past 64 bits) that
    // convert to float64 are taken as float64.
    // (`None`, which numpy would make NaN, is no number.)
    let holds_none = || -> PyResult<bool> {
        np.call_method1("equal", (&array, obj.py().None()))?
            .call_method0("any")?
            .extract()
    };
    if kind == "O"
        && !holds_none()?
        && let Ok(floats) = np.call_method1("asarray", (&array, np.getattr("float64")?))
    {
        array = floats;
        dtype = array.getattr("dtype")?;
        kind = dtype.getattr("kind")?.extract()?;
    }
    if !matches!(kind.as_str(), "b" | "i" | "u" | "f") {
        return Err(PyTypeError::new_err(format!(
            "{name} must be an array of numbers that convert to float64, got dtype {}",
            dtype.str()?
        )));
    }
    let converted = np.call_method1("ascontiguousarray", (array, np.getattr("float64")?))?;
    Ok(converted.cast_into::<PyArrayDyn<f64>>()?)
}

/// An array shape as a string, `(4, 2)`.
pub fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        s => format!(
            "({})",
            s.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A row-major float64 array of shape `shape` that owns `values` (no copy).
pub fn owned_array<'py>(
    py: Python<'py>,
    shape: &[usize],
    values: Vec<f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let array = Array::from_shape_vec(IxDyn(shape), values)
        .map_err(|e| value_error(format!("internal shape mismatch: {e}")))?;
    Ok(array.into_pyarray(py))
}

/// `fractions.Fraction(numerator, denominator)` of an exact rational.
pub fn fraction<'py>(py: Python<'py>, r: &Rational) -> PyResult<Bound<'py, PyAny>> {
    let class = py.import("fractions")?.getattr("Fraction")?;
    let (num, den): (&BigInt, &BigInt) = (r.numer(), r.denom());
    class.call1((num.clone(), den.clone()))
}

/// A JSON value as the Python value `json.loads` would give.
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => match (n.as_u64(), n.as_i64()) {
            (Some(u), _) => u.into_pyobject(py)?.into_any(),
            (None, Some(i)) => i.into_pyobject(py)?.into_any(),
            (None, None) => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(json_to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, item) in map {
                dict.set_item(k, json_to_py(py, item)?)?;
            }
            dict.into_any()
        }
    })
}
