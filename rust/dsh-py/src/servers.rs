//! Bindings for the socket servers and their clients (`dsh serve`, `dsh.network`): one
//! `Servers` object for otos or oculo alone or for the whole robot side over the simulator,
//! the otos and oculo client connections (`servers/clients.rs`), the fault-injecting proxy of
//! the link tests (`servers/fault.rs`). Blocking calls release the GIL.
use std::net::SocketAddr;
use std::path::Path;
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use dsh_base::lock_ignoring_poison;
use dsh_camera_server::{
    Callback, CameraServer, CameraServerConfig, CommandSource, DEFAULT_RATE_HZ, Frame, FrameSource,
    Pattern, Still, file,
};
use dsh_pioneer::{PioneerPort, PortConfig, SimSetup};
use dsh_robot_server::{RobotLink, RobotServer, RobotServerConfig};
use dsh_sim::{CameraConfig, RobotId};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{self, to_py};

mod clients;
mod fault;
mod ros2;

pub(crate) use clients::{Open, PyOculoConnection, PyOtosConnection};

/// How long one GIL-free sleep of a `wait` lasts before signals are checked again.
const SIGNAL_POLL: Duration = Duration::from_millis(100);

pub(crate) fn secs(s: f64, what: &str) -> PyResult<Duration> {
    if s.is_finite() && s > 0.0 {
        Ok(Duration::from_secs_f64(s))
    } else {
        Err(errors::invalid(format!(
            "{what} must be positive seconds, not {s}"
        )))
    }
}

fn bind_addr(bind: &str, port: u16) -> PyResult<SocketAddr> {
    let ip = bind
        .parse()
        .map_err(|_| errors::invalid(format!("bind: not an IP address: {bind:?}")))?;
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
        lock_ignoring_poison(&self.0)
    }

    fn with<R>(&self, f: impl FnOnce(&T) -> PyResult<R>) -> PyResult<R> {
        match self.guard().as_ref() {
            Some(t) => f(t),
            None => Err(errors::closed("already stopped or closed")),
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
    laser_181: bool,
    verbose: bool,
) -> PyResult<RobotServerConfig> {
    let mut config = RobotServerConfig::new(robot);
    config.bind = bind;
    config.watchdog = secs(watchdog, "watchdog")?;
    config.laser_181 = laser_181;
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
/// The frames of a camera server: "pattern", "cmd:COMMAND" (raw 320x240 RGB frames from its
/// standard output), a V4L2 device ("/dev/videoN", through ffmpeg's `-f v4l2`), or an image
/// file.
fn named_source(source: &str) -> PyResult<Box<dyn FrameSource>> {
    if source == "pattern" {
        return Ok(Box::new(Pattern::source()));
    }
    let (w, h) = dsh_camera_server::SIF;
    if let Some(command) = source.strip_prefix("cmd:") {
        let spawned = CommandSource::spawn(command, w, h);
        return Ok(Box::new(spawned.map_err(errors::io(
            format!("starting the camera command {command:?}"),
            None,
        ))?));
    }
    if source.starts_with("/dev/video") {
        let device = Path::new(source);
        if !device.exists() {
            return Err(errors::io("opening the camera", Some(device))(
                std::io::ErrorKind::NotFound.into(),
            ));
        }
        // ffmpeg speaks V4L2 (its ioctls are not in std, and unsafe code is denied here).
        let command = format!(
            "exec ffmpeg -loglevel error -f v4l2 -i '{source}' -vf scale={w}:{h} \
             -f rawvideo -pix_fmt rgb24 -"
        );
        let spawned = CommandSource::spawn(&command, w, h);
        return Ok(Box::new(spawned.map_err(errors::io(
            "starting ffmpeg for the camera",
            Some(device),
        ))?));
    }
    let path = Path::new(source);
    let frame = file::load(path).map_err(errors::image(path))?;
    Ok(Box::new(Still::new(frame)))
}

fn camera_config(bind: SocketAddr, rate: f64, verbose: bool) -> PyResult<CameraServerConfig> {
    let config = CameraServerConfig {
        bind,
        rate_hz: rate,
        verbose,
        ..CameraServerConfig::default()
    };
    config
        .period()
        .map_err(|e| errors::invalid(e.to_string()))?;
    Ok(config)
}

fn camera_stats<'py>(py: Python<'py>, s: &CameraServer) -> PyResult<Bound<'py, PyDict>> {
    let mut named = s.stats().named();
    named.extend(s.frame_stats().named());
    stats_dict(py, named)
}

