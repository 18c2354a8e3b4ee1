//! Balls: seen by the camera in their colour, where geometry puts them and hidden by what is
//! nearer; heard by sonar and laser; solid to the robots; rolling their path, waiting for a
//! robot in the way.

mod common;

use dsh_sim::{
    BallSpec, CameraConfig, HitTarget, LaserConfig, Pose, RobotModel, Vec2, World, parse_map,
};

const RED: [u8; 3] = [230, 40, 30];

fn ball(radius: f64, colour: [u8; 3]) -> BallSpec {
    BallSpec {
        radius,
        colour,
        ..BallSpec::default()
    }
}

/// The columns (first, last) of the pixels whose colour has the hue of `colour` (the camera
/// only scales a ball's colour), anywhere in the image.
fn columns_of(image: &dsh_sim::Image, colour: [u8; 3]) -> Option<(usize, usize)> {
    let same_hue = |p: [u8; 3]| {
        let (a, b) = (f64::from(p[0]), f64::from(p[1]));
        let k = f64::from(colour[1]) / f64::from(colour[0]);
        p[0] > 20 && (b - a * k).abs() <= 3.0 && p[2] < p[0] / 2
    };
    let cols: Vec<usize> = (0..image.width)
        .filter(|&c| (0..image.height).any(|r| same_hue(image.pixel(r, c).unwrap())))
        .collect();
    Some((*cols.first()?, *cols.last()?))
}

#[test]
fn the_camera_draws_a_ball_where_geometry_puts_it_and_sized_by_distance() {
    let config = CameraConfig::default();
    let f = 160.0 / (config.hfov / 2.0).tan();
    for (d, bearing) in [(1.0, 0.0), (2.0, 0.2), (3.0, -0.3)] {
        let mut world = World::new(common::wall_at(10.0), common::exact());
        let id = world
            .add_robot(RobotModel::p2dx_saphira(), Pose::new(0.0, 0.0, 0.0))
            .unwrap();
        // The camera sits 0.19 m ahead of the centre; place the ball from there.
        let at = Vec2::new(0.19, 0.0) + Vec2::from_angle(bearing) * d;
        world.add_ball(at, ball(0.1, RED)).unwrap();
        let image = world.camera_image(id, &config).unwrap();
        let (first, last) = columns_of(&image, RED).expect("the ball is in view");
        let centre = (first + last + 1) as f64 / 2.0;
        let expected = 160.0 - f * bearing.tan();
        assert!(
            (centre - expected).abs() < 2.0,
            "{d} m: {centre} vs {expected}"
        );
        let width = (last + 1 - first) as f64;
        let expected = 2.0 * f * 0.1 / (d * d - 0.01_f64).sqrt() / bearing.cos();
        assert!(
            (width - expected).abs() < 0.15 * expected + 2.0,
            "{width} vs {expected}"
        );
    }
}

#[test]
fn a_ball_behind_a_wall_is_not_drawn_and_the_nearer_of_two_hides_the_farther() {
    let mut world = World::new(common::wall_at(2.0), common::exact());
    let id = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    world.add_ball(Vec2::new(3.0, 0.0), ball(0.1, RED)).unwrap();
    let image = world.camera_image(id, &CameraConfig::default()).unwrap();
    assert_eq!(columns_of(&image, RED), None);

    let blue = [30, 60, 220];
    world
        .add_ball(Vec2::new(1.5, 0.0), ball(0.2, blue))
        .unwrap();
    world
        .add_ball(Vec2::new(1.2, 0.0), ball(0.1, [40, 200, 40]))
        .unwrap();
    let image = world.camera_image(id, &CameraConfig::default()).unwrap();
    // The green ball's centre (row 226 by geometry) shows green, not the blue behind it; the
    // blue one's (row 175) is above the green one's outline.
    let [r, g, b] = image.pixel(226, 160).unwrap().map(u16::from);
    assert!(g > 2 * r && g > 2 * b, "{:?}", (r, g, b));
    let [r, g, b] = image.pixel(175, 160).unwrap().map(u16::from);
    assert!(b > 2 * r && b > 2 * g, "{:?}", (r, g, b));
}

