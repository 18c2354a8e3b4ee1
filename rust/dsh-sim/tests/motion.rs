//! Driving, stalls on walls, bumper attribution, odometry, teleport/reset and determinism.

mod common;

use dsh_sim::{Bumpers, Pose, RobotModel, World, WorldConfig, parse_map};

#[test]
fn a_robot_stalls_on_a_wall_without_entering_it() {
    let mut world = World::new(common::wall_at(2.0), common::exact());
    let id = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(1.0, 0.0, 0.0))
        .unwrap();
    world.set_velocity(id, 0.5, 0.0).unwrap();
    world.step_n(600);
    let r = world.robot(id).unwrap();
    // The front face is 0.22 m ahead of the centre: the robot ends up touching the wall.
    assert!(r.pose().x <= 2.0 - 0.22 + 1e-9, "x {}", r.pose().x);
    assert!(r.pose().x > 2.0 - 0.22 - 0.002, "x {}", r.pose().x);
    assert!(r.stall().left && r.stall().right);
    assert_eq!(
        r.bumpers(),
        Bumpers {
            front: 0b01110,
            rear: 0
        },
        "flush front face presses the middle three"
    );
    assert_eq!(r.velocity().0, 0.0);
    // Backing off clears the stall and the bumpers.
    world.set_velocity(id, -0.2, 0.0).unwrap();
    world.step_n(50);
    let r = world.robot(id).unwrap();
    assert!(!r.stall().any() && !r.bumpers().any());
}

fn post_map(y_mm: i64) -> dsh_sim::Map {
    // A 2 cm post at x = 2.0..2.02 m.
    parse_map(&format!(
        "2D-Map\nCairn: Sim.BoxObstacle 0 0 0 \"\" ICON \"\" 2000 {} 2020 {}\n",
        y_mm - 10,
        y_mm + 10
    ))
    .unwrap()
}

#[test]
fn bumper_segments_are_attributed_by_contact_direction() {
    // The post meets the front-left chamfer at about +46 degrees: front segment 0 (+54).
    let run = |y_mm: i64, forward: bool| {
        let mut world = World::new(post_map(y_mm), common::exact());
        let (x, theta) = if forward { (1.0, 0.0) } else { (3.0, 0.0) };
        let id = world
            .add_robot(RobotModel::p2dx_saphira(), Pose::new(x, 0.0, theta))
            .unwrap();
        world
            .set_velocity(id, if forward { 0.4 } else { -0.4 }, 0.0)
            .unwrap();
        world.step_n(400);
        let r = world.robot(id).unwrap();
        (r.bumpers(), r.stall().any())
    };
    assert_eq!(
        run(170, true),
        (
            Bumpers {
                front: 0b00001,
                rear: 0
            },
            true
        )
    );
    assert_eq!(
        run(-170, true),
        (
            Bumpers {
                front: 0b10000,
                rear: 0
            },
            true
        )
    );
    assert_eq!(
        run(0, true),
        (
            Bumpers {
                front: 0b00100,
                rear: 0
            },
            true
        )
    );
    // Backing into the post with the rear-left chamfer: rear segment 4 (+126 degrees).
    assert_eq!(
        run(170, false),
        (
            Bumpers {
                front: 0,
                rear: 0b10000
            },
            true
        )
    );
    assert_eq!(
        run(-170, false),
        (
            Bumpers {
                front: 0,
                rear: 0b00001
            },
            true
        )
    );
}

#[test]
fn robots_block_each_other_and_both_feel_the_bump() {
    let (mut world, a, b) = common::facing_pair(1.0);
    world.set_velocity(a, 0.5, 0.0).unwrap();
    world.step_n(300);
    let (ra, rb) = (world.robot(a).unwrap(), world.robot(b).unwrap());
    assert!(
        ra.pose().x <= 1.0 - 0.44 + 1e-9 && ra.pose().x > 1.0 - 0.44 - 0.002,
        "x {}",
        ra.pose().x
    );
    assert!(ra.stall().any() && !rb.stall().any());
    assert_ne!(ra.bumpers().front, 0);
    assert_ne!(
        rb.bumpers().front,
        0,
        "the standing robot's front bumper is pressed too"
    );
    assert_eq!(rb.pose(), Pose::new(1.0, 0.0, std::f64::consts::PI));
}

