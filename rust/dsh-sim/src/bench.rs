//! Benchmarks (not tests): sonar rays per second, robot-steps per second as a real-time factor
//! and camera frames per second, each beside a brute-force baseline (loops over every segment
//! and robot) measured in the same run; callable from Python through the bindings.

use std::f64::consts::PI;
use std::fmt;
use std::path::PathBuf;
use std::time::Instant;

use crate::camera::{CameraConfig, Image};
use crate::default_world;
use crate::geometry::{Aabb, Pose, Segment, Vec2, convex_overlap};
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
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            map: None,
            budget: 1.0,
            robot_counts: vec![1, 100, 1000],
        }
    }
}

/// Sonar-style ray casts (16 discs at random free-space poses, 5 m) on one world.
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
    /// Camera.
    pub camera: CameraFigures,
}

/// Runs the whole benchmark. Fails only if the extra map cannot be loaded.
pub fn run(options: &BenchOptions) -> Result<BenchReport, MapError> {
    let budget = if options.budget.is_finite() && options.budget > 0.0 {
        options.budget
    } else {
        1.0
    };
    let mut rays = vec![ray_figures(
        "default office",
        World::office(WorldConfig::default()),
        budget,
    )];
    if let Some(path) = &options.map {
        let map = load_map(path)?;
        rays.push(ray_figures(
            &path.display().to_string(),
            World::new(map, WorldConfig::default()),
            budget,
        ));
    }
    let steps = options
        .robot_counts
        .iter()
        .map(|&n| step_figures(n, budget))
        .collect();
    Ok(BenchReport {
        rays,
        steps,
        camera: camera_figures(budget),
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

fn ray_figures(name: &str, mut world: World, budget: f64) -> RayFigures {
    let probes = sonar_probes(&world, 2000);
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
    let rays_per_s = measure(&world, budget);
    world.set_brute_force(true);
    let brute_rays_per_s = measure(&world, budget / 5.0);
    RayFigures {
        world: name.to_string(),
        segments: world.segment_count(),
        rays_per_s,
        brute_rays_per_s,
        mismatches,
    }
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
        let pose = Pose::new(
            rng.uniform(b.min.x, b.max.x),
            rng.uniform(b.min.y, b.max.y),
            rng.uniform(-PI, PI),
        );
        for disc in &model.sonar {
            let p = pose.compose(&disc.pose);
            out.push((p.position(), Vec2::from_angle(p.theta)));
        }
    }
    out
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
fn crowded_world(n: usize) -> World {
    let tiles = n.div_ceil(150).max(1);
    let nx = (tiles as f64).sqrt().ceil() as usize;
    let ny = tiles.div_ceil(nx);
    let mut world = World::new(office_campus(nx, ny), WorldConfig::default());
    let b = world.map().bounds();
    let model = RobotModel::default();
    let mut rng = Rng::new(2);
    let mut placed: Vec<Vec<Vec2>> = Vec::new();
    let mut attempts = 0;
    while placed.len() < n && attempts < 200 * n + 1000 {
        attempts += 1;
        let pose = Pose::new(
            rng.uniform(b.min.x, b.max.x),
            rng.uniform(b.min.y, b.max.y),
            rng.uniform(-PI, PI),
        );
        // Grown by 5 cm so robots do not start touching.
        let body: Vec<Vec2> = model
            .body
            .iter()
            .map(|p| pose.transform_point(*p * 1.2))
            .collect();
        let clear_of_robots = placed.iter().all(|o| !convex_overlap(&body, o));
        if clear_of_robots
            && !world.scene().overlaps(&body)
            && world.add_robot(model.clone(), pose).is_ok()
        {
            placed.push(body);
        }
    }
    world
}

/// A wander controller: go ahead, turn away when the front discs see something near.
fn wander(world: &mut World) {
    for i in 0..world.robot_count() {
        let id = RobotId(i);
        let Ok(r) = world.robot(id) else { continue };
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

fn step_figures(n: usize, budget: f64) -> StepFigures {
    let mut world = crowded_world(n);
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

fn camera_figures(budget: f64) -> CameraFigures {
    let mut world = World::office(WorldConfig::default());
    let config = CameraConfig::default();
    let ids: Vec<RobotId> = [(1.5, 6.0, 0.0), (9.5, 8.0, 1.57), (12.0, 3.0, 2.5)]
        .iter()
        .filter_map(|&(x, y, t)| {
            world
                .add_robot(RobotModel::default(), Pose::new(x, y, t))
                .ok()
        })
        .collect();
    let mut image = Image::default();
    let mut measure = |world: &World, seconds: f64| {
        rate(seconds, || {
            for id in &ids {
                let _ = world.render_camera(*id, &config, &mut image);
            }
            ids.len() as u64
        })
    };
    let frames_per_s = measure(&world, budget);
    world.set_brute_force(true);
    let brute_frames_per_s = measure(&world, budget / 5.0);
    CameraFigures {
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
                "  {:<40} {:>6} segments  {:>12.0} rays/s  brute {:>12.0} rays/s  x{:.1}  mismatches {}",
                r.world,
                r.segments,
                r.rays_per_s,
                r.brute_rays_per_s,
                ratio(r.rays_per_s, r.brute_rays_per_s),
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
        let c = &self.camera;
        writeln!(
            f,
            "camera {}x{}: {:.0} frames/s  brute {:.0} frames/s  x{:.1}",
            c.width,
            c.height,
            c.frames_per_s,
            c.brute_frames_per_s,
            ratio(c.frames_per_s, c.brute_frames_per_s)
        )
    }
}
