//! Python exceptions of `dsh._core`, and the one conversion from runtime errors.
//!
//! Guide: a new runtime error is a variant of `dsh_core::Error`; map it to one of the classes
//! below in `to_py`. Callback failures are Python exceptions already and stay what they were.

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyKeyError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    dsh._core,
    DshError,
    PyException,
    "Base class of the errors raised by dsh."
);
create_exception!(
    dsh._core,
    SchemaBusyError,
    DshError,
    "A motor schema is already awake under another parent (one level at a time)."
);
create_exception!(
    dsh._core,
    NotAllowedError,
    DshError,
    "The schema may not do this in its current state (e.g. wake others while not ACTIVE)."
);
create_exception!(
    dsh._core,
    StoppedError,
    DshError,
    "The runtime has been stopped."
);

/// The Python exception for a runtime error.
pub fn to_py(e: dsh_core::Error) -> PyErr {
    use dsh_core::Error::*;
    let message = e.to_string();
    match e {
        UnknownSchema(_) => PyKeyError::new_err(message),
        DuplicateName(_) | Invalid(_) => PyValueError::new_err(message),
        Busy { .. } => SchemaBusyError::new_err(message),
        NotAllowed(_) => NotAllowedError::new_err(message),
        Stopped => StoppedError::new_err(message),
    }
}

/// A Python exception as a callback error: its one-line message and its formatted traceback.
pub fn callback_error(py: Python<'_>, err: &PyErr) -> dsh_core::CallbackError {
    let value = err.value(py);
    let type_name = value
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "Exception".into());
    let message = format!("{type_name}: {value}");
    let traceback = py
        .import("traceback")
        .and_then(|tb| {
            tb.call_method1(
                "format_exception",
                (value.get_type(), value, err.traceback(py)),
            )
        })
        .and_then(|lines| lines.extract::<Vec<String>>())
        .map(|lines| lines.concat())
        .unwrap_or_default();
    dsh_core::CallbackError { message, traceback }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("DshError", py.get_type::<DshError>())?;
    m.add("SchemaBusyError", py.get_type::<SchemaBusyError>())?;
    m.add("NotAllowedError", py.get_type::<NotAllowedError>())?;
    m.add("StoppedError", py.get_type::<StoppedError>())?;
    Ok(())
}
