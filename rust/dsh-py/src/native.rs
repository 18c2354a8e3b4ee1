//! The Rust library schemas as Python values, added to a runtime with `Runtime.add_native`:
//! they run with no Python call at all (on the lane with the interpreter released, or inline
//! under the virtual clock).

use std::sync::Arc;

use dsh_core::Schema;
use dsh_schemas::{BumperContact, ObstacleDistance, SonarEncoders, Stepper};
use dsh_sim::RobotId;
use pyo3::prelude::*;

use crate::errors;
use crate::sim::PySimWorld;

/// A schema written in Rust, ready to be added to a runtime (a perceptual schema).
#[pyclass(module = "dsh._core", name = "NativeSchema", frozen)]
pub struct PyNative {
    pub schema: Arc<dyn Schema>,
    pub what: &'static str,
}

#[pymethods]
impl PyNative {
    fn __repr__(&self) -> String {
        format!("<dsh._core.NativeSchema {}>", self.what)
    }
}

/// The sonar and encoder collector of robot `robot` of `world`.
#[pyfunction]
fn native_sonar_encoders(world: &PySimWorld, robot: usize) -> PyResult<PyNative> {
    let schema = SonarEncoders::new(world.shared(), RobotId(robot)).map_err(errors::no_robot)?;
    Ok(PyNative {
        schema: Arc::new(schema),
        what: "SonarEncoders",
    })
}

/// Bumper contact (and its latch) of robot `robot` of `world`.
#[pyfunction]
fn native_bumper_contact(world: &PySimWorld, robot: usize) -> PyNative {
    PyNative {
        schema: Arc::new(BumperContact::new(world.shared(), RobotId(robot))),
        what: "BumperContact",
    }
}

/// Obstacle distance in a direction, over the echo points of the Rust collector `sensors`.
#[pyfunction]
fn native_obstacle_distance(sensors: &str, body_radius: f64) -> PyResult<PyNative> {
    if !(body_radius.is_finite() && body_radius >= 0.0) {
        return Err(errors::invalid(format!(
            "body_radius must be a non-negative number of metres, not {body_radius}"
        )));
    }
    Ok(PyNative {
        schema: Arc::new(ObstacleDistance::new(sensors, body_radius)),
        what: "ObstacleDistance",
    })
}

/// Steps `world` `steps` fixed steps per iteration.
#[pyfunction]
fn native_stepper(world: &PySimWorld, steps: u64) -> PyNative {
    PyNative {
        schema: Arc::new(Stepper::new(world.shared(), steps)),
        what: "Stepper",
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyNative>()?;
    m.add_function(wrap_pyfunction!(native_sonar_encoders, m)?)?;
    m.add_function(wrap_pyfunction!(native_obstacle_distance, m)?)?;
    m.add_function(wrap_pyfunction!(native_bumper_contact, m)?)?;
    m.add_function(wrap_pyfunction!(native_stepper, m)?)?;
    Ok(())
}
