//! Monte Carlo localization on the built-in office and on AMROffice.map (read in place from
//! ../shared/maps), with a worn Pioneer's systematic odometry drift: the estimate must stay
//! near the true pose where raw odometry ends far off.

use std::path::PathBuf;

use dsh_schemas::localize::{LocalizeConfig, SensorModel, Start, Tracker};
use dsh_sim::geometry::normalize_angle;
use dsh_sim::{
    OdometryConfig, OdometryErrorMode, Pose, RobotId, RobotModel, SonarConfig, SonarMode, World,
    WorldConfig, load_map,
};

/// AMROffice.map, or None (the test is skipped) when ../shared/maps is absent; under
/// `CI=true` its absence fails the test instead.
fn amroffice() -> Option<World> {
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
fn extra_seed() -> u64 {
    std::env::var("LOCALIZE_SEED").map_or(0, |s| s.parse().expect("LOCALIZE_SEED is a number"))
}

fn world_config(sonar: SonarMode) -> WorldConfig {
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
struct Drift {
    trans: f64,
    rot: f64,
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

const WORN: Drift = Drift {
    trans: 0.02,
    rot: 0.05,
};

/// Velocity towards `target` on the true pose: turn on the spot when facing away.
fn steer(pose: &Pose, target: (f64, f64)) -> (f64, f64) {
    let (dx, dy) = (target.0 - pose.x, target.1 - pose.y);
    let err = normalize_angle(dy.atan2(dx) - pose.theta);
    let w = (2.0 * err).clamp(-1.0, 1.0);
    if err.abs() > 0.3 {
        (0.0, w)
    } else {
        ((dx.hypot(dy) * 1.5).clamp(0.1, 0.4), w)
    }
}

fn distance(a: &Pose, b: &Pose) -> f64 {
    (a.x - b.x).hypot(a.y - b.y)
}

/// What a run measured.
#[derive(Debug, Default)]
struct Outcome {
    /// Largest error of the estimate by the true pose (m, rad), after the first update.
    worst: (f64, f64),
    /// The estimate's error at the end.
    last: (f64, f64),
    /// Raw odometry's error at the end (from the true start, as if nothing corrected it).
    odometry: f64,
    /// Metres driven.
    driven: f64,
    /// Particles at the end, and the fewest and most seen.
    particles: (usize, usize, usize),
    confidence: f64,
    seconds: f64,
    /// Every tracker step: time, errors (m, rad), confidence, particles.
    trace: Vec<Sample>,
}

#[derive(Clone, Copy, Debug)]
struct Sample {
    t: f64,
    err: (f64, f64),
    confidence: f64,
    particles: usize,
    /// w_fast / w_slow.
    ratio: f64,
}

/// Drives `id` through `waypoints` (on its true pose) with drift, the tracker stepping every
/// 100 ms; `event(world, next waypoint, tracker)` runs before each tracker step.
fn tour(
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

fn tracker_at_home(world: &mut World, model: SensorModel, seed: u64) -> (RobotId, Tracker) {
    let id = world.add_robot_at_home(RobotModel::default()).unwrap();
    let home = world.robot(id).unwrap().pose();
    let config = LocalizeConfig {
        seed: seed + extra_seed(),
        ..LocalizeConfig::at(model, home, [0.1, 0.1, 0.05])
    };
    let tracker = Tracker::new(world, id, config).unwrap();
    (id, tracker)
}

/// Home, east along the corridor, once round the pillar anticlockwise (so the turns add up:
/// 5% of them is what makes odometry drift), then the far office: 26 m.
const OFFICE_TOUR: &[(f64, f64)] = &[
    (4.00, 6.60),
    (15.00, 6.60),
    (15.00, 5.40),
    (17.00, 5.40),
    (17.00, 6.60),
    (15.20, 6.60),
    (15.00, 5.40),
    (17.00, 5.40),
    (18.30, 6.50),
    (18.30, 7.20),
    (18.00, 10.50),
];

/// RobotHome, Outside, room1: 21.7 m with 466 degrees of turns.
const AMROFFICE_TOUR: &[(f64, f64)] = &[
    (-4.38, -0.68),
    (-6.58, 1.42),
    (-6.88, 1.62),
    (-6.98, 1.82),
    (-7.18, 5.12),
    (-6.78, 5.72),
    (-6.08, 6.12),
    (-5.16, 8.73),
    (-6.29, 5.92),
    (-7.18, 5.32),
    (-7.38, 4.42),
    (-7.78, 3.52),
    (-8.97, 2.27),
];

fn no_event(_: &mut World, _: &mut usize, _: &Tracker) {}

fn check(name: &str, o: &Outcome) {
    eprintln!(
        "{name}: worst {:.3} m {:.3} rad, last {:.3} m {:.3} rad, raw odometry {:.2} m off, \
         {:.1} m driven in {:.0} s, particles {:?} (last, fewest, most), confidence {:.2}, \
         lowest w_fast / w_slow {:.2}",
        o.worst.0,
        o.worst.1,
        o.last.0,
        o.last.1,
        o.odometry,
        o.driven,
        o.seconds,
        o.particles,
        o.confidence,
        o.trace.iter().skip(10).map(|s| s.ratio).fold(1.0, f64::min)
    );
    assert!(o.driven > 18.0, "{name}: drove only {:.1} m", o.driven);
    assert!(
        o.odometry > 1.0,
        "{name}: raw odometry only {:.2} m off: the drift is too weak",
        o.odometry
    );
    assert!(
        o.worst.0 < 0.3 && o.worst.1 < 0.1,
        "{name}: the estimate strayed {:?}",
        o.worst
    );
}

#[test]
fn laser_tracks_the_office_tour_with_drift() {
    let mut world = World::office(world_config(SonarMode::Single));
    let (id, mut t) = tracker_at_home(&mut world, SensorModel::Laser, 1);
    let o = tour(&mut world, id, &mut t, OFFICE_TOUR, 300.0, &mut no_event);
    check("office, laser", &o);
}

#[test]
fn sonar_tracks_the_office_tour_with_drift() {
    let mut world = World::office(world_config(SonarMode::Single));
    let (id, mut t) = tracker_at_home(&mut world, SensorModel::Sonar, 1);
    let o = tour(&mut world, id, &mut t, OFFICE_TOUR, 300.0, &mut no_event);
    check("office, sonar", &o);
}

#[test]
fn laser_tracks_the_amroffice_tour_with_drift() {
    let Some(mut world) = amroffice() else { return };
    let (id, mut t) = tracker_at_home(&mut world, SensorModel::Laser, 1);
    let o = tour(&mut world, id, &mut t, AMROFFICE_TOUR, 300.0, &mut no_event);
    check("AMROffice, laser", &o);
}

#[test]
fn sonar_tracks_the_amroffice_tour_with_drift() {
    let Some(mut world) = amroffice() else { return };
    let (id, mut t) = tracker_at_home(&mut world, SensorModel::Sonar, 1);
    let o = tour(&mut world, id, &mut t, AMROFFICE_TOUR, 300.0, &mut no_event);
    check("AMROffice, sonar", &o);
}

/// Teleports the robot once, when `when(pose)` first holds, to `to`, and carries on from
/// waypoint `next`; records the time.
fn kidnap(
    id: RobotId,
    when: impl Fn(&Pose) -> bool + 'static,
    to: Pose,
    next: usize,
    at: &mut Option<f64>,
) -> impl FnMut(&mut World, &mut usize, &Tracker) + '_ {
    move |world, n, _| {
        let pose = world.robot(id).unwrap().pose();
        if at.is_none() && when(&pose) {
            assert!(distance(&pose, &to) > 4.9, "a kidnapping of 5 m");
            world.teleport(id, to).unwrap();
            *n = next;
            *at = Some(world.time());
        }
    }
}

/// After a kidnapping at `at`: how long until the estimate is within 0.3 m and 0.1 rad again
/// and stays there; and the lowest confidence meanwhile.
fn recovery(o: &Outcome, at: f64) -> (Option<f64>, f64) {
    let after: Vec<&Sample> = o.trace.iter().filter(|s| s.t > at).collect();
    let lowest = after.iter().map(|s| s.confidence).fold(1.0, f64::min);
    let last_bad = after.iter().rposition(|s| s.err.0 >= 0.3 || s.err.1 >= 0.1);
    let found = match last_bad {
        None => Some(0.0),
        Some(i) if i + 1 < after.len() => Some(after[i + 1].t - at),
        Some(_) => None,
    };
    (found, lowest)
}

fn check_kidnap(name: &str, o: &Outcome, at: Option<f64>, within: f64) {
    let at = at.expect("the robot was kidnapped");
    let (found, lowest) = recovery(o, at);
    let before = o
        .trace
        .iter()
        .filter(|s| s.t < at)
        .map(|s| s.err.0)
        .fold(0.0, f64::max);
    eprintln!(
        "{name}: kidnapped at {at:.1} s, found again after {found:?} s (of {:.0} s left), \
         lowest confidence meanwhile {lowest:.2}, most particles {}, worst before {before:.3} m",
        o.seconds - at,
        o.particles.2
    );
    assert!(before < 0.3, "{name}: lost before the kidnapping");
    let found = found.unwrap_or_else(|| panic!("{name}: never found again"));
    assert!(found > 0.0, "{name}: the kidnapping went unnoticed?");
    assert!(
        found < within,
        "{name}: found again only after {found:.1} s"
    );
    assert!(
        lowest < 0.5,
        "{name}: the confidence stayed at {lowest:.2} while lost"
    );
    assert!(
        o.confidence > 0.8,
        "{name}: confidence {:.2} at the end",
        o.confidence
    );
}

/// East along the corridor until kidnapped into the room south of it, then out of its door
/// and on as `OFFICE_TOUR`.
fn office_kidnap_tour() -> Vec<(f64, f64)> {
    let mut tour = vec![(4.0, 6.6), (7.0, 6.6), (7.5, 3.5), (7.5, 6.6)];
    tour.extend_from_slice(&OFFICE_TOUR[1..]);
    tour
}

/// From the corridor at x = 5.5 into the middle south room, 5.3 m away.
const OFFICE_KIDNAP: Pose = Pose::new(8.5, 2.0, std::f64::consts::FRAC_PI_2);

#[test]
fn laser_finds_a_robot_kidnapped_in_the_office() {
    let mut world = World::office(world_config(SonarMode::Single));
    let (id, mut t) = tracker_at_home(&mut world, SensorModel::Laser, 1);
    let mut at = None;
    let mut event = kidnap(id, |p| p.x > 5.5, OFFICE_KIDNAP, 2, &mut at);
    let o = tour(
        &mut world,
        id,
        &mut t,
        &office_kidnap_tour(),
        300.0,
        &mut event,
    );
    drop(event);
    check_kidnap("office, laser", &o, at, 30.0);
}

#[test]
fn sonar_finds_a_robot_kidnapped_in_the_office() {
    let mut world = World::office(world_config(SonarMode::Single));
    let (id, mut t) = tracker_at_home(&mut world, SensorModel::Sonar, 1);
    let mut at = None;
    let mut event = kidnap(id, |p| p.x > 5.5, OFFICE_KIDNAP, 2, &mut at);
    let o = tour(
        &mut world,
        id,
        &mut t,
        &office_kidnap_tour(),
        300.0,
        &mut event,
    );
    drop(event);
    check_kidnap("office, sonar", &o, at, 60.0);
}

#[test]
fn laser_finds_a_robot_kidnapped_in_amroffice() {
    let Some(mut world) = amroffice() else { return };
    let (id, mut t) = tracker_at_home(&mut world, SensorModel::Laser, 1);
    let mut at = None;
    // On the way north from (-6.98, 1.82), on to the leg to "Outside".
    let to = Pose::new(-5.66, 7.3, 2.61f64.atan2(0.92));
    let mut event = kidnap(id, |p| p.y > 2.5 && p.x < -6.5, to, 7, &mut at);
    let o = tour(&mut world, id, &mut t, AMROFFICE_TOUR, 300.0, &mut event);
    drop(event);
    check_kidnap("AMROffice, laser", &o, at, 30.0);
}

#[test]
fn sonar_finds_a_robot_kidnapped_in_amroffice() {
    let Some(mut world) = amroffice() else { return };
    let (id, mut t) = tracker_at_home(&mut world, SensorModel::Sonar, 1);
    let mut at = None;
    let to = Pose::new(-5.66, 7.3, 2.61f64.atan2(0.92));
    let mut event = kidnap(id, |p| p.y > 2.5 && p.x < -6.5, to, 7, &mut at);
    let o = tour(&mut world, id, &mut t, AMROFFICE_TOUR, 300.0, &mut event);
    drop(event);
    check_kidnap("AMROffice, sonar", &o, at, 60.0);
}

/// A Pioneer-like sonar: the nearest of 5 rays over a 30-degree cone (MobileSim's "closest"
/// projection), which the model takes from the world.
fn cone_sonar() -> SonarMode {
    SonarMode::Cone {
        rays: 5,
        fov: 30f64.to_radians(),
    }
}

#[test]
fn sonar_cones_track_the_office_tour_with_drift() {
    let mut world = World::office(world_config(cone_sonar()));
    let (id, mut t) = tracker_at_home(&mut world, SensorModel::Sonar, 1);
    let o = tour(&mut world, id, &mut t, OFFICE_TOUR, 300.0, &mut no_event);
    check("office, sonar cones", &o);
}

#[test]
fn sonar_cones_track_the_amroffice_tour_with_drift() {
    let Some(world) = amroffice() else { return };
    let mut world = World::new(world.map().clone(), world_config(cone_sonar()));
    let (id, mut t) = tracker_at_home(&mut world, SensorModel::Sonar, 1);
    let o = tour(&mut world, id, &mut t, AMROFFICE_TOUR, 300.0, &mut no_event);
    check("AMROffice, sonar cones", &o);
}

/// Global localization: 5000 particles over the whole office, shrunk by KLD sampling to
/// the minimum once they agree.
#[test]
fn kld_shrinks_a_global_cloud_once_it_converges() {
    let mut world = World::office(world_config(SonarMode::Single));
    let id = world.add_robot_at_home(RobotModel::default()).unwrap();
    let config = LocalizeConfig {
        model: SensorModel::Laser,
        start: Start::Global,
        ..LocalizeConfig::default()
    };
    let mut t = Tracker::new(&world, id, config).unwrap();
    assert_eq!(t.mcl().particles().len(), 5000);
    let o = tour(&mut world, id, &mut t, OFFICE_TOUR, 300.0, &mut no_event);
    let first = o.trace.first().unwrap();
    let converged = o
        .trace
        .iter()
        .position(|s| s.err.0 < 0.3 && s.err.1 < 0.1)
        .unwrap();
    let settled = &o.trace[converged..];
    let late = &settled[settled.len() / 2..];
    let most_late = late.iter().map(|s| s.particles).max().unwrap();
    eprintln!(
        "global: {} particles at first, converged after {:.1} s, {} particles at most in the \
         second half after that, last error {:.3} m",
        first.particles, o.trace[converged].t, most_late, o.last.0
    );
    assert!(
        first.particles > 1000,
        "{} particles after the first update",
        first.particles
    );
    assert!(o.trace[converged].t < 20.0);
    assert!(
        settled.iter().all(|s| s.err.0 < 0.3 && s.err.1 < 0.1),
        "lost again"
    );
    assert!(most_late <= 300, "{most_late} particles once converged");
    assert_eq!(o.particles.0, 100, "the minimum at the end");
}
