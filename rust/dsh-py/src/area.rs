//! Declarative activation regions as Python values: `dsh.below(...)`, `dsh.above(...)`,
//! `dsh.between(...)`, `dsh.holds(...)`, combined with `&`, `|` and `~`.

use dsh_core::{Area, Stimulus};
use pyo3::prelude::*;

/// An area of the stimulus space, evaluated by the runtime with no Python call.
#[pyclass(module = "dsh._core", name = "Area", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyArea(pub Area);

#[pymethods]
impl PyArea {
    fn __and__(&self, other: &PyArea) -> PyArea {
        PyArea(self.0.clone().and(other.0.clone()))
    }

    fn __or__(&self, other: &PyArea) -> PyArea {
        PyArea(self.0.clone().or(other.0.clone()))
    }

    fn __invert__(&self) -> PyArea {
        PyArea(self.0.clone().not())
    }

    fn __str__(&self) -> String {
        self.0.to_string()
    }

    fn __repr__(&self) -> String {
        format!("<dsh.Area {}>", self.0)
    }

    /// The stimuli the area reads, as `(schema, key)` pairs in the order they appear.
    #[getter]
    fn stimuli(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        stimuli_of(&self.0, &mut out);
        out
    }
}

fn stimuli_of(area: &Area, out: &mut Vec<(String, String)>) {
    match area {
        Area::Below(s, _) | Area::Above(s, _) | Area::Between(s, _, _) | Area::Holds(s) => {
            out.push((s.schema.clone(), s.key.clone()));
        }
        Area::And(a, b) | Area::Or(a, b) => {
            stimuli_of(a, out);
            stimuli_of(b, out);
        }
        Area::Not(a) => stimuli_of(a, out),
    }
}

fn number(what: &str, x: f64) -> PyResult<f64> {
    if x.is_nan() {
        return Err(crate::errors::invalid(format!(
            "{what} must be a number, not NaN"
        )));
    }
    Ok(x)
}

/// The area where stimulus `key` of `schema` is below `limit`.
#[pyfunction]
fn below(schema: &str, key: &str, limit: f64) -> PyResult<PyArea> {
    Ok(PyArea(Area::Below(
        Stimulus::new(schema, key),
        number("limit", limit)?,
    )))
}

/// The area where stimulus `key` of `schema` is at or above `limit`.
#[pyfunction]
fn above(schema: &str, key: &str, limit: f64) -> PyResult<PyArea> {
    Ok(PyArea(Area::Above(
        Stimulus::new(schema, key),
        number("limit", limit)?,
    )))
}

/// The area where `low <= schema.key < high`.
#[pyfunction]
fn between(schema: &str, key: &str, low: f64, high: f64) -> PyResult<PyArea> {
    let (low, high) = (number("low", low)?, number("high", high)?);
    if low > high {
        return Err(crate::errors::invalid(format!(
            "between: low ({low}) is above high ({high})"
        )));
    }
    Ok(PyArea(Area::Between(Stimulus::new(schema, key), low, high)))
}

/// The area where stimulus `key` of `schema` is true (a boolean, or a non-zero number).
#[pyfunction]
fn holds(schema: &str, key: &str) -> PyArea {
    PyArea(Area::Holds(Stimulus::new(schema, key)))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyArea>()?;
    m.add_function(wrap_pyfunction!(below, m)?)?;
    m.add_function(wrap_pyfunction!(above, m)?)?;
    m.add_function(wrap_pyfunction!(between, m)?)?;
    m.add_function(wrap_pyfunction!(holds, m)?)?;
    Ok(())
}
