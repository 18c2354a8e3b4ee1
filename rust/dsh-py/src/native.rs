//! The Rust library schemas as Python values, added to a runtime with `Runtime.add_native`:
//! they run with no Python call at all (on the lane with the interpreter released, or inline
//! under the virtual clock). The motor schemas command a robot through a `NativeDrive` and
//! share a body's `NativeGuard`.

use std::sync::{Arc, Mutex};

use dsh_base::lock_ignoring_poison;
use dsh_core::Schema;
use dsh_schemas::{
    Advance, BackOff, BumperContact, Drive, FollowWall, GoToPoint, Inputs, KnownWalls,
    ObstacleDistance, OtosDrive, OtosSource, SimDrive, SimSource, SonarEncoders, Source, Stepper,
    Stop, WallPoints,
};
use dsh_sim::{Pose, RobotId, RobotModel};
use numpy::{PyArray2, PyReadonlyArray2};

use crate::behaviors::{PyGuard, points_arg, points_out};
use pyo3::prelude::*;

use crate::errors;
use crate::ros2::PyRos2Connection;
use crate::servers::PyOtosConnection;
use crate::sim::PySimWorld;
use dsh_ros2::{Ros2Drive, Ros2Source};

/// A schema written in Rust, ready to be added to a runtime (a perceptual schema).
#[pyclass(module = "dsh._core", name = "NativeSchema", frozen)]
pub struct PyNative {
    pub schema: Arc<dyn Schema>,
    pub what: &'static str,
}

impl PyNative {
    pub(crate) fn new(schema: impl Schema, what: &'static str) -> PyNative {
        PyNative {
            schema: Arc::new(schema),
            what,
        }
    }
}

#[pymethods]
impl PyNative {
    fn __repr__(&self) -> String {
        format!("<dsh._core.NativeSchema {}>", self.what)
    }
}

/// The sonar and encoder collector of whatever robot `source` reads.
fn collector(source: impl Source) -> PyNative {
    PyNative::new(SonarEncoders::new(Arc::new(source)), "SonarEncoders")
}

/// The sonar and encoder collector of robot `robot` of `world`.
#[pyfunction]
fn native_sonar_encoders(world: &PySimWorld, robot: usize) -> PyResult<PyNative> {
    let source = SimSource::new(world.shared(), RobotId(robot)).map_err(errors::no_robot)?;
    Ok(collector(source))
}

/// The sonar and encoder collector of the robot behind an otos `connection`: a robot of
/// `robot_model` (its sonar mounts), its odometry in the frame whose pose `origin` is its start.
#[pyfunction]
#[pyo3(signature = (connection, robot_model="p2dx", origin=(0.0, 0.0, 0.0)))]
fn native_sonar_encoders_otos(
    connection: &PyOtosConnection,
    robot_model: &str,
    origin: (f64, f64, f64),
) -> PyResult<PyNative> {
    let model = RobotModel::by_name(robot_model).ok_or_else(|| {
        errors::invalid(format!(
            "unknown robot model {robot_model:?} (p2dx, p3dx or p3at)"
        ))
    })?;
    let mounts = model.sonar.iter().map(|d| d.pose).collect();
    let origin = Pose::new(origin.0, origin.1, origin.2);
    Ok(collector(OtosSource::new(
        connection.client()?,
        origin,
        mounts,
    )))
}

/// The sonar and encoder collector (here: the laser's and the odometry's) of the ROS 2 robot
/// behind `connection`, its laser at `laser_pose`, its odometry put in the frame of `origin`.
#[pyfunction]
#[pyo3(signature = (connection, laser_pose, origin=None))]
fn native_sonar_encoders_ros2(
    connection: &PyRos2Connection,
    laser_pose: (f64, f64, f64),
    origin: Option<(f64, f64, f64)>,
) -> PyResult<PyNative> {
    let mount = Pose::new(laser_pose.0, laser_pose.1, laser_pose.2);
    let origin = origin.map(|(x, y, t)| Pose::new(x, y, t));
    Ok(collector(Ros2Source::new(
        connection.client()?,
        mount,
        origin,
    )))
}

