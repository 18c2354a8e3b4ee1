//! Recording for Python (`dsh.record`): `Recorder` over a runtime and a robot, and the
//! channel table. A simulated robot is read in Rust (`SimSource`); any other robot object
//! (over the network, or written in Python) through its `dsh.Robot` methods, with the
//! interpreter taken for each reading.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard};

use dsh_base::lock_ignoring_poison;
use dsh_record::{
    CHANNELS, MapGeometry, Options, Profile, Reading, Recorder, SimSource, Source, Want, world_map,
};
use dsh_sim::{Image, Pose, RobotId, SimWorld};
use numpy::{PyReadonlyArray1, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;
use crate::runtime::PyRuntime;
use crate::sim::PySimWorld;

/// A robot object read through its Python methods.
struct PySource {
    robot: Py<PyAny>,
    /// Where the map comes from, if anywhere.
    world: Option<Arc<dyn SimWorld>>,
}

/// (x, y, theta) from any sequence of three numbers (a `dsh.Pose`, a tuple, a list).
fn pose(obj: &Bound<'_, PyAny>) -> PyResult<Pose> {
    let [x, y, theta]: [f64; 3] = obj.extract()?;
    Ok(Pose::new(x, y, theta))
}

fn floats(obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    match obj.extract::<PyReadonlyArray1<'_, f64>>() {
        Ok(a) => Ok(a.as_array().to_vec()),
        Err(_) => obj.extract(),
    }
}

fn image(obj: &Bound<'_, PyAny>) -> PyResult<Image> {
    let a: PyReadonlyArray3<'_, u8> = obj.extract()?;
    let pixels = a.as_array();
    let (height, width, channels) = pixels.dim();
    if channels != 3 {
        return Err(errors::invalid("a camera image is (height, width, 3) RGB"));
    }
    Ok(Image {
        width,
        height,
        data: pixels.iter().copied().collect(),
    })
}

impl PySource {
    fn read_py(&self, py: Python<'_>, want: Want) -> PyResult<Reading> {
        let robot = self.robot.bind(py);
        let true_pose = match robot.getattr("true_pose") {
            Ok(f) if f.is_callable() => Some(pose(&f.call0()?)?),
            _ => None,
        };
        let laser = if want.laser {
            robot.call_method0("laser")?
        } else {
            py.None().into_bound(py)
        };
        let bumpers = robot.call_method0("bumpers")?;
        let bumpers: Vec<bool> = match bumpers.extract::<PyReadonlyArray1<'_, bool>>() {
            Ok(a) => a.as_array().to_vec(),
            Err(_) => bumpers.extract()?,
        };
        let frame = if want.camera {
            let img = robot.call_method0("camera")?;
            if img.is_none() {
                None
            } else {
                Some(image(&img)?)
            }
        } else {
            None
        };
        Ok(Reading {
            odometry: pose(&robot.call_method0("odometry")?)?,
            true_pose,
            sonar: floats(&robot.call_method0("sonar")?)?,
            laser: if laser.is_none() {
                None
            } else {
                Some(floats(&laser)?)
            },
            bumpers,
            stalled: robot.call_method0("stalled")?.is_truthy()?,
            command: robot
                .call_method0("command")?
                .extract::<Option<[f64; 2]>>()? // None: not kept
                .map(|[v, w]| (v, w)),
            camera: frame,
            others: Vec::new(),
            balls: Vec::new(),
            laser_shot: None,
            velocity: None,
        })
    }
}

impl Source for PySource {
    fn read(&mut self, want: Want) -> Result<Reading, String> {
        Python::attach(|py| self.read_py(py, want).map_err(|e| e.to_string()))
    }

    fn sonar_mounts(&mut self) -> Vec<Pose> {
        let mounts = Python::attach(|py| -> PyResult<Vec<Pose>> {
            let mounts = self.robot.bind(py).call_method0("sonar_poses")?;
            let rows: Vec<[f64; 3]> = mounts.call_method0("tolist")?.extract()?;
            Ok(rows
                .into_iter()
                .map(|[x, y, t]| Pose::new(x, y, t))
                .collect())
        });
        mounts.unwrap_or_else(|e| {
            dsh_base::log::warn!("dsh-record", "no sonar mounts (no echo points): {e}");
            Vec::new()
        })
    }

    fn map(&mut self) -> Option<MapGeometry> {
        self.world.as_deref().and_then(world_map)
    }
}

/// No robot: none was passed and no schema holds one (as `.robot`). The recording has the
/// trace and the hierarchy (and the map of a world given); the one warning of the first
/// sample says how to give the robot.
struct NoRobot {
    world: Option<Arc<dyn SimWorld>>,
}

impl Source for NoRobot {
    fn read(&mut self, _want: Want) -> Result<Reading, String> {
        Err(
            "no robot found (no schema holds one as .robot): pass robot= to \
             Runtime.record (or Recorder) to record its readings"
                .to_string(),
        )
    }

    fn sonar_mounts(&mut self) -> Vec<Pose> {
        Vec::new()
    }

    fn map(&mut self) -> Option<MapGeometry> {
        self.world.as_deref().and_then(world_map)
    }
}

/// Records a runtime and a robot into an MCAP file (see `dsh.record.Recorder`).
#[pyclass(module = "dsh._core", name = "Recorder", frozen)]
pub struct PyRecorder {
    inner: Mutex<Recorder>,
    path: PathBuf,
}

