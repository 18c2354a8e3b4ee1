//! What the localization tests share: worlds with a worn Pioneer's systematic odometry
//! drift, a waypoint driver on the true pose, the tours, and what a run measured.
#![allow(dead_code)]

pub mod tours;

use std::path::PathBuf;

use dsh_localize::{LocalizeConfig, SensorModel, Tracker};
use dsh_sim::geometry::normalize_angle;
use dsh_sim::{
    OdometryConfig, OdometryErrorMode, Pose, RobotId, RobotModel, SonarConfig, SonarMode, World,
    WorldConfig, load_map,
};

/// AMROffice.map, or None (the test is skipped) when ../shared/maps is absent; under
/// `CI=true` its absence fails the test instead.
pub fn amroffice() -> Option<World> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/maps/AMROffice.map");
    if !path.exists() {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "{} is absent: CI must read the shared maps",
            path.display()
        );
        eprintln!("skipping: {} is absent", path.display());
        return None;
    }
    let map = load_map(&path).expect("AMROffice.map loads");
    Some(World::new(map, world_config(SonarMode::Single)))
}

/// `LOCALIZE_SEED` (0 when unset) is added to the world's and the filter's seeds, to try the
/// tests over other noise; `LOCALIZE_TRACE=k` prints the filter's figures every k steps.
pub fn extra_seed() -> u64 {
    std::env::var("LOCALIZE_SEED").map_or(0, |s| s.parse().expect("LOCALIZE_SEED is a number"))
}

pub fn world_config(sonar: SonarMode) -> WorldConfig {
    WorldConfig {
        seed: 3 + extra_seed(),
        // The drift is put in by `Drift`, exactly.
        odometry: OdometryConfig {
            mode: OdometryErrorMode::None,
            ..OdometryConfig::default()
        },
        sonar: SonarConfig {
            mode: sonar,
            ..SonarConfig::default()
        },
        ..WorldConfig::default()
    }
}

/// A worn Pioneer: every step's odometry travel is `1 + trans` times the true one and every
/// turn `1 + rot` times, always the same way (a systematic error, not noise).
pub struct Drift {
    pub trans: f64,
    pub rot: f64,
}

impl Drift {
    /// Steps the world once and rewrites the robot's odometry with the drifted step.
    fn step(&self, world: &mut World, id: RobotId) {
        let before = world.robot(id).unwrap().odometry();
        world.step();
        let after = world.robot(id).unwrap().odometry();
        let dth = normalize_angle(after.theta - before.theta);
        let mid = before.theta + dth / 2.0;
        let (dx, dy) = (after.x - before.x, after.y - before.y);
        let ds = dx * mid.cos() + dy * mid.sin();
        let (ds, dth) = (ds * (1.0 + self.trans), dth * (1.0 + self.rot));
        let mid = before.theta + dth / 2.0;
        let drifted = Pose::new(
            before.x + ds * mid.cos(),
            before.y + ds * mid.sin(),
            normalize_angle(before.theta + dth),
        );
        world.robot_mut(id).unwrap().set_odometry(drifted).unwrap();
    }
}

pub const WORN: Drift = Drift {
    trans: 0.02,
    rot: 0.05,
};

/// Velocity towards `target` on the true pose: turn on the spot when facing away.
pub fn steer(pose: &Pose, target: (f64, f64)) -> (f64, f64) {
    let (dx, dy) = (target.0 - pose.x, target.1 - pose.y);
    let err = normalize_angle(dy.atan2(dx) - pose.theta);
    let w = (2.0 * err).clamp(-1.0, 1.0);
    if err.abs() > 0.3 {
        (0.0, w)
    } else {
        ((dx.hypot(dy) * 1.5).clamp(0.1, 0.4), w)
    }
}

pub fn distance(a: &Pose, b: &Pose) -> f64 {
    (a.x - b.x).hypot(a.y - b.y)
}

/// What a run measured.
#[derive(Debug, Default)]
pub struct Outcome {
    /// Largest error of the estimate by the true pose (m, rad), after the first update.
    pub worst: (f64, f64),
    /// The estimate's error at the end.
    pub last: (f64, f64),
    /// Raw odometry's error at the end (from the true start, as if nothing corrected it).
    pub odometry: f64,
    /// Metres driven.
    pub driven: f64,
    /// Particles at the end, and the fewest and most seen.
    pub particles: (usize, usize, usize),
    pub confidence: f64,
    pub seconds: f64,
    /// Every tracker step: time, errors (m, rad), confidence, particles.
    pub trace: Vec<Sample>,
}

