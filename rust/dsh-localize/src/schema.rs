//! The `Localize` perceptual schema: the filter fed by a [`Tracker`] from a robot's sensors (a
//! simulated world read directly, or an otos robot server: `sensors`).

use std::sync::{Arc, Mutex};

use dsh_core::{CallbackError, CallbackResult, Context, FloatArray, Schema, Value};
use dsh_sim::geometry::normalize_angle;
use dsh_sim::{Map, Pose, RobotId, RobotModel, World};

use crate::beam::SonarBeam;
use crate::config::{LocalizeConfig, SensorModel, SonarCone, Start};
use crate::filter::{Mcl, Observation};
use crate::laser::LaserBeams;
use crate::relative;
use crate::sensors::{Reading, Sensors, SimSensors, WorldSensors};
use dsh_sim::SimWorld;

/// Why a [`Tracker`] or [`Localize`] could not be made.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LocalizeError {
    /// There is no robot with this index in the world.
    NoRobot(usize),
    /// A setting makes no sense, or the map cannot be localized in (no walls, too large, no
    /// free space); the message says which.
    Invalid(String),
}

impl std::fmt::Display for LocalizeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LocalizeError::NoRobot(i) => write!(f, "no robot {i} in the world"),
            LocalizeError::Invalid(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for LocalizeError {}

/// A sonar reading waiting for the next update, with the odometry pose it was heard from.
#[derive(Clone, Copy)]
struct Heard {
    range: f64,
    time: f64,
    odometry: Pose,
}

/// Feeds a [`Mcl`] from a robot's sensors `S`: its odometry every step, then at each update
/// either a laser scan taken then, or the sonar readings heard since the last update, each
/// placed where the robot was when its disc fired (interpolating the odometry between
/// steps), so that a disc fired 0.3 s ago is not taken for one fired now.
///
/// `Tracker` alone (`S` = [`WorldSensors`]) reads a simulated world the caller holds
/// ([`Tracker::new`], [`Tracker::step`]); any [`Sensors`] are read by [`Tracker::update`].
pub struct Tracker<S = WorldSensors> {
    mcl: Mcl,
    mounts: Vec<Pose>,
    laser_mount: Pose,
    heard: Vec<Option<Heard>>,
    last: Option<(f64, Pose)>,
    sensors: S,
}

impl Tracker {
    /// A tracker of `robot` in `world`, over the world's map; the sonar's range and the
    /// sensor mounts come from the robot's model.
    pub fn new(
        world: &World,
        robot: RobotId,
        config: LocalizeConfig,
    ) -> Result<Tracker, LocalizeError> {
        Tracker::for_world(world, robot, None, config, WorldSensors::new(robot))
    }

    /// Reads the robot's odometry, and the sensor the model uses if an update is due.
    pub fn read(&mut self, world: &World) -> Result<Reading, String> {
        self.sensors.read(world, &self.mcl)
    }

    /// `read` then `process`.
    pub fn step(&mut self, world: &World) -> Result<bool, String> {
        let reading = self.read(world)?;
        Ok(self.process(reading))
    }
}

impl<S> Tracker<S> {
    /// A tracker of `robot` of `world` read through `sensors`, over `map` (with its DATA
    /// points as obstacles when the flag says so) or else the world's own map, with the
    /// world's sonar cone unless `config` sets one.
    pub fn for_world(
        world: &World,
        robot: RobotId,
        map: Option<(&Map, bool)>,
        mut config: LocalizeConfig,
        sensors: S,
    ) -> Result<Tracker<S>, LocalizeError> {
        let r = world
            .robot(robot)
            .map_err(|_| LocalizeError::NoRobot(robot.0))?;
        if config.sonar.cone.is_none() {
            config.sonar.cone = Some(SonarCone::of(&world.config().sonar.mode));
        }
        let (map, include_points) = map.unwrap_or((world.map(), world.config().include_points));
        Tracker::with_sensors(map, include_points, r.model(), config, sensors)
    }

    /// A tracker of a robot of `model` on `map` (with its DATA points as obstacles when
    /// `include_points`), read through `sensors`; the sonar's range and the sensor mounts
    /// come from the model.
    pub fn with_sensors(
        map: &Map,
        include_points: bool,
        model: &RobotModel,
        mut config: LocalizeConfig,
        sensors: S,
    ) -> Result<Tracker<S>, LocalizeError> {
        config.sonar.max_range = model.sonar_max_range;
        let mcl = Mcl::new(map, include_points, config).map_err(LocalizeError::Invalid)?;
        Ok(Tracker {
            mcl,
            mounts: model.sonar.iter().map(|d| d.pose).collect(),
            laser_mount: model.laser_pose,
            heard: vec![None; model.sonar.len()],
            last: None,
            sensors,
        })
    }

    pub fn mcl(&self) -> &Mcl {
        &self.mcl
    }

    pub fn mcl_mut(&mut self) -> &mut Mcl {
        &mut self.mcl
    }

    pub fn sensors_mut(&mut self) -> &mut S {
        &mut self.sensors
    }

    /// Runs the filter on a reading; returns whether it updated.
    pub fn process(&mut self, reading: Reading) -> bool {
        let Reading {
            time,
            odometry,
            scan,
            fresh,
        } = reading;
        let before = self.last.replace((time, odometry));
        for f in fresh {
            let at = match before {
                Some((t0, o0)) if time > t0 => {
                    interpolate(&o0, &odometry, (f.time - t0) / (time - t0))
                }
                _ => odometry,
            };
            if let Some(slot) = self.heard.get_mut(f.disc) {
                *slot = Some(Heard {
                    range: f.range,
                    time: f.time,
                    odometry: at,
                });
            }
        }
        match self.mcl.model() {
            SensorModel::Laser => {
                let Some(scan) = scan else {
                    return false;
                };
                let l = &self.mcl.config().laser;
                let beams = LaserBeams::select(
                    self.laser_mount,
                    scan.start_angle,
                    scan.step_angle,
                    &scan.ranges,
                    l.scanner.max_range,
                    l.max_beams,
                );
                self.mcl.update(odometry, &Observation::Laser(&beams))
            }
            SensorModel::Sonar => {
                if !self.mcl.due(odometry) {
                    return false;
                }
                let oldest = time - self.mcl.config().sonar.max_age;
                let beams: Vec<SonarBeam> = (self.heard.iter().zip(&self.mounts))
                    .filter_map(|(h, mount)| {
                        let h = h.filter(|h| h.time >= oldest)?;
                        Some(SonarBeam {
                            origin: relative(&odometry, &h.odometry).compose(mount),
                            range: h.range,
                        })
                    })
                    .collect();
                // Each reading counts once.
                self.heard.iter_mut().for_each(|h| *h = None);
                self.mcl.update(odometry, &Observation::Sonar(&beams))
            }
        }
    }

    /// The odometry pose of the last step.
    pub fn odometry(&self) -> Pose {
        self.last.map_or_else(Pose::default, |(_, o)| o)
    }

    /// The map-frame pose now: the last estimate carried along by the odometry since.
    pub fn pose(&self) -> Pose {
        self.mcl.pose_at(self.odometry())
    }
}

impl<S: Sensors> Tracker<S> {
    /// Reads the sensors and runs the filter; whether it updated (false too while the
    /// sensors have no odometry yet).
    pub fn update(&mut self) -> Result<bool, String> {
        Ok(match self.sensors.read(&self.mcl)? {
            Some(reading) => self.process(reading),
            None => false,
        })
    }
}

fn interpolate(a: &Pose, b: &Pose, t: f64) -> Pose {
    let t = t.clamp(0.0, 1.0);
    Pose::new(
        a.x + (b.x - a.x) * t,
        a.y + (b.y - a.y) * t,
        normalize_angle(a.theta + normalize_angle(b.theta - a.theta) * t),
    )
}

/// Monte Carlo localization of a robot, as a perceptual schema: a simulated one
/// ([`Localize::new`]) or one behind any other [`Sensors`] ([`Localize::with_tracker`]). While
/// awake it attends to the streams its sensors need (`on_activate`), and lets them go asleep.
///
/// Stimuli, every iteration: `pose` ([x, y, theta], map frame, now: the last estimate
/// carried along by the odometry since), `covariance` (3 x 3 array, of the estimate),
/// `confidence` (in [0, 1]), `particles` (N x 3 array of x, y, theta, carried along the same
/// way), `odometry` ([x, y, theta], the odometry pose `pose` goes with: a reader carries
/// `pose` on to a later odometry pose `o` as `pose (+) (odometry^-1 (+) o)`), `updates` (the
/// filter's sensor updates so far).
///
/// Parameter: `reset`, a pose [x, y, theta] (with `spread` [sx, sy, stheta], default the
/// configured start's or 0.3 m, 0.3 m, 0.2 rad) or `"global"`: the particles are placed
/// afresh each time its value changes.
pub struct Localize {
    state: Mutex<State>,
}

struct State {
    tracker: Tracker<Box<dyn Sensors>>,
    reset: Option<Value>,
}

impl Localize {
    /// Localizes robot `robot` of `sim` against the world's map.
    pub fn new(
        sim: Arc<dyn SimWorld>,
        robot: RobotId,
        config: LocalizeConfig,
    ) -> Result<Localize, LocalizeError> {
        Localize::simulated(sim, robot, None, config)
    }

    /// Localizes robot `robot` of `sim` against `map` rather than the world's own (with its
    /// DATA points as obstacles when `include_points`): a map that is not the world.
    pub fn on_map(
        sim: Arc<dyn SimWorld>,
        robot: RobotId,
        map: &Map,
        include_points: bool,
        config: LocalizeConfig,
    ) -> Result<Localize, LocalizeError> {
        Localize::simulated(sim, robot, Some((map, include_points)), config)
    }

    fn simulated(
        sim: Arc<dyn SimWorld>,
        robot: RobotId,
        map: Option<(&Map, bool)>,
        config: LocalizeConfig,
    ) -> Result<Localize, LocalizeError> {
        let mut tracker = Err(LocalizeError::NoRobot(robot.0));
        sim.with_world(&mut |w| {
            let sensors: Box<dyn Sensors> = Box::new(SimSensors::new(Arc::clone(&sim), robot));
            tracker = Tracker::for_world(w, robot, map, config, sensors);
        });
        Ok(Localize::with_tracker(tracker?))
    }

    /// Localizes with `tracker`, whatever its sensors.
    pub fn with_tracker(tracker: Tracker<Box<dyn Sensors>>) -> Localize {
        Localize {
            state: Mutex::new(State {
                tracker,
                reset: None,
            }),
        }
    }

    fn state(&self) -> std::sync::MutexGuard<'_, State> {
        dsh_base::sync::lock_ignoring_poison(&self.state)
    }
}

