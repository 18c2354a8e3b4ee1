//! Monte Carlo localization tracks a worn Pioneer (2% travel, 5% turn systematic drift)
//! through tours of the built-in office and AMROffice.map (read in place from
//! ../shared/maps), with the laser and with sonar alone: the estimate stays within 0.3 m and
//! 0.1 rad of the true pose while raw odometry ends more than a metre off.

mod common;

use common::tours::*;
use common::*;
use dsh_localize::SensorModel;
use dsh_sim::{SonarMode, World};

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
