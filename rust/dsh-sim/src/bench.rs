//! Benchmarks (not tests): sonar rays per second, robot-steps per second as a real-time factor
//! and camera frames per second, each beside a brute-force baseline (loops over every segment
//! and robot) measured in the same run; callable from Python through the bindings.

use std::f64::consts::PI;
use std::fmt;
use std::path::PathBuf;
use std::time::Instant;

use crate::camera::{CameraConfig, Image};
use crate::default_world;
use crate::geometry::{Aabb, Pose, Probe, Segment, Vec2, convex_overlap};
use crate::map::{Map, MapError, MapObject, load_map};
use crate::model::RobotModel;
use crate::rng::Rng;
use crate::world::{RobotId, World, WorldConfig};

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
    /// Rays per second through parry2d's BVH over the same segments (a `Polyline`), for scale.
    pub parry_bvh_rays_per_s: f64,
    /// Rays where the two methods disagreed (should be 0).
    pub mismatches: u64,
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
    let mut mismatches = 0;
    for &(o, d) in &probes {
        let fast = world.cast_ray(o, d, 5.0, None).map(|h| h.distance);
        world.set_brute_force(true);
        let slow = world.cast_ray(o, d, 5.0, None).map(|h| h.distance);
        world.set_brute_force(false);
        if fast != slow {
            mismatches += 1;
        }
    }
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
    let parry_bvh_rays_per_s = parry_rate(world, &probes, budget / 5.0);
    RayFigures {
        world: name.to_string(),
        segments: world.segment_count(),
        rays_per_s,
        brute_rays_per_s,
        parry_bvh_rays_per_s,
        mismatches,
    }
}

/// The same probes through a parry2d `Polyline` (its BVH over disjoint segments, f32).
fn parry_rate(world: &World, probes: &[(Vec2, Vec2)], seconds: f64) -> f64 {
    use parry2d::math::Vector;
    use parry2d::query::{Ray, RayCast};
    let segments = &world.scene().segments;
    if segments.is_empty() {
        return 0.0;
    }
    let v = |p: Vec2| Vector::new(p.x as f32, p.y as f32);
    let vertices = segments.iter().flat_map(|s| [v(s.a), v(s.b)]).collect();
    let indices = (0..segments.len() as u32)
        .map(|i| [2 * i, 2 * i + 1])
        .collect();
    let polyline = parry2d::shape::Polyline::new(vertices, Some(indices));
    let rays: Vec<Ray> = probes.iter().map(|&(o, d)| Ray::new(v(o), v(d))).collect();
    rate(seconds, || {
        let hits = rays
            .iter()
            .filter(|r| polyline.cast_local_ray(r, 5.0, true).is_some())
            .count();
        std::hint::black_box(hits);
        rays.len() as u64
    })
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
    let mut rng = Rng::new(2);
    let mut placed: Vec<Vec<Vec2>> = Vec::new();
    let mut attempts = 0;
    while placed.len() < n && attempts < 200 * n + 1000 {
        attempts += 1;
        let pose = random_pose(&mut rng, &b);
        // Grown by 5 cm so robots do not start touching.
        let body: Vec<Vec2> = model
            .body
            .iter()
            .map(|p| pose.transform_point(*p * 1.2))
            .collect();
        let clear_of_robots = placed.iter().all(|o| !convex_overlap(&body, o));
        if clear_of_robots
            && !world.scene().overlaps(&Probe::new(&body))
            && world.add_robot(model.clone(), pose).is_ok()
        {
            placed.push(body);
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
    world.set_brute_force(true);
    let brute_steps_per_s = measure(&mut world, budget / 5.0);
    StepFigures {
        robots,
        dt,
        robot_steps_per_s: steps_per_s * robots as f64,
        real_time_factor: steps_per_s * dt,
        brute_real_time_factor: brute_steps_per_s * dt,
    }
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
            !world
                .scene()
                .overlaps(&Probe::new(&world.body_polygon(id, p)))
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
            "sonar rays (16 discs at random poses, 5 m), grid vs brute force over all segments:"
        )?;
        for r in &self.rays {
            writeln!(
                f,
                "  {:<40} {:>6} segments  grid {:>10.0} rays/s  brute {:>10.0} rays/s (x{:.1})  parry2d BVH {:>10.0} rays/s  mismatches {}",
                r.world,
                r.segments,
                r.rays_per_s,
                r.brute_rays_per_s,
                ratio(r.rays_per_s, r.brute_rays_per_s),
                r.parry_bvh_rays_per_s,
                r.mismatches
            )?;
        }
        writeln!(
            f,
            "world steps (robots wander, sense and block each other), grid vs brute force:"
        )?;
        for s in &self.steps {
            writeln!(
                f,
                "  {:>5} robots  dt {:.3} s  {:>11.0} robot-steps/s  real-time x{:<10.1} brute x{:<9.2} (x{:.1})",
                s.robots,
                s.dt,
                s.robot_steps_per_s,
                s.real_time_factor,
                s.brute_real_time_factor,
                ratio(s.real_time_factor, s.brute_real_time_factor)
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