fn three(v: &Value) -> Option<[f64; 3]> {
    match v {
        Value::List(items) if items.len() == 3 => {
            let mut out = [0.0; 3];
            for (o, i) in out.iter_mut().zip(items.iter()) {
                *o = i.as_f64().filter(|x| x.is_finite())?;
            }
            Some(out)
        }
        Value::Array(a) if a.data.len() == 3 && a.data.iter().all(|x| x.is_finite()) => {
            Some([a.data[0], a.data[1], a.data[2]])
        }
        _ => None,
    }
}

fn start_from(reset: &Value, spread: Option<Value>, configured: &Start) -> CallbackResult<Start> {
    if matches!(reset, Value::Str(s) if &**s == "global") {
        return Ok(Start::Global);
    }
    let Some([x, y, theta]) = three(reset) else {
        return Err(CallbackError::new(format!(
            "reset must be a pose [x, y, theta] or \"global\", not {reset:?}"
        )));
    };
    let spread = match spread {
        Some(s) => three(&s)
            .filter(|s| s.iter().all(|v| *v >= 0.0))
            .ok_or_else(|| {
                CallbackError::new(format!("spread must be [sx, sy, stheta] >= 0, not {s:?}"))
            })?,
        None => match configured {
            Start::Pose { spread, .. } => *spread,
            Start::Global => [0.3, 0.3, 0.2],
        },
    };
    Ok(Start::Pose {
        pose: Pose::new(x, y, theta),
        spread,
    })
}