/// A simulator world of its own (one robot of `model` in the map or the built-in office),
/// served on `bind:port` over P2OS.
pub(crate) fn simulator(
    map: Option<std::path::PathBuf>,
    model: &str,
    seed: u64,
    bind: SocketAddr,
    verbose: bool,
) -> PyResult<PioneerPort> {
    let setup = SimSetup {
        map,
        robots: 1,
        model: model.to_owned(),
        seed,
        port: PortConfig {
            bind: bind.ip(),
            base_port: bind.port(),
            verbose,
            ..PortConfig::default()
        },
        ..SimSetup::default()
    };
    dsh_pioneer::serve(&setup).map_err(errors::serve(bind, 1))
}

/// Puts `balls` (where each starts, and what it is) in a served world.
fn add_balls(
    world: &Mutex<dsh_sim::World>,
    balls: &[(dsh_sim::Vec2, dsh_sim::BallSpec)],
) -> PyResult<()> {
    let mut world = lock_ignoring_poison(world);
    for (at, spec) in balls {
        world.add_ball(*at, spec.clone()).map_err(errors::to_py)?;
    }
    Ok(())
}

/// Robot 0's camera rendered from the shared world at the requested pan.
pub(crate) fn sim_camera(port: &PioneerPort) -> Box<dyn FrameSource> {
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
            let world = lock_ignoring_poison(&world);
            let image = world.camera_image(RobotId(0), &config).ok()?;
            Frame::new(image.width, image.height, image.data)
        },
        true,
    ))
}

/// What one `Servers` object runs: any of the simulator's Pioneer port, otos and oculo.
#[derive(Default)]
struct Running {
    sim: Option<PioneerPort>,
    ros2: Option<dsh_ros2::SimBridge>,
    robot: Option<RobotServer>,
    camera: Option<CameraServer>,
}

impl Running {
    /// Clients first, the world last, so the robot is stopped through its link.
    fn stop(&mut self) {
        if let Some(b) = self.ros2.as_mut() {
            b.stop();
        }
        if let Some(c) = self.camera.as_mut() {
            c.stop();
        }
        if let Some(r) = self.robot.as_mut() {
            r.stop();
        }
        if let Some(s) = self.sim.as_mut() {
            s.stop();
        }
    }
}

/// Running socket servers: made by :func:`serve_all`, :func:`serve_robot` or
/// :func:`serve_camera`. Use it as a context manager, or call :meth:`stop`.
#[pyclass(module = "dsh._core", name = "Servers")]
pub struct PyServers(Slot<Running>);

