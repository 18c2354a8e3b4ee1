//! Bindings for vision: a robot's camera as the Rust colour schemas read it, the colour blob
//! and the ball tracker as native schemas, and the segmentation itself over a numpy image (for
//! the benchmark, and to hold Python's own against it).

use std::sync::Arc;

use dsh_schemas::vision::{Camera, Classifier, ColourRange, OculoCamera, Optics, SimCamera};
use dsh_schemas::{BallTracker, ColourBlob};
use dsh_sim::{CameraConfig, Pose, RobotId};
use numpy::PyReadonlyArray3;
use pyo3::prelude::*;

use crate::errors;
use crate::native::PyNative;
use crate::ros2::PyRos2Connection;
use crate::servers::{PyOculoConnection, PyOtosConnection};
use crate::sim::PySimWorld;

/// A robot's camera for the Rust colour schemas; `frames` counts the images taken for them.
#[pyclass(module = "dsh._core", name = "NativeCamera", frozen)]
pub struct PyCamera {
    camera: Arc<dyn Camera>,
    what: String,
}

#[pymethods]
impl PyCamera {
    /// Frames taken (rendered, or received) for the schemas so far.
    #[getter]
    fn frames(&self) -> u64 {
        self.camera.frames()
    }

    fn __repr__(&self) -> String {
        format!("<dsh._core.NativeCamera {}>", self.what)
    }
}

/// The camera of robot `robot` of `world`, turned `pan` (rad) on its mount: each frame is
/// rendered when a schema asks for it.
#[pyfunction]
#[pyo3(signature = (world, robot, pan=0.0))]
fn sim_camera(world: &PySimWorld, robot: usize, pan: f64) -> PyResult<PyCamera> {
    if !pan.is_finite() {
        return Err(errors::invalid(format!(
            "camera pan must be finite, not {pan}"
        )));
    }
    let config = CameraConfig {
        pan,
        ..CameraConfig::default()
    };
    let camera =
        SimCamera::new(world.shared(), RobotId(robot), config).map_err(errors::no_robot)?;
    Ok(PyCamera {
        camera: Arc::new(camera),
        what: format!("sim robot {robot}"),
    })
}

/// The camera behind an oculo `connection` of a robot whose odometry its otos `robot`
/// connection gives (in the frame whose pose `origin` is its start): its lens at `mount`
/// (x, y, theta, robot frame), `height` m up, `hfov` wide (rad). A frame is asked for each
/// time a schema grabs one.
#[pyfunction]
#[pyo3(signature = (connection, robot, origin, mount, height, hfov))]
fn oculo_camera(
    connection: &PyOculoConnection,
    robot: &PyOtosConnection,
    origin: (f64, f64, f64),
    mount: (f64, f64, f64),
    height: f64,
    hfov: f64,
) -> PyResult<PyCamera> {
    if ![origin.0, origin.1, origin.2].iter().all(|v| v.is_finite()) {
        return Err(errors::invalid("the camera's origin must be finite"));
    }
    let optics = optics(mount, height, hfov)?;
    let origin = Pose::new(origin.0, origin.1, origin.2);
    let camera = OculoCamera::new(connection.client()?, robot.client()?, origin, optics);
    Ok(PyCamera {
        camera: Arc::new(camera),
        what: "oculo".into(),
    })
}

/// The camera of the ROS 2 robot behind `connection` (raw `camera/image_raw`), its odometry
/// in the frame of `origin` when given, its lens as `oculo_camera`'s.
#[pyfunction]
#[pyo3(signature = (connection, origin, mount, height, hfov))]
fn ros2_camera(
    connection: &PyRos2Connection,
    origin: Option<(f64, f64, f64)>,
    mount: (f64, f64, f64),
    height: f64,
    hfov: f64,
) -> PyResult<PyCamera> {
    let optics = optics(mount, height, hfov)?;
    let origin = origin.map(|(x, y, t)| Pose::new(x, y, t));
    let camera = dsh_ros2::Ros2Camera::new(connection.client()?, origin, optics);
    Ok(PyCamera {
        camera: Arc::new(camera),
        what: "ros2".into(),
    })
}

/// A lens at `mount` (x, y, theta, robot frame), `height` m up, `hfov` wide (rad), checked.
fn optics(mount: (f64, f64, f64), height: f64, hfov: f64) -> PyResult<Optics> {
    let numbers = [mount.0, mount.1, mount.2, height];
    let lens = hfov.is_finite() && hfov > 0.0 && hfov < std::f64::consts::PI;
    if !lens || numbers.iter().any(|v| !v.is_finite()) {
        return Err(errors::invalid(
            "camera geometry must be finite, its hfov in (0, pi)",
        ));
    }
    Ok(Optics {
        mount: Pose::new(mount.0, mount.1, mount.2),
        height,
        hfov,
        pan: 0.0,
    })
}

/// The colour blob over `camera`'s frames.
#[pyfunction]
fn native_colour_blob(camera: &PyCamera) -> PyNative {
    PyNative::new(ColourBlob::new(camera.camera.clone()), "ColourBlob")
}

/// The ball tracker over the colour blob schema `blob`.
#[pyfunction]
#[pyo3(signature = (blob="blob"))]
fn native_ball_tracker(blob: &str) -> PyNative {
    PyNative::new(BallTracker::new(blob), "BallTracker")
}

/// A colour range (hue in degrees and its tolerance, minimum saturation and value, 0 to 1)
/// ready to find its blob in RGB images.
#[pyclass(module = "dsh._core", name = "ColourClassifier", frozen)]
pub struct PyClassifier {
    classifier: Classifier,
}

#[pymethods]
impl PyClassifier {
    #[new]
    #[pyo3(signature = (hue, *, hue_tolerance=15.0, min_saturation=0.5, min_value=0.15))]
    fn new(hue: f64, hue_tolerance: f64, min_saturation: f64, min_value: f64) -> PyResult<Self> {
        if ![hue, hue_tolerance, min_saturation, min_value]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(errors::invalid("colour thresholds must be finite numbers"));
        }
        let range = ColourRange {
            hue,
            hue_tolerance,
            min_saturation,
            min_value,
        };
        Ok(PyClassifier {
            classifier: Classifier::new(range),
        })
    }

    /// The blob of the colour in ``image`` (a C-contiguous (height, width, 3) uint8 RGB
    /// array): (pixels, centroid column, centroid row, left, top, right, bottom), or None.
    #[allow(clippy::type_complexity)]
    fn blob(
        &self,
        py: Python<'_>,
        image: PyReadonlyArray3<'_, u8>,
    ) -> PyResult<Option<(usize, f64, f64, usize, usize, usize, usize)>> {
        let (height, width, channels) = image.as_array().dim();
        let data = match image.as_slice() {
            Ok(data) if channels == 3 => data,
            _ => {
                return Err(errors::invalid(
                    "an image is a C-contiguous (height, width, 3) uint8 RGB array",
                ));
            }
        };
        let blob = py.detach(|| self.classifier.blob(data, width, height));
        Ok(blob.map(|b| {
            let (x, y) = b.centroid;
            (b.pixels, x, y, b.left, b.top, b.right, b.bottom)
        }))
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCamera>()?;
    m.add_class::<PyClassifier>()?;
    m.add_function(wrap_pyfunction!(sim_camera, m)?)?;
    m.add_function(wrap_pyfunction!(oculo_camera, m)?)?;
    m.add_function(wrap_pyfunction!(ros2_camera, m)?)?;
    m.add_function(wrap_pyfunction!(native_colour_blob, m)?)?;
    m.add_function(wrap_pyfunction!(native_ball_tracker, m)?)?;
    Ok(())
}
