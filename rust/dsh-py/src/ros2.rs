//! Bindings for a ROS 2 robot (`dsh.robots.Ros2Robot`): the connection to its topics, whose
//! threads and participant are plain Rust (`dsh-ros2`). Blocking calls release the GIL.
use std::time::Duration;

use dsh_ros2::{Attention, ClientConfig, Range, RobotClient, Ros2Config};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{self, to_py};
use crate::servers::{Open, secs};

/// The environment's ROS 2 settings (`ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE`), with
/// `domain` and `range` (`"localhost"` or `"subnet"`) taking their place when given.
pub(crate) fn ros2_config(domain: Option<u16>, range: Option<&str>) -> PyResult<Ros2Config> {
    let mut config = Ros2Config::from_env().map_err(to_py)?;
    if let Some(d) = domain {
        if d > dsh_ros2::participant::MAX_DOMAIN_ID {
            return Err(errors::invalid(format!(
                "domain must be 0 to {}, not {d}",
                dsh_ros2::participant::MAX_DOMAIN_ID
            )));
        }
        config.domain = d;
    }
    if let Some(r) = range {
        config.range = Range::parse(r).map_err(to_py)?;
    }
    Ok(config)
}

/// The topics of a ROS 2 robot in ``namespace`` (``"/"`` or ``"/robot0"``): ``scan``,
/// ``odom`` and ``camera/image_raw`` while attended (:meth:`attend`), ``cmd_vel``
/// (``TwistStamped`` if ``stamped``).
/// Odometry as Python gets it: ``(x, y, theta, v, w, stamp)``.
type Odometry = (f64, f64, f64, f64, f64, f64);

fn odometry(o: dsh_ros2::OdometryReading) -> Odometry {
    (o.x, o.y, o.theta, o.v, o.w, o.stamp)
}

#[pyclass(module = "dsh._core", name = "Ros2Connection", frozen)]
pub struct PyRos2Connection(Open<RobotClient>);

impl PyRos2Connection {
    /// The client, for the Rust schemas that read and drive the robot.
    pub(crate) fn client(&self) -> PyResult<std::sync::Arc<RobotClient>> {
        self.0.get()
    }
}

#[pymethods]
impl PyRos2Connection {
    #[new]
    #[pyo3(signature = (namespace="/", *, stamped=false, domain=None, range=None, compressed_camera=false))]
    fn new(
        py: Python<'_>,
        namespace: &str,
        stamped: bool,
        domain: Option<u16>,
        range: Option<&str>,
        compressed_camera: bool,
    ) -> PyResult<Self> {
        let config = ClientConfig {
            ros2: ros2_config(domain, range)?,
            namespace: namespace.to_owned(),
            stamped_cmd_vel: stamped,
            compressed_camera,
            ..ClientConfig::default()
        };
        let client = py.detach(|| RobotClient::open(&config)).map_err(to_py)?;
        Ok(Self(Open::new(client)))
    }

    #[getter]
    fn namespace(&self) -> PyResult<String> {
        self.0.with(|c| Ok(c.namespace().to_owned()))
    }

    /// Attention: ``who`` reads ``scan``, ``odom`` and ``camera/image_raw`` where true from
    /// now on; a topic is subscribed while anyone (a Python schema, or a Rust one reading this
    /// connection) attends to it.
    #[pyo3(signature = (who, scan, odom, camera=false, sonar=false))]
    fn attend(
        &self,
        py: Python<'_>,
        who: &str,
        scan: bool,
        odom: bool,
        camera: bool,
        sonar: bool,
    ) -> PyResult<()> {
        let c = self.0.get()?;
        let attention = Attention {
            scan,
            odometry: odom,
            camera,
            sonar,
        };
        py.detach(|| c.attend(who, attention)).map_err(to_py)
    }

    /// ``who`` takes a turn at once, through ``trigger``, when a message of a topic it attends
    /// to arrives (a schema that follows the robot), until it is ignored.
    fn trigger_on(
        &self,
        py: Python<'_>,
        who: &str,
        trigger: &crate::runtime::PyTrigger,
    ) -> PyResult<()> {
        let c = self.0.get()?;
        let trigger = trigger.0.clone();
        py.detach(|| c.trigger_on(who, trigger)).map_err(to_py)
    }

    /// ``who`` reads nothing any more.
    fn ignore(&self, py: Python<'_>, who: &str) -> PyResult<()> {
        let c = self.0.get()?;
        py.detach(|| c.ignore(who)).map_err(to_py)
    }

    /// Seconds since the latest ``odom`` message came in; None before the first.
    #[getter]
    fn since_odometry(&self) -> PyResult<Option<f64>> {
        self.0
            .with(|c| Ok(c.since_odometry().map(|d| d.as_secs_f64())))
    }