/// The `cmd_vel` of the ROS 2 robot behind `connection`.
#[pyfunction]
fn ros2_drive(connection: &PyRos2Connection) -> PyResult<PyDrive> {
    Ok(PyDrive::new(
        Arc::new(Ros2Drive(connection.client()?)),
        "ros2".into(),
    ))
}

/// The motors of the robot behind an otos `connection`.
#[pyfunction]
fn otos_drive(connection: &PyOtosConnection) -> PyResult<PyDrive> {
    let drive = OtosDrive::new(connection.client()?);
    Ok(PyDrive::new(Arc::new(drive), "otos".into()))
}

/// Bumper contact (and its latch) of robot `robot` of `world`.
#[pyfunction]
fn native_bumper_contact(world: &PySimWorld, robot: usize) -> PyNative {
    PyNative::new(
        BumperContact::new(world.shared(), RobotId(robot)),
        "BumperContact",
    )
}

/// Obstacle distance in a direction, over the echo points of the Rust collector `sensors`.
#[pyfunction]
fn native_obstacle_distance(sensors: &str, body_radius: f64) -> PyResult<PyNative> {
    if !(body_radius.is_finite() && body_radius >= 0.0) {
        return Err(errors::invalid(format!(
            "body_radius must be a non-negative number of metres, not {body_radius}"
        )));
    }
    Ok(PyNative::new(
        ObstacleDistance::new(sensors, body_radius),
        "ObstacleDistance",
    ))
}

/// A robot's motors as the Rust motor schemas command them, with no interpreter.
#[pyclass(module = "dsh._core", name = "NativeDrive", frozen)]
pub struct PyDrive {
    drive: Arc<dyn Drive>,
    what: String,
}

impl PyDrive {
    pub(crate) fn new(drive: Arc<dyn Drive>, what: String) -> PyDrive {
        PyDrive { drive, what }
    }
}

#[pymethods]
impl PyDrive {
    fn __repr__(&self) -> String {
        format!("<dsh._core.NativeDrive {}>", self.what)
    }
}

/// The motors of robot `robot` of `world`.
#[pyfunction]
fn sim_drive(world: &PySimWorld, robot: usize) -> PyDrive {
    let drive = SimDrive::new(world.shared(), RobotId(robot));
    PyDrive::new(Arc::new(drive), format!("sim robot {robot}"))
}

/// Stop, giving `guard` the collector's echoes while the robot stands.
#[pyfunction]
#[pyo3(signature = (drive, guard=None, sensors="sensors"))]
fn native_stop(drive: &PyDrive, guard: Option<&PyGuard>, sensors: &str) -> PyNative {
    let inputs = Inputs {
        sensors: sensors.into(),
        ..Inputs::default()
    };
    let guard = guard.map(|g| g.guard.clone());
    PyNative::new(Stop::new(drive.drive.clone(), inputs, guard), "Stop")
}

/// Advance towards a heading through `guard`.
#[pyfunction]
#[pyo3(signature = (drive, guard, sensors="sensors", obstacle="obstacle", walls="walls"))]
fn native_advance(
    drive: &PyDrive,
    guard: &PyGuard,
    sensors: &str,
    obstacle: &str,
    walls: &str,
) -> PyNative {
    let inputs = Inputs {
        sensors: sensors.into(),
        obstacle: obstacle.into(),
        walls: walls.into(),
        ..Inputs::default()
    };
    let schema = Advance::new(drive.drive.clone(), inputs, guard.guard.clone());
    PyNative::new(schema, "Advance")
}

/// Followwall through `guard`.
#[pyfunction]
#[pyo3(signature = (drive, guard, sensors="sensors", walls="walls"))]
fn native_followwall(drive: &PyDrive, guard: &PyGuard, sensors: &str, walls: &str) -> PyNative {
    let inputs = Inputs {
        sensors: sensors.into(),
        walls: walls.into(),
        ..Inputs::default()
    };
    let schema = FollowWall::new(drive.drive.clone(), inputs, guard.guard.clone());
    PyNative::new(schema, "FollowWall")
}