#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub t: f64,
    pub err: (f64, f64),
    pub confidence: f64,
    pub particles: usize,
    /// w_fast / w_slow.
    pub ratio: f64,
}

/// Drives `id` through `waypoints` (on its true pose) with drift, the tracker stepping every
/// 100 ms; `event(world, next waypoint, tracker)` runs before each tracker step.
pub fn tour(
    world: &mut World,
    id: RobotId,
    tracker: &mut Tracker,
    waypoints: &[(f64, f64)],
    limit: f64,
    event: &mut dyn FnMut(&mut World, &mut usize, &Tracker),
) -> Outcome {
    let start = world.robot(id).unwrap().pose();
    let mut out = Outcome {
        particles: (0, usize::MAX, 0),
        ..Outcome::default()
    };
    let mut next = 0;
    let mut last_true = start;
    let steps_per_iteration = (0.1 / world.dt()).round() as u64;
    let mut step = 0u64;
    while next < waypoints.len() && world.time() < limit {
        if step.is_multiple_of(steps_per_iteration) {
            event(world, &mut next, tracker);
            last_true = world.robot(id).unwrap().pose();
            tracker.step(world).unwrap();
            let truth = world.robot(id).unwrap().pose();
            let est = tracker.pose();
            let err = (
                distance(&est, &truth),
                normalize_angle(est.theta - truth.theta).abs(),
            );
            out.worst = (out.worst.0.max(err.0), out.worst.1.max(err.1));
            out.last = err;
            let n = tracker.mcl().particles().len();
            out.particles = (n, out.particles.1.min(n), out.particles.2.max(n));
            out.confidence = tracker.mcl().estimate().confidence;
            out.trace.push(Sample {
                t: world.time(),
                err,
                confidence: out.confidence,
                particles: n,
                ratio: {
                    let d = tracker.mcl().diagnostics();
                    if d.w_slow > 0.0 {
                        d.w_fast / d.w_slow
                    } else {
                        1.0
                    }
                },
            });
            if std::env::var("LOCALIZE_TRACE").is_ok()
                && step.is_multiple_of(
                    steps_per_iteration
                        * std::env::var("LOCALIZE_TRACE")
                            .unwrap()
                            .parse::<u64>()
                            .unwrap_or(10),
                )
            {
                let d = tracker.mcl().diagnostics();
                eprintln!(
                    "t {:5.1} true ({:6.2} {:6.2} {:5.2}) err {:.3} {:.3} n {:4} conf {:.2} fit {:.3} slow {:.3} fast {:.3} inj {} beams {}",
                    world.time(),
                    truth.x,
                    truth.y,
                    truth.theta,
                    err.0,
                    err.1,
                    n,
                    out.confidence,
                    d.fit,
                    d.w_slow,
                    d.w_fast,
                    d.injected,
                    d.beams
                );
            }
        }
        let pose = world.robot(id).unwrap().pose();
        if distance(&pose, &Pose::new(waypoints[next].0, waypoints[next].1, 0.0)) < 0.15 {
            next += 1;
            continue;
        }
        let (v, w) = steer(&pose, waypoints[next]);
        world.set_velocity(id, v, w).unwrap();
        WORN.step(world, id);
        let now = world.robot(id).unwrap().pose();
        if distance(&now, &last_true) < 0.5 {
            out.driven += distance(&now, &last_true);
        }
        last_true = now;
        step += 1;
    }
    let truth = world.robot(id).unwrap().pose();
    let raw = start.compose(&world.robot(id).unwrap().odometry());
    out.odometry = distance(&raw, &truth);
    out.seconds = world.time();
    out
}

pub fn tracker_at_home(world: &mut World, model: SensorModel, seed: u64) -> (RobotId, Tracker) {
    let id = world.add_robot_at_home(RobotModel::default()).unwrap();
    let home = world.robot(id).unwrap().pose();
    let config = LocalizeConfig {
        seed: seed + extra_seed(),
        ..LocalizeConfig::at(model, home, [0.1, 0.1, 0.05])
    };
    let tracker = Tracker::new(world, id, config).unwrap();
    (id, tracker)
}

/// A Pioneer-like sonar: the nearest of 5 rays over a 30-degree cone (MobileSim's "closest"
/// projection), which the model takes from the world.
pub fn cone_sonar() -> SonarMode {
    SonarMode::Cone {
        rays: 5,
        fov: 30f64.to_radians(),
    }
}
