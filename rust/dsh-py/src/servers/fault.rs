//! Binding of dsh-net's fault-injecting proxy (`dsh_net::fault`), for the tests and
//! `dsh bench link`: 127.0.0.1 only.
use std::sync::Arc;

use dsh_net::client::parse_address;
use dsh_net::fault::{Direction, Fault, FaultProxy};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::{Slot, secs, stats_dict};
use crate::errors;

/// A TCP proxy on 127.0.0.1 in front of ``upstream`` (a loopback ``HOST:PORT``) that cuts
/// the link or blackholes or delays one direction on request.
#[pyclass(module = "dsh._core", name = "FaultProxy")]
pub struct PyFaultProxy(Slot<Arc<FaultProxy>>);

impl PyFaultProxy {
    fn with<R>(&self, f: impl FnOnce(&FaultProxy) -> R) -> PyResult<R> {
        self.0.with(|p| Ok(f(p)))
    }
}

fn direction(name: &str) -> PyResult<Direction> {
    match name {
        "to_server" => Ok(Direction::ToServer),
        "to_client" => Ok(Direction::ToClient),
        other => Err(errors::invalid(format!(
            "unknown direction {other:?}: to_server or to_client"
        ))),
    }
}

#[pymethods]
impl PyFaultProxy {
    #[new]
    fn new(py: Python<'_>, upstream: &str) -> PyResult<Self> {
        let proxy = py
            .detach(|| FaultProxy::start(parse_address(upstream)?))
            .map_err(errors::io(format!("cannot proxy {upstream}"), None))?;
        Ok(Self(Slot::new(Arc::new(proxy))))
    }

    /// Where clients connect: ``(host, port)``.
    #[getter]
    fn address(&self) -> PyResult<(String, u16)> {
        self.with(|p| (p.address().ip().to_string(), p.address().port()))
    }

    /// Cuts the link now for ``seconds``: every connection closed, new ones refused until the
    /// cut ends. Returns at once.
    fn cut(&self, seconds: f64) -> PyResult<()> {
        let d = secs(seconds, "seconds")?;
        self.with(|p| p.cut(d))
    }

    /// True during a cut.
    #[getter]
    fn is_cut(&self) -> PyResult<bool> {
        self.with(FaultProxy::is_cut)
    }

    /// Waits (GIL released) until the proxy listens again after a cut; True if it does
    /// within ``timeout`` seconds.
    #[pyo3(signature = (timeout=10.0))]
    fn wait_listening(&self, py: Python<'_>, timeout: f64) -> PyResult<bool> {
        let d = secs(timeout, "timeout")?;
        // Waits on a clone, so that no other call waits for the slot meanwhile.
        let proxy = self.0.with(|p| Ok(Arc::clone(p)))?;
        Ok(py.detach(|| proxy.wait_listening(d)))
    }

    /// What happens to the bytes of ``direction`` ("to_server", "to_client"): ``fault`` is
    /// "pass", "drop" (thrown away, no FIN) or "delay" (by ``delay`` seconds).
    #[pyo3(signature = (direction, fault, delay=0.0))]
    fn set_fault(&self, direction: &str, fault: &str, delay: f64) -> PyResult<()> {
        let dir = self::direction(direction)?;
        let fault = match fault {
            "pass" => Fault::Pass,
            "drop" => Fault::Drop,
            "delay" => Fault::Delay(secs(delay, "delay")?),
            other => {
                return Err(errors::invalid(format!(
                    "unknown fault {other:?}: pass, drop or delay"
                )));
            }
        };
        self.with(|p| p.set_fault(dir, fault))
    }

    /// The counters: connections, upstream_failures, cuts, cut_connections, bytes_to_server,
    /// bytes_to_client, bytes_dropped.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        stats_dict(py, self.with(FaultProxy::stats)?.named())
    }

    /// Closes every connection and the listener (idempotent).
    fn stop(&self, py: Python<'_>) {
        if let Some(p) = self.0.take() {
            py.detach(move || p.stop());
        }
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    #[pyo3(signature = (*_exc))]
    fn __exit__(&self, py: Python<'_>, _exc: &Bound<'_, pyo3::types::PyTuple>) -> bool {
        self.stop(py);
        false
    }
}
