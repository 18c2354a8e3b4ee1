//! The callbacks of the library's Rust behaviour schemas as Python functions, over numpy
//! arrays: the echo memory, obstacle distance, the motion guard, the commands of advance and
//! followwall. The schemas call them in Rust; these let a program without the runtime call
//! exactly the same code (the benchmark's py_trees tree and hand-rolled loop do), and tests
//! hold them against the Python reference in `dsh.behaviors`.

use dsh_base::lock_ignoring_poison;
use dsh_schemas::SharedGuard;
use dsh_schemas::commands;
use dsh_schemas::echoes::EchoMemory;
use dsh_schemas::guard::{self, Guard, Point};
use dsh_schemas::points;
use dsh_sim::Pose;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use std::sync::{Arc, Mutex};

use crate::errors;

/// An (M, 2) array's rows.
pub fn points_arg(points: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Point>> {
    if points.shape()[1] != 2 {
        return Err(errors::invalid(format!(
            "points must be an (M, 2) array, not {:?}",
            points.shape()
        )));
    }
    Ok(points
        .as_array()
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1]])
        .collect())
}

/// Points as an (M, 2) numpy array.
pub fn points_out<'py>(py: Python<'py>, points: Vec<Point>) -> Bound<'py, PyArray2<f64>> {
    let n = points.len();
    let flat = points.into_iter().flatten().collect();
    Array2::from_shape_vec((n, 2), flat)
        .expect("two columns per point")
        .into_pyarray(py)
}

/// The collector's short echo memory (`dsh-schemas`' `echoes.rs`).
#[pyclass(module = "dsh._core", name = "EchoMemory")]
pub struct PyEchoMemory {
    memory: Mutex<EchoMemory>,
}

#[pymethods]
impl PyEchoMemory {
    #[new]
    fn new() -> PyEchoMemory {
        PyEchoMemory {
            memory: Mutex::default(),
        }
    }

    /// One scan of `ranges` from discs at `mounts` ((N, 3): x, y, heading), the robot at
    /// `pose` (odometry): the echo points to count now, robot frame, as the collector
    /// publishes them; `memory` is how far (m) the robot moves before it forgets an echo,
    /// and `now` (s) dates the echoes heard now.
    fn update<'py>(
        &self,
        py: Python<'py>,
        now: f64,
        pose: [f64; 3],
        ranges: PyReadonlyArray1<'_, f64>,
        mounts: PyReadonlyArray2<'_, f64>,
        memory: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let ranges = ranges.as_array().to_vec();
        let mounts = mounts.as_array();
        if mounts.shape() != [ranges.len(), 3] {
            return Err(errors::invalid(format!(
                "mounts must be an ({}, 3) array, one per range, not {:?}",
                ranges.len(),
                mounts.shape()
            )));
        }
        let mounts: Vec<Pose> = (mounts.rows().into_iter())
            .map(|m| Pose::new(m[0], m[1], m[2]))
            .collect();
        let scan = points::sonar_scan(&ranges, &mounts);
        let out =
            lock_ignoring_poison(&self.memory).update(now, pose, &ranges, &mounts, &scan, memory);
        Ok(points_out(py, out))
    }

    /// Where, in the points the last update gave, those heard within the last second begin.
    #[getter]
    fn recent_from(&self) -> usize {
        lock_ignoring_poison(&self.memory).recent_from()
    }
}

/// Free distance (m) from the body along `direction` within a corridor of `half_width`.
#[pyfunction]
fn distance_in_direction(
    points: PyReadonlyArray2<'_, f64>,
    direction: f64,
    half_width: f64,
    body_radius: f64,
) -> PyResult<f64> {
    let p = points_arg(&points)?;
    Ok(points::distance_in_direction(
        &p,
        direction,
        half_width,
        body_radius,
    ))
}

/// (left, right): the range of the nearest echo on each side of `direction`.
#[pyfunction]
fn side_clearances(points: PyReadonlyArray2<'_, f64>, direction: f64) -> PyResult<(f64, f64)> {
    Ok(points::side_clearances(&points_arg(&points)?, direction))
}

/// advance's (v, w) towards `heading`.
#[pyfunction]
#[pyo3(signature = (theta, heading, free, speed=0.5, clear=1.5))]
fn advance_command(theta: f64, heading: f64, free: f64, speed: f64, clear: f64) -> (f64, f64) {
    commands::advance_command(theta, heading, free, speed, clear)
}

/// followwall's (v, w) along the nearest obstacle on one side, and whether it turns out of
/// an inside corner.
#[pyfunction]
#[pyo3(signature = (points, left=true, keep=0.5, speed=0.3, cornering=false))]
fn followwall_command(
    points: PyReadonlyArray2<'_, f64>,
    left: bool,
    keep: f64,
    speed: f64,
    cornering: bool,
) -> PyResult<(f64, f64, bool)> {
    Ok(commands::followwall_command(
        &points_arg(&points)?,
        left,
        keep,
        speed,
        cornering,
    ))
}

/// The guard's continuation of faces among `points`.
#[pyfunction]
#[pyo3(name = "continued")]
fn continued_faces<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'_, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = points_arg(&points)?;
    Ok(points_out(py, guard::continued(&p, guard::REACH, 0.3)))
}

/// The motion guard of one body, shared by the Rust motor schemas that drive it.
#[pyclass(module = "dsh._core", name = "NativeGuard", frozen)]
pub struct PyGuard {
    pub guard: SharedGuard,
}

#[pymethods]
impl PyGuard {
    #[new]
    fn new() -> PyGuard {
        PyGuard {
            guard: Arc::new(Mutex::new(Guard::default())),
        }
    }

    /// How many echoes the body holds.
    #[getter]
    fn held(&self) -> usize {
        lock_ignoring_poison(&self.guard).held()
    }

    /// `points` and the echoes held by the body, robot frame at the odometry `pose`.
    fn hold<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'_, f64>,
        pose: [f64; 3],
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = points_arg(&points)?;
        Ok(points_out(
            py,
            lock_ignoring_poison(&self.guard).hold(&p, pose),
        ))
    }

    /// (v, w) made safe among `points`, with `expected` points that only slow it.
    fn command(
        &self,
        v: f64,
        w: f64,
        points: PyReadonlyArray2<'_, f64>,
        expected: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<(f64, f64)> {
        let (p, e) = (points_arg(&points)?, points_arg(&expected)?);
        Ok(lock_ignoring_poison(&self.guard).command(v, w, &p, &e))
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGuard>()?;
    m.add_class::<PyEchoMemory>()?;
    m.add_function(wrap_pyfunction!(distance_in_direction, m)?)?;
    m.add_function(wrap_pyfunction!(side_clearances, m)?)?;
    m.add_function(wrap_pyfunction!(advance_command, m)?)?;
    m.add_function(wrap_pyfunction!(followwall_command, m)?)?;
    m.add_function(wrap_pyfunction!(continued_faces, m)?)?;
    Ok(())
}
