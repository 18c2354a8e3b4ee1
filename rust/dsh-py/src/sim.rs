//! Bindings for the simulator (`dsh.sim`): a world over an ARIA map or the built-in office, its
//! robots, their commands and sensors (numpy arrays).
use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard};

use dsh_base::lock_ignoring_poison;
use dsh_sim::{
    BallSpec, CameraConfig, HitTarget, LaserConfig, Map, MapError, MotionLimits, Pose, RobotId,
    SimError, SonarCursor, Vec2, World, WorldConfig,
};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;

pub(crate) mod config;

use crate::errors::{internal, to_py};

use config::{model_named, odometry_config, sonar_config, sonar_mode_of, value_err};

/// A ball as Python reads it: x, y, radius, colour.
type BallRow = (f64, f64, f64, (u8, u8, u8));

/// A ball as Python gives it: x, y, radius, colour, path, speed.
pub(crate) type BallArgs = (f64, f64, f64, (u8, u8, u8), Vec<(f64, f64)>, f64);

/// Where a ball given as `BallArgs` starts, and what it is.
pub(crate) fn ball_spec((x, y, radius, color, path, speed): BallArgs) -> (Vec2, BallSpec) {
    let spec = BallSpec {
        radius,
        colour: [color.0, color.1, color.2],
        path: path.into_iter().map(|(x, y)| Vec2::new(x, y)).collect(),
        speed,
    };
    (Vec2::new(x, y), spec)
}

fn pose_tuple(p: Pose) -> (f64, f64, f64) {
    (p.x, p.y, p.theta)
}

/// The world and one fresh-sonar cursor per robot for the Python consumer.
struct State {
    world: World,
    cursors: Vec<SonarCursor>,
}

/// A simulated world: an ARIA map (or the built-in office) with Pioneer robots, advanced in fixed
/// steps, deterministic for a seed. Robots are numbered 0, 1, ... in the order they are added.
#[pyclass(module = "dsh._core", name = "SimWorld")]
pub struct PySimWorld {
    /// Shared with the Rust schemas that sense and step this world (`crate::native`).
    state: Arc<Mutex<State>>,
}

/// The world as the Rust library schemas reach it.
struct Shared(Arc<Mutex<State>>);

impl dsh_sim::SimWorld for Shared {
    fn with_world(&self, f: &mut dyn FnMut(&mut World)) {
        f(&mut lock_ignoring_poison(&self.0).world)
    }
}

impl PySimWorld {
    /// A handle on the world for the Rust library schemas.
    pub fn shared(&self) -> Arc<dyn dsh_sim::SimWorld> {
        Arc::new(Shared(self.state.clone()))
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        lock_ignoring_poison(&self.state)
    }

    fn with<T>(&self, f: impl FnOnce(&mut State) -> Result<T, SimError>) -> PyResult<T> {
        f(&mut self.lock()).map_err(to_py)
    }

    fn robot<T>(&self, robot: usize, f: impl FnOnce(&dsh_sim::Robot) -> T) -> PyResult<T> {
        self.with(|s| s.world.robot(RobotId(robot)).map(f))
    }

    fn robot_mut<T>(
        &self,
        robot: usize,
        f: impl FnOnce(&mut dsh_sim::Robot) -> Result<T, SimError>,
    ) -> PyResult<T> {
        self.with(|s| s.world.robot_mut(RobotId(robot)).and_then(f))
    }
}

