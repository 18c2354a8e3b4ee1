//! Bindings for the socket servers and their clients (`dsh serve`, `dsh.network`): otos and
//! oculo servers alone or as the whole robot side over the simulator, the otos and oculo
//! client connections, and the servers benchmark. Blocking calls release the GIL.
use std::net::SocketAddr;
use std::path::Path;
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use dsh_camera_server::{
    Callback, CameraServer, CameraServerConfig, Frame, FrameSource, Pattern, Still, file,
};
use dsh_net::client::{OculoClient, OtosClient, parse_address};
use dsh_pioneer::{PioneerPort, PortConfig, SimSetup};
use dsh_proto::jde::{ImageKind, Stream};
use dsh_robot_server::{RobotLink, RobotServer, RobotServerConfig};
use dsh_sim::{CameraConfig, RobotId};
use numpy::{IntoPyArray, PyArray3, ndarray::Array3};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// How long one GIL-free sleep of a `wait` lasts before signals are checked again.
const SIGNAL_POLL: Duration = Duration::from_millis(100);

fn os_err(e: impl std::fmt::Display) -> PyErr {
    PyOSError::new_err(e.to_string())
}

fn secs(s: f64, what: &str) -> PyResult<Duration> {
    if s.is_finite() && s > 0.0 {
        Ok(Duration::from_secs_f64(s))
    } else {
        Err(PyValueError::new_err(format!(
            "{what} must be positive seconds, not {s}"
        )))
    }
}

fn bind_addr(bind: &str, port: u16) -> PyResult<SocketAddr> {
    let ip = bind
        .parse()
        .map_err(|_| PyValueError::new_err(format!("bind: not an IP address: {bind:?}")))?;
    Ok(SocketAddr::new(ip, port))
}

fn pair(a: SocketAddr) -> (String, u16) {
    (a.ip().to_string(), a.port())
}

/// A running thing held by a Python object until `stop`.
struct Slot<T>(Mutex<Option<T>>);

impl<T> Slot<T> {
    fn new(t: T) -> Self {
        Self(Mutex::new(Some(t)))
    }

    fn guard(&self) -> MutexGuard<'_, Option<T>> {
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn with<R>(&self, f: impl FnOnce(&T) -> PyResult<R>) -> PyResult<R> {
        match self.guard().as_ref() {
            Some(t) => f(t),
            None => Err(PyValueError::new_err("already stopped or closed")),
        }
    }

    fn take(&self) -> Option<T> {
        self.guard().take()
    }

    fn is_some(&self) -> bool {
        self.guard().is_some()
    }
}

/// Blocks until `timeout` (forever if None) or until `running` turns false, with the GIL
/// released; Ctrl-C raises KeyboardInterrupt. Returns whether it is still running.
fn wait(py: Python<'_>, timeout: Option<f64>, running: impl Fn() -> bool) -> PyResult<bool> {
    let deadline = timeout.map(|s| Instant::now() + Duration::from_secs_f64(s.max(0.0)));
    loop {
        if !running() {
            return Ok(false);
        }
        let nap = deadline.map_or(SIGNAL_POLL, |d| {
            d.saturating_duration_since(Instant::now()).min(SIGNAL_POLL)
        });
        if nap.is_zero() {
            return Ok(true);
        }
        py.detach(|| std::thread::sleep(nap));
        py.check_signals()?;
    }
}

fn robot_config(
    robot: RobotLink,
    bind: SocketAddr,
    watchdog: f64,
    verbose: bool,
) -> PyResult<RobotServerConfig> {
    let mut config = RobotServerConfig::new(robot);
    config.bind = bind;
    config.watchdog = secs(watchdog, "watchdog")?;
    config.verbose = verbose;
    Ok(config)
}

fn stats_dict<'py>(
    py: Python<'py>,
    named: Vec<(&'static str, u64)>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in named {
        d.set_item(k, v)?;
    }
    Ok(d)
}