#[test]
fn odometry_is_separate_from_the_true_pose_and_settable() {
    let mut world = World::new(common::wall_at(30.0), WorldConfig::default());
    let id = world
        .add_robot(RobotModel::p3dx(), Pose::new(5.0, 2.0, 0.0))
        .unwrap();
    world.set_velocity(id, 0.5, 0.2).unwrap();
    world.step_n(500);
    let r = world.robot(id).unwrap();
    let (p, o) = (r.pose(), r.odometry());
    // Odometry starts at zero in its own frame; the drift is small but not zero.
    let moved = ((p.x - 5.0).powi(2) + (p.y - 2.0).powi(2)).sqrt();
    let believed = (o.x.powi(2) + o.y.powi(2)).sqrt();
    assert!(moved > 1.0);
    assert!((moved - believed).abs() < 0.05 * moved && (moved - believed).abs() > 0.0);
    world
        .robot_mut(id)
        .unwrap()
        .set_odometry(Pose::new(1.0, 2.0, 0.5))
        .unwrap();
    assert_eq!(
        world.robot(id).unwrap().odometry(),
        Pose::new(1.0, 2.0, 0.5)
    );
    assert!(
        world
            .robot_mut(id)
            .unwrap()
            .set_velocity(f64::NAN, 0.0)
            .is_err()
    );
}

#[test]
fn heading_and_distance_targets_are_reached() {
    let mut world = World::new(common::wall_at(30.0), common::exact());
    let id = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    world.robot_mut(id).unwrap().set_heading(1.0).unwrap();
    world.step_n(300);
    assert!((world.robot(id).unwrap().pose().theta - 1.0).abs() < 0.01);
    world.robot_mut(id).unwrap().move_by(1.0).unwrap();
    world.step_n(800);
    let p = world.robot(id).unwrap().pose();
    assert!(
        ((p.x.powi(2) + p.y.powi(2)).sqrt() - 1.0).abs() < 0.01,
        "{p:?}"
    );
}

fn run_office(seed: u64) -> Vec<(Pose, Pose, Vec<f64>)> {
    let mut world = World::office(WorldConfig {
        seed,
        ..Default::default()
    });
    let ids: Vec<_> = (0..3)
        .map(|k| {
            world
                .add_robot(
                    RobotModel::default(),
                    Pose::new(2.0 + 3.0 * k as f64, 6.0, 0.3 * k as f64),
                )
                .unwrap()
        })
        .collect();
    for step in 0..600 {
        for (k, id) in ids.iter().enumerate() {
            let w = if (step / 100 + k) % 2 == 0 { 0.4 } else { -0.3 };
            world.set_velocity(*id, 0.4, w).unwrap();
        }
        world.step();
    }
    world
        .robots()
        .iter()
        .map(|r| (r.pose(), r.odometry(), r.sonar_ranges()))
        .collect()
}

#[test]
fn runs_are_deterministic_for_a_seed_and_reset_replays_them() {
    let a = run_office(11);
    assert_eq!(a, run_office(11));
    let c = run_office(12);
    assert_ne!(
        a.iter().map(|x| x.1).collect::<Vec<_>>(),
        c.iter().map(|x| x.1).collect::<Vec<_>>(),
        "odometry noise depends on the seed"
    );

    let mut world = World::office(WorldConfig::default());
    let id = world.add_robot_at_home(RobotModel::default()).unwrap();
    world.set_velocity(id, 0.3, 0.1).unwrap();
    world.step_n(100);
    let first = (
        world.robot(id).unwrap().pose(),
        world.robot(id).unwrap().sonar_ranges(),
    );
    world.reset();
    assert_eq!(world.time(), 0.0);
    assert_eq!(world.robot(id).unwrap().pose(), world.map().robot_home());
    world.set_velocity(id, 0.3, 0.1).unwrap();
    world.step_n(100);
    assert_eq!(
        (
            world.robot(id).unwrap().pose(),
            world.robot(id).unwrap().sonar_ranges()
        ),
        first
    );
}

#[test]
fn teleport_and_reset_robot() {
    let mut world = World::office(WorldConfig::default());
    let id = world.add_robot_at_home(RobotModel::p3at()).unwrap();
    world.teleport(id, Pose::new(9.5, 6.0, 1.0)).unwrap();
    assert_eq!(world.robot(id).unwrap().pose(), Pose::new(9.5, 6.0, 1.0));
    world.set_velocity(id, 0.3, 0.0).unwrap();
    world.step_n(50);
    world.reset_robot(id).unwrap();
    let r = world.robot(id).unwrap();
    assert_eq!(r.pose(), world.map().robot_home());
    assert_eq!(r.odometry(), Pose::default());
    assert!(
        world
            .teleport(dsh_sim::RobotId(9), Pose::default())
            .is_err()
    );
    assert!(
        world
            .teleport(id, Pose::new(f64::INFINITY, 0.0, 0.0))
            .is_err()
    );
}