/// The backoff reflex, on the latch of the bumper schema `bumpers`.
#[pyfunction]
#[pyo3(signature = (drive, bumpers="bumpers"))]
fn native_backoff(drive: &PyDrive, bumpers: &str) -> PyNative {
    let inputs = Inputs {
        bumpers: bumpers.into(),
        ..Inputs::default()
    };
    PyNative::new(BackOff::new(drive.drive.clone(), inputs), "BackOff")
}

/// The paper's gotopoint, reading the collector `sensors`.
#[pyfunction]
#[pyo3(signature = (drive, sensors="sensors"))]
fn native_gotopoint(drive: &PyDrive, sensors: &str) -> PyNative {
    PyNative::new(GoToPoint::new(drive.drive.clone(), sensors), "GoToPoint")
}

/// The points of a map's walls (and what was added on the way) that navigate's planner keeps,
/// shared with the Rust known-walls schema that reads them.
#[pyclass(module = "dsh._core", name = "WallPoints", frozen)]
pub struct PyWallPoints {
    walls: dsh_schemas::SharedWalls,
}

#[pymethods]
impl PyWallPoints {
    #[new]
    fn new(points: PyReadonlyArray2<'_, f64>) -> PyResult<PyWallPoints> {
        Ok(PyWallPoints {
            walls: Arc::new(Mutex::new(WallPoints::new(points_arg(&points)?))),
        })
    }

    /// Obstacles met on the way (map frame), an (M, 2) array.
    fn add(&self, points: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        lock_ignoring_poison(&self.walls).add(&points_arg(&points)?);
        Ok(())
    }

    /// Back to the map's own walls.
    fn forget(&self) {
        lock_ignoring_poison(&self.walls).forget();
    }

    /// The points within `radius` m of (`x`, `y`), an (M, 2) array.
    fn near<'py>(&self, py: Python<'py>, x: f64, y: f64, radius: f64) -> Bound<'py, PyArray2<f64>> {
        points_out(py, lock_ignoring_poison(&self.walls).near(x, y, radius))
    }
}

/// The known walls near the robot, read from `walls` at the pose of the collector `sensors`.
#[pyfunction]
#[pyo3(signature = (walls, sensors="sensors"))]
fn native_known_walls(walls: &PyWallPoints, sensors: &str) -> PyNative {
    PyNative::new(KnownWalls::new(walls.walls.clone(), sensors), "KnownWalls")
}

/// Steps `world` `steps` fixed steps per iteration.
#[pyfunction]
fn native_stepper(world: &PySimWorld, steps: u64) -> PyNative {
    PyNative::new(Stepper::new(world.shared(), steps), "Stepper")
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyNative>()?;
    m.add_function(wrap_pyfunction!(native_sonar_encoders, m)?)?;
    m.add_function(wrap_pyfunction!(native_sonar_encoders_otos, m)?)?;
    m.add_function(wrap_pyfunction!(otos_drive, m)?)?;
    m.add_function(wrap_pyfunction!(native_sonar_encoders_ros2, m)?)?;
    m.add_function(wrap_pyfunction!(ros2_drive, m)?)?;
    m.add_function(wrap_pyfunction!(native_obstacle_distance, m)?)?;
    m.add_function(wrap_pyfunction!(native_bumper_contact, m)?)?;
    m.add_function(wrap_pyfunction!(native_stepper, m)?)?;
    m.add_class::<PyDrive>()?;
    m.add_function(wrap_pyfunction!(sim_drive, m)?)?;
    m.add_function(wrap_pyfunction!(native_stop, m)?)?;
    m.add_function(wrap_pyfunction!(native_advance, m)?)?;
    m.add_function(wrap_pyfunction!(native_followwall, m)?)?;
    m.add_function(wrap_pyfunction!(native_backoff, m)?)?;
    m.add_function(wrap_pyfunction!(native_gotopoint, m)?)?;
    m.add_class::<PyWallPoints>()?;
    m.add_function(wrap_pyfunction!(native_known_walls, m)?)?;
    Ok(())
}