fn robot_stats<'py>(py: Python<'py>, s: &RobotServer) -> PyResult<Bound<'py, PyDict>> {
    let d = stats_dict(py, s.stats().named())?;
    let link = s.link_stats();
    let l = PyDict::new(py);
    l.set_item("connected", link.connected)?;
    l.set_item("subclass", link.subclass)?;
    for (k, v) in [
        ("connections", link.connections),
        ("sips", link.sips),
        ("laser_scans", link.laser_scans),
        ("rejected_packets", link.rejected_packets),
        ("motor_commands", link.motor_commands),
        ("watchdog_stops", link.watchdog_stops),
        ("disconnects", link.disconnects),
    ] {
        l.set_item(k, v)?;
    }
    d.set_item("link", l)?;
    Ok(d)
}

/// A camera source by name: "pattern", an image file (PPM, PGM or PNG); "/dev/video*" is
/// refused (no V4L2 without a system binding).
fn named_source(source: &str) -> PyResult<Box<dyn FrameSource>> {
    if source == "pattern" {
        return Ok(Box::new(Pattern::source()));
    }
    if source.starts_with("/dev/video") {
        return Err(PyValueError::new_err(
            "V4L2 webcams are not supported in this build (they need ioctls); use a file or \
             'pattern'",
        ));
    }
    let frame = file::load(Path::new(source)).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(Box::new(Still::new(frame)))
}

fn camera_config(bind: SocketAddr, verbose: bool) -> CameraServerConfig {
    CameraServerConfig {
        bind,
        verbose,
        ..CameraServerConfig::default()
    }
}

/// The otos robot server connected to a Pioneer: ``robot`` is ``tcp:HOST:PORT`` or
/// ``serial:DEVICE[:BAUD]``. ``port=0`` picks a free port.
#[pyclass(module = "dsh._core", name = "RobotServer")]
pub struct PyRobotServer(Slot<RobotServer>);

#[pymethods]
impl PyRobotServer {
    #[new]
    #[pyo3(signature = (robot, *, port=3000, bind="127.0.0.1", watchdog=1.0, verbose=false))]
    fn new(
        py: Python<'_>,
        robot: &str,
        port: u16,
        bind: &str,
        watchdog: f64,
        verbose: bool,
    ) -> PyResult<Self> {
        let link = RobotLink::parse(robot).map_err(PyValueError::new_err)?;
        let config = robot_config(link, bind_addr(bind, port)?, watchdog, verbose)?;
        let server = py.detach(|| RobotServer::start(config)).map_err(os_err)?;
        Ok(Self(Slot::new(server)))
    }

    /// ``(host, port)`` clients connect to.
    #[getter]
    fn address(&self) -> PyResult<(String, u16)> {
        self.0.with(|s| Ok(pair(s.address())))
    }