#[test]
fn robots_added_at_home_get_free_spots_around_it() {
    let mut world = World::office(WorldConfig::default());
    let ids: Vec<_> = (0..6)
        .map(|_| world.add_robot_at_home(RobotModel::default()).unwrap())
        .collect();
    let home = world.map().robot_home();
    assert_eq!(world.robot(ids[0]).unwrap().pose(), home);
    for (k, a) in ids.iter().enumerate() {
        let pa = world.robot(*a).unwrap().pose();
        assert!(
            (pa.x - home.x).hypot(pa.y - home.y) < 2.0,
            "robot {k} is near home"
        );
        for b in &ids[k + 1..] {
            let pb = world.robot(*b).unwrap().pose();
            let body_a = world.body_polygon(*a, &pa);
            let body_b = world.body_polygon(*b, &pb);
            assert!(
                !dsh_sim::geometry::convex_overlap(&body_a, &body_b),
                "{a:?} and {b:?} overlap"
            );
        }
    }
    // They can all drive off without being stuck in each other.
    for id in &ids {
        world.set_velocity(*id, 0.2, 0.0).unwrap();
    }
    world.step_n(10);
    assert!(
        ids.iter()
            .any(|id| !world.robot(*id).unwrap().stall().any())
    );
}

#[test]
fn random_driving_never_puts_a_robot_into_a_wall_or_another_robot() {
    use dsh_sim::geometry::convex_overlap;
    let mut world = World::office(WorldConfig {
        seed: 8,
        ..Default::default()
    });
    let ids: Vec<_> = (0..25)
        .map(|_| world.add_robot_at_home(RobotModel::default()).unwrap())
        .collect();
    let mut obstacles: Vec<Vec<dsh_sim::Vec2>> =
        world.map().lines.iter().map(|s| vec![s.a, s.b]).collect();
    obstacles.extend(world.map().boxes().iter().map(|q| q.to_vec()));
    let mut rng = dsh_sim::rng::Rng::new(8);
    let mut stalls = 0;
    for step in 0..1500 {
        if step % 50 == 0 {
            for id in &ids {
                world
                    .set_velocity(*id, rng.uniform(-0.3, 0.75), rng.uniform(-1.5, 1.5))
                    .unwrap();
            }
        }
        world.step();
        if step % 10 != 0 {
            continue;
        }
        let bodies: Vec<_> = ids
            .iter()
            .map(|id| world.body_polygon(*id, &world.robot(*id).unwrap().pose()))
            .collect();
        for (k, body) in bodies.iter().enumerate() {
            assert!(
                !obstacles.iter().any(|o| convex_overlap(body, o)),
                "robot {k} in a wall at step {step}"
            );
            assert!(
                !bodies[k + 1..].iter().any(|o| convex_overlap(body, o)),
                "robot {k} in a robot at step {step}"
            );
        }
        stalls += ids
            .iter()
            .filter(|id| world.robot(**id).unwrap().stall().any())
            .count();
    }
    assert!(stalls > 0, "the run should include blocked moves");
}

#[test]
fn odometry_counts_slip_while_blocked_only_when_asked() {
    let odometry_gain = |slip: f64| {
        let mut config = common::exact();
        config.odometry.slip = slip;
        let mut world = World::new(common::wall_at(2.0), config);
        let id = world
            .add_robot(RobotModel::p2dx_saphira(), Pose::new(1.0, 0.0, 0.0))
            .unwrap();
        let robot = world.robot_mut(id).unwrap();
        robot.set_odometry(Pose::new(1.0, 0.0, 0.0)).unwrap();
        robot.set_velocity(0.5, 0.0).unwrap();
        world.step_n(600);
        let r = world.robot(id).unwrap();
        assert!(r.stall().any(), "pushing against the wall");
        r.odometry().x - r.pose().x
    };
    assert!(
        odometry_gain(0.0).abs() < 1e-9,
        "no slip: odometry is the true motion"
    );
    let slipped = odometry_gain(0.5);
    // A stall zeroes the wheels' speed, so each step pushes from rest: millimetres, not metres.
    assert!(
        slipped > 0.002,
        "the wheels slipped against the wall: {slipped} m counted"
    );
}
