//! Bindings for the otos and oculo client connections that `dsh.network` builds on.
use std::sync::{Arc, Mutex};
use std::time::Duration;

use dsh_base::lock_ignoring_poison;
use dsh_net::client::{LinkStats, OculoClient, OtosClient, parse_address};
use dsh_proto::jde::{ImageKind, Stream};
use numpy::{IntoPyArray, PyArray3, ndarray::Array3};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::secs;
use crate::errors;

/// An open client shared by the Python threads that use it. Calls clone the `Arc` and release
/// the mutex at once, so no thread waits for the mutex while holding the GIL or takes the GIL
/// while holding the mutex (a blocking call releases the GIL inside).
pub(crate) struct Open<T>(Mutex<Option<Arc<T>>>);

impl<T> Open<T> {
    pub(crate) fn new(t: T) -> Self {
        Self(Mutex::new(Some(Arc::new(t))))
    }

    pub(crate) fn get(&self) -> PyResult<Arc<T>> {
        lock_ignoring_poison(&self.0)
            .clone()
            .ok_or_else(|| errors::closed("the connection is closed"))
    }

    pub(crate) fn with<R>(&self, f: impl FnOnce(&T) -> PyResult<R>) -> PyResult<R> {
        f(&*self.get()?)
    }

    pub(crate) fn take(&self) -> Option<Arc<T>> {
        lock_ignoring_poison(&self.0).take()
    }
}

/// What a link went through, as a dict (the keys of `LinkStats`).
fn link_stats_dict<'py>(py: Python<'py>, l: &LinkStats) -> PyResult<Bound<'py, PyDict>> {
    let d = super::stats_dict(py, l.named())?;
    d.set_item("connected", l.connected)?;
    Ok(d)
}

/// The otos streams by their Python names.
const STREAMS: [(&str, Stream); 5] = [
    ("sonar", Stream::Sonar),
    ("bumpers", Stream::Bumpers),
    ("encoders", Stream::Encoders),
    ("battery", Stream::Battery),
    ("laser", Stream::Laser),
];

fn stream_by_name(name: &str) -> PyResult<Stream> {
    STREAMS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, s)| *s)
        .ok_or_else(|| {
            errors::invalid(format!(
                "unknown stream {name:?}: sonar, bumpers, encoders, battery or laser"
            ))
        })
}

fn streams_by_name(names: &[String]) -> PyResult<Vec<Stream>> {
    names.iter().map(|n| stream_by_name(n)).collect()
}

/// A client connection to an otos server (``HOST:PORT`` or ``otos://HOST:PORT``): a background
/// thread keeps the latest readings, in the protocol's units (mm, degrees, µs, volts), and
/// reconnects when the link breaks (``connected`` is False meanwhile, and commands are
/// dropped and counted).
#[pyclass(module = "dsh._core", name = "OtosConnection")]
pub struct PyOtosConnection(Open<OtosClient>);

impl PyOtosConnection {
    /// The client, for the Rust schemas that read it (`crate::localize`).
    pub(crate) fn client(&self) -> PyResult<Arc<OtosClient>> {
        self.0.get()
    }
}

#[pymethods]
impl PyOtosConnection {
    #[new]
    #[pyo3(signature = (address, *, name="dsh", timeout=5.0))]
    fn new(py: Python<'_>, address: &str, name: &str, timeout: f64) -> PyResult<Self> {
        let timeout = secs(timeout, "timeout")?;
        let client = py
            .detach(|| OtosClient::connect(parse_address(address)?, name, timeout))
            .map_err(errors::io(
                format!("cannot connect to otos at {address}"),
                None,
            ))?;
        Ok(Self(Open::new(client)))
    }

    /// Subscribes to each of ``streams`` ("sonar", "bumpers", "encoders", "battery", "laser").
    fn subscribe(&self, streams: Vec<String>) -> PyResult<()> {
        self.0.with(|c| {
            for s in streams_by_name(&streams)? {
                c.subscribe(s).map_err(errors::io("otos", None))?;
            }
            Ok(())
        })
    }

    /// Unsubscribes from each of ``streams``: the server stops sending them.
    fn unsubscribe(&self, streams: Vec<String>) -> PyResult<()> {
        self.0.with(|c| {
            for s in streams_by_name(&streams)? {
                c.unsubscribe(s).map_err(errors::io("otos", None))?;
            }
            Ok(())
        })
    }

