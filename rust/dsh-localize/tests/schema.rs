//! The `Localize` schema in a runtime under the virtual clock, beside the stepper and a
//! driver: its stimuli, its `reset` parameter, and the same run for the same seed.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use dsh_core::{
    CallbackResult, ClockKind, Context, Kind, NoHost, Placement, Runtime, Schema, Value,
};
use dsh_localize::Localize;
use dsh_localize::{LocalizeConfig, LocalizeError, SensorModel, Start};
use dsh_schemas::Stepper;
use dsh_sim::SimWorld;
use dsh_sim::geometry::normalize_angle;
use dsh_sim::{Pose, RobotId, RobotModel, World, WorldConfig};

struct Shared(Mutex<World>);

impl SimWorld for Shared {
    fn with_world(&self, f: &mut dyn FnMut(&mut World)) {
        f(&mut self.0.lock().unwrap())
    }
}

/// Drives east along the office corridor to x = 9 m, then turns on the spot (on the true
/// pose).
struct Driver(Arc<Shared>);

impl Schema for Driver {
    fn iteration(&self, _: &Context) -> CallbackResult<()> {
        self.0.with_world(&mut |w| {
            let p = w.robot(RobotId(0)).unwrap().pose();
            let heading = (2.0 * (6.6 - p.y)).atan();
            let (v, turn) = if p.x < 9.0 {
                (0.4, 2.0 * normalize_angle(heading - p.theta))
            } else {
                (0.0, 1.0)
            };
            w.set_velocity(RobotId(0), v, turn.clamp(-0.5, 0.5))
                .unwrap();
        });
        Ok(())
    }
}

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::List(items) => items.iter().map(|i| i.as_f64().unwrap()).collect(),
        Value::Array(a) => a.data.clone(),
        other => panic!("not numbers: {other:?}"),
    }
}

/// Runs `seconds` of a world with the localizer (started with `params`); returns the
/// localizer's stimuli by name and the true pose.
fn run(
    config: LocalizeConfig,
    params: Vec<(String, Value)>,
    seconds: u64,
) -> (Vec<(String, Value)>, Pose) {
    let mut world = World::office(WorldConfig::default());
    world.add_robot_at_home(RobotModel::default()).unwrap();
    let sim = Arc::new(Shared(Mutex::new(world)));
    let rt = Runtime::new(ClockKind::Virtual, 0, Arc::new(NoHost));
    let add = |name: &str, period: u64, schema: Arc<dyn Schema>| {
        rt.add(
            name,
            Kind::Perceptual,
            Duration::from_millis(period),
            schema,
            Placement::default(),
        )
        .unwrap();
    };
    add("stepper", 10, Arc::new(Stepper::new(sim.clone(), 1)));
    add("driver", 50, Arc::new(Driver(sim.clone())));
    let localize = Localize::new(sim.clone(), RobotId(0), config).unwrap();
    add("localize", 100, Arc::new(localize));
    rt.start("stepper", vec![]).unwrap();
    rt.start("driver", vec![]).unwrap();
    rt.start("localize", params).unwrap();
    rt.run(Some(Duration::from_secs(seconds)), &mut || false)
        .unwrap();
    let cx = rt.context("localize").unwrap();
    let stimuli = [
        "pose",
        "covariance",
        "confidence",
        "particles",
        "odometry",
        "updates",
    ]
    .iter()
    .map(|k| {
        (
            k.to_string(),
            cx.stimulus("localize", k).unwrap().expect(k).0,
        )
    })
    .collect();
    rt.stop();
    let truth = sim.0.lock().unwrap().robot(RobotId(0)).unwrap().pose();
    (stimuli, truth)
}

fn get<'a>(stimuli: &'a [(String, Value)], key: &str) -> &'a Value {
    &stimuli.iter().find(|(k, _)| k == key).unwrap().1
}

