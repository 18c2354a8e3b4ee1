//! Helpers shared by the integration tests: small hand-made maps and noise-free configs.
#![allow(dead_code)]

use dsh_sim::{
    Map, OdometryConfig, OdometryErrorMode, Pose, RobotId, RobotModel, SonarConfig, SonarTiming,
    World, WorldConfig, parse_map,
};

/// A map with one long wall along x = `x` metres (from y = -10 to 10).
pub fn wall_at(x: f64) -> Map {
    let mm = (x * 1000.0) as i64;
    parse_map(&format!("2D-Map\nLINES\n{mm} -10000 {mm} 10000\n")).unwrap()
}

/// A config with no sonar/laser noise, no odometry error and every disc firing each step.
pub fn exact() -> WorldConfig {
    WorldConfig {
        sonar: SonarConfig {
            noise: 0.0,
            timing: SonarTiming::EveryStep,
            ..Default::default()
        },
        odometry: OdometryConfig {
            mode: OdometryErrorMode::None,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// An exact world (a far wall at x = 30 m) with two P2-DX facing each other on the x axis:
/// the first at the origin looking +x, the second `gap` metres away looking back.
pub fn facing_pair(gap: f64) -> (World, RobotId, RobotId) {
    let mut world = World::new(wall_at(30.0), exact());
    let a = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    let b = world
        .add_robot(
            RobotModel::p2dx_saphira(),
            Pose::new(gap, 0.0, std::f64::consts::PI),
        )
        .unwrap();
    (world, a, b)
}
