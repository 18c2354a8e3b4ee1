//! `dsh sim --robots N`: every robot starts on a free spot near the map's RobotHome (no wall or
//! other robot crosses its body, its laser reads nothing closer than 0.1 m), checked in the
//! world `SimSetup` builds and, for the robot that used to stand in the office's y = 7 m wall,
//! through its own port.
mod common;

use std::time::Duration;

use dsh_pioneer::{PortConfig, SimSetup};
use dsh_proto::p2os::{Command, LrfVia, ServerPacket};
use dsh_sim::{LaserConfig, RobotId, Vec2, World};

fn setup(model: &str, robots: usize) -> SimSetup {
    SimSetup {
        robots,
        model: model.into(),
        port: PortConfig {
            base_port: 0,
            ..PortConfig::default()
        },
        ..SimSetup::default()
    }
}

/// Robot `id`'s outline and the spokes from its centre to the outline's corners are clear of
/// walls and other robots.
fn on_a_free_spot(world: &World, id: RobotId) -> bool {
    let pose = world.robot(id).expect("robot").pose();
    let body = world.body_polygon(id, &pose);
    let centre = Vec2::new(pose.x, pose.y);
    let clear = |from: Vec2, to: Vec2| {
        let d = to - from;
        let length = d.length();
        world
            .cast_ray(from, d * (1.0 / length), length, Some(id))
            .is_none()
    };
    body.iter().enumerate().all(|(k, &corner)| {
        let next = body[(k + 1) % body.len()];
        clear(corner, next) && clear(centre, corner)
    })
}

#[test]
fn every_robot_starts_on_a_free_spot_near_home() {
    for (model, robots) in [("p2dx", 6), ("p3dx", 4), ("p3at", 3)] {
        let world = setup(model, robots).build_world().expect("world");
        let home = world.map().robot_home();
        assert_eq!(world.robot_count(), robots);
        for n in 0..robots {
            let id = RobotId(n);
            assert!(on_a_free_spot(&world, id), "{model} robot {n} is not free");
            let scan = world.laser_scan(id, &LaserConfig::default()).expect("scan");
            let closest = scan.ranges.iter().copied().fold(f64::MAX, f64::min);
            assert!(closest >= 0.1, "{model} robot {n}: laser reads {closest} m");
            let pose = world.robot(id).unwrap().pose();
            let away = (pose.x - home.x).hypot(pose.y - home.y);
            assert!(away <= 2.0, "{model} robot {n} is {away} m from home");
            assert_eq!(pose.theta, home.theta, "same heading as home");
        }
    }
}

#[test]
fn robot_1_of_the_office_sees_no_wall_at_its_feet() {
    let port = dsh_pioneer::serve(&setup("p3dx", 2)).expect("port");
    let world = port.world();
    let mut c = common::opened(port.addresses()[1]);
    c.send(&Command::LrfEnable {
        mode: 2,
        via: LrfVia::Sim { index: None },
    });
    c.send(&Command::SimStat(Some(1)));
    let stat = c.next_simstat().expect("SIMSTAT");
    let pose = world.lock().unwrap().robot(RobotId(1)).unwrap().pose();
    assert!((f64::from(stat.x_mm) - pose.x * 1000.0).abs() <= 1.0);
    assert!((f64::from(stat.y_mm) - pose.y * 1000.0).abs() <= 1.0);
    // The office's north wall is at y = 7 m; the body is 0.4 m wide.
    assert!(pose.y < 7.0 - 0.2, "robot 1 at {pose:?}");
    let mut readings = Vec::new();
    while readings.len() < 181 {
        let laser = c
            .wait_for(Duration::from_secs(2), |p| match p {
                ServerPacket::Laser(l) => Some(l.clone()),
                _ => None,
            })
            .expect("laser packets");
        if laser.first == 0 {
            readings.clear();
        }
        readings.extend(laser.readings.iter().map(|r| r.range_mm));
    }
    let closest = readings.iter().min().copied().unwrap_or(0);
    assert!(closest >= 100, "robot 1's laser reads {closest} mm");
}