    /// Attention: ``who`` reads ``streams`` from now on. The server sends a stream while
    /// anyone attends to it (a schema here, or one in Rust reading this connection).
    fn attend(&self, py: Python<'_>, who: &str, streams: Vec<String>) -> PyResult<()> {
        let streams = streams_by_name(&streams)?;
        let c = self.0.get()?;
        py.detach(|| c.attend(who, &streams))
            .map_err(errors::io("otos", None))
    }

    /// ``who`` reads nothing any more.
    fn ignore(&self, py: Python<'_>, who: &str) -> PyResult<()> {
        let c = self.0.get()?;
        py.detach(|| c.ignore(who))
            .map_err(errors::io("otos", None))
    }

    /// The streams attention has the server send now.
    #[getter]
    fn subscribed(&self) -> PyResult<Vec<&'static str>> {
        let subscribed = self.0.get()?.subscribed();
        Ok(STREAMS
            .iter()
            .filter(|(_, s)| subscribed.contains(s))
            .map(|(n, _)| *n)
            .collect())
    }

    /// Bytes received from the server since the connection opened.
    #[getter]
    fn bytes_received(&self) -> PyResult<u64> {
        self.0.with(|c| Ok(c.bytes_received()))
    }

    /// The link is up now (False during a cut, until the client has reconnected).
    #[getter]
    fn connected(&self) -> PyResult<bool> {
        self.0.with(|c| Ok(c.connected()))
    }

    /// Seconds since the last reading arrived (None before the first).
    #[getter]
    fn since_last_reading(&self) -> PyResult<Option<f64>> {
        self.0
            .with(|c| Ok(c.since_last_reading().map(|d| d.as_secs_f64())))
    }

    /// What the link went through: ``connected``, ``connections``, ``drops``, ``silences``,
    /// ``failed_attempts``, ``dropped_messages``, and ``dropped_commands`` (motor commands
    /// dropped while down), ``reanchored`` (times a restarted server's odometry was
    /// re-anchored at the last pose).
    fn link_stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.0.get()?;
        let d = link_stats_dict(py, &c.link_stats())?;
        d.set_item("dropped_commands", c.dropped_commands())?;
        d.set_item("reanchored", c.reanchored())?;
        Ok(d)
    }

    /// Sends ``22 v 0.0`` and ``23 w 0.0`` (mm/s, deg/s counter-clockwise positive).
    fn drive(&self, v_mm_s: f64, w_deg_s: f64) -> PyResult<()> {
        self.0
            .with(|c| c.drive(v_mm_s, w_deg_s).map_err(errors::io("otos", None)))
    }

    /// Sends the last command again (otos stops a silent commander).
    fn resend(&self) -> PyResult<()> {
        self.0
            .with(|c| c.resend().map_err(errors::io("otos", None)))
    }

    /// The last command (mm/s, deg/s), whoever gave it (a Python schema or a Rust one), and
    /// how many seconds ago it last changed.
    #[getter]
    fn command(&self) -> PyResult<(f64, f64, f64)> {
        self.0.with(|c| {
            let (v, w, since) = c.command();
            Ok((v, w, since.as_secs_f64()))
        })
    }

    fn limp(&self) -> PyResult<()> {
        self.0.with(|c| c.limp().map_err(errors::io("otos", None)))
    }

    /// Waits (GIL released) until more than ``after`` readings have arrived (or the client is
    /// closed); the latest readings as a dict: ``sonar`` {disc: mm}, ``encoders`` (x, y,
    /// theta_deg, time_us), ``bumpers`` [(segment, contact)], ``battery`` volts, ``laser``
    /// [mm], ``updates``, ``connected``, ``closed``; missing readings are None.
    #[pyo3(signature = (after=0, timeout=0.0))]
    fn state<'py>(
        &self,
        py: Python<'py>,
        after: u64,
        timeout: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let timeout = Duration::from_secs_f64(if timeout.is_finite() {
            timeout.max(0.0)
        } else {
            0.0
        });
        let s = self
            .0
            .with(|c| Ok(py.detach(|| c.wait_for(timeout, |s| s.updates > after || s.closed))))?;
        let d = PyDict::new(py);
        let sonar = PyDict::new(py);
        for (i, r) in &s.sonar {
            sonar.set_item(i, r.value)?;
        }
        d.set_item("sonar", sonar)?;
        d.set_item("encoders", s.encoders.map(|r| r.value))?;
        d.set_item("bumpers", s.bumpers.map(|r| r.value))?;
        d.set_item("battery", s.battery.map(|r| r.value))?;
        d.set_item("laser", s.laser.map(|r| r.value))?;
        d.set_item("updates", s.updates)?;
        d.set_item("connected", s.connected)?;
        d.set_item("closed", s.closed)?;
        Ok(d)
    }

    /// Zero speeds, goodbye, close. Idempotent.
    fn close(&self, py: Python<'_>) {
        if let Some(c) = self.0.take() {
            py.detach(move || c.close());
        }
    }
}

