//! Recovery: a robot kidnapped 5 m mid-tour is found again, and a global cloud converges
//! and shrinks by KLD sampling.

mod common;

use common::tours::*;
use common::*;
use dsh_localize::{LocalizeConfig, SensorModel, Start, Tracker};
use dsh_sim::{Pose, RobotModel, SonarMode, World};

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
    // Converged: within 0.3 m and 0.1 rad from then on.
    let converged = o
        .trace
        .iter()
        .rposition(|s| s.err.0 >= 0.3 || s.err.1 >= 0.1)
        .map_or(0, |i| i + 1);
    assert!(converged < o.trace.len(), "never converged");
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
    assert!(most_late <= 300, "{most_late} particles once converged");
    assert_eq!(o.particles.0, 100, "the minimum at the end");
}
