//! Monte Carlo localization (`dsh_schemas::localize`) for Python: the `Localize` schema as a
//! native schema, of a simulated robot (`native_localize`) or of one behind an otos robot
//! server (`native_localize_otos`), with its settings given once (`LocalizeOptions`), and
//! one filter update timed with its inputs for a baseline (`bench_localize`, for `dsh bench
//! localize`).

use std::path::PathBuf;
use std::sync::Arc;

use dsh_schemas::Localize;
use dsh_bench::localize::{BenchRun, bench_update};
use dsh_schemas::localize::{
    CONE_RAYS, LocalizeConfig, OtosSensors, SensorModel, SonarCone, Start,
};
use dsh_sim::{Map, Pose, RobotId, RobotModel};
use numpy::IntoPyArray;
use numpy::ndarray::{Array1, Array2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;
use crate::native::PyNative;
use crate::servers::PyOtosConnection;
use crate::sim::PySimWorld;

fn model_of(model: &str) -> PyResult<SensorModel> {
    SensorModel::by_name(model).ok_or_else(|| {
        errors::invalid(format!(
            "model must be \"laser\" or \"sonar\", not {model:?}"
        ))
    })
}

/// The filter's settings, given once for either `native_localize` function.
#[pyclass(module = "dsh._core", name = "LocalizeOptions", frozen)]
pub struct PyLocalizeOptions {
    config: LocalizeConfig,
}

/// `particles` and `spread` when not given (also when no options are).
const PARTICLES: (usize, usize) = (100, 5000);
const SPREAD: (f64, f64, f64) = (0.3, 0.3, 0.2);
const LASER_BEAMS: usize = 60;

#[pymethods]
impl PyLocalizeOptions {
    /// The filter's settings: `model` "laser" or "sonar"; `particles` bounds the count KLD
    /// sampling picks (min, max); `pose` is the map-frame start (x, y, theta) with Gaussian
    /// `spread` (m, m, rad), or None for anywhere in the map (global localization); `seed`
    /// fixes the filter's random stream. `laser_beams` is how many of the scan's readings an
    /// update uses; `sonar_cone` the width (rad) of a disc's cone and `sonar_cone_rays` its
    /// rays (0: a continuous cone), None for one ray. Raises InvalidArgumentError for
    /// settings that make no sense.
    #[new]
    #[pyo3(signature = (*, model="laser", particles=PARTICLES, pose=None, spread=SPREAD, seed=0, laser_beams=LASER_BEAMS, sonar_cone=None, sonar_cone_rays=0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &str,
        particles: (usize, usize),
        pose: Option<(f64, f64, f64)>,
        spread: (f64, f64, f64),
        seed: u64,
        laser_beams: usize,
        sonar_cone: Option<f64>,
        sonar_cone_rays: usize,
    ) -> PyResult<PyLocalizeOptions> {
        let mut config = LocalizeConfig {
            model: model_of(model)?,
            min_particles: particles.0,
            max_particles: particles.1,
            start: match pose {
                Some((x, y, theta)) => Start::Pose {
                    pose: Pose::new(x, y, theta),
                    spread: [spread.0, spread.1, spread.2],
                },
                None => Start::Global,
            },
            seed,
            ..LocalizeConfig::default()
        };
        config.laser.max_beams = laser_beams;
        config.sonar.cone = sonar_cone.map(|width| SonarCone {
            width,
            rays: sonar_cone_rays,
        });
        config.validate().map_err(errors::invalid)?;
        Ok(PyLocalizeOptions { config })
    }
}

/// The settings of `options`, or the defaults of `LocalizeOptions()` when None.
fn config_of(options: Option<&PyLocalizeOptions>) -> PyResult<LocalizeConfig> {
    match options {
        Some(o) => Ok(o.config),
        None => Ok(PyLocalizeOptions::new(
            "laser",
            PARTICLES,
            None,
            SPREAD,
            0,
            LASER_BEAMS,
            None,
            0,
        )?
        .config),
    }
}

fn native(schema: Localize) -> PyNative {
    PyNative {
        schema: Arc::new(schema),
        what: "Localize",
    }
}

