//! Sonar, laser and camera against hand-computed geometry, and robots sensing each other.

mod common;

use dsh_sim::{
    CameraConfig, HitTarget, LaserConfig, Pose, RobotId, RobotModel, SonarCursor, SonarMode,
    SonarTiming, Vec2, World, WorldConfig,
};

#[test]
fn sonar_ranges_match_hand_computed_geometry() {
    let mut world = World::new(common::wall_at(2.0), common::exact());
    let model = RobotModel::p2dx_saphira();
    let id = world
        .add_robot(model.clone(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    world.step();
    let ranges = world.robot(id).unwrap().sonar_ranges();
    for (k, disc) in model.sonar.iter().enumerate() {
        let (p, th) = (disc.pose.position(), disc.pose.theta);
        // Distance along the disc axis to the plane x = 2, if it lies ahead within 5 m.
        let expected = if th.cos() > 1e-9 {
            ((2.0 - p.x) / th.cos()).min(5.0)
        } else {
            5.0
        };
        assert!(
            (ranges[k] - expected).abs() < 1e-9,
            "disc {k}: {} vs {expected}",
            ranges[k]
        );
    }
    // Disc 3 by hand: (0.21, 0.025) at 10 degrees -> 1.79 / cos(10 deg).
    assert!((ranges[3] - 1.79 / 10_f64.to_radians().cos()).abs() < 1e-9);
    assert_eq!(ranges[0], 5.0, "a disc parallel to the wall sees nothing");
    assert_eq!(ranges[8], 5.0, "rear discs face away");
}

#[test]
fn sonar_clips_to_minimum_range_and_cone_mode_sees_wider() {
    let mut world = World::new(common::wall_at(0.25), common::exact());
    let id = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    world.step();
    assert_eq!(
        world.robot(id).unwrap().sonar_ranges()[3],
        0.1,
        "0.04 m is below the 0.1 m minimum"
    );

    // A wall parallel to disc 0's axis (+y from x = 0.115): one ray misses it, a 30-degree
    // cone catches it.
    let disc0_axis_wall = |mode| {
        let mut config = common::exact();
        config.sonar.mode = mode;
        let mut w = World::new(common::wall_at(0.3), config);
        let id = w
            .add_robot(RobotModel::p2dx_saphira(), Pose::new(0.0, 0.0, 0.0))
            .unwrap();
        w.step();
        w.robot(id).unwrap().sonar_ranges()[0]
    };
    let single = disc0_axis_wall(SonarMode::Single);
    let cone = disc0_axis_wall(SonarMode::Cone {
        rays: 7,
        fov: 30_f64.to_radians(),
    });
    assert_eq!(single, 5.0);
    // The cone's outermost ray (75 degrees) meets x = 0.3 after 0.185 / cos(75 degrees).
    assert!(
        (cone - 0.185 / 75_f64.to_radians().cos()).abs() < 1e-9,
        "cone {cone}"
    );
}

#[test]
fn specular_mode_loses_echoes_from_oblique_walls_only() {
    let ranges = |mode| {
        let mut config = common::exact();
        config.sonar.mode = mode;
        let mut w = World::new(common::wall_at(2.0), config);
        let id = w
            .add_robot(RobotModel::p2dx_saphira(), Pose::new(0.0, 0.0, 0.0))
            .unwrap();
        // Another robot facing disc 7 (at x = 0.115, pointing -y) squarely, 0.65 m away.
        w.add_robot(
            RobotModel::p2dx_saphira(),
            Pose::new(0.115, -1.0, std::f64::consts::FRAC_PI_2),
        )
        .unwrap();
        w.step();
        w.robot(id).unwrap().sonar_ranges()
    };
    let single = ranges(SonarMode::Single);
    let specular = ranges(SonarMode::Specular {
        max_incidence: 40_f64.to_radians(),
    });
    // Discs 3 and 2 meet the wall 10 and 30 degrees off its normal: echoes as in single mode.
    assert_eq!(specular[3], single[3]);
    assert_eq!(specular[2], single[2]);
    // Disc 1 meets it 50 degrees off: lost, while the single ray sees it at 1.845 / cos 50.
    assert!((single[1] - 1.845 / 50_f64.to_radians().cos()).abs() < 1e-9);
    assert_eq!(specular[1], 5.0);
    // Disc 7 meets the other robot's front face squarely: it still echoes.
    assert!((specular[7] - 0.65).abs() < 1e-9, "{}", specular[7]);
}

#[test]
fn firmware_timing_delivers_two_fresh_readings_per_40_ms() {
    let mut config = common::exact();
    config.sonar.timing = SonarTiming::Firmware { cycle: 0.04 };
    let mut world = World::new(common::wall_at(2.0), config);
    let id = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    let mut cursor = SonarCursor::default();
    world.step_n(10); // 0.1 s: firings at 0.04 and 0.08
    let fresh = world.robot(id).unwrap().fresh_sonar(&mut cursor);
    let discs: Vec<usize> = fresh.iter().map(|r| r.disc).collect();
    assert_eq!(discs, vec![0, 1, 8, 9]);
    assert!(
        world.robot(id).unwrap().fresh_sonar(&mut cursor).is_empty(),
        "nothing new without a step"
    );
    world.step_n(4); // 0.14 s: one more firing at 0.12
    let fresh = world.robot(id).unwrap().fresh_sonar(&mut cursor);
    assert_eq!(
        fresh.iter().map(|r| r.disc).collect::<Vec<_>>(),
        vec![2, 10]
    );
    assert!((fresh[0].time - 0.12).abs() < 1e-9);
}

#[test]
fn robots_see_each_other_with_ray_sonar_and_laser() {
    let (mut world, a, b) = common::facing_pair(1.2);
    world.step();
    // B's front face is at x = 1.2 - 0.22.
    let hit = world
        .cast_ray(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), 10.0, Some(a))
        .unwrap();
    assert_eq!(hit.target, HitTarget::Robot(b));
    assert!((hit.distance - 0.98).abs() < 1e-9);
    let laser = world
        .laser_scan(
            a,
            &LaserConfig {
                noise: 0.0,
                ..Default::default()
            },
        )
        .unwrap();
    assert_eq!(laser.ranges.len(), 181);
    assert!(
        (laser.ranges[90] - (0.98 - 0.019)).abs() < 1e-9,
        "centre beam {}",
        laser.ranges[90]
    );
    let sonar = world.robot(a).unwrap().sonar_ranges();
    assert!(
        sonar[3] < 1.0 && sonar[4] < 1.0,
        "front discs see B: {sonar:?}"
    );
    let sonar_b = world.robot(b).unwrap().sonar_ranges();
    assert!(sonar_b[3] < 1.0, "and B sees A");
    // Without B, the same discs see the far wall only.
    world.teleport(b, Pose::new(0.0, 20.0, 0.0)).unwrap();
    world.step();
    assert_eq!(world.robot(a).unwrap().sonar_ranges()[3], 5.0);
}

#[test]
fn laser_sees_a_wall_at_hand_computed_ranges() {
    let mut world = World::new(common::wall_at(3.0), common::exact());
    let id = world
        .add_robot(RobotModel::p3dx(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    let scan = world
        .laser_scan(
            id,
            &LaserConfig {
                noise: 0.0,
                ..Default::default()
            },
        )
        .unwrap();
    for (k, r) in scan.ranges.iter().enumerate() {
        let a = scan.start_angle + scan.step_angle * k as f64;
        // The wall spans y = -10..10 m.
        let t = (3.0 - 0.018) / a.cos();
        let expected = if a.cos() > 1e-9 && (t * a.sin()).abs() <= 10.0 {
            t.min(32.767)
        } else {
            32.767
        };
        assert!((r - expected).abs() < 1e-6, "beam {k}: {r} vs {expected}");
    }
    assert!(
        world
            .laser_scan(RobotId(5), &LaserConfig::default())
            .is_err()
    );
}

#[test]
fn camera_has_the_right_shape_and_a_wall_changes_the_pixels() {
    let config = CameraConfig::default();
    let mut near = World::new(common::wall_at(1.0), WorldConfig::default());
    let id = near
        .add_robot(RobotModel::default(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    let with_wall = near.camera_image(id, &config).unwrap();
    assert_eq!(
        (with_wall.height, with_wall.width, with_wall.data.len()),
        (240, 320, 240 * 320 * 3)
    );

    let mut empty = World::new(common::wall_at(-50.0), WorldConfig::default());
    let id2 = empty
        .add_robot(RobotModel::default(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    let open = empty.camera_image(id2, &config).unwrap();
    let differing = with_wall
        .data
        .chunks(3)
        .zip(open.data.chunks(3))
        .filter(|(a, b)| a != b)
        .count();
    assert!(differing > 320 * 100, "only {differing} pixels changed");
    // The centre column at the horizon shows the wall, not the background.
    assert_ne!(with_wall.pixel(120, 160), open.pixel(120, 160));

    // A robot in front paints its (red) span below the horizon (it is lower than the camera);
    // panning away removes it.
    empty
        .add_robot(RobotModel::default(), Pose::new(1.5, 0.0, 0.0))
        .unwrap();
    let robot_view = empty.camera_image(id2, &config).unwrap();
    let px = robot_view.pixel(200, 160).unwrap();
    assert!(
        px[0] > 2 * px[1] && px[0] > 2 * px[2],
        "expected red, got {px:?}"
    );
    assert_eq!(
        robot_view.pixel(100, 160),
        open.pixel(100, 160),
        "nothing above the horizon"
    );
    let panned = empty
        .camera_image(id2, &CameraConfig { pan: 1.2, ..config })
        .unwrap();
    assert_eq!(panned.pixel(200, 160), open.pixel(200, 160));
    assert!(
        empty
            .camera_image(id2, &CameraConfig { width: 0, ..config })
            .is_err()
    );
}

#[test]
fn camera_draws_a_box_in_front_of_a_wall_and_the_wall_above_it() {
    let map = dsh_sim::parse_map(
        "2D-Map\nCairn: Sim.BoxObstacle 0 0 0 \"\" ICON \"\" 1500 -1000 1800 1000\nLINES\n3000 -5000 3000 5000\n",
    )
    .unwrap();
    let mut world = World::new(map, WorldConfig::default());
    let id = world
        .add_robot(RobotModel::default(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    let img = world.camera_image(id, &CameraConfig::default()).unwrap();
    let green = |p: [u8; 3]| p[1] > p[0] + 40 && p[1] > p[2] + 40;
    // The 0.75 m box is 1.31 m from the camera: its top edge is at row 120 - 359 * 0.35 / 1.31.
    let box_px = img.pixel(100, 160).unwrap();
    assert!(green(box_px), "box expected at row 100, got {box_px:?}");
    // Above it the 2.5 m wall behind still shows.
    let wall_px = img.pixel(10, 160).unwrap();
    assert!(!green(wall_px), "wall expected at row 10, got {wall_px:?}");
    let mut open = World::new(dsh_sim::Map::default(), WorldConfig::default());
    let id2 = open
        .add_robot(RobotModel::default(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    let ceiling = open
        .camera_image(id2, &CameraConfig::default())
        .unwrap()
        .pixel(10, 160);
    assert_ne!(
        ceiling,
        Some(wall_px),
        "row 10 shows the wall, not the ceiling"
    );
}

#[test]
fn a_box_dropped_into_the_world_is_sensed_and_met() {
    let mut world = World::new(common::wall_at(4.0), common::exact());
    let id = world
        .add_robot(RobotModel::p2dx_saphira(), Pose::new(0.0, 0.0, 0.0))
        .unwrap();
    world.step();
    let front = |w: &World| w.robot(id).unwrap().sonar_ranges()[3];
    let before = front(&world);
    assert!(before > 3.0, "the wall at 4 m: {before}");
    let segments = world.segment_count();
    world.add_box(1.0, -0.5, 1.5, 0.5).unwrap();
    assert_eq!(world.segment_count(), segments + 4);
    world.step_n(10);
    let after = front(&world);
    assert!(after < 1.0, "the box at 1 m: {after}");
    assert!(world.add_box(f64::NAN, 0.0, 1.0, 1.0).is_err());
    assert!(
        world.add_box(2.0, 0.0, 2.0, 1.0).is_err(),
        "a box of no width"
    );
    // Driving on, the robot stops at the box, in contact.
    world.set_velocity(id, 0.5, 0.0).unwrap();
    world.step_n(400);
    let r = world.robot(id).unwrap();
    assert!(r.pose().x < 1.0 && r.bumpers().front != 0);
}
