//! Python schemas seen from the runtime, and the handle a Python schema acts through.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use dsh_core::{
    CallbackResult, Conflict, Context, Decision, Region, Schema, WakeOptions, WeakContext,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use crate::area::PyArea;
use crate::convert;
use crate::errors::{self, callback_error, to_py};

/// Which optional callbacks the Python class overrides; the others are not called at all.
#[derive(Clone, Copy, Default)]
pub struct Overrides {
    /// False for a schema whose iteration is the base class's, which does nothing (a parent
    /// that only wakes its children): a Python call saved every period.
    pub iteration: bool,
    pub precondition: bool,
    pub arbitrate: bool,
    pub on_activate: bool,
    pub on_deactivate: bool,
}

/// Set when a KeyboardInterrupt came out of a schema's callback; `take_interrupt` reads it.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Whether Ctrl-C came out of a schema's callback since the last call.
pub fn take_interrupt() -> bool {
    INTERRUPTED.swap(false, Ordering::SeqCst)
}

/// A Python schema object driving a runtime schema.
pub struct PySchema {
    pub obj: Py<PyAny>,
    pub overrides: Overrides,
}

impl PySchema {
    /// Calls a method of the Python object by its (interned) name.
    fn call(&self, method: &Bound<'_, PyString>) -> CallbackResult<Py<PyAny>> {
        let py = method.py();
        self.obj.call_method0(py, method).map_err(|e| {
            if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
                // Ctrl-C landed in a schema's callback (under the virtual clock the calling
                // thread runs them): it is the user's, not the schema's. `run` raises it.
                INTERRUPTED.store(true, Ordering::SeqCst);
            }
            callback_error(py, &e)
        })
    }

    fn truth(&self, method: &Bound<'_, PyString>) -> CallbackResult<bool> {
        let py = method.py();
        self.call(method)?
            .bind(py)
            .is_truthy()
            .map_err(|e| callback_error(py, &e))
    }
}

impl Schema for PySchema {
    fn iteration(&self, _cx: &Context) -> CallbackResult<()> {
        if !self.overrides.iteration {
            return Ok(());
        }
        Python::attach(|py| self.call(pyo3::intern!(py, "iteration")).map(drop))
    }

    fn precondition(&self, _cx: &Context) -> CallbackResult<bool> {
        if !self.overrides.precondition {
            return Ok(true);
        }
        Python::attach(|py| self.truth(pyo3::intern!(py, "precondition")))
    }

    fn on_activate(&self, _cx: &Context) -> CallbackResult<()> {
        if !self.overrides.on_activate {
            return Ok(());
        }
        Python::attach(|py| self.call(pyo3::intern!(py, "on_activate")).map(drop))
    }

    fn on_deactivate(&self, _cx: &Context) -> CallbackResult<()> {
        if !self.overrides.on_deactivate {
            return Ok(());
        }
        Python::attach(|py| self.call(pyo3::intern!(py, "on_deactivate")).map(drop))
    }

    fn arbitrate(&self, _cx: &Context, conflict: &Conflict) -> CallbackResult<Decision> {
        if !self.overrides.arbitrate {
            return Ok(Decision::Default);
        }
        Python::attach(|py| {
            let decide = || -> PyResult<Decision> {
                let c = conflict_to_py(py, conflict)?;
                // The Python base class turns the user's answer into (kind, name).
                let method = pyo3::intern!(py, "_dsh_arbitrate");
                let (kind, name): (String, Option<String>) =
                    self.obj.call_method1(py, method, (c,))?.extract(py)?;
                Ok(match (kind.as_str(), name) {
                    ("winner", Some(n)) => Decision::Winner(n),
                    ("escalate", _) => Decision::Escalate,
                    _ => Decision::NoWinner,
                })
            };
            decide().map_err(|e| callback_error(py, &e))
        })
    }
}

fn conflict_to_py<'py>(py: Python<'py>, c: &Conflict) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("level", &c.level)?;
    d.set_item("situation", c.situation.as_str())?;
    d.set_item("candidates", PyList::new(py, &c.candidates)?)?;
    let regions = PyDict::new(py);
    for (name, value) in &c.regions {
        regions.set_item(name, value)?;
    }
    d.set_item("regions", regions)?;
    d.set_item("active", &c.active)?;
    d.set_item("reporter", &c.reporter)?;
    d.set_item("escalated_from", &c.escalated_from)?;
    Ok(d)
}