impl PyRecorder {
    fn lock(&self) -> MutexGuard<'_, Recorder> {
        lock_ignoring_poison(&self.inner)
    }
}

#[pymethods]
impl PyRecorder {
    /// Creates ``path``, starts the writer's thread and has the runtime take samples (on its
    /// lane under the wall clock, as its clock advances under the virtual one) from now until
    /// ``close``. The robot is robot ``robot`` of the
    /// simulated ``world`` when ``robot`` is an int (read in Rust), or else any object with
    /// the ``dsh.Robot`` methods (read with the interpreter); the map comes from ``world``.
    /// ``profile`` is ``"json"`` (Foxglove's JSON schemas) or ``"ros2"`` (CDR messages with
    /// ``ros2msg`` schemas, as ``ros2 bag`` writes them).
    /// Raises OSError when the file cannot be created, InvalidArgumentError for bad rates or
    /// an unknown profile.
    #[new]
    #[pyo3(signature = (path, runtime, robot, *, world=None, rate=10.0, laser_rate=None, hierarchy_rate=2.5, camera_rate=0.2, navigate="navigate", backlog=1000, jpeg_quality=80, metadata=BTreeMap::new(), profile="json"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        path: PathBuf,
        runtime: &PyRuntime,
        robot: Bound<'_, PyAny>,
        world: Option<&PySimWorld>,
        rate: f64,
        laser_rate: Option<f64>,
        hierarchy_rate: f64,
        camera_rate: f64,
        navigate: &str,
        backlog: usize,
        jpeg_quality: u8,
        metadata: BTreeMap<String, String>,
        profile: &str,
    ) -> PyResult<PyRecorder> {
        let profile = Profile::parse(profile).map_err(errors::to_py)?;
        let world = world.map(PySimWorld::shared);
        let source: Box<dyn Source> = match (robot.extract::<usize>(), &world) {
            (Ok(index), Some(w)) => Box::new(SimSource::new(w.clone(), RobotId(index))),
            (Ok(_), None) => return Err(errors::invalid("a robot index needs its world")),
            (Err(_), _) if robot.is_none() => Box::new(NoRobot { world }),
            (Err(_), _) => Box::new(PySource {
                robot: robot.unbind(),
                world,
            }),
        };
        let options = Options {
            rate,
            laser_rate,
            hierarchy_rate,
            camera_rate,
            navigate: navigate.to_string(),
            backlog,
            jpeg_quality,
            metadata,
            profile,
        };
        let watch = runtime.watch();
        let recorder = py
            .detach(|| Recorder::create(&path, watch, source, options))
            .map_err(errors::recording(&path))?;
        Ok(PyRecorder {
            inner: Mutex::new(recorder),
            path,
        })
    }

    /// The file's path.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    /// Messages written so far per topic.
    fn counts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (topic, n) in self.lock().counts() {
            d.set_item(topic, n)?;
        }
        Ok(d)
    }

    /// Samples dropped because the writer fell behind (a slow disk).
    #[getter]
    fn dropped(&self) -> u64 {
        self.lock().dropped()
    }

    /// CPU seconds spent so far taking samples and encoding and writing them: what recording
    /// costs the process.
    #[getter]
    fn busy(&self) -> f64 {
        self.lock().busy().as_secs_f64()
    }

    /// Readings or messages that could not be read, encoded or written.
    #[getter]
    fn errors(&self) -> u64 {
        self.lock().errors()
    }

    /// Stops sampling and finishes the file (what is queued, its summary and index);
    /// idempotent.
    fn close(&self, py: Python<'_>) -> PyResult<()> {
        py.detach(|| self.lock().close())
            .map_err(errors::recording(&self.path))
    }
}

/// The recording's channels in ``profile`` (``"json"`` or ``"ros2"``): (topic, schema name,
/// schema text) each: a JSON schema, or a type's full ``ros2msg`` definition.
#[pyfunction]
#[pyo3(signature = (profile="json"))]
fn record_channels(profile: &str) -> PyResult<Vec<(&'static str, String, String)>> {
    let profile = Profile::parse(profile).map_err(errors::to_py)?;
    Ok(match profile {
        Profile::Json => CHANNELS
            .iter()
            .map(|c| (c.topic, c.schema.to_string(), c.schema_json.to_string()))
            .collect(),
        Profile::Ros2 => dsh_record::profile::ros2::CHANNELS
            .iter()
            .map(|c| (c.topic, c.type_name(), c.definition()))
            .collect(),
    })
}

/// A ROS 2 message of type ``type_name`` (``sensor_msgs/msg/LaserScan``) from its CDR
/// ``data`` (as a ``ros2`` recording stores it), as JSON text: fields named as in the
/// definition, ``null`` for a float that is not finite. Raises InvalidArgumentError for a
/// type dsh does not know or data that is not such a message.
#[pyfunction]
fn ros2_message_json(py: Python<'_>, type_name: &str, data: &[u8]) -> PyResult<String> {
    py.detach(|| dsh_ros2_msgs::json::to_json(type_name, data))
        .map_err(|e| errors::invalid(format!("{type_name}: {e}")))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRecorder>()?;
    m.add_function(wrap_pyfunction!(record_channels, m)?)?;
    m.add_function(wrap_pyfunction!(ros2_message_json, m)?)?;
    Ok(())
}
