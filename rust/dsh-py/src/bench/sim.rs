//! The simulator benchmark as a Python function: ``sim_bench`` runs it with the GIL released.

use std::path::PathBuf;

use dsh_bench::sim::{BenchOptions, BenchReport};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::to_py;
use crate::sim::config::value_err;

fn report_dict<'py>(py: Python<'py>, report: &BenchReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let rays: Vec<Bound<'py, PyDict>> = report
        .rays
        .iter()
        .map(|r| {
            let e = PyDict::new(py);
            e.set_item("world", &r.world)?;
            e.set_item("segments", r.segments)?;
            e.set_item("rays_per_s", r.rays_per_s)?;
            e.set_item("brute_rays_per_s", r.brute_rays_per_s)?;
            e.set_item("mismatches", r.mismatches)?;
            e.set_item("parry_bvh_rays_per_s", r.parry_bvh_rays_per_s)?;
            e.set_item("parry_bvh_mismatches", r.parry_bvh_mismatches)?;
            e.set_item("parry_polyline_rays_per_s", r.parry_polyline_rays_per_s)?;
            e.set_item("parry_polyline_mismatches", r.parry_polyline_mismatches)?;
            e.set_item("laser_scans_per_s", r.laser_scans_per_s)?;
            e.set_item(
                "laser_ray_by_ray_scans_per_s",
                r.laser_ray_by_ray_scans_per_s,
            )?;
            e.set_item("laser_mismatches", r.laser_mismatches)?;
            Ok(e)
        })
        .collect::<PyResult<_>>()?;
    let steps: Vec<Bound<'py, PyDict>> = report
        .steps
        .iter()
        .map(|s| {
            let e = PyDict::new(py);
            e.set_item("robots", s.robots)?;
            e.set_item("dt", s.dt)?;
            e.set_item("robot_steps_per_s", s.robot_steps_per_s)?;
            e.set_item("real_time_factor", s.real_time_factor)?;
            e.set_item("brute_real_time_factor", s.brute_real_time_factor)?;
            e.set_item("robot_rays_per_s", s.robot_rays_per_s)?;
            e.set_item("robot_bvh_rays_per_s", s.robot_bvh_rays_per_s)?;
            e.set_item("robot_ray_mismatches", s.robot_ray_mismatches)?;
            Ok(e)
        })
        .collect::<PyResult<_>>()?;
    let cameras: Vec<Bound<'py, PyDict>> = report
        .cameras
        .iter()
        .map(|c| {
            let e = PyDict::new(py);
            e.set_item("world", &c.world)?;
            e.set_item("width", c.width)?;
            e.set_item("height", c.height)?;
            e.set_item("frames_per_s", c.frames_per_s)?;
            e.set_item("brute_frames_per_s", c.brute_frames_per_s)?;
            Ok(e)
        })
        .collect::<PyResult<_>>()?;
    d.set_item("rays", rays)?;
    d.set_item("steps", steps)?;
    d.set_item("cameras", cameras)?;
    d.set_item("text", report.to_string())?;
    Ok(d)
}

/// Runs the simulator benchmark (GIL released) and returns its figures as a dict with "rays",
/// "steps", "cameras" (lists of dicts) and "text" (the printed table). ``budget`` is the
/// wall-clock seconds per fast-path measurement.
#[pyfunction]
#[pyo3(signature = (map=None, *, budget=1.0, robot_counts=vec![1, 100, 1000], step_lengths=vec![0.01, 0.1]))]
pub(super) fn sim_bench<'py>(
    py: Python<'py>,
    map: Option<PathBuf>,
    budget: f64,
    robot_counts: Vec<usize>,
    step_lengths: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    if !(budget.is_finite() && budget > 0.0 && budget <= 600.0) {
        return Err(value_err("budget (0 < budget <= 600 s)", budget));
    }
    if let Some(n) = robot_counts.iter().find(|n| **n == 0 || **n > 100_000) {
        return Err(value_err("robot count (1..100000)", n));
    }
    if let Some(dt) = step_lengths
        .iter()
        .find(|dt| !(dt.is_finite() && **dt > 0.0 && **dt <= 10.0))
    {
        return Err(value_err("step length (0 < dt <= 10 s)", dt));
    }
    let options = BenchOptions {
        map,
        budget,
        robot_counts,
        step_lengths,
    };
    let report = py.detach(|| dsh_bench::sim::run(&options)).map_err(to_py)?;
    report_dict(py, &report)
}