    /// Client-side counters, with the robot link's under ``"link"``.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.0.with(|s| robot_stats(py, s))
    }

    #[pyo3(signature = (timeout=None))]
    fn wait(&self, py: Python<'_>, timeout: Option<f64>) -> PyResult<bool> {
        wait(py, timeout, || self.0.is_some())
    }

    fn stop(&self, py: Python<'_>) {
        if let Some(mut s) = self.0.take() {
            py.detach(move || s.stop());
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

/// The oculo camera server over ``source``: "pattern" or an image file (PPM, PGM, PNG).
#[pyclass(module = "dsh._core", name = "CameraServer")]
pub struct PyCameraServer(Slot<CameraServer>);

#[pymethods]
impl PyCameraServer {
    #[new]
    #[pyo3(signature = (source="pattern", *, port=3001, bind="127.0.0.1", verbose=false))]
    fn new(py: Python<'_>, source: &str, port: u16, bind: &str, verbose: bool) -> PyResult<Self> {
        let source = named_source(source)?;
        let config = camera_config(bind_addr(bind, port)?, verbose);
        let server = py
            .detach(|| CameraServer::start(config, source))
            .map_err(os_err)?;
        Ok(Self(Slot::new(server)))
    }

    #[getter]
    fn address(&self) -> PyResult<(String, u16)> {
        self.0.with(|s| Ok(pair(s.address())))
    }

    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.0.with(|s| stats_dict(py, s.stats().named()))
    }

    #[pyo3(signature = (timeout=None))]
    fn wait(&self, py: Python<'_>, timeout: Option<f64>) -> PyResult<bool> {
        wait(py, timeout, || self.0.is_some())
    }

    fn stop(&self, py: Python<'_>) {
        if let Some(mut s) = self.0.take() {
            py.detach(move || s.stop());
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

/// The whole robot side in one process: the simulator with its Pioneer port, otos connected
/// to that port over TCP, oculo fed by robot 0's simulated camera (which pans).
struct Side {
    port: PioneerPort,
    robot: RobotServer,
    camera: CameraServer,
}

impl Side {
    fn stop(&mut self) {
        self.camera.stop();
        self.robot.stop();
        self.port.stop();
    }
}

/// Robot 0's camera rendered from the shared world at the requested pan.
fn sim_camera(port: &PioneerPort) -> Box<dyn FrameSource> {
    let world = port.world();
    Box::new(Callback::new(
        move |device, pan_deg: f64| {
            if device != 0 {
                return None;
            }
            let config = CameraConfig {
                pan: pan_deg.to_radians(),
                ..CameraConfig::default()
            };
            let world = world.lock().unwrap_or_else(|p| p.into_inner());
            let image = world.camera_image(RobotId(0), &config).ok()?;
            Frame::new(image.width, image.height, image.data)
        },
        true,
    ))
}

#[pyclass(module = "dsh._core", name = "RobotSide")]
pub struct PyRobotSide(Slot<Side>);

#[pymethods]
impl PyRobotSide {
    /// Ports of 0 pick free ones.
    #[new]
    #[pyo3(signature = (*, map=None, model="p2dx", seed=0, bind="127.0.0.1", sim_port=8101, robot_port=3000, camera_port=3001, watchdog=1.0, verbose=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        map: Option<std::path::PathBuf>,
        model: &str,
        seed: u64,
        bind: &str,
        sim_port: u16,
        robot_port: u16,
        camera_port: u16,
        watchdog: f64,
        verbose: bool,
    ) -> PyResult<Self> {
        let setup = SimSetup {
            map,
            robots: 1,
            model: model.to_owned(),
            seed,
            port: PortConfig {
                bind: bind_addr(bind, sim_port)?.ip(),
                base_port: sim_port,
                verbose,
                ..PortConfig::default()
            },
        };
        let robot_bind = bind_addr(bind, robot_port)?;
        let camera_bind = bind_addr(bind, camera_port)?;
        let side = py.detach(|| -> PyResult<Side> {
            let port =
                dsh_pioneer::serve(&setup).map_err(|e| PyValueError::new_err(e.to_string()))?;
            let sim = port.addresses()[0];
            // Through the loopback even when serving on another address.
            let sim = SocketAddr::new(
                if sim.ip().is_unspecified() {
                    [127, 0, 0, 1].into()
                } else {
                    sim.ip()
                },
                sim.port(),
            );
            let config = robot_config(
                RobotLink::Tcp(sim.to_string()),
                robot_bind,
                watchdog,
                verbose,
            )?;
            let robot = RobotServer::start(config).map_err(os_err)?;
            let camera =
                CameraServer::start(camera_config(camera_bind, verbose), sim_camera(&port))
                    .map_err(os_err)?;
            Ok(Side {
                port,
                robot,
                camera,
            })
        })?;
        Ok(Self(Slot::new(side)))
    }

    /// ``{"sim": (host, port), "robot": ..., "camera": ...}``.
    #[getter]
    fn addresses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.0.with(|s| {
            let d = PyDict::new(py);
            d.set_item("sim", pair(s.port.addresses()[0]))?;
            d.set_item("robot", pair(s.robot.address()))?;
            d.set_item("camera", pair(s.camera.address()))?;
            Ok(d)
        })
    }

    /// The simulated robot's true pose ``(x, y, theta)`` (m, rad).
    fn pose(&self) -> PyResult<(f64, f64, f64)> {
        self.0.with(|s| {
            let world = s.port.world();
            let world = world.lock().unwrap_or_else(|p| p.into_inner());
            let p = world.robot(RobotId(0)).map_err(os_err)?.pose();
            Ok((p.x, p.y, p.theta))
        })
    }

    /// ``{"robot": {...}, "camera": {...}}`` counters.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.0.with(|s| {
            let d = PyDict::new(py);
            d.set_item("robot", robot_stats(py, &s.robot)?)?;
            d.set_item("camera", stats_dict(py, s.camera.stats().named())?)?;
            Ok(d)
        })
    }

    #[pyo3(signature = (timeout=None))]
    fn wait(&self, py: Python<'_>, timeout: Option<f64>) -> PyResult<bool> {
        wait(py, timeout, || self.0.is_some())
    }

    fn stop(&self, py: Python<'_>) {
        if let Some(mut s) = self.0.take() {
            py.detach(move || s.stop());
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

fn stream_by_name(name: &str) -> PyResult<Stream> {
    Ok(match name {
        "sonar" => Stream::Sonar,
        "bumpers" => Stream::Bumpers,
        "encoders" => Stream::Encoders,
        "battery" => Stream::Battery,
        "laser" => Stream::Laser,
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown stream {other:?}: sonar, bumpers, encoders, battery or laser"
            )));
        }
    })
}

