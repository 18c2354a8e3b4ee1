//! The runtime as a Python class: adding schemas, running the clock, reading the trace.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use dsh_core::{ClockKind, Event, Executor, Kind, Placement, Runtime, Schema};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList};
use pyo3::{PyTraverseError, PyVisit};

use crate::convert;
use crate::errors::{self, to_py};
use crate::host::PyHost;
use crate::native::PyNative;
use crate::schema::{Overrides, PyRegion, PySchema, SchemaHandle, period_arg};
use crate::signals;

#[pyclass(module = "dsh._core", name = "Runtime", frozen)]
pub struct PyRuntime {
    rt: Runtime,
}

/// An executor by its Python name.
pub fn executor_arg(executor: &str) -> PyResult<Executor> {
    match executor {
        "lanes" => Ok(Executor::Lanes),
        "threads" => Ok(Executor::Threads),
        other => Err(errors::invalid(format!(
            "executor must be \"lanes\" or \"threads\", not {other:?}"
        ))),
    }
}

fn kind_arg(kind: &str) -> PyResult<Kind> {
    match kind {
        "perceptual" => Ok(Kind::Perceptual),
        "motor" => Ok(Kind::Motor),
        other => Err(errors::invalid(format!("unknown schema kind {other:?}"))),
    }
}

fn duration_arg(secs: f64) -> PyResult<Duration> {
    if secs.is_finite() && secs >= 0.0 {
        Ok(Duration::from_secs_f64(secs))
    } else {
        Err(errors::invalid(format!(
            "duration must be a non-negative number of seconds, not {secs}"
        )))
    }
}

impl PyRuntime {
    /// A read-only handle for observers on threads of their own (a recorder).
    pub fn watch(&self) -> dsh_core::Watch {
        self.rt.watch()
    }
}

#[pymethods]
impl PyRuntime {
    #[new]
    #[pyo3(signature = (clock="wall", seed=0, executor="lanes"))]
    fn new(clock: &str, seed: u64, executor: &str) -> PyResult<PyRuntime> {
        let clock = match clock {
            "wall" => ClockKind::Wall,
            "virtual" => ClockKind::Virtual,
            other => {
                return Err(errors::invalid(format!(
                    "clock must be \"wall\" or \"virtual\", not {other:?}"
                )));
            }
        };
        Ok(PyRuntime {
            rt: Runtime::with_executor(clock, executor_arg(executor)?, seed, Arc::new(PyHost)),
        })
    }

