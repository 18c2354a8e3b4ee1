//! Benchmarks (not tests): sonar rays per second, laser scans per second, robot-steps per second
//! as a real-time factor and camera frames per second, each beside a baseline measured in the
//! same run (loops over every segment and robot; for the laser, its rays cast one by one);
//! callable from Python through the bindings.
//!
//! The rays also go through parry2d's BVH on the same rays, with the results compared, because
//! the world keeps its uniform grids for rays only while they are the faster: over the walls
//! (a `Bvh` over the same segments with the same f64 hit test, and parry's own f32 `Polyline`
//! cast) and over the robots of the crowded worlds (the crowd's `Bvh` against its grid).

use std::f64::consts::PI;
use std::fmt;
use std::path::PathBuf;
use std::time::Instant;

use dsh_sim::bench_hooks;
use dsh_sim::camera::{CameraConfig, Image};
use dsh_sim::default_world;
use dsh_sim::geometry::{Aabb, Pose, Segment, Vec2};
use dsh_sim::map::{Map, MapError, MapObject, load_map};
use dsh_sim::model::RobotModel;
use dsh_sim::rng::Rng;
use dsh_sim::{LaserConfig, RobotId, World, WorldConfig};

/// What to measure.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchOptions {
    /// An extra map for the ray benchmark (the default world is always measured).
    pub map: Option<PathBuf>,
    /// Wall-clock seconds spent on each fast-path measurement (baselines get a fifth of it).
    pub budget: f64,
    /// Robot counts for the stepping benchmark.
    pub robot_counts: Vec<usize>,
    /// Step lengths (s) for the stepping benchmark: the default 10 ms and MobileSim's 100 ms.
    pub step_lengths: Vec<f64>,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            map: None,
            budget: 1.0,
            robot_counts: vec![1, 100, 1000],
            step_lengths: vec![0.01, 0.1],
        }
    }
}

/// Sonar-style ray casts (16 discs at random poses in the map's bounds, 5 m) on one world.
#[derive(Clone, Debug, PartialEq)]
pub struct RayFigures {
    /// Which world ("default office" or the map path).
    pub world: String,
    /// Static segments in it.
    pub segments: usize,
    /// Rays per second through the grid.
    pub rays_per_s: f64,
    /// Rays per second testing every segment.
    pub brute_rays_per_s: f64,
    /// Rays where the grid and brute force disagreed (should be 0).
    pub mismatches: u64,
    /// Rays per second through parry2d's `Bvh` over the same segments, with the same f64 hit
    /// test as the grid: the two acceleration structures side by side.
    pub parry_bvh_rays_per_s: f64,
    /// Rays where the `Bvh` and the grid disagreed (should be 0).
    pub parry_bvh_mismatches: u64,
    /// Rays per second of parry2d's own f32 cast on a `Polyline` of the segments (its BVH).
    pub parry_polyline_rays_per_s: f64,
    /// Rays where the `Polyline` cast and the grid disagreed by more than 0.1 mm or on
    /// hitting at all (f32 world coordinates).
    pub parry_polyline_mismatches: u64,
    /// Laser scans (181 rays over 180 degrees, no noise) per second as the world casts them
    /// (a fan, segment by segment, on maps of up to a few hundred segments).
    pub laser_scans_per_s: f64,
    /// The same scans with each ray cast on its own through the grid, as `cast_ray` does.
    pub laser_ray_by_ray_scans_per_s: f64,
    /// Readings where the two disagreed (should be 0).
    pub laser_mismatches: u64,
}

/// Whole-world stepping with robots that sense and avoid each other.
#[derive(Clone, Debug, PartialEq)]
pub struct StepFigures {
    /// Number of robots.
    pub robots: usize,
    /// Step length (s).
    pub dt: f64,
    /// Robot-steps per wall-clock second.
    pub robot_steps_per_s: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
    /// The same with brute-force casts and collision tests.
    pub brute_real_time_factor: f64,
    /// Sonar rays per second against the robots only, through the crowd's grid.
    pub robot_rays_per_s: f64,
    /// The same rays through the crowd's parry2d `Bvh`.
    pub robot_bvh_rays_per_s: f64,
    /// Rays where the two disagreed (should be 0).
    pub robot_ray_mismatches: u64,
}