fn pose_value(p: &Pose) -> Value {
    Value::List(vec![Value::Float(p.x), Value::Float(p.y), Value::Float(p.theta)].into())
}

impl Schema for Localize {
    fn on_activate(&self, cx: &Context) -> CallbackResult<()> {
        let mut state = self.state();
        let model = state.tracker.mcl().model();
        state
            .tracker
            .sensors_mut()
            .attend(&cx.name(), model)
            .map_err(CallbackError::new)
    }

    fn on_deactivate(&self, cx: &Context) -> CallbackResult<()> {
        let mut state = self.state();
        let sensors = state.tracker.sensors_mut();
        sensors.ignore(&cx.name()).map_err(CallbackError::new)
    }

    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        let mut state = self.state();
        let state = &mut *state;
        if let Some(reset) = cx.param("reset")
            && state.reset.as_ref() != Some(&reset)
        {
            let start = start_from(
                &reset,
                cx.param("spread"),
                &state.tracker.mcl().config().start,
            )?;
            state.tracker.mcl_mut().reset(start);
            state.reset = Some(reset);
        }
        let tracker = &mut state.tracker;
        tracker.update().map_err(CallbackError::new)?;
        if tracker.last.is_none() {
            return Ok(()); // no odometry yet: nothing to say
        }
        let mcl = tracker.mcl();
        let estimate = mcl.estimate();
        let odometry = tracker.odometry();
        let carry = relative(&estimate.odometry, &odometry);
        let particles: Vec<f64> = mcl
            .particles()
            .iter()
            .flat_map(|p| {
                let q = p.compose(&carry);
                [q.x, q.y, q.theta]
            })
            .collect();
        let n = particles.len() / 3;
        let covariance: Vec<f64> = estimate.covariance.iter().flatten().copied().collect();
        let stimuli = vec![
            ("pose".into(), pose_value(&estimate.pose.compose(&carry))),
            (
                "covariance".into(),
                Value::Array(FloatArray::matrix(3, 3, covariance).expect("3 x 3").into()),
            ),
            ("confidence".into(), Value::Float(estimate.confidence)),
            (
                "particles".into(),
                Value::Array(
                    FloatArray::matrix(n, 3, particles)
                        .expect("3 columns")
                        .into(),
                ),
            ),
            ("odometry".into(), pose_value(&odometry)),
            (
                "updates".into(),
                Value::Int(mcl.diagnostics().updates as i64),
            ),
        ];
        cx.publish(stimuli);
        Ok(())
    }
}
