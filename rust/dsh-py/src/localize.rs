//! Monte Carlo localization (`dsh-localize`) for Python: the `Localize` schema as a
//! native schema, of a simulated robot (`native_localize`) or of one behind an otos robot
//! server (`native_localize_otos`), with its settings given once (`LocalizeOptions`).

use std::path::PathBuf;
use std::sync::Arc;

use dsh_localize::{Localize, LocalizeConfig, OtosSensors, SensorModel, SonarCone, Start};
use dsh_sim::{Map, Pose, RobotId, RobotModel};
use pyo3::prelude::*;

use crate::errors;
use crate::native::PyNative;
use crate::servers::PyOtosConnection;
use crate::sim::PySimWorld;

/// A sensor model by its Python name.
pub(crate) fn model_of(model: &str) -> PyResult<SensorModel> {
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

/// The defaults of `LocalizeOptions()` that are not literals in its signature; no options at
/// all mean `LocalizeOptions()` (`config_of`).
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
        None => {
            Ok(
                PyLocalizeOptions::new("laser", PARTICLES, None, SPREAD, 0, LASER_BEAMS, None, 0)?
                    .config,
            )
        }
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
/// in dsh-localize for the stimuli (`pose`, `covariance`, `confidence`, `particles`,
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

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyLocalizeOptions>()?;
    m.add_function(wrap_pyfunction!(native_localize, m)?)?;
    m.add_function(wrap_pyfunction!(native_localize_otos, m)?)?;
    Ok(())
}