/// A client connection to an otos server (``HOST:PORT`` or ``otos://HOST:PORT``): a background
/// thread keeps the latest readings, in the protocol's units (mm, degrees, µs, volts).
#[pyclass(module = "dsh._core", name = "OtosConnection")]
pub struct PyOtosConnection(Slot<OtosClient>);

#[pymethods]
impl PyOtosConnection {
    #[new]
    #[pyo3(signature = (address, *, name="dsh", timeout=5.0))]
    fn new(py: Python<'_>, address: &str, name: &str, timeout: f64) -> PyResult<Self> {
        let timeout = secs(timeout, "timeout")?;
        let client = py
            .detach(|| OtosClient::connect(parse_address(address)?, name, timeout))
            .map_err(os_err)?;
        Ok(Self(Slot::new(client)))
    }

    /// Subscribes to each of ``streams`` ("sonar", "bumpers", "encoders", "battery", "laser").
    fn subscribe(&self, streams: Vec<String>) -> PyResult<()> {
        self.0.with(|c| {
            for s in &streams {
                c.subscribe(stream_by_name(s)?).map_err(os_err)?;
            }
            Ok(())
        })
    }

    /// Sends ``22 v 0.0`` and ``23 w 0.0`` (mm/s, deg/s counter-clockwise positive).
    fn drive(&self, v_mm_s: f64, w_deg_s: f64) -> PyResult<()> {
        self.0.with(|c| c.drive(v_mm_s, w_deg_s).map_err(os_err))
    }

    fn limp(&self) -> PyResult<()> {
        self.0.with(|c| c.limp().map_err(os_err))
    }

    /// Waits (GIL released) until more than ``after`` readings have arrived; the latest
    /// readings as a dict: ``sonar`` {disc: mm}, ``encoders`` (x, y, theta_deg, time_us),
    /// ``bumpers`` [(segment, contact)], ``battery`` volts, ``laser`` [mm], ``updates``,
    /// ``connected``; missing readings are None.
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
        let s = self.0.with(|c| {
            Ok(py.detach(|| c.wait_for(timeout, |s| s.updates > after || !s.connected)))
        })?;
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
            return Err(PyValueError::new_err(format!(
                "unknown image kind {other:?}: sif (1017), grey (1015) or rgb (1019)"
            )));
        }
    })
}

/// A client connection to an oculo server (``HOST:PORT`` or ``oculo://HOST:PORT``).
#[pyclass(module = "dsh._core", name = "OculoConnection")]
pub struct PyOculoConnection(Slot<OculoClient>);