/// Camera rendering.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraFigures {
    /// Which world.
    pub world: String,
    /// Image width (pixels).
    pub width: usize,
    /// Image height (pixels).
    pub height: usize,
    /// Frames per second.
    pub frames_per_s: f64,
    /// Frames per second with brute-force casts.
    pub brute_frames_per_s: f64,
}

/// All figures of one benchmark run.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchReport {
    /// Ray casting, default world first.
    pub rays: Vec<RayFigures>,
    /// Stepping, one entry per robot count.
    pub steps: Vec<StepFigures>,
    /// Camera, default world first.
    pub cameras: Vec<CameraFigures>,
}

/// Runs the whole benchmark. Fails only if the extra map cannot be loaded.
pub fn run(options: &BenchOptions) -> Result<BenchReport, MapError> {
    let budget = if options.budget.is_finite() && options.budget > 0.0 {
        options.budget
    } else {
        1.0
    };
    let mut worlds = vec![(
        "default office".to_string(),
        World::office(WorldConfig::default()),
    )];
    if let Some(path) = &options.map {
        worlds.push((
            path.display().to_string(),
            World::new(load_map(path)?, WorldConfig::default()),
        ));
    }
    let rays = worlds
        .iter_mut()
        .map(|(name, world)| ray_figures(name, world, budget))
        .collect();
    let cameras = worlds
        .iter_mut()
        .map(|(name, world)| camera_figures(name, world, budget))
        .collect();
    let mut steps = Vec::new();
    for &dt in &options.step_lengths {
        for &n in &options.robot_counts {
            steps.push(step_figures(n, dt, budget));
        }
    }
    Ok(BenchReport {
        rays,
        steps,
        cameras,
    })
}

/// Calls `batch` (which returns how many units it did) until `seconds` have passed, at least
/// once, and returns units per second.
fn rate(seconds: f64, mut batch: impl FnMut() -> u64) -> f64 {
    let start = Instant::now();
    let mut units = 0;
    loop {
        units += batch();
        let elapsed = start.elapsed().as_secs_f64();
        if elapsed >= seconds {
            return units as f64 / elapsed;
        }
    }
}

fn ray_figures(name: &str, world: &mut World, budget: f64) -> RayFigures {
    let probes = sonar_probes(world, 2000);
    let grid: Vec<Option<f64>> = probes
        .iter()
        .map(|&(o, d)| world.cast_ray(o, d, 5.0, None).map(|h| h.distance))
        .collect();
    world.set_brute_force(true);
    let mismatches = count_mismatches(&grid, &probes, 0.0, |o, d| {
        world.cast_ray(o, d, 5.0, None).map(|h| h.distance)
    });
    world.set_brute_force(false);
    let measure = |world: &World, seconds: f64| {
        rate(seconds, || {
            let mut hits = 0_u64;
            for &(o, d) in &probes {
                hits += u64::from(world.cast_ray(o, d, 5.0, None).is_some());
            }
            std::hint::black_box(hits);
            probes.len() as u64
        })
    };
    let rays_per_s = measure(world, budget);
    world.set_brute_force(true);
    let brute_rays_per_s = measure(world, budget / 5.0);
    world.set_brute_force(false);
    let segments = bench_hooks::static_segments(world);
    let bvh = SegmentBvh::new(segments);
    let parry_bvh_mismatches = count_mismatches(&grid, &probes, 0.0, |o, d| bvh.cast(o, d, 5.0));
    let parry_bvh_rays_per_s = rays_rate(&probes, budget / 5.0, |o, d| bvh.cast(o, d, 5.0));
    let (parry_polyline_rays_per_s, parry_polyline_mismatches) =
        polyline_figures(segments, &probes, &grid, budget / 5.0);
    let (laser_scans_per_s, laser_ray_by_ray_scans_per_s, laser_mismatches) =
        laser_figures(world, &probes, budget / 5.0);
    RayFigures {
        world: name.to_string(),
        segments: world.segment_count(),
        rays_per_s,
        brute_rays_per_s,
        mismatches,
        parry_bvh_rays_per_s,
        parry_bvh_mismatches,
        parry_polyline_rays_per_s,
        parry_polyline_mismatches,
        laser_scans_per_s,
        laser_ray_by_ray_scans_per_s,
        laser_mismatches,
    }
}

