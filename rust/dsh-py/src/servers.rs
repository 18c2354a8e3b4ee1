//! Bindings for the socket servers and their clients (`dsh serve`, `dsh.network`): otos and
//! oculo servers alone or as the whole robot side over the simulator, the otos and oculo
//! client connections (`servers/clients.rs`), and the servers benchmark (`servers/bench.rs`).
//! Blocking calls release the GIL.
use std::net::SocketAddr;
use std::path::Path;
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use dsh_camera_server::{
    Callback, CameraServer, CameraServerConfig, Frame, FrameSource, Pattern, Still, file,
};
use dsh_pioneer::{PioneerPort, PortConfig, SimSetup};
use dsh_robot_server::{RobotLink, RobotServer, RobotServerConfig};
use dsh_sim::{CameraConfig, RobotId};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

mod bench;
mod clients;

/// How long one GIL-free sleep of a `wait` lasts before signals are checked again.
const SIGNAL_POLL: Duration = Duration::from_millis(100);

pub(crate) fn os_err(e: impl std::fmt::Display) -> PyErr {
    PyOSError::new_err(e.to_string())
}

pub(crate) fn secs(s: f64, what: &str) -> PyResult<Duration> {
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

/// A camera server and, for the "sim" source, the simulator world it renders.
struct Camera {
    server: CameraServer,
    world: Option<PioneerPort>,
}

impl Camera {
    fn stop(&mut self) {
        self.server.stop();
        if let Some(w) = self.world.as_mut() {
            w.stop();
        }
    }
}

/// The oculo camera server over ``source``: "pattern", an image file (PPM, PGM, PNG), or
/// "sim" (a simulator world of its own, the built-in office with one p2dx, rendered at the
/// camera's pan).
#[pyclass(module = "dsh._core", name = "CameraServer")]
pub struct PyCameraServer(Slot<Camera>);

#[pymethods]
impl PyCameraServer {
    #[new]
    #[pyo3(signature = (source="pattern", *, port=3001, bind="127.0.0.1", verbose=false))]
    fn new(py: Python<'_>, source: &str, port: u16, bind: &str, verbose: bool) -> PyResult<Self> {
        let config = camera_config(bind_addr(bind, port)?, verbose);
        let camera = py.detach(|| -> PyResult<Camera> {
            let (source, world) = if source == "sim" {
                let setup = SimSetup {
                    port: PortConfig {
                        base_port: 0,
                        ..PortConfig::default()
                    },
                    ..SimSetup::default()
                };
                let world =
                    dsh_pioneer::serve(&setup).map_err(|e| PyValueError::new_err(e.to_string()))?;
                (sim_camera(&world), Some(world))
            } else {
                (named_source(source)?, None)
            };
            let server = CameraServer::start(config, source).map_err(os_err)?;
            Ok(Camera { server, world })
        })?;
        Ok(Self(Slot::new(camera)))
    }

    #[getter]
    fn address(&self) -> PyResult<(String, u16)> {
        self.0.with(|s| Ok(pair(s.server.address())))
    }

    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.0.with(|s| stats_dict(py, s.server.stats().named()))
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

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(bench::bench_servers, m)?)?;
    m.add_class::<PyRobotServer>()?;
    m.add_class::<PyCameraServer>()?;
    m.add_class::<PyRobotSide>()?;
    m.add_class::<clients::PyOtosConnection>()?;
    m.add_class::<clients::PyOculoConnection>()?;
    Ok(())
}
