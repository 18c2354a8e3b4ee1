//! Bindings for the simulator's Pioneer port (`dsh sim`): start a world served over P2OS, read
//! its addresses, counters and robot poses, wait for Ctrl-C, stop it.
use std::sync::Mutex;
use std::time::{Duration, Instant};

use std::net::{IpAddr, SocketAddr};

use dsh_base::lock_ignoring_poison;
use dsh_pioneer::{PioneerPort, PortConfig, SimSetup};
use dsh_sim::RobotId;
use pyo3::prelude::*;

use crate::errors::{self, to_py};
use crate::sim::config::odometry_config;

/// How long one GIL-free sleep of `wait` lasts before signals are checked again.
const SIGNAL_POLL: Duration = Duration::from_millis(100);

/// A running simulator world with its Pioneer port: robot n on TCP port ``port + n``.
///
/// Legacy Pioneer clients (ARIA, RosAria, Player's p2os) connect to it as to MobileSim. Use it
/// as a context manager, or call :meth:`stop`.
#[pyclass(module = "dsh._core", name = "PioneerPort")]
pub struct PyPioneerPort {
    inner: Mutex<Option<PioneerPort>>,
}

impl PyPioneerPort {
    fn with<T>(&self, f: impl FnOnce(&PioneerPort) -> PyResult<T>) -> PyResult<T> {
        let guard = lock_ignoring_poison(&self.inner);
        match guard.as_ref() {
            Some(port) => f(port),
            None => Err(errors::closed("the Pioneer port has been stopped")),
        }
    }
}

#[pymethods]
impl PyPioneerPort {
    /// Builds the world (the map file, or the built-in office) with ``robots`` robots of
    /// ``model`` ("p2dx", "p3dx", "p3at"), robot 0 at the map's home and the others on the
    /// nearest free spots around it, and starts serving it. ``port=0`` picks free ports;
    /// ``watchdog`` (seconds, or None) stops a robot whose client falls silent. The odometry
    /// errs as ``SimWorld``'s does (``odometry_error``, ``trans_error``, ``rot_error``,
    /// ``odometry_slip``; "fixed" drifts systematically).
    #[new]
    #[pyo3(signature = (*, map=None, robots=1, port=8101, bind="127.0.0.1", model="p2dx", seed=0, watchdog=Some(2.0), verbose=false, odometry_error="each_update", trans_error=0.0075, rot_error=0.0075, odometry_slip=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        map: Option<std::path::PathBuf>,
        robots: usize,
        port: u16,
        bind: &str,
        model: &str,
        seed: u64,
        watchdog: Option<f64>,
        verbose: bool,
        odometry_error: &str,
        trans_error: f64,
        rot_error: f64,
        odometry_slip: f64,
    ) -> PyResult<Self> {
        let odometry = odometry_config(odometry_error, trans_error, rot_error, odometry_slip)?;
        let bind: IpAddr = bind
            .parse()
            .map_err(|_| errors::invalid(format!("bind: not an IP address: {bind:?}")))?;
        let watchdog = match watchdog {
            Some(s) if s.is_finite() && s > 0.0 => Some(Duration::from_secs_f64(s)),
            Some(s) => {
                return Err(errors::invalid(format!(
                    "watchdog must be positive seconds, not {s}"
                )));
            }
            None => None,
        };
        let setup = SimSetup {
            map,
            robots,
            model: model.to_owned(),
            seed,
            odometry,
            port: PortConfig {
                bind,
                base_port: port,
                watchdog,
                verbose,
                ..PortConfig::default()
            },
        };
        // Loading a large map takes a while; other Python threads may run meanwhile.
        let listen = SocketAddr::new(bind, port);
        let port = py
            .detach(|| dsh_pioneer::serve(&setup))
            .map_err(errors::serve(listen, robots))?;
        Ok(Self {
            inner: Mutex::new(Some(port)),
        })
    }

    /// ``(host, port)`` of each robot, robot 0 first.
    #[getter]
    fn addresses(&self) -> PyResult<Vec<(String, u16)>> {
        self.with(|p| {
            Ok(p.addresses()
                .iter()
                .map(|a| (a.ip().to_string(), a.port()))
                .collect())
        })
    }

    /// True until :meth:`stop`.
    #[getter]
    fn running(&self) -> bool {
        self.with(|p| Ok(p.is_running())).unwrap_or(false)
    }

    /// The counters of robot ``robot``'s port (connections, refused, bad_checksum, ...).
    fn stats(&self, robot: usize) -> PyResult<Vec<(&'static str, u64)>> {
        self.with(|p| {
            p.stats(robot)
                .map(|s| s.named())
                .ok_or_else(|| errors::no_robot(format!("no robot {robot}")))
        })
    }

    /// The true pose ``(x, y, theta)`` of robot ``robot`` in metres and radians.
    fn pose(&self, robot: usize) -> PyResult<(f64, f64, f64)> {
        self.with(|p| {
            let world = p.world();
            let world = lock_ignoring_poison(&world);
            let pose = world.robot(RobotId(robot)).map_err(to_py)?.pose();
            Ok((pose.x, pose.y, pose.theta))
        })
    }

    /// Blocks until ``timeout`` seconds pass (forever if None), with the GIL released; Ctrl-C
    /// raises KeyboardInterrupt. Returns whether the port is still running.
    #[pyo3(signature = (timeout=None))]
    fn wait(&self, py: Python<'_>, timeout: Option<f64>) -> PyResult<bool> {
        let deadline = timeout.map(|s| Instant::now() + Duration::from_secs_f64(s.max(0.0)));
        loop {
            if !self.running() {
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

    /// Ends every session, closes the sockets and joins the threads. Idempotent.
    fn stop(&self, py: Python<'_>) {
        let port = lock_ignoring_poison(&self.inner).take();
        if let Some(mut port) = port {
            py.detach(move || port.stop());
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
    m.add_class::<PyPioneerPort>()?;
    Ok(())
}