    /// The camera's topic: ``camera/image_raw``, or ``camera/image_raw/compressed``.
    #[getter]
    fn camera_topic(&self) -> PyResult<&'static str> {
        self.0.with(|c| Ok(c.camera_topic()))
    }

    /// ``(scan, odom, camera, sonar)``: which are subscribed now (sonar: ``sonar`` and
    /// ``tf_static``).
    #[getter]
    fn attended(&self) -> PyResult<(bool, bool, bool, bool)> {
        let a = self.0.with(|c| Ok(c.attended()))?;
        Ok((a.scan, a.odometry, a.camera, a.sonar))
    }

    /// The sonar discs known so far, in frame order: ``(ranges, mounts)``, ranges (m) an (N,)
    /// array, mounts an (N, 3) array of (x, y, heading) on the robot.
    #[allow(clippy::type_complexity)]
    fn sonar<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>)> {
        let discs = self.0.with(|c| Ok(c.sonar()))?;
        let ranges: Vec<f64> = discs.iter().map(|d| d.range).collect();
        let flat: Vec<f64> = discs.iter().flat_map(|d| d.mount).collect();
        let mounts = Array2::from_shape_vec((discs.len(), 3), flat)
            .expect("three numbers per mount")
            .into_pyarray(py);
        Ok((ranges.into_pyarray(py), mounts))
    }

    /// The latest image as ``(height, width, step, encoding, data, compressed)``, data a
    /// uint8 array as received (``compressed``: a whole JPEG or PNG file, ``encoding`` its
    /// format, no size); None before the first.
    #[allow(clippy::type_complexity)]
    fn image<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Option<(u32, u32, u32, String, Bound<'py, PyArray1<u8>>, bool)>> {
        let frame = self.0.with(|c| Ok(c.frame()))?;
        Ok(frame.map(|f| {
            (
                f.height,
                f.width,
                f.step,
                f.encoding,
                f.data.into_pyarray(py),
                f.compressed,
            )
        }))
    }

    /// The latest scan as ``(angle_min, angle_increment, range_min, range_max, ranges,
    /// stamp, frame_id)``, ranges a float32 array as received; None before the first.
    #[allow(clippy::type_complexity)]
    fn scan<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Option<(f32, f32, f32, f32, Bound<'py, PyArray1<f32>>, f64, String)>> {
        let scan = self.0.with(|c| Ok(c.scan()))?;
        Ok(scan.map(|s| {
            (
                s.angle_min,
                s.angle_increment,
                s.range_min,
                s.range_max,
                s.ranges.into_pyarray(py),
                s.stamp,
                s.frame_id,
            )
        }))
    }

    /// The latest odometry ``(x, y, theta, v, w, stamp)``; None before the first.
    fn odometry(&self) -> PyResult<Option<Odometry>> {
        self.0.with(|c| Ok(c.odometry().map(odometry)))
    }

    /// Waits (GIL released) up to ``timeout`` s for odometry beyond the first ``after``
    /// messages; raises TimedOutError.
    #[pyo3(signature = (after=0, timeout=5.0))]
    fn wait_odometry(&self, py: Python<'_>, after: u64, timeout: f64) -> PyResult<Odometry> {
        let c = self.0.get()?;
        let timeout: Duration = secs(timeout, "timeout")?;
        let o = py.detach(|| c.wait_odometry(after, timeout));
        o.map(odometry).map_err(to_py)
    }

    /// Commands ``v`` (m/s forward) and ``w`` (rad/s counter-clockwise); resent every 100 ms
    /// while it moves the robot.
    fn drive(&self, v: f64, w: f64) -> PyResult<()> {
        self.0.with(|c| c.drive(v, w).map_err(to_py))
    }

    /// The last command ``(v, w)``, whoever gave it (a Python schema, a Rust one), and how
    /// many seconds ago it last changed (None: no command yet).
    #[getter]
    fn command(&self) -> PyResult<((f64, f64), Option<f64>)> {
        self.0.with(|c| {
            let (vw, since) = c.command();
            Ok((vw, since.map(|d| d.as_secs_f64())))
        })
    }

    /// Counters: ``scans``, ``odometry``, ``dropped``, ``commands_sent``, ``commands_failed``.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.0.with(|c| Ok(c.stats()))?;
        let d = PyDict::new(py);
        d.set_item("scans", s.scans)?;
        d.set_item("odometry", s.odometry)?;
        d.set_item("images", s.images)?;
        d.set_item("dropped", s.dropped)?;
        d.set_item("commands_sent", s.commands_sent)?;
        d.set_item("commands_failed", s.commands_failed)?;
        Ok(d)
    }

    /// Publishes ``runtime``'s hierarchy and trace (JSON) on ``dsh/hierarchy`` and
    /// ``dsh/trace`` in the robot's namespace until it stops.
    fn publish_runtime(&self, runtime: &crate::runtime::PyRuntime) -> PyResult<()> {
        let watch = runtime.watch();
        self.0.with(|c| c.publish_runtime(watch).map_err(to_py))
    }

    /// Ends the threads and the participant. Idempotent.
    fn close(&self, py: Python<'_>) {
        if let Some(c) = self.0.take() {
            py.detach(move || drop(c));
        }
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRos2Connection>()?;
    Ok(())
}