/// Laser scans from the first 100 probes' poses, with another robot standing among them: the
/// world's own, and ray by ray (what the laser did before it cast fans), readings compared.
fn laser_figures(world: &mut World, probes: &[(Vec2, Vec2)], seconds: f64) -> (f64, f64, u64) {
    let config = LaserConfig {
        noise: 0.0,
        ..Default::default()
    };
    let id = world
        .add_robot(RobotModel::default(), Pose::default())
        .unwrap_or(RobotId(0));
    let poses: Vec<Pose> = probes
        .iter()
        .take(100)
        .map(|(o, d)| Pose::new(o.x, o.y, d.y.atan2(d.x)))
        .collect();
    // Another robot standing in the map, as in the demo, for the rays to meet or pass.
    let other = world.add_robot(RobotModel::default(), poses[poses.len() / 2]);
    let ray_by_ray = |world: &World| {
        let Ok(r) = world.robot(id) else {
            return Vec::new();
        };
        let mount = r.pose().compose(&r.model().laser_pose);
        let step = config.fov / (config.readings - 1) as f64;
        (0..config.readings)
            .map(|k| {
                let dir = Vec2::from_angle(mount.theta - config.fov / 2.0 + step * k as f64);
                world
                    .cast_ray(mount.position(), dir, config.max_range, Some(id))
                    .map_or(config.max_range, |h| h.distance.min(config.max_range))
            })
            .collect()
    };
    let mut mismatches = 0;
    for p in &poses {
        let _ = world.teleport(id, *p);
        let scan = world.laser_scan(id, &config).map(|s| s.ranges);
        let expected: Vec<f64> = ray_by_ray(world);
        let got = scan.unwrap_or_default();
        mismatches += expected.iter().zip(&got).filter(|(a, b)| a != b).count() as u64;
        mismatches += expected.len().abs_diff(got.len()) as u64;
    }
    let measure = |world: &mut World, scan: &dyn Fn(&World) -> usize| {
        rate(seconds, || {
            for p in &poses {
                let _ = world.teleport(id, *p);
                std::hint::black_box(scan(world));
            }
            poses.len().max(1) as u64
        })
    };
    let fan = measure(world, &|w| {
        w.laser_scan(id, &config).map_or(0, |s| s.ranges.len())
    });
    let one_by_one = measure(world, &|w| ray_by_ray(w).len());
    // Out of the way of the camera's views.
    for r in [Ok(id), other].into_iter().flatten() {
        let _ = world.teleport(r, Pose::new(1e6, 1e6 + r.0 as f64, 0.0));
    }
    (fan, one_by_one, mismatches)
}

/// Rays whose hit (distance, or none) from `cast` differs from `expected` by more than `tol`.
fn count_mismatches(
    expected: &[Option<f64>],
    probes: &[(Vec2, Vec2)],
    tol: f64,
    mut cast: impl FnMut(Vec2, Vec2) -> Option<f64>,
) -> u64 {
    let same = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => (a - b).abs() <= tol,
        _ => false,
    };
    probes
        .iter()
        .zip(expected)
        .filter(|((o, d), e)| !same(cast(*o, *d), **e))
        .count() as u64
}

/// Rays per second of `cast` over the probes.
fn rays_rate(
    probes: &[(Vec2, Vec2)],
    seconds: f64,
    cast: impl Fn(Vec2, Vec2) -> Option<f64>,
) -> f64 {
    rate(seconds, || {
        let hits = probes
            .iter()
            .filter(|(o, d)| cast(*o, *d).is_some())
            .count();
        std::hint::black_box(hits);
        probes.len() as u64
    })
}

/// parry2d's `Bvh` over the segments' boxes, with the grid's f64 hit test at the leaves.
struct SegmentBvh<'a> {
    segments: &'a [Segment],
    bvh: parry2d::partitioning::Bvh,
}

impl<'a> SegmentBvh<'a> {
    fn new(segments: &'a [Segment]) -> Self {
        let leaves: Vec<_> = segments
            .iter()
            .map(|s| bench_hooks::parry_aabb(&s.aabb()))
            .collect();
        let bvh = parry2d::partitioning::Bvh::from_leaves(
            parry2d::partitioning::BvhBuildStrategy::Binned,
            &leaves,
        );
        Self { segments, bvh }
    }