#[pymethods]
impl PyServers {
    /// ``{"sim": (host, port), "robot": ..., "camera": ...}`` for the parts running.
    #[getter]
    fn addresses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.0.with(|r| {
            let d = PyDict::new(py);
            if let Some(s) = &r.sim {
                d.set_item("sim", pair(s.addresses()[0]))?;
            }
            if let Some(s) = &r.robot {
                d.set_item("robot", pair(s.address()))?;
            }
            if let Some(s) = &r.camera {
                d.set_item("camera", pair(s.address()))?;
            }
            Ok(d)
        })
    }

    /// ``{"robot": {...}, "camera": {...}}`` counters of the servers running; the robot's
    /// link counters are under ``["robot"]["link"]``.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.0.with(|r| {
            let d = PyDict::new(py);
            if let Some(s) = &r.robot {
                d.set_item("robot", robot_stats(py, s)?)?;
            }
            if let Some(s) = &r.camera {
                d.set_item("camera", camera_stats(py, s)?)?;
            }
            if let Some(b) = &r.ros2 {
                d.set_item("ros2", ros2::stats(py, b)?)?;
            }
            Ok(d)
        })
    }

    /// The ROS 2 namespace of each simulated robot (``["/"]``, or ``["/robot0", ...]``),
    /// empty when ROS 2 is not served.
    #[getter]
    fn namespaces(&self) -> PyResult<Vec<String>> {
        self.0.with(|r| {
            Ok(r.ros2
                .as_ref()
                .map(|b| b.namespaces().to_vec())
                .unwrap_or_default())
        })
    }

    /// Simulated robot ``robot``'s true pose ``(x, y, theta)`` (m, rad).
    #[pyo3(signature = (robot=0))]
    fn pose(&self, robot: usize) -> PyResult<(f64, f64, f64)> {
        self.0.with(|r| {
            let sim = r
                .sim
                .as_ref()
                .ok_or_else(|| errors::invalid("no simulator is running here"))?;
            let world = sim.world();
            let world = lock_ignoring_poison(&world);
            let p = world.robot(RobotId(robot)).map_err(to_py)?.pose();
            Ok((p.x, p.y, p.theta))
        })
    }

    /// Blocks until ``timeout`` seconds pass (forever if None) or :meth:`stop`, with the GIL
    /// released; Ctrl-C raises KeyboardInterrupt. Returns whether it is still running.
    #[pyo3(signature = (timeout=None))]
    fn wait(&self, py: Python<'_>, timeout: Option<f64>) -> PyResult<bool> {
        wait(py, timeout, || self.0.is_some())
    }

    /// Disconnects every client, stops the robot and closes everything. Idempotent.
    fn stop(&self, py: Python<'_>) {
        if let Some(mut r) = self.0.take() {
            py.detach(move || r.stop());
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

/// Starts `build` with the GIL released; whatever it started is stopped if it fails.
fn start(
    py: Python<'_>,
    build: impl FnOnce(&mut Running) -> PyResult<()> + Send,
) -> PyResult<PyServers> {
    let running = py.detach(|| {
        let mut r = Running::default();
        match build(&mut r) {
            Ok(()) => Ok(r),
            Err(e) => {
                r.stop();
                Err(e)
            }
        }
    })?;
    Ok(PyServers(Slot::new(running)))
}

/// The whole robot side in one process: the simulator with its Pioneer port, otos connected to
/// that port over TCP (the P2OS path a real robot uses), and oculo fed by the simulated
/// robot's camera, which pans, at ``camera_rate`` frames/s (0: unpaced). ``laser_181`` sends
/// all 181 laser readings instead of JDE's 180. Ports of 0 pick free ones. ``balls`` are put
/// in the world first: (x, y, radius, (r, g, b), path, speed) each, as ``SimWorld.add_ball``.
/// ``camera`` serves another source than the simulated robot's camera (as ``serve_camera``'s
/// ``source``: a webcam, a command, a file, the pattern).
#[pyfunction]
#[pyo3(signature = (*, map=None, model="p2dx", seed=0, bind="127.0.0.1", sim_port=8101, robot_port=3000, camera_port=3001, watchdog=1.0, camera_rate=DEFAULT_RATE_HZ, laser_181=false, verbose=false, balls=Vec::new(), camera=None))]
#[allow(clippy::too_many_arguments)]
fn serve_all(
    py: Python<'_>,
    map: Option<std::path::PathBuf>,
    model: &str,
    seed: u64,
    bind: &str,
    sim_port: u16,
    robot_port: u16,
    camera_port: u16,
    watchdog: f64,
    camera_rate: f64,
    laser_181: bool,
    verbose: bool,
    balls: Vec<crate::sim::BallArgs>,
    camera: Option<String>,
) -> PyResult<PyServers> {
    let balls = balls
        .into_iter()
        .map(crate::sim::ball_spec)
        .collect::<Vec<_>>();
    let sim_bind = bind_addr(bind, sim_port)?;
    let robot_bind = bind_addr(bind, robot_port)?;
    let camera_config = camera_config(bind_addr(bind, camera_port)?, camera_rate, verbose)?;
    start(py, |r| {
        let sim = r
            .sim
            .insert(simulator(map, model, seed, sim_bind, verbose)?);
        add_balls(&sim.world(), &balls)?;
        let at = sim.addresses()[0];
        // Through the loopback when serving on every address.
        let ip = if at.ip().is_unspecified() {
            [127, 0, 0, 1].into()
        } else {
            at.ip()
        };
        let link = RobotLink::Tcp(SocketAddr::new(ip, at.port()).to_string());
        let camera = match &camera {
            None => sim_camera(sim),
            Some(source) => named_source(source)?,
        };
        let config = robot_config(link, robot_bind, watchdog, laser_181, verbose)?;
        let robot = RobotServer::start(config);
        r.robot = Some(robot.map_err(errors::listen("the robot server (otos)", robot_bind))?);
        let camera_bind = camera_config.bind;
        let camera = CameraServer::start(camera_config, camera);
        r.camera = Some(camera.map_err(errors::listen("the camera server (oculo)", camera_bind))?);
        Ok(())
    })
}

/// otos alone, connected to a Pioneer: ``robot`` is ``tcp:HOST:PORT`` or
/// ``serial:DEVICE[:BAUD]``; ``laser_181`` as for :func:`serve_all`.
#[pyfunction]
#[pyo3(signature = (robot, *, port=3000, bind="127.0.0.1", watchdog=1.0, laser_181=false, verbose=false))]
fn serve_robot(
    py: Python<'_>,
    robot: &str,
    port: u16,
    bind: &str,
    watchdog: f64,
    laser_181: bool,
    verbose: bool,
) -> PyResult<PyServers> {
    let link = RobotLink::parse(robot).map_err(errors::invalid)?;
    let at = bind_addr(bind, port)?;
    let config = robot_config(link, at, watchdog, laser_181, verbose)?;
    start(py, |r| {
        let robot = RobotServer::start(config);
        r.robot = Some(robot.map_err(errors::listen("the robot server (otos)", at))?);
        Ok(())
    })
}

/// oculo alone over ``source``: "pattern", an image file (PPM, PGM, PNG), or "sim" (a
/// simulator world of its own, the built-in office with one p2dx, on a free port), at
/// ``rate`` frames/s (0: every request answered at once, unpaced).
#[pyfunction]
#[pyo3(signature = (source="pattern", *, port=3001, bind="127.0.0.1", rate=DEFAULT_RATE_HZ, verbose=false))]
fn serve_camera(
    py: Python<'_>,
    source: &str,
    port: u16,
    bind: &str,
    rate: f64,
    verbose: bool,
) -> PyResult<PyServers> {
    let config = camera_config(bind_addr(bind, port)?, rate, verbose)?;
    start(py, |r| {
        let frames = if source == "sim" {
            let loopback = SocketAddr::new([127, 0, 0, 1].into(), 0);
            sim_camera(r.sim.insert(simulator(None, "p2dx", 0, loopback, verbose)?))
        } else {
            named_source(source)?
        };
        let at = config.bind;
        let camera = CameraServer::start(config, frames);
        r.camera = Some(camera.map_err(errors::listen("the camera server (oculo)", at))?);
        Ok(())
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyServers>()?;
    m.add_function(wrap_pyfunction!(serve_all, m)?)?;
    m.add_function(wrap_pyfunction!(serve_robot, m)?)?;
    m.add_function(wrap_pyfunction!(serve_camera, m)?)?;
    m.add_function(wrap_pyfunction!(ros2::serve_ros2, m)?)?;
    m.add_class::<clients::PyOtosConnection>()?;
    m.add_class::<clients::PyOculoConnection>()?;
    m.add_class::<fault::PyFaultProxy>()?;
    Ok(())
}
