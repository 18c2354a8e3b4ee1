//! The real ARIA maps in `/work/shared/maps` (read in place, never copied) and the built-in office.

use std::path::PathBuf;

use dsh_sim::{RobotModel, World, WorldConfig, default_world, load_map};

/// The shared maps, or None (the test is skipped) when they are absent; under `CI=true` their
/// absence fails the test instead, so that CI never passes without having read them.
fn shared_maps() -> Option<Vec<PathBuf>> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/maps");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "{} is absent: CI must read the shared maps",
            dir.display()
        );
        eprintln!("skipping: ../shared/maps is absent");
        return None;
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "map"))
        .collect();
    files.sort();
    Some(files)
}

#[test]
fn every_shared_map_loads_and_runs() {
    let Some(files) = shared_maps() else {
        return;
    };
    assert!(!files.is_empty());
    for path in files {
        let map = load_map(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(!map.lines.is_empty(), "{} has no lines", path.display());
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
            .to_string();
        match name.as_str() {
            "columbia.map" => {
                assert_eq!((map.lines.len(), map.points.len()), (470, 63311));
                assert!(
                    map.goals()
                        .iter()
                        .any(|g| g.name == "Lobby door" && g.has_heading)
                );
            }
            "AMROffice.map" => {
                assert_eq!(map.lines.len(), 243);
                assert_eq!(map.boxes().len(), 5);
            }
            "triangle.map" => assert_eq!(map.lines.len(), 9),
            _ => {}
        }
        let mut world = World::new(
            map,
            WorldConfig {
                include_points: true,
                ..Default::default()
            },
        );
        let id = world.add_robot_at_home(RobotModel::default()).unwrap();
        world.set_velocity(id, 0.3, 0.2).unwrap();
        world.step_n(20);
        let ranges = world.robot(id).unwrap().sonar_ranges();
        assert!(
            ranges.iter().all(|r| (0.1..=5.0).contains(r)),
            "{name}: {ranges:?}"
        );
    }
}

#[test]
fn grid_casts_agree_with_brute_force_on_the_shared_maps() {
    let Some(files) = shared_maps() else {
        return;
    };
    for path in files {
        let map = load_map(&path).unwrap();
        let b = map.bounds();
        let mut world = World::new(
            map,
            WorldConfig {
                include_points: true,
                ..Default::default()
            },
        );
        let mut rng = dsh_sim::rng::Rng::new(4);
        // Few rays: the brute-force side walks up to 127,000 segments per ray in a debug build.
        for _ in 0..300 {
            let o =
                dsh_sim::Vec2::new(rng.uniform(b.min.x, b.max.x), rng.uniform(b.min.y, b.max.y));
            let d = dsh_sim::Vec2::from_angle(rng.uniform(-3.2, 3.2));
            let fast = world.cast_ray(o, d, 8.0, None);
            world.set_brute_force(true);
            let slow = world.cast_ray(o, d, 8.0, None);
            world.set_brute_force(false);
            assert_eq!(
                fast.map(|h| h.distance),
                slow.map(|h| h.distance),
                "{} from {o:?}",
                path.display()
            );
        }
    }
}

#[test]
fn the_office_has_home_goals_and_a_goal_behind_walls() {
    let map = default_world::office();
    let home = map.robot_home();
    let names: Vec<String> = map.goals().into_iter().map(|g| g.name).collect();
    for n in ["Kitchen", "Lab bench", "Far office", "Printer"] {
        assert!(names.iter().any(|x| x == n), "missing {n}");
    }
    let mut world = World::office(WorldConfig::default());
    world.add_robot_at_home(RobotModel::default()).unwrap();
    let lab = map.goal("Lab bench").unwrap().pose.position();
    let to_lab = lab - home.position();
    let dir = to_lab * (1.0 / to_lab.length());
    let hit = world.cast_ray(
        home.position(),
        dir,
        to_lab.length(),
        Some(dsh_sim::RobotId(0)),
    );
    assert!(
        hit.is_some(),
        "the straight line home -> Lab bench is blocked"
    );
    assert!(map.boxes().len() >= 4);
}

#[test]
fn extreme_maps_build_bounded_grids_and_never_panic() {
    // Thousands of long diagonal walls over a 2000 km square: the grid must coarsen itself
    // instead of listing millions of cells per wall.
    let mut text = String::from("2D-Map\nLINES\n");
    for k in 0..3000 {
        let o = k as f64 * 300.0;
        text.push_str(&format!(
            "{} -1000000000 {} 1000000000\n",
            -1e9 + o,
            1e9 - o
        ));
    }
    text.push_str("0 0 0 0\n");
    let map = dsh_sim::parse_map(&text).unwrap();
    let mut world = World::new(map, WorldConfig::default());
    let id = world
        .add_robot(RobotModel::default(), dsh_sim::Pose::new(0.0, 0.0, 0.3))
        .unwrap();
    world.set_velocity(id, 0.5, 0.5).unwrap();
    world.step_n(20);
    let far = dsh_sim::Pose::new(1e12, -1e12, 0.0);
    world.teleport(id, far).unwrap();
    world.step_n(5);
    assert_eq!(world.robot(id).unwrap().sonar_ranges().len(), 16);
    let img = world
        .camera_image(id, &dsh_sim::CameraConfig::default())
        .unwrap();
    assert_eq!(img.data.len(), 240 * 320 * 3);
    assert!(
        world
            .laser_scan(id, &dsh_sim::LaserConfig::default())
            .is_ok()
    );
}

/// The laser's fan of rays (segment by segment, `fan`) gives exactly what casting its rays one
/// by one does, walls and robots, on the built-in office and on every shared map (those over
/// the fan's size take the grid: the same answer), and so does a scan wider than a half turn
/// (cast ray by ray); a shot taken of the world and cast after it has moved on gives the scan
/// of when it was taken.
#[test]
fn laser_scans_equal_ray_by_ray_casts() {
    let mut maps = vec![("office".to_string(), default_world::office())];
    for path in shared_maps().unwrap_or_default() {
        maps.push((path.display().to_string(), load_map(&path).unwrap()));
    }
    let exact = dsh_sim::LaserConfig {
        noise: 0.0,
        ..Default::default()
    };
    let wide = dsh_sim::LaserConfig {
        readings: 271,
        fov: 1.5 * std::f64::consts::PI,
        ..exact
    };
    let mut rng = dsh_sim::rng::Rng::new(7);
    for (name, map) in maps {
        let b = map.bounds();
        let mut world = World::new(map, WorldConfig::default());
        let pose = |rng: &mut dsh_sim::rng::Rng| {
            dsh_sim::Pose::new(
                rng.uniform(b.min.x, b.max.x),
                rng.uniform(b.min.y, b.max.y),
                rng.uniform(-3.2, 3.2),
            )
        };
        let robots: Vec<_> = (0..3)
            .map(|_| {
                world
                    .add_robot(RobotModel::default(), pose(&mut rng))
                    .unwrap()
            })
            .collect();
        let mut seen_robot = false;
        for _ in 0..200 {
            for &r in &robots {
                world.teleport(r, pose(&mut rng)).unwrap();
            }
            // A second robot just in front of the first, so that scans meet robots often.
            let p = world.robot(robots[0]).unwrap().pose();
            let ahead =
                dsh_sim::Pose::new(p.x + 1.5 * p.theta.cos(), p.y + 1.5 * p.theta.sin(), 0.0);
            world.teleport(robots[1], ahead).unwrap();
            let id = robots[0];
            let robot = world.robot(id).unwrap();
            let mount = robot.pose().compose(&robot.model().laser_pose);
            for config in [&exact, &wide] {
                let scan = world.laser_scan(id, config).unwrap();
                for (k, &range) in scan.ranges.iter().enumerate() {
                    let dir = dsh_sim::Vec2::from_angle(
                        mount.theta + scan.start_angle + scan.step_angle * k as f64,
                    );
                    let hit = world.cast_ray(mount.position(), dir, config.max_range, Some(id));
                    seen_robot |=
                        hit.is_some_and(|h| matches!(h.target, dsh_sim::HitTarget::Robot(_)));
                    let expected = hit.map_or(config.max_range, |h| {
                        h.distance.clamp(0.0, config.max_range)
                    });
                    assert_eq!(
                        range, expected,
                        "{name}: beam {k} of {config:?} from {mount:?}"
                    );
                }
            }
            let shot = world
                .laser_shot(id, &dsh_sim::LaserConfig::default())
                .unwrap();
            let scan = world
                .laser_scan(id, &dsh_sim::LaserConfig::default())
                .unwrap();
            world.teleport(robots[1], pose(&mut rng)).unwrap();
            world.step();
            assert_eq!(shot.scan(), scan, "{name}: a shot cast later");
        }
        assert!(seen_robot, "{name}: no beam met a robot");
    }
}