    fn cast(&self, o: Vec2, d: Vec2, max_t: f64) -> Option<f64> {
        use parry2d::math::Vector;
        let hit = |i: u32| {
            self.segments[i as usize]
                .ray_hit(o, d)
                .filter(|t| *t <= max_t)
        };
        let ray = parry2d::query::Ray::new(
            Vector::new(o.x as f32, o.y as f32),
            Vector::new(d.x as f32, d.y as f32),
        );
        // The boxes are tested in f32: a little slack on the limit, the f64 test decides.
        let slack = 1e-3 + 1e-6 * o.length();
        self.bvh
            .cast_ray(&ray, (max_t + slack) as f32, |i, _| {
                hit(i).map(|t| t as f32)
            })
            .and_then(|(i, _)| hit(i))
    }
}

/// Rays per second and mismatches (beyond 0.1 mm) of parry2d's f32 cast on a `Polyline`.
fn polyline_figures(
    segments: &[Segment],
    probes: &[(Vec2, Vec2)],
    grid: &[Option<f64>],
    seconds: f64,
) -> (f64, u64) {
    use parry2d::math::Vector;
    use parry2d::query::{Ray, RayCast};
    if segments.is_empty() {
        return (0.0, 0);
    }
    let v = |p: Vec2| Vector::new(p.x as f32, p.y as f32);
    let vertices = segments.iter().flat_map(|s| [v(s.a), v(s.b)]).collect();
    let indices = (0..segments.len() as u32)
        .map(|i| [2 * i, 2 * i + 1])
        .collect();
    let polyline = parry2d::shape::Polyline::new(vertices, Some(indices));
    let cast = |o: Vec2, d: Vec2| {
        polyline
            .cast_local_ray(&Ray::new(v(o), v(d)), 5.0, true)
            .map(f64::from)
    };
    let mismatches = count_mismatches(grid, probes, 1e-4, cast);
    (rays_rate(probes, seconds, cast), mismatches)
}

/// `poses` random poses inside the map's bounds, 16 P2-DX sonar rays each.
fn sonar_probes(world: &World, poses: usize) -> Vec<(Vec2, Vec2)> {
    let b = world.map().bounds();
    let b = if b.is_valid() {
        b
    } else {
        Aabb::from_points(&[Vec2::default()]).inflated(5.0)
    };
    let model = RobotModel::p2dx_saphira();
    let mut rng = Rng::new(1);
    let mut out = Vec::with_capacity(poses * model.sonar.len());
    for _ in 0..poses {
        let pose = random_pose(&mut rng, &b);
        for disc in &model.sonar {
            let p = pose.compose(&disc.pose);
            out.push((p.position(), Vec2::from_angle(p.theta)));
        }
    }
    out
}

/// A uniformly random pose inside `b`.
fn random_pose(rng: &mut Rng, b: &Aabb) -> Pose {
    Pose::new(
        rng.uniform(b.min.x, b.max.x),
        rng.uniform(b.min.y, b.max.y),
        rng.uniform(-PI, PI),
    )
}

/// The default office tiled `nx` x `ny` times, so a thousand robots fit without crowding.
fn office_campus(nx: usize, ny: usize) -> Map {
    let tile = default_world::office();
    let (w, h) = (20.0, 12.0);
    let mut map = Map::default();
    for i in 0..nx {
        for j in 0..ny {
            let off = Vec2::new(i as f64 * w, j as f64 * h);
            map.lines.extend(
                tile.lines
                    .iter()
                    .map(|s| Segment::new(s.a + off, s.b + off)),
            );
            map.objects.extend(tile.objects.iter().map(|o| {
                MapObject {
                    pose: Pose::new(o.pose.x + off.x, o.pose.y + off.y, o.pose.theta),
                    params: o
                        .params
                        .chunks(2)
                        .flat_map(|c| [c[0] + off.x, c.get(1).map_or(0.0, |y| y + off.y)])
                        .collect(),
                    ..o.clone()
                }
            }));
        }
    }
    map
}