    #[getter]
    fn executor(&self) -> &'static str {
        match self.rt.executor() {
            Executor::Lanes => "lanes",
            Executor::Threads => "threads",
        }
    }

    /// The garbage collector sees the Python objects the pool holds (schemas and their
    /// regions), so a runtime nobody stopped is still collected with them.
    fn __traverse__(&self, visit: PyVisit<'_>) -> Result<(), PyTraverseError> {
        let mut result = Ok(());
        self.rt.visit_user_objects(&mut |obj| {
            if result.is_err() {
                return;
            }
            if let Some(schema) = obj.downcast_ref::<PySchema>() {
                result = visit.call(&schema.obj);
            } else if let Some(region) = obj.downcast_ref::<PyRegion>() {
                result = visit.call(&region.0);
            }
        });
        result
    }

    /// Breaks the cycles: the runtime stops and lets go of every Python object (its threads
    /// are joined when it is deallocated, right after).
    fn __clear__(&self) {
        drop(self.rt.retire());
    }

    #[getter]
    fn clock(&self) -> &'static str {
        match self.rt.clock() {
            ClockKind::Wall => "wall",
            ClockKind::Virtual => "virtual",
        }
    }

    #[getter]
    fn seed(&self) -> u64 {
        self.rt.seed()
    }

    fn now(&self) -> f64 {
        self.rt.now().as_secs_f64()
    }

    /// Adds a Python schema object; `kind` is "perceptual" or "motor". `own_thread` gives it an
    /// OS thread of its own (for a schema that blocks), whatever the executor.
    #[pyo3(signature = (name, kind, period, obj, iteration=true, precondition=false, arbitrate=false, on_activate=false, on_deactivate=false, own_thread=false))]
    #[allow(clippy::too_many_arguments)] // one flag per overridable callback, named at the call site
    fn add(
        &self,
        name: &str,
        kind: &str,
        period: f64,
        obj: Py<PyAny>,
        iteration: bool,
        precondition: bool,
        arbitrate: bool,
        on_activate: bool,
        on_deactivate: bool,
        own_thread: bool,
    ) -> PyResult<SchemaHandle> {
        let overrides = Overrides {
            iteration,
            precondition,
            arbitrate,
            on_activate,
            on_deactivate,
        };
        let schema = Arc::new(PySchema { obj, overrides });
        self.add_schema(name, kind, period, schema, true, own_thread)
    }

    /// Adds a schema written in Rust (`dsh._core.native_*`): it runs with no Python call.
    #[pyo3(signature = (name, kind, period, native, own_thread=false))]
    fn add_native(
        &self,
        name: &str,
        kind: &str,
        period: f64,
        native: &PyNative,
        own_thread: bool,
    ) -> PyResult<SchemaHandle> {
        self.add_schema(name, kind, period, native.schema.clone(), false, own_thread)
    }

    #[pyo3(signature = (name, **params))]
    fn start(&self, name: &str, params: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        self.rt.start(name, convert::params(params)?).map_err(to_py)
    }

    /// A handle that makes `name`'s next turn due at once when fired, from any thread.
    fn trigger(&self, name: &str) -> PyResult<PyTrigger> {
        Ok(PyTrigger(self.rt.trigger(name).map_err(to_py)?))
    }

    /// `follower` takes a turn at once whenever `publisher` publishes, while awake.
    fn follow(&self, follower: &str, publisher: &str) -> PyResult<()> {
        self.rt.follow(follower, publisher).map_err(to_py)
    }

    /// Holds parameters (and the period) of `name` whoever wakes it.
    #[pyo3(signature = (name, params, period=None))]
    fn fix_params(
        &self,
        name: &str,
        params: Option<&Bound<'_, PyDict>>,
        period: Option<f64>,
    ) -> PyResult<()> {
        let period = period.map(duration_arg).transpose()?;
        (self.rt)
            .fix_params(name, convert::params(params)?, period)
            .map_err(to_py)
    }

    fn release(&self, name: &str) -> PyResult<()> {
        self.rt.release(name).map_err(to_py)
    }

    fn state(&self, name: &str) -> PyResult<&'static str> {
        self.rt.state(name).map(|s| s.as_str()).map_err(to_py)
    }

    /// Runs the clock. `until()` is checked between steps (every 10 ms under the wall clock);
    /// `on_error(report)` receives each callback failure as it happens. Ctrl-C stops the
    /// runtime and raises KeyboardInterrupt: without `until` a wall-clock run wakes only for
    /// it (or another signal), a failure or `stop` (`signals`), unless the program has a
    /// signal wakeup fd of its own, when it looks every 200 ms.
    ///
    /// The calling thread keeps the interpreter: under the virtual clock it takes the Python
    /// schemas' turns itself; it lets go of it whenever it waits.
    #[pyo3(signature = (duration=None, until=None, on_error=None))]
    fn run(
        &self,
        py: Python<'_>,
        duration: Option<f64>,
        until: Option<Py<PyAny>>,
        on_error: Option<Py<PyAny>>,
    ) -> PyResult<()> {
        let duration = duration.map(duration_arg).transpose()?;
        let mut failure: Option<PyErr> = None;
        // Failures and `stop` wake the run, and signals too while `watch` lives: only `until`
        // needs a timer, or signals when the program has a wakeup fd of its own.
        let watch =
            (self.rt.clock() == ClockKind::Wall).then(|| signals::watch(py, self.rt.run_waker()));
        let every = match &until {
            Some(_) => Some(Duration::from_millis(10)),
            None if watch.as_ref().is_some_and(signals::Watch::needs_polling) => {
                Some(Duration::from_millis(200))
            }
            None => None,
        };
        let mut poll = || {
            let step = || -> PyResult<bool> {
                py.check_signals()?;
                if crate::schema::take_interrupt() {
                    return Err(crate::errors::interrupted());
                }
                if let Some(on_error) = &on_error {
                    for report in self.rt.take_errors() {
                        on_error.call1(py, (error_to_py(py, &report)?,))?;
                    }
                }
                match &until {
                    Some(until) => until.call0(py)?.bind(py).is_truthy(),
                    None => Ok(false),
                }
            };
            step().unwrap_or_else(|e| {
                failure = Some(e);
                true
            })
        };
        let result = self.rt.run_polling(duration, every, &mut poll);
        drop(watch);
        if let Some(e) = failure {
            if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
                self.stop(py);
            }
            return Err(e);
        }
        if let Some(on_error) = &on_error {
            for report in self.rt.take_errors() {
                on_error.call1(py, (error_to_py(py, &report)?,))?;
            }
        }
        result.map_err(to_py)
    }

    /// Ends every executor and waits for their threads (with the GIL released, as they may
    /// wait for it), then drops every Python object the runtime held (with the GIL, outside
    /// any lock of the runtime: finalizers may call back into it).
    fn stop(&self, py: Python<'_>) {
        py.detach(|| self.rt.halt());
        drop(self.rt.retire());
        let _ = self.rt.flush_trace();
    }

    #[getter]
    fn stopped(&self) -> bool {
        self.rt.is_stopped()
    }

    fn names(&self) -> Vec<String> {
        self.rt.names()
    }

    fn hierarchy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for info in self.rt.hierarchy() {
            let d = PyDict::new(py);
            d.set_item("name", &*info.name)?;
            d.set_item("kind", info.kind.as_str())?;
            d.set_item("state", info.state.as_str())?;
            d.set_item("parent", info.parent.as_deref())?;
            let holders: Vec<&str> = info.holders.iter().map(|h| &**h).collect();
            d.set_item("holders", holders)?;
            d.set_item("period", info.period.as_secs_f64())?;
            d.set_item("params", convert::map_to_py(py, &info.params)?)?;
            d.set_item("default", info.default)?;
            d.set_item("region", info.region.as_deref())?;
            d.set_item("region_value", info.wants)?;
            d.set_item("faulted", info.faulted)?;
            d.set_item("iterations", info.iterations)?;
            d.set_item("overruns", info.overruns)?;
            d.set_item("depth", info.depth)?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// Trace events with `seq >= since`, as dicts: each is its JSON Lines line decoded
    /// (`Event::write_json`, the trace's one serializer), so the two never disagree.
    #[pyo3(signature = (since=0))]
    fn trace<'py>(&self, py: Python<'py>, since: u64) -> PyResult<Bound<'py, PyAny>> {
        let events = self.rt.trace_since(since);
        let mut text = String::with_capacity(2 + 160 * events.len());
        text.push('[');
        for (i, event) in events.iter().enumerate() {
            if i > 0 {
                text.push(',');
            }
            event.write_json(&mut text);
        }
        text.push(']');
        static LOADS: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
        LOADS.import(py, "json", "loads")?.call1((text,))
    }

    /// The trace events with `seq >= since` as JSON Lines lines (no newline).
    fn trace_json(&self, since: u64) -> Vec<String> {
        self.rt
            .trace_since(since)
            .iter()
            .map(Event::to_json)
            .collect()
    }

    fn trace_to(&self, path: PathBuf) -> PyResult<()> {
        self.rt
            .trace_to(&path)
            .map_err(errors::io("cannot write the trace", Some(&path)))
    }

    fn flush_trace(&self) -> PyResult<()> {
        self.rt
            .flush_trace()
            .map_err(|e| errors::io("cannot write the trace", None)(std::io::Error::other(e)))
    }
}

