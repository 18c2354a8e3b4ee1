//! Contacts on parry2d: time of impact against thin walls and robots at teleport speed, robot
//! bodies and boxes as solids, bumpers on both robots of a collision.

mod common;

use dsh_sim::{MotionLimits, Pose, RobotId, RobotModel, World, WorldConfig, parse_map};

/// An exact world with steps of `dt` seconds over `map`.
fn world_with_step(map: dsh_sim::Map, dt: f64) -> World {
    World::new(
        map,
        WorldConfig {
            dt,
            ..common::exact()
        },
    )
}

/// Lets robot `id` reach 2 m/s from standstill in one step.
fn make_fast(world: &mut World, id: RobotId) {
    world
        .robot_mut(id)
        .unwrap()
        .set_limits(MotionLimits {
            max_trans_vel: 2.0,
            max_rot_vel: 1.0,
            trans_accel: 100.0,
            trans_decel: 100.0,
            rot_accel: 100.0,
            rot_decel: 100.0,
        })
        .unwrap();
}

#[test]
fn a_robot_at_teleport_speed_stops_at_a_one_centimetre_wall() {
    // A 1 cm thick wall at x = 2.00..2.01 m; one step of 1 s at 2 m/s would put the whole body
    // (0.44 m long) past it, so only the path shows the wall.
    let map =
        parse_map("2D-Map\nCairn: Sim.BoxObstacle 0 0 0 \"\" ICON \"\" 2000 -5000 2010 5000\n")
            .unwrap();
    let mut world = world_with_step(map, 1.0);
    let id = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(1.5, 0.0, 0.0))
        .unwrap();
    make_fast(&mut world, id);
    world.set_velocity(id, 2.0, 0.0).unwrap();
    world.step();
    let r = world.robot(id).unwrap();
    let front = r.pose().x + 0.22;
    assert!(
        front <= 2.0 && front > 2.0 - 0.001,
        "front face at {front}: the robot went through"
    );
    assert!(r.stall().any());
    assert_eq!(r.bumpers().front, 0b01110);
    // The same with a wall of no thickness (a map line).
    let mut world = world_with_step(common::wall_at(2.0), 1.0);
    let id = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(1.5, 0.0, 0.0))
        .unwrap();
    make_fast(&mut world, id);
    world.set_velocity(id, 2.0, 0.0).unwrap();
    world.step_n(3);
    assert!(world.robot(id).unwrap().pose().x < 2.0 - 0.22 + 1e-9);
}

#[test]
fn a_robot_at_teleport_speed_stops_at_another_robot_and_both_feel_it() {
    // Two P2-DX facing each other 1 m apart, with 1 s steps.
    let mut world = world_with_step(common::wall_at(30.0), 1.0);
    let a = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    let b = world
        .add_robot(
            RobotModel::p2dx_saphira(),
            Pose::new(1.0, 0.0, std::f64::consts::PI),
        )
        .unwrap();
    make_fast(&mut world, a);
    world.set_velocity(a, 2.0, 0.0).unwrap();
    world.step();
    let (ra, rb) = (world.robot(a).unwrap(), world.robot(b).unwrap());
    // Front faces 0.22 m from each centre: contact at x = 0.56.
    assert!(
        ra.pose().x <= 0.56 && ra.pose().x > 0.56 - 0.001,
        "x {}: the robot went through the other",
        ra.pose().x
    );
    assert!(ra.stall().any() && !rb.stall().any());
    assert_eq!(
        ra.bumpers().front,
        0b01110,
        "face to face: the middle three"
    );
    assert_eq!(
        rb.bumpers().front,
        0b01110,
        "the robot hit feels it in the same step"
    );
    assert_eq!(rb.pose(), Pose::new(1.0, 0.0, std::f64::consts::PI));
}

#[test]
fn boxes_are_solid_to_their_exact_extent() {
    // A 2 m box over the robot home: a robot there meets none of its four sides, but a solid
    // box takes the whole spot, so the robot is put outside it.
    let map = parse_map(
        "2D-Map\nCairn: RobotHome 0 0 0 \"\" ICON \"\"\nCairn: Sim.BoxObstacle 0 0 0 \"\" ICON \"\" -1000 -1000 1000 1000\n",
    )
    .unwrap();
    let mut world = World::new(map, common::exact());
    let id = world.add_robot_at_home(RobotModel::p2dx_saphira()).unwrap();
    let p = world.robot(id).unwrap().pose();
    assert!(
        p.x.abs().max(p.y.abs()) > 1.19,
        "placed in the box at {p:?}"
    );
    // Driving at a box: the front face stops at the box's face, within the contact tolerance.
    let map = parse_map("2D-Map\nCairn: Sim.BoxObstacle 0 0 0 \"\" ICON \"\" 2000 -300 2400 300\n")
        .unwrap();
    let mut world = World::new(map, common::exact());
    let id = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(1.0, 0.0, 0.0))
        .unwrap();
    world.set_velocity(id, 0.5, 0.0).unwrap();
    world.step_n(400);
    let front = world.robot(id).unwrap().pose().x + 0.22;
    assert!(front <= 2.0 && front > 2.0 - 0.001, "front face at {front}");
}