/// A world with `n` robots at random free poses (seeded).
fn crowded_world(n: usize, dt: f64) -> World {
    let tiles = n.div_ceil(150).max(1);
    let nx = (tiles as f64).sqrt().ceil() as usize;
    let ny = tiles.div_ceil(nx);
    let mut world = World::new(
        office_campus(nx, ny),
        WorldConfig {
            dt,
            ..Default::default()
        },
    );
    let b = world.map().bounds();
    let model = RobotModel::default();
    // Grown by 20 % (about 5 cm) so robots do not start touching.
    let grown: Vec<Vec2> = model.body.iter().map(|p| *p * 1.2).collect();
    let radius = 1.2 * model.bounding_radius();
    let mut rng = Rng::new(2);
    let mut attempts = 0;
    while world.robot_count() < n && attempts < 200 * n + 1000 {
        attempts += 1;
        let pose = random_pose(&mut rng, &b);
        if bench_hooks::is_free(&world, &grown, radius, &pose, None) {
            let _ = world.add_robot(model.clone(), pose);
        }
    }
    world
}

/// A wander controller: go ahead, turn away when the front discs see something near, back off
/// when stalled.
fn wander(world: &mut World) {
    for i in 0..world.robot_count() {
        let id = RobotId(i);
        let Ok(r) = world.robot(id) else { continue };
        if r.stall().any() {
            let _ = world.set_velocity(id, -0.1, 0.8);
            continue;
        }
        let s = r.sonar();
        let near = |k: usize| s.get(k).copied().flatten().is_some_and(|x| x.range < 0.7);
        let (v, w) = if near(2) || near(3) {
            (0.05, -0.8)
        } else if near(4) || near(5) {
            (0.05, 0.8)
        } else {
            (0.4, 0.0)
        };
        let _ = world.set_velocity(id, v, w);
    }
}

fn step_figures(n: usize, dt: f64, budget: f64) -> StepFigures {
    let mut world = crowded_world(n, dt);
    let robots = world.robot_count();
    let dt = world.dt();
    for _ in 0..10 {
        wander(&mut world);
        world.step();
    }
    let measure = |world: &mut World, seconds: f64| {
        rate(seconds, || {
            wander(world);
            world.step();
            1
        })
    };
    let steps_per_s = measure(&mut world, budget);
    let (robot_rays_per_s, robot_bvh_rays_per_s, robot_ray_mismatches) =
        robot_ray_figures(&world, budget / 5.0);
    world.set_brute_force(true);
    let brute_steps_per_s = measure(&mut world, budget / 5.0);
    StepFigures {
        robots,
        dt,
        robot_steps_per_s: steps_per_s * robots as f64,
        real_time_factor: steps_per_s * dt,
        brute_real_time_factor: brute_steps_per_s * dt,
        robot_rays_per_s,
        robot_bvh_rays_per_s,
        robot_ray_mismatches,
    }
}

/// Every robot's 16 sonar rays against the other robots only: through the crowd's grid and
/// its parry2d `Bvh` (rays/s each), and how many disagreed.
fn robot_ray_figures(world: &World, seconds: f64) -> (f64, f64, u64) {
    let mut probes = Vec::new();
    for (i, r) in world.robots().iter().enumerate() {
        for disc in &r.model().sonar {
            let p = r.pose().compose(&disc.pose);
            probes.push((i, p.position(), Vec2::from_angle(p.theta)));
        }
    }
    let crowd = bench_hooks::robot_rays(world);
    let grid: Vec<Option<f64>> = probes
        .iter()
        .map(|&(i, o, d)| crowd.cast(o, d, 5.0, Some(i)).map(|h| h.1))
        .collect();
    let mismatches = probes
        .iter()
        .zip(&grid)
        .filter(|((i, o, d), g)| crowd.cast_bvh(*o, *d, 5.0, Some(*i)).map(|h| h.1) != **g)
        .count() as u64;
    let measure = |bvh: bool| {
        rate(seconds, || {
            let hits = probes
                .iter()
                .filter(|&&(i, o, d)| {
                    if bvh {
                        crowd.cast_bvh(o, d, 5.0, Some(i)).is_some()
                    } else {
                        crowd.cast(o, d, 5.0, Some(i)).is_some()
                    }
                })
                .count();
            std::hint::black_box(hits);
            probes.len().max(1) as u64
        })
    };
    (measure(false), measure(true), mismatches)
}