impl PyRuntime {
    /// Adds `schema` to the pool; its handle holds the runtime weakly.
    fn add_schema(
        &self,
        name: &str,
        kind: &str,
        period: f64,
        schema: Arc<dyn Schema>,
        hosted: bool,
        own_thread: bool,
    ) -> PyResult<SchemaHandle> {
        let (kind, period) = (kind_arg(kind)?, period_arg(period, Some(name))?);
        let placement = Placement { hosted, own_thread };
        let cx = self
            .rt
            .add(name, kind, period, schema, placement)
            .map_err(to_py)?;
        Ok(SchemaHandle { cx: cx.downgrade() })
    }
}

impl Drop for PyRuntime {
    fn drop(&mut self) {
        // Joining threads that may be waiting for the GIL must happen with the GIL released.
        let rt = &self.rt;
        match Python::try_attach(|py| self.stop(py)) {
            Some(()) => {}
            None => rt.stop(),
        }
    }
}

fn error_to_py<'py>(py: Python<'py>, r: &dsh_core::ErrorReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t", r.t.as_secs_f64())?;
    d.set_item("schema", &r.schema)?;
    d.set_item("callback", r.callback)?;
    d.set_item("message", &r.error.message)?;
    d.set_item("traceback", &r.error.traceback)?;
    Ok(d)
}

/// Makes one schema's next turn due at once (`Runtime.trigger`); for the threads of a robot
/// connection, which fire it when a message arrives.
#[pyclass(module = "dsh._core", name = "Trigger", frozen)]
pub struct PyTrigger(pub dsh_core::Trigger);

#[pymethods]
impl PyTrigger {
    /// The schema's next turn is due now, if it is awake; True if so.
    fn fire(&self, py: Python<'_>) -> bool {
        py.detach(|| self.0.fire())
    }
}