/// An activation region given from Python: a callable with no arguments returning a truth value.
pub struct PyRegion(pub Py<PyAny>);

impl Region for PyRegion {
    fn matches(&self, _cx: &Context) -> CallbackResult<bool> {
        Python::attach(|py| {
            let r = self.0.call0(py).map_err(|e| callback_error(py, &e))?;
            r.bind(py).is_truthy().map_err(|e| callback_error(py, &e))
        })
    }
}

/// A period from Python, checked; `schema` names the schema in the error when given.
pub(crate) fn period_arg(period: f64, schema: Option<&str>) -> PyResult<Duration> {
    dsh_core::period_from_secs(period).ok_or_else(|| {
        let of = schema
            .map(|n| format!("schema {n:?}: "))
            .unwrap_or_default();
        errors::invalid(format!(
            "{of}period must be a positive number of seconds, not {period}"
        ))
    })
}

/// What a Python schema acts through: its own context on the runtime. It does not keep the
/// runtime alive (the runtime holds the schema, which holds this handle).
#[pyclass(module = "dsh._core", frozen)]
pub struct SchemaHandle {
    pub cx: WeakContext,
}

impl SchemaHandle {
    fn cx(&self) -> PyResult<Context> {
        self.cx
            .upgrade()
            .ok_or_else(|| errors::stopped("the runtime of this schema no longer exists"))
    }
}

#[pymethods]
impl SchemaHandle {
    #[getter]
    fn name(&self) -> PyResult<String> {
        Ok(self.cx()?.name())
    }

    /// `region`: a `dsh.Area`, or a callable with no arguments.
    #[pyo3(signature = (name, region=None, default=None, period=None, params=None))]
    fn wake(
        &self,
        name: &str,
        region: Option<Bound<'_, PyAny>>,
        default: Option<bool>,
        period: Option<f64>,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<()> {
        let opts = WakeOptions {
            region: region.map(|r| match r.cast::<PyArea>() {
                Ok(area) => Arc::new(area.get().0.clone()) as Arc<dyn Region>,
                Err(_) => Arc::new(PyRegion(r.unbind())),
            }),
            default,
            period: period.map(|p| period_arg(p, None)).transpose()?,
            params: convert::params(params)?,
        };
        self.cx()?.wake(name, opts).map_err(to_py)
    }

    /// A trigger of this schema's turns (a robot's connection fires it on new readings).
    fn trigger(&self) -> PyResult<crate::runtime::PyTrigger> {
        Ok(crate::runtime::PyTrigger(self.cx()?.trigger()))
    }

    fn release(&self, name: &str) -> PyResult<()> {
        self.cx()?.release(name).map_err(to_py)
    }

    fn release_all(&self) -> PyResult<()> {
        self.cx()?.release_all();
        Ok(())
    }

    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::map_to_py(py, &self.cx()?.params())
    }

    fn period(&self) -> PyResult<f64> {
        Ok(self.cx()?.period().as_secs_f64())
    }

    fn set_period(&self, name: &str, period: f64) -> PyResult<()> {
        self.cx()?
            .set_period(name, period_arg(period, None)?)
            .map_err(to_py)
    }

    fn state(&self) -> PyResult<&'static str> {
        Ok(self.cx()?.state().as_str())
    }

    fn state_of(&self, name: &str) -> PyResult<&'static str> {
        self.cx()?.state_of(name).map(|s| s.as_str()).map_err(to_py)
    }

    fn now(&self) -> PyResult<f64> {
        Ok(self.cx()?.now().as_secs_f64())
    }

    fn publish(&self, stimuli: &Bound<'_, PyDict>) -> PyResult<()> {
        self.cx()?.publish(convert::params(Some(stimuli))?);
        Ok(())
    }

    /// `(value, time, age)` of a stimulus, or `None` if it was never published.
    fn stimulus<'py>(
        &self,
        py: Python<'py>,
        schema: &str,
        key: &str,
    ) -> PyResult<Option<(Bound<'py, PyAny>, f64, f64)>> {
        let cx = self.cx()?;
        match cx.stimulus(schema, key).map_err(to_py)? {
            Some((value, t)) => {
                let age = cx.now().since(t).as_secs_f64();
                Ok(Some((convert::to_py(py, &value)?, t.as_secs_f64(), age)))
            }
            None => Ok(None),
        }
    }
}