#[test]
fn the_schema_publishes_the_pose_its_covariance_a_confidence_and_the_particles() {
    let home = World::office(WorldConfig::default()).map().robot_home();
    let config = LocalizeConfig::at(SensorModel::Laser, home, [0.1, 0.1, 0.05]);
    let (s, truth) = run(config, vec![], 25);
    let pose = floats(get(&s, "pose"));
    assert_eq!(pose.len(), 3);
    let err = (pose[0] - truth.x).hypot(pose[1] - truth.y);
    assert!(
        err < 0.1 && normalize_angle(pose[2] - truth.theta).abs() < 0.05,
        "{pose:?} vs {truth:?}"
    );
    let Value::Array(cov) = get(&s, "covariance") else {
        panic!("covariance is an array")
    };
    assert_eq!(cov.shape, [3, 3]);
    assert!(cov.data[0] > 0.0 && cov.data[0] < 0.01 && (cov.data[1] - cov.data[3]).abs() < 1e-12);
    let Value::Float(confidence) = get(&s, "confidence") else {
        panic!("confidence is a float")
    };
    assert!((0.8..=1.0).contains(confidence), "{confidence}");
    let Value::Array(particles) = get(&s, "particles") else {
        panic!("particles are an array")
    };
    assert_eq!(particles.shape[1], 3);
    assert!(
        (100..=300).contains(&particles.shape[0]),
        "{:?}",
        particles.shape
    );
    let odometry = floats(get(&s, "odometry"));
    assert!(
        odometry[0] > 5.0,
        "the odometry pose the estimate goes with: {odometry:?}"
    );
    let Value::Int(updates) = get(&s, "updates") else {
        panic!("updates is an int")
    };
    assert!(*updates > 50, "{updates}");
}

#[test]
fn the_same_seed_gives_the_same_particles_and_another_seed_others() {
    let home = World::office(WorldConfig::default()).map().robot_home();
    let config = |seed| LocalizeConfig {
        seed,
        ..LocalizeConfig::at(SensorModel::Sonar, home, [0.2, 0.2, 0.1])
    };
    let (a, _) = run(config(5), vec![], 8);
    let (b, _) = run(config(5), vec![], 8);
    let (c, _) = run(config(6), vec![], 8);
    assert_eq!(get(&a, "particles"), get(&b, "particles"));
    assert_eq!(get(&a, "pose"), get(&b, "pose"));
    assert_ne!(get(&a, "particles"), get(&c, "particles"));
}

#[test]
fn reset_places_the_particles_afresh_around_the_pose_given() {
    let home = World::office(WorldConfig::default()).map().robot_home();
    let config = LocalizeConfig {
        model: SensorModel::Laser,
        start: Start::Global,
        ..LocalizeConfig::default()
    };
    let reset = Value::List(
        vec![
            Value::Float(home.x),
            Value::Float(home.y),
            Value::Float(home.theta),
        ]
        .into(),
    );
    let spread =
        Value::List(vec![Value::Float(0.05), Value::Float(0.05), Value::Float(0.02)].into());
    let (s, truth) = run(
        config,
        vec![("reset".into(), reset), ("spread".into(), spread)],
        5,
    );
    let pose = floats(get(&s, "pose"));
    assert!(
        (pose[0] - truth.x).hypot(pose[1] - truth.y) < 0.1,
        "{pose:?} vs {truth:?}"
    );
    let bad = Value::Str("nowhere".into());
    let config = LocalizeConfig::default();
    let mut world = World::office(WorldConfig::default());
    world.add_robot_at_home(RobotModel::default()).unwrap();
    let sim = Arc::new(Shared(Mutex::new(world)));
    let rt = Runtime::new(ClockKind::Virtual, 0, Arc::new(NoHost));
    let l = Localize::new(sim, RobotId(0), config).unwrap();
    rt.add(
        "localize",
        Kind::Perceptual,
        Duration::from_millis(100),
        Arc::new(l),
        Placement::default(),
    )
    .unwrap();
    rt.start("localize", vec![("reset".into(), bad)]).unwrap();
    rt.run(Some(Duration::from_secs(1)), &mut || false).unwrap();
    let errors = rt.take_errors();
    assert!(!errors.is_empty(), "a bad reset is reported");
    rt.stop();
}

#[test]
fn a_robot_that_is_not_there_is_an_error_not_a_panic() {
    let sim = Arc::new(Shared(Mutex::new(World::office(WorldConfig::default()))));
    let err = Localize::new(sim, RobotId(3), LocalizeConfig::default()).err();
    assert_eq!(err, Some(LocalizeError::NoRobot(3)));
    let mut world = World::office(WorldConfig::default());
    world.add_robot_at_home(RobotModel::default()).unwrap();
    let sim = Arc::new(Shared(Mutex::new(world)));
    let bad = LocalizeConfig {
        min_particles: 10,
        max_particles: 5,
        ..LocalizeConfig::default()
    };
    assert!(
        Localize::new(sim, RobotId(0), bad)
            .err()
            .is_some_and(|e| matches!(e, LocalizeError::Invalid(m) if m.contains("particles")))
    );
}
