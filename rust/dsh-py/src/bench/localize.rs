//! One localization update timed with its inputs, for a baseline to repeat it
//! (`bench_localize`, for `dsh bench localize`).

use std::path::PathBuf;

use dsh_bench::localize::{BenchRun, bench_update};
use dsh_localize::bench_hooks::CONE_RAYS;
use dsh_sim::Pose;
use numpy::IntoPyArray;
use numpy::ndarray::{Array1, Array2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;
use crate::localize::model_of;

fn vector(py: Python<'_>, v: Vec<f64>) -> Bound<'_, PyAny> {
    Array1::from_vec(v).into_pyarray(py).into_any()
}

fn matrix(py: Python<'_>, rows: usize, v: Vec<f64>) -> PyResult<Bound<'_, PyAny>> {
    let columns = v.len().checked_div(rows).unwrap_or(0);
    let a = Array2::from_shape_vec((rows, columns), v)
        .map_err(|e| errors::internal("a benchmark array", e))?;
    Ok(a.into_pyarray(py).into_any())
}

fn poses<'py>(py: Python<'py>, p: &[Pose]) -> PyResult<Bound<'py, PyAny>> {
    matrix(
        py,
        p.len(),
        p.iter().flat_map(|p| [p.x, p.y, p.theta]).collect(),
    )
}

fn run_to_dict<'py>(py: Python<'py>, r: BenchRun) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("model", r.model.name())?;
    d.set_item("micros", vector(py, r.micros))?;
    d.set_item("cpu_micros", r.cpu_micros)?;
    d.set_item("cold_micros", r.cold_micros)?;
    d.set_item("particles", poses(py, &r.particles)?)?;
    d.set_item("step", (r.step.rot1, r.step.trans, r.step.rot2))?;
    d.set_item("alpha", r.alpha.to_vec())?;
    d.set_item("log_likelihood", vector(py, r.log_likelihood))?;
    d.set_item("tempering", r.tempering)?;
    d.set_item("min_effective", r.config.min_effective)?;
    d.set_item("mount", (r.mount.x, r.mount.y, r.mount.theta))?;
    d.set_item("bearings", vector(py, r.bearings))?;
    d.set_item("ranges", vector(py, r.ranges))?;
    let (frame, values, far) = r.field;
    d.set_item("field_origin", (frame.x0, frame.y0))?;
    d.set_item("field_resolution", frame.res)?;
    let values = values.into_iter().map(f64::from).collect();
    d.set_item("field", matrix(py, frame.height, values)?)?;
    d.set_item("field_far", far as f64)?;
    let origins: Vec<Pose> = r.sonar.iter().map(|b| b.origin).collect();
    d.set_item("sonar_origins", poses(py, &origins)?)?;
    d.set_item(
        "sonar_ranges",
        vector(py, r.sonar.iter().map(|b| b.range).collect()),
    )?;
    let (frame, cones) = r.cones;
    d.set_item("cone_origin", (frame.x0, frame.y0))?;
    d.set_item("cone_resolution", frame.res)?;
    d.set_item("cone_shape", (frame.height, frame.width))?;
    let cones = cones.into_iter().map(f64::from).collect();
    d.set_item("cones", matrix(py, frame.cells(), cones)?)?;
    d.set_item("cone_rays", CONE_RAYS)?;
    let s = r.config.sonar;
    d.set_item("sonar_max_range", r.sonar_max_range)?;
    let mixture = PyDict::new(py);
    for (k, v) in [
        ("sigma_hit", s.sigma_hit),
        ("z_hit", s.z_hit),
        ("z_short", s.z_short),
        ("z_max", s.z_max),
        ("z_rand", s.z_rand),
        ("lambda_short", s.lambda_short),
    ] {
        mixture.set_item(k, v)?;
    }
    d.set_item("sonar_model", mixture)?;
    d.set_item("cone_bearings", r.cone_rays)?;
    let walls: Vec<f64> = r
        .walls
        .iter()
        .flat_map(|s| [s.a.x, s.a.y, s.b.x, s.b.y])
        .collect();
    d.set_item("walls", matrix(py, r.walls.len(), walls)?)?;
    Ok(d)
}

/// Times `repeats` filter updates of `particles` particles with `model` ("laser": all 181
/// beams; "sonar": the 16 discs) for a robot at the home of the map at `map` (the built-in
/// office when None), the interpreter released; returns the microseconds of each and the
/// update's inputs (particles, odometry step, beams, the likelihood field and the cone
/// table, ...) for a baseline implementation to repeat it.
#[pyfunction]
#[pyo3(signature = (map=None, *, model="laser", particles=1000, repeats=200, seed=0))]
pub(super) fn bench_localize<'py>(
    py: Python<'py>,
    map: Option<PathBuf>,
    model: &str,
    particles: usize,
    repeats: usize,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let model = model_of(model)?;
    if !(1..=1_000_000).contains(&particles) || repeats > 1_000_000 {
        return Err(errors::invalid(format!(
            "particles must be within 1..=1000000 and repeats at most 1000000, not {particles} \
             and {repeats}"
        )));
    }
    let run = py.detach(move || -> PyResult<BenchRun> {
        let map = match map {
            Some(path) => Some(dsh_sim::load_map(&path).map_err(errors::to_py)?),
            None => None,
        };
        bench_update(map, model, particles, repeats, seed).map_err(errors::invalid)
    })?;
    run_to_dict(py, run)
}