#[test]
fn sonar_laser_and_rays_hear_a_ball_as_the_round_obstacle_it_is() {
    let mut world = World::new(common::wall_at(10.0), common::exact());
    let id = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    let b = world.add_ball(Vec2::new(1.0, 0.0), ball(0.2, RED)).unwrap();
    let hit = world
        .cast_ray(Vec2::default(), Vec2::new(1.0, 0.0), 5.0, Some(id))
        .unwrap();
    assert_eq!(hit.target, HitTarget::Ball(b));
    assert!((hit.distance - 0.8).abs() < 1e-9);
    let miss = world.cast_ray(Vec2::new(0.0, 0.25), Vec2::new(1.0, 0.0), 20.0, Some(id));
    assert!(matches!(miss.map(|h| h.target), Some(HitTarget::Wall(_))));

    let laser = LaserConfig {
        noise: 0.0,
        ..LaserConfig::default()
    };
    let scan = world.laser_scan(id, &laser).unwrap();
    let mount = RobotModel::p2dx_saphira().laser_pose.x;
    assert!(
        (scan.ranges[90] - (0.8 - mount)).abs() < 1e-9,
        "{}",
        scan.ranges[90]
    );
    assert!(
        scan.ranges[120] > 9.0,
        "30 degrees off, the ray passes the ball"
    );

    world.step();
    let sonar = world.robot(id).unwrap().sonar_ranges();
    // Discs 3 and 4 (10 degrees either side of ahead) pass within 0.2 m of the ball's centre;
    // the wall is out of the sonar's 5 m.
    assert!(sonar[3] < 1.0 && sonar[4] < 1.0, "{sonar:?}");
    assert_eq!(sonar[2], 5.0, "{sonar:?}");
}

#[test]
fn a_robot_driving_at_a_ball_stops_at_it_and_its_bumpers_say_so() {
    let mut world = World::new(common::wall_at(10.0), common::exact());
    let id = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    world.add_ball(Vec2::new(1.0, 0.0), ball(0.1, RED)).unwrap();
    world.set_velocity(id, 0.5, 0.0).unwrap();
    world.step_n(400);
    let r = world.robot(id).unwrap();
    let front = RobotModel::p2dx_saphira()
        .body
        .iter()
        .map(|p| p.x)
        .fold(f64::MIN, f64::max);
    assert!(r.pose().x + front < 0.9 + 1e-3, "{:?}", r.pose());
    assert!(r.pose().x + front > 0.88, "{:?}", r.pose());
    assert!(r.bumpers().any());
}

#[test]
fn a_ball_rolls_round_its_path_waits_for_a_robot_in_its_way_and_resets() {
    let map = parse_map("2D-Map\nLINES\n10000 -10000 10000 10000\n").unwrap();
    let mut world = World::new(map, common::exact());
    let spec = BallSpec {
        path: vec![Vec2::new(2.0, 0.0), Vec2::new(0.0, 0.0)],
        speed: 1.0,
        ..ball(0.1, RED)
    };
    let b = world.add_ball(Vec2::default(), spec).unwrap();
    world.step_n(150); // 1.5 m: to (2, 0) and half a metre back
    let at = world.balls()[b.0].centre();
    assert!((at - Vec2::new(1.5, 0.0)).length() < 1e-9, "{at:?}");
    // A robot standing across its way back: the ball stops short of its body.
    let id = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(0.6, 0.0, 0.0))
        .unwrap();
    world.step_n(200);
    let at = world.balls()[b.0].centre();
    let front = RobotModel::p2dx_saphira()
        .body
        .iter()
        .map(|p| p.x)
        .fold(f64::MIN, f64::max);
    assert!(at.x > 0.6 + front + 0.1, "the ball waits in front: {at:?}");
    assert!(at.x < 0.6 + front + 0.2, "and close to the robot: {at:?}");
    assert!(!world.robot(id).unwrap().bumpers().any());
    world.reset();
    assert_eq!(world.balls()[b.0].centre(), Vec2::default());
}

#[test]
fn a_coloured_box_is_drawn_in_its_colour_and_the_others_keep_theirs() {
    let mut world = World::new(common::wall_at(10.0), common::exact());
    let id = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    world.add_box(2.0, 0.6, 2.4, 1.0).unwrap();
    world
        .add_coloured_box(2.0, -0.2, 2.4, 0.2, [240, 200, 20])
        .unwrap();
    let image = world.camera_image(id, &CameraConfig::default()).unwrap();
    // Straight ahead, below the horizon: the yellow box's face, shaded but yellow.
    let [r, g, b] = image.pixel(140, 160).unwrap().map(u16::from);
    assert!(r > 3 * b && g > 3 * b && r > g, "{:?}", (r, g, b));
    assert_eq!(
        columns_of(&image, [240, 200, 20]).map(|(a, _)| a > 100),
        Some(true)
    );
    // The first box, to the left, keeps the default green.
    let [r, g, b] = image.pixel(140, 20).unwrap().map(u16::from);
    assert!(g > 2 * r && g > 2 * b, "{:?}", (r, g, b));
}