fn image_kind(kind: &str) -> PyResult<ImageKind> {
    Ok(match kind {
        "sif" => ImageKind::RgbSif,
        "grey" => ImageKind::Grey,
        "rgb" => ImageKind::Rgb,
        other => {
            return Err(errors::invalid(format!(
                "unknown image kind {other:?}: sif (1017), grey (1015) or rgb (1019)"
            )));
        }
    })
}

/// A client connection to an oculo server (``HOST:PORT`` or ``oculo://HOST:PORT``); it
/// reconnects when the link breaks, and ``image`` fails at once while it is down.
#[pyclass(module = "dsh._core", name = "OculoConnection")]
pub struct PyOculoConnection(Open<OculoClient>);

#[pymethods]
impl PyOculoConnection {
    #[new]
    #[pyo3(signature = (address, *, name="dsh", timeout=5.0))]
    fn new(py: Python<'_>, address: &str, name: &str, timeout: f64) -> PyResult<Self> {
        let timeout = secs(timeout, "timeout")?;
        let client = py
            .detach(|| OculoClient::connect(parse_address(address)?, name, timeout))
            .map_err(errors::io(
                format!("cannot connect to oculo at {address}"),
                None,
            ))?;
        Ok(Self(Open::new(client)))
    }

    /// One frame of ``device`` as a (rows, columns, bytes per pixel) uint8 array in the wire's
    /// order (B, G, R for colour), and its tag. ``kind``: "sif", "grey" or "rgb".
    #[pyo3(signature = (kind="sif", device=0, timeout=5.0))]
    fn image<'py>(
        &self,
        py: Python<'py>,
        kind: &str,
        device: u32,
        timeout: f64,
    ) -> PyResult<(u64, Bound<'py, PyArray3<u8>>)> {
        let kind = image_kind(kind)?;
        let timeout = secs(timeout, "timeout")?;
        let frame = self.0.with(|c| {
            py.detach(|| c.image(kind, device, timeout))
                .map_err(errors::io("oculo", None))
        })?;
        let h = frame.header;
        let shape = (
            h.rows as usize,
            h.columns as usize,
            h.bytes_per_pixel as usize,
        );
        let a = Array3::from_shape_vec(shape, frame.data)
            .map_err(|e| errors::internal("an oculo frame", e))?;
        Ok((h.tag, a.into_pyarray(py)))
    }

    /// Sends ``1006 pan tilt [pan_speed tilt_speed]`` (degrees, deg/s).
    #[pyo3(signature = (pan_deg, tilt_deg, speeds=None))]
    fn pantilt(&self, pan_deg: f64, tilt_deg: f64, speeds: Option<(f64, f64)>) -> PyResult<()> {
        self.0.with(|c| {
            c.pantilt_position(pan_deg, tilt_deg, speeds)
                .map_err(errors::io("oculo", None))
        })
    }

    /// Subscribes to the pan-tilt encoders, then waits up to ``timeout`` for a reading newer
    /// than tag ``after``: ``(tag, pan_deg, tilt_deg)`` or None.
    #[pyo3(signature = (after=0, timeout=1.0))]
    fn pantilt_reading(
        &self,
        py: Python<'_>,
        after: u64,
        timeout: f64,
    ) -> PyResult<Option<(u64, f64, f64)>> {
        let timeout = secs(timeout, "timeout")?;
        self.0.with(|c| {
            c.subscribe_pantilt().map_err(errors::io("oculo", None))?;
            Ok(py
                .detach(|| c.wait_pantilt(after, timeout))
                .map(|r| (r.tag, r.pan_deg, r.tilt_deg)))
        })
    }

    /// The link is up now.
    #[getter]
    fn connected(&self) -> PyResult<bool> {
        self.0.with(|c| Ok(c.connected()))
    }

    /// What the link went through (as ``OtosConnection.link_stats``, without the commands).
    fn link_stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        link_stats_dict(py, &self.0.get()?.link_stats())
    }

    fn close(&self, py: Python<'_>) {
        if let Some(c) = self.0.take() {
            py.detach(move || c.close());
        }
    }
}