fn camera_figures(name: &str, world: &mut World, budget: f64) -> CameraFigures {
    let config = CameraConfig::default();
    // Three views from free poses, so the figure does not hinge on one lucky view.
    let probes = sonar_probes(world, 64);
    let id = world
        .add_robot(RobotModel::default(), Pose::default())
        .unwrap_or(RobotId(0));
    let poses: Vec<Pose> = probes
        .iter()
        .step_by(16)
        .map(|(o, d)| Pose::new(o.x, o.y, d.y.atan2(d.x)))
        .filter(|p| {
            let model = RobotModel::default();
            bench_hooks::is_free(world, &model.body, model.bounding_radius(), p, Some(id))
        })
        .take(3)
        .collect();
    let mut image = Image::default();
    let mut measure = |world: &mut World, seconds: f64| {
        rate(seconds, || {
            for p in &poses {
                let _ = world.teleport(id, *p);
                let _ = world.render_camera(id, &config, &mut image);
            }
            poses.len().max(1) as u64
        })
    };
    let frames_per_s = measure(world, budget);
    world.set_brute_force(true);
    let brute_frames_per_s = measure(world, budget / 5.0);
    world.set_brute_force(false);
    CameraFigures {
        world: name.to_string(),
        width: config.width,
        height: config.height,
        frames_per_s,
        brute_frames_per_s,
    }
}

fn ratio(fast: f64, slow: f64) -> f64 {
    if slow > 0.0 {
        fast / slow
    } else {
        f64::INFINITY
    }
}

impl fmt::Display for BenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "sonar rays (16 discs at random poses, 5 m) on the walls: grid vs brute force vs parry2d (its Bvh with the same f64 test; its f32 Polyline cast):"
        )?;
        for r in &self.rays {
            writeln!(
                f,
                "  {:<40} {:>6} segments  grid {:>10.0} rays/s  brute {:>10.0} rays/s (x{:.1}, mismatches {})  parry2d Bvh {:>10.0} rays/s (mismatches {})  Polyline {:>10.0} rays/s (mismatches {})  grid/Bvh x{:.2}",
                r.world,
                r.segments,
                r.rays_per_s,
                r.brute_rays_per_s,
                ratio(r.rays_per_s, r.brute_rays_per_s),
                r.mismatches,
                r.parry_bvh_rays_per_s,
                r.parry_bvh_mismatches,
                r.parry_polyline_rays_per_s,
                r.parry_polyline_mismatches,
                ratio(r.rays_per_s, r.parry_bvh_rays_per_s)
            )?;
        }
        writeln!(
            f,
            "laser scans (181 rays from random poses): the world's (a fan on maps of up to a few hundred segments) vs ray by ray through the grid:"
        )?;
        for r in &self.rays {
            writeln!(
                f,
                "  {:<40} {:>6} segments  {:>8.0} scans/s  ray by ray {:>8.0} scans/s (x{:.1}, mismatches {})",
                r.world,
                r.segments,
                r.laser_scans_per_s,
                r.laser_ray_by_ray_scans_per_s,
                ratio(r.laser_scans_per_s, r.laser_ray_by_ray_scans_per_s),
                r.laser_mismatches
            )?;
        }
        writeln!(
            f,
            "world steps (robots wander, sense and block each other), grid vs brute force:"
        )?;
        for s in &self.steps {
            writeln!(
                f,
                "  {:>5} robots  dt {:.3} s  {:>11.0} robot-steps/s  real-time x{:<10.1} brute x{:<9.2} (x{:.1})  sonar on robots: grid {:>10.0} rays/s  parry2d Bvh {:>10.0} rays/s (mismatches {})",
                s.robots,
                s.dt,
                s.robot_steps_per_s,
                s.real_time_factor,
                s.brute_real_time_factor,
                ratio(s.real_time_factor, s.brute_real_time_factor),
                s.robot_rays_per_s,
                s.robot_bvh_rays_per_s,
                s.robot_ray_mismatches
            )?;
        }
        writeln!(f, "camera frames, grid vs brute force:")?;
        for c in &self.cameras {
            writeln!(
                f,
                "  {:<40} {}x{}  {:>8.0} frames/s  brute {:>8.0} frames/s (x{:.1})",
                c.world,
                c.width,
                c.height,
                c.frames_per_s,
                c.brute_frames_per_s,
                ratio(c.frames_per_s, c.brute_frames_per_s)
            )?;
        }
        Ok(())
    }
}