#[pymethods]
impl PySimWorld {
    /// Builds a world over the ARIA map at ``map`` (the built-in office when None). Raises
    /// NotFoundError (a FileNotFoundError) or DshOSError if the file cannot be read, and
    /// FileFormatError (a ValueError, with the line number) if it is malformed.
    #[new]
    #[pyo3(signature = (map=None, *, seed=0, dt=0.01, sonar_mode="single", cone_rays=5, cone_fov=0.5235987755982988, specular_incidence=std::f64::consts::FRAC_PI_4, sonar_timing="firmware", sonar_noise=0.0005, odometry_error="each_update", trans_error=0.0075, rot_error=0.0075, odometry_slip=0.0, include_points=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        map: Option<PathBuf>,
        seed: u64,
        dt: f64,
        sonar_mode: &str,
        cone_rays: usize,
        cone_fov: f64,
        specular_incidence: f64,
        sonar_timing: &str,
        sonar_noise: f64,
        odometry_error: &str,
        trans_error: f64,
        rot_error: f64,
        odometry_slip: f64,
        include_points: bool,
    ) -> PyResult<Self> {
        if !(dt.is_finite() && dt > 0.0 && dt <= 10.0) {
            return Err(value_err("step length dt (0 < dt <= 10 s)", dt));
        }
        let config = WorldConfig {
            seed,
            dt,
            sonar: sonar_config(
                sonar_mode_of(sonar_mode, cone_rays, cone_fov, specular_incidence)?,
                sonar_timing,
                sonar_noise,
            )?,
            odometry: odometry_config(odometry_error, trans_error, rot_error, odometry_slip)?,
            include_points,
        };
        let world = py.detach(move || -> Result<World, MapError> {
            let map: Map = match map {
                Some(path) => dsh_sim::load_map(&path)?,
                None => dsh_sim::default_world::office(),
            };
            Ok(World::new(map, config))
        });
        let world = world.map_err(to_py)?;
        Ok(Self {
            state: Arc::new(Mutex::new(State {
                world,
                cursors: Vec::new(),
            })),
        })
    }

    /// Adds a robot of ``model`` ("p2dx", "p3dx", "p3at") at ``pose`` (x, y, theta), or at the
    /// map's home when None; without its sonar ring when not ``sonar``. Returns its index.
    #[pyo3(signature = (model="p2dx", pose=None, sonar=true))]
    fn add_robot(
        &self,
        model: &str,
        pose: Option<(f64, f64, f64)>,
        sonar: bool,
    ) -> PyResult<usize> {
        let model = model_named(model)?;
        let model = if sonar { model } else { model.without_sonar() };
        self.with(|s| {
            let id = match pose {
                Some((x, y, t)) => s.world.add_robot(model, Pose::new(x, y, t))?,
                None => s.world.add_robot_at_home(model)?,
            };
            s.cursors.push(SonarCursor::default());
            Ok(id.0)
        })
    }

    /// Number of robots.
    #[getter]
    fn robot_count(&self) -> usize {
        self.lock().world.robot_count()
    }

    /// Simulated time (s) since creation or the last reset.
    #[getter]
    fn time(&self) -> f64 {
        self.lock().world.time()
    }

    /// Step length (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.lock().world.dt()
    }

    /// Steps taken since creation or the last reset.
    #[getter]
    fn steps(&self) -> u64 {
        self.lock().world.steps()
    }

    /// Number of static segments (walls, box sides, points) the sensors see.
    #[getter]
    fn segment_count(&self) -> usize {
        self.lock().world.segment_count()
    }

    /// Advances ``n`` steps (the GIL is released meanwhile).
    #[pyo3(signature = (n=1))]
    fn step(&self, py: Python<'_>, n: u64) {
        py.detach(|| self.lock().world.step_n(n));
    }

    /// Restores the world to just after the robots were added (time 0, start poses, re-seeded).
    fn reset(&self) {
        let mut s = self.lock();
        s.world.reset();
        s.cursors
            .iter_mut()
            .for_each(|c| *c = SonarCursor::default());
    }

    /// Puts one robot back at its start pose, stopped, odometry zero.
    fn reset_robot(&self, robot: usize) -> PyResult<()> {
        self.with(|s| s.world.reset_robot(RobotId(robot)))
    }

    /// Moves a robot's true pose (odometry untouched) and stops its wheels.
    fn teleport(&self, robot: usize, x: f64, y: f64, theta: f64) -> PyResult<()> {
        self.with(|s| s.world.teleport(RobotId(robot), Pose::new(x, y, theta)))
    }

    /// Commands translational (m/s) and rotational (rad/s) speed, clamped to the limits.
    fn set_velocity(&self, robot: usize, v: f64, w: f64) -> PyResult<()> {
        self.robot_mut(robot, |r| r.set_velocity(v, w))
    }

    /// Commands zero speed; the robot decelerates at its limits.
    fn stop(&self, robot: usize) -> PyResult<()> {
        self.robot_mut(robot, |r| {
            r.stop();
            Ok(())
        })
    }

    /// Turns to an absolute odometry heading (rad).
    fn set_heading(&self, robot: usize, theta: f64) -> PyResult<()> {
        self.robot_mut(robot, |r| r.set_heading(theta))
    }

    /// Drives ``distance`` metres (negative: backwards), then stops.
    fn move_by(&self, robot: usize, distance: f64) -> PyResult<()> {
        self.robot_mut(robot, |r| r.move_by(distance))
    }

    /// The speed and acceleration limits as a dict (m/s, rad/s, m/s^2, rad/s^2).
    fn limits<'py>(&self, py: Python<'py>, robot: usize) -> PyResult<Bound<'py, PyDict>> {
        let l = self.robot(robot, |r| r.limits())?;
        let d = PyDict::new(py);
        d.set_item("max_trans_vel", l.max_trans_vel)?;
        d.set_item("max_rot_vel", l.max_rot_vel)?;
        d.set_item("trans_accel", l.trans_accel)?;
        d.set_item("trans_decel", l.trans_decel)?;
        d.set_item("rot_accel", l.rot_accel)?;
        d.set_item("rot_decel", l.rot_decel)?;
        Ok(d)
    }

    /// Changes some of the limits (each positive); the others stay.
    #[pyo3(signature = (robot, *, max_trans_vel=None, max_rot_vel=None, trans_accel=None, trans_decel=None, rot_accel=None, rot_decel=None))]
    #[allow(clippy::too_many_arguments)]
    fn set_limits(
        &self,
        robot: usize,
        max_trans_vel: Option<f64>,
        max_rot_vel: Option<f64>,
        trans_accel: Option<f64>,
        trans_decel: Option<f64>,
        rot_accel: Option<f64>,
        rot_decel: Option<f64>,
    ) -> PyResult<()> {
        self.robot_mut(robot, |r| {
            let l = r.limits();
            r.set_limits(MotionLimits {
                max_trans_vel: max_trans_vel.unwrap_or(l.max_trans_vel),
                max_rot_vel: max_rot_vel.unwrap_or(l.max_rot_vel),
                trans_accel: trans_accel.unwrap_or(l.trans_accel),
                trans_decel: trans_decel.unwrap_or(l.trans_decel),
                rot_accel: rot_accel.unwrap_or(l.rot_accel),
                rot_decel: rot_decel.unwrap_or(l.rot_decel),
            })
        })
    }

    /// The true poses of all robots, an (n, 3) float array of (x, y, theta) by robot index.
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self
            .lock()
            .world
            .robots()
            .iter()
            .flat_map(|r| {
                let p = r.pose();
                [p.x, p.y, p.theta]
            })
            .collect();
        let a =
            Array2::from_shape_vec((flat.len() / 3, 3), flat).map_err(|e| internal("poses", e))?;
        Ok(a.into_pyarray(py))
    }

    /// The true pose (x, y, theta).
    fn pose(&self, robot: usize) -> PyResult<(f64, f64, f64)> {
        self.robot(robot, |r| pose_tuple(r.pose()))
    }

    /// The odometry pose (x, y, theta), with odometry error, in the robot's odometry frame.
    fn odometry(&self, robot: usize) -> PyResult<(f64, f64, f64)> {
        self.robot(robot, |r| pose_tuple(r.odometry()))
    }

    /// Sets the odometry pose.
    fn set_odometry(&self, robot: usize, x: f64, y: f64, theta: f64) -> PyResult<()> {
        self.robot_mut(robot, |r| r.set_odometry(Pose::new(x, y, theta)))
    }

    /// The actual translational (m/s) and rotational (rad/s) speed.
    fn velocity(&self, robot: usize) -> PyResult<(f64, f64)> {
        self.robot(robot, |r| r.velocity())
    }

    /// The laser's mount (x, y, heading) in the robot frame.
    fn laser_pose(&self, robot: usize) -> PyResult<(f64, f64, f64)> {
        self.robot(robot, |r| {
            let p = r.model().laser_pose;
            (p.x, p.y, p.theta)
        })
    }

    /// The commanded translational (m/s) and rotational (rad/s) speed; None while either
    /// axis is given a distance or a heading instead.
    fn command(&self, robot: usize) -> PyResult<Option<(f64, f64)>> {
        use dsh_sim::{RotCommand, TransCommand};
        self.robot(robot, |r| match r.commands() {
            (TransCommand::Velocity(v), RotCommand::Velocity(w)) => Some((v, w)),
            _ => None,
        })
    }

    /// The stall flags (left, right).
    fn stall(&self, robot: usize) -> PyResult<(bool, bool)> {
        self.robot(robot, |r| (r.stall().left, r.stall().right))
    }

    /// The bumper bits (front, rear); bit i is segment i as ARIA numbers them.
    fn bumpers(&self, robot: usize) -> PyResult<(u8, u8)> {
        self.robot(robot, |r| (r.bumpers().front, r.bumpers().rear))
    }

    /// The battery voltage (V), constant.
    fn battery_voltage(&self, robot: usize) -> PyResult<f64> {
        self.robot(robot, |r| r.battery_voltage())
    }

    /// The robot's model name.
    fn model_name(&self, robot: usize) -> PyResult<String> {
        self.robot(robot, |r| r.model().name.clone())
    }

    /// The sonar mounts as an (n, 3) float array of (x, y, heading) in the robot frame.
    fn sonar_poses<'py>(
        &self,
        py: Python<'py>,
        robot: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self.robot(robot, |r| {
            r.model()
                .sonar
                .iter()
                .flat_map(|d| [d.pose.x, d.pose.y, d.pose.theta])
                .collect()
        })?;
        let n = flat.len() / 3;
        let a = Array2::from_shape_vec((n, 3), flat).map_err(|e| internal("sonar table", e))?;
        Ok(a.into_pyarray(py))
    }

    /// The latest range (m) of each sonar disc; the maximum range for discs not fired yet.
    fn sonar<'py>(&self, py: Python<'py>, robot: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(
            py,
            self.robot(robot, |r| r.sonar_ranges())?,
        ))
    }

    /// The readings fired since the previous call for this robot: arrays (discs, ranges, times).
    #[allow(clippy::type_complexity)]
    fn sonar_fresh<'py>(
        &self,
        py: Python<'py>,
        robot: usize,
    ) -> PyResult<(
        Bound<'py, PyArray1<i64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let fresh = self.with(|s| {
            let State { world, cursors } = s;
            let r = world.robot(RobotId(robot))?;
            Ok(cursors
                .get_mut(robot)
                .map(|c| r.fresh_sonar(c))
                .unwrap_or_default())
        })?;
        let discs = fresh.iter().map(|f| f.disc as i64).collect();
        let ranges = fresh.iter().map(|f| f.range).collect();
        let times = fresh.iter().map(|f| f.time).collect();
        Ok((
            PyArray1::from_vec(py, discs),
            PyArray1::from_vec(py, ranges),
            PyArray1::from_vec(py, times),
        ))
    }

    /// A laser scan (ranges in m, right to left over ``fov``) from the robot's laser mount.
    #[pyo3(signature = (robot, readings=181, fov=std::f64::consts::PI, max_range=32.767, noise=0.005))]
    fn laser<'py>(
        &self,
        py: Python<'py>,
        robot: usize,
        readings: usize,
        fov: f64,
        max_range: f64,
        noise: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if !(noise.is_finite() && noise >= 0.0) {
            return Err(value_err("laser noise", noise));
        }
        let config = LaserConfig {
            readings,
            fov,
            max_range,
            noise,
        };
        let scan = self.with(|s| s.world.laser_scan(RobotId(robot), &config))?;
        Ok(PyArray1::from_vec(py, scan.ranges))
    }

    /// The robot's camera view as an (height, width, 3) uint8 RGB array; ``pan`` turns the
    /// camera relative to the robot (rad).
    #[pyo3(signature = (robot, width=320, height=240, hfov=48_f64.to_radians(), pan=0.0))]
    fn camera<'py>(
        &self,
        py: Python<'py>,
        robot: usize,
        width: usize,
        height: usize,
        hfov: f64,
        pan: f64,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let config = CameraConfig {
            width,
            height,
            hfov,
            pan,
            ..CameraConfig::default()
        };
        let image = py
            .detach(|| self.lock().world.camera_image(RobotId(robot), &config))
            .map_err(to_py)?;
        let a = Array3::from_shape_vec((image.height, image.width, 3), image.data)
            .map_err(|e| internal("camera image", e))?;
        Ok(a.into_pyarray(py))
    }

    /// The nearest hit of a ray from (x, y) at heading ``theta`` within ``max_range``: None, or
    /// (distance, "wall", "robot" or "ball", segment, robot or ball index). ``exclude`` skips one robot.
    #[pyo3(signature = (x, y, theta, max_range=30.0, exclude=None))]
    fn cast_ray(
        &self,
        x: f64,
        y: f64,
        theta: f64,
        max_range: f64,
        exclude: Option<usize>,
    ) -> PyResult<Option<(f64, &'static str, usize)>> {
        if ![x, y, theta, max_range].iter().all(|v| v.is_finite()) {
            return Err(value_err(
                "ray (non-finite value)",
                format!("{x}, {y}, {theta}, {max_range}"),
            ));
        }
        let hit = self.lock().world.cast_ray(
            Vec2::new(x, y),
            Vec2::from_angle(theta),
            max_range,
            exclude.map(RobotId),
        );
        Ok(hit.map(|h| match h.target {
            HitTarget::Wall(s) => (h.distance, "wall", s),
            HitTarget::Robot(r) => (h.distance, "robot", r.0),
            HitTarget::Ball(b) => (h.distance, "ball", b.0),
        }))
    }

    /// The map's home pose (first RobotHome, else Dock, else the origin).
    fn home(&self) -> (f64, f64, f64) {
        pose_tuple(self.lock().world.map().robot_home())
    }

    /// The map's goals as a list of (name, x, y, theta, has_heading).
    fn goals(&self) -> Vec<(String, f64, f64, f64, bool)> {
        self.lock()
            .world
            .map()
            .goals()
            .into_iter()
            .map(|g| (g.name, g.pose.x, g.pose.y, g.pose.theta, g.has_heading))
            .collect()
    }

    /// The map's wall segments as an (n, 4) float array of (x1, y1, x2, y2).
    fn lines<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self
            .lock()
            .world
            .map()
            .lines
            .iter()
            .flat_map(|s| [s.a.x, s.a.y, s.b.x, s.b.y])
            .collect();
        let a = Array2::from_shape_vec((flat.len() / 4, 4), flat)
            .map_err(|e| internal("map lines", e))?;
        Ok(a.into_pyarray(py))
    }

    /// Drops a solid box with opposite corners (x1, y1), (x2, y2) into the world, of ``color``
    /// (RGB) in the camera image when given.
    #[pyo3(signature = (x1, y1, x2, y2, color=None))]
    fn add_box(
        &self,
        x1: f64,
        y1: f64,
        x2: f64,
        y2: f64,
        color: Option<(u8, u8, u8)>,
    ) -> PyResult<()> {
        self.with(|s| match color {
            Some((r, g, b)) => s.world.add_coloured_box(x1, y1, x2, y2, [r, g, b]),
            None => s.world.add_box(x1, y1, x2, y2),
        })
    }

    /// Adds a ball of ``radius`` and ``color`` (RGB) at (x, y), rolling along the looped
    /// ``path`` at ``speed``; returns its index.
    #[pyo3(signature = (x, y, radius, color, path, speed))]
    fn add_ball(
        &self,
        x: f64,
        y: f64,
        radius: f64,
        color: (u8, u8, u8),
        path: Vec<(f64, f64)>,
        speed: f64,
    ) -> PyResult<usize> {
        let (at, spec) = ball_spec((x, y, radius, color, path, speed));
        self.with(|s| s.world.add_ball(at, spec).map(|b| b.0))
    }

    /// The balls as a list of (x, y, radius, (r, g, b)).
    fn balls(&self) -> Vec<BallRow> {
        let state = self.lock();
        let balls = state.world.balls().iter();
        balls
            .map(|b| {
                let (c, [r, g, bl]) = (b.centre(), b.colour());
                (c.x, c.y, b.radius(), (r, g, bl))
            })
            .collect()
    }

    /// The map's solid boxes as an (n, 4, 2) float array of corners.
    fn boxes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let flat: Vec<f64> = self
            .lock()
            .world
            .map()
            .boxes()
            .iter()
            .flatten()
            .flat_map(|p| [p.x, p.y])
            .collect();
        let a = Array3::from_shape_vec((flat.len() / 8, 4, 2), flat)
            .map_err(|e| internal("map boxes", e))?;
        Ok(a.into_pyarray(py))
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySimWorld>()?;
    Ok(())
}