#[pymethods]
impl PyOculoConnection {
    #[new]
    #[pyo3(signature = (address, *, name="dsh", timeout=5.0))]
    fn new(py: Python<'_>, address: &str, name: &str, timeout: f64) -> PyResult<Self> {
        let timeout = secs(timeout, "timeout")?;
        let client = py
            .detach(|| OculoClient::connect(parse_address(address)?, name, timeout))
            .map_err(os_err)?;
        Ok(Self(Slot::new(client)))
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
        let frame = self
            .0
            .with(|c| py.detach(|| c.image(kind, device, timeout)).map_err(os_err))?;
        let h = frame.header;
        let shape = (
            h.rows as usize,
            h.columns as usize,
            h.bytes_per_pixel as usize,
        );
        let a = Array3::from_shape_vec(shape, frame.data).map_err(os_err)?;
        Ok((h.tag, a.into_pyarray(py)))
    }

    /// Sends ``1006 pan tilt [pan_speed tilt_speed]`` (degrees, deg/s).
    #[pyo3(signature = (pan_deg, tilt_deg, speeds=None))]
    fn pantilt(&self, pan_deg: f64, tilt_deg: f64, speeds: Option<(f64, f64)>) -> PyResult<()> {
        self.0.with(|c| {
            c.pantilt_position(pan_deg, tilt_deg, speeds)
                .map_err(os_err)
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
            c.subscribe_pantilt().map_err(os_err)?;
            Ok(py
                .detach(|| c.wait_pantilt(after, timeout))
                .map(|r| (r.tag, r.pan_deg, r.tilt_deg)))
        })
    }

    fn close(&self, py: Python<'_>) {
        if let Some(c) = self.0.take() {
            py.detach(move || c.close());
        }
    }
}

/// The servers benchmark, measured in Rust: reading latency with ``clients`` encoder
/// subscribers (``readings`` SIPs every ``period`` s), frames/s beside plain loopback TCP for
/// ``budget`` s each, and resident memory per client over ``memory_clients`` clients.
#[pyfunction]
#[pyo3(signature = (*, clients=64, readings=200, period=0.005, budget=1.0, memory_clients=200))]
fn bench_servers<'py>(
    py: Python<'py>,
    clients: usize,
    readings: usize,
    period: f64,
    budget: f64,
    memory_clients: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let period = secs(period, "period")?;
    let budget = secs(budget, "budget")?;
    let (latency, frames, memory) = py
        .detach(|| -> std::io::Result<_> {
            Ok((
                dsh_robot_server::bench::latency(clients, readings, period)?,
                dsh_camera_server::bench::frames(budget)?,
                dsh_robot_server::bench::memory_per_client(memory_clients)?,
            ))
        })
        .map_err(os_err)?;
    let d = PyDict::new(py);
    d.set_item("clients", latency.clients)?;
    d.set_item("readings", latency.readings)?;
    d.set_item("samples", latency.samples_us.len())?;
    d.set_item("latency_p50_us", latency.quantile(0.5))?;
    d.set_item("latency_p99_us", latency.quantile(0.99))?;
    d.set_item("latency_max_us", latency.quantile(1.0))?;
    d.set_item("dropped", latency.dropped)?;
    d.set_item("frame_bytes", frames.frame_bytes)?;
    d.set_item("oculo_fps", frames.oculo_fps)?;
    d.set_item("tcp_request_fps", frames.tcp_request_fps)?;
    d.set_item("tcp_stream_fps", frames.tcp_stream_fps)?;
    d.set_item("memory_clients", memory_clients)?;
    d.set_item("bytes_per_client", memory)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(bench_servers, m)?)?;
    m.add_class::<PyRobotServer>()?;
    m.add_class::<PyCameraServer>()?;
    m.add_class::<PyRobotSide>()?;
    m.add_class::<PyOtosConnection>()?;
    m.add_class::<PyOculoConnection>()?;
    Ok(())
}