/// Monte Carlo localization of robot `robot` of `world` against the world's map (or `map`: a
/// path or another `SimWorld`), with the settings of `options` (a `LocalizeOptions`: the laser
/// or the sonar alone, the particles, the start ...; its defaults when None); see `Localize`
/// in dsh-schemas for the stimuli (`pose`, `covariance`, `confidence`, `particles`,
/// `odometry`, `updates`) and the `reset` parameter.
#[pyfunction]
#[pyo3(signature = (world, robot, *, map=None, options=None))]
fn native_localize(
    py: Python<'_>,
    world: &PySimWorld,
    robot: usize,
    map: Option<&Bound<'_, PyAny>>,
    options: Option<&PyLocalizeOptions>,
) -> PyResult<PyNative> {
    let config = config_of(options)?;
    let (sim, robot) = (world.shared(), RobotId(robot));
    let schema = match map {
        Some(map) => {
            let (map, include_points) = map_of(py, map)?;
            Localize::on_map(sim, robot, &map, include_points, config)
        }
        None => Localize::new(sim, robot, config),
    };
    Ok(native(schema.map_err(errors::to_py)?))
}

/// A map to localize against: an ARIA map file, or a `SimWorld`'s map (with its DATA points
/// when the world counts them).
fn map_of(py: Python<'_>, map: &Bound<'_, PyAny>) -> PyResult<(Map, bool)> {
    if let Ok(world) = map.cast::<PySimWorld>() {
        let mut out = (Map::default(), false);
        world
            .borrow()
            .shared()
            .with_world(&mut |w| out = (w.map().clone(), w.config().include_points));
        return Ok(out);
    }
    let path: PathBuf = map.extract().map_err(|_| {
        errors::invalid(format!(
            "map must be an ARIA map file's path or a SimWorld, not {}",
            map.get_type()
        ))
    })?;
    let map = py
        .detach(|| dsh_sim::load_map(&path))
        .map_err(errors::to_py)?;
    Ok((map, false))
}

/// Monte Carlo localization of the robot behind the otos `connection`, a `robot_model`
/// ("p2dx", "p3dx", "p3at": the sensor mounts, which the protocol does not carry), against
/// `map` (a path or a `SimWorld`: the map does not come over the network); its odometry is
/// put in the map frame by `origin`, the robot's start pose there. It reads the client's
/// latest readings in Rust, and subscribes to the encoders and the laser or sonar while it
/// is awake (the connection's attention). `options` as for `native_localize`, except that
/// otos sends 180 laser readings and a `sonar_cone` of None is the simulator's and
/// MobileSim's one ray.
#[pyfunction]
#[pyo3(signature = (connection, map, *, robot_model="p2dx", origin=(0.0, 0.0, 0.0), options=None))]
fn native_localize_otos(
    py: Python<'_>,
    connection: &PyOtosConnection,
    map: &Bound<'_, PyAny>,
    robot_model: &str,
    origin: (f64, f64, f64),
    options: Option<&PyLocalizeOptions>,
) -> PyResult<PyNative> {
    let config = config_of(options)?;
    let robot = RobotModel::by_name(robot_model).ok_or_else(|| {
        errors::invalid(format!(
            "unknown robot model {robot_model:?} (p2dx, p3dx or p3at)"
        ))
    })?;
    let (map, include_points) = map_of(py, map)?;
    let origin = Pose::new(origin.0, origin.1, origin.2);
    let sensors = OtosSensors::new(connection.client()?, origin);
    // The distance field over a large map takes a while: other Python threads run meanwhile.
    let tracker = py
        .detach(|| sensors.tracker(&map, include_points, &robot, config))
        .map_err(errors::to_py)?;
    Ok(native(Localize::with_tracker(tracker)))
}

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
fn bench_localize<'py>(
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

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyLocalizeOptions>()?;
    m.add_function(wrap_pyfunction!(bench_localize, m)?)?;
    m.add_function(wrap_pyfunction!(native_localize, m)?)?;
    m.add_function(wrap_pyfunction!(native_localize_otos, m)?)?;
    Ok(())
}
