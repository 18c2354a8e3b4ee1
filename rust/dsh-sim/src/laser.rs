//! A SICK LMS-200 style laser: 181 readings over 180 degrees from the model's laser mount,
//! seeing walls (`fan`), other robots and balls, with MobileSim's seeded range noise.

use std::sync::Arc;

use crate::balls::circle_ray_hit;
use crate::crowd::Body;
use crate::error::SimError;
use crate::fan::Fan;
use crate::geometry::{Pose, Vec2};
use crate::rng::{Rng, mix_seed};
use crate::scene::Scene;
use crate::world::{RobotId, World};

/// Laser settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaserConfig {
    /// Number of readings (181 for the LMS-200 at 1 degree).
    pub readings: usize,
    /// Full scan width (rad); readings go from right (-fov/2) to left (+fov/2).
    pub fov: f64,
    /// Longest range (m), reported when nothing is hit; MobileSim's LMS-200 uses 32.767.
    pub max_range: f64,
    /// Half-width of the uniform range noise (m); MobileSim uses 0.005.
    pub noise: f64,
}

impl Default for LaserConfig {
    fn default() -> Self {
        Self {
            readings: 181,
            fov: std::f64::consts::PI,
            max_range: 32.767,
            noise: 0.005,
        }
    }
}

/// One laser scan.
#[derive(Clone, Debug, PartialEq)]
pub struct LaserScan {
    /// Bearing of the first reading in the laser frame (rad).
    pub start_angle: f64,
    /// Angle between consecutive readings (rad).
    pub step_angle: f64,
    /// Ranges (m), right to left; `max_range` where nothing was hit.
    pub ranges: Vec<f64>,
    /// Simulated time of the scan (s).
    pub time: f64,
}

/// Tag that separates the laser's noise stream from the other streams of a robot.
const LASER_STREAM: u64 = 0x004C_4153_4552;

/// What a laser scan needs of the world at one instant: the walls (shared), copies of the
/// other robots' bodies in reach and of the balls' circles, the laser's pose and the noise's seed. `scan` casts it,
/// whenever and on whatever thread: a recorder takes shots between schema turns and casts them
/// on its own thread, in batches that find the casting code in the caches.
#[derive(Clone, Debug)]
pub struct LaserShot {
    scene: Arc<Scene>,
    others: Vec<Body>,
    /// Centre and radius of each ball.
    balls: Vec<(Vec2, f64)>,
    mount: Pose,
    seed: u64,
    time: f64,
    config: LaserConfig,
}

impl World {
    /// A laser scan from robot `id` in the current state. The noise depends only on the seed,
    /// the robot and the step, so asking twice in a step gives the same scan.
    pub fn laser_scan(&self, id: RobotId, config: &LaserConfig) -> Result<LaserScan, SimError> {
        Ok(self.laser_shot(id, config)?.scan())
    }

    /// What `laser_scan` would cast now, to be cast later: the same scan.
    pub fn laser_shot(&self, id: RobotId, config: &LaserConfig) -> Result<LaserShot, SimError> {
        let r = self.robot(id)?;
        if config.readings == 0 || config.readings > 100_000 {
            return Err(SimError::BadValue {
                what: "laser reading count",
                value: config.readings as f64,
            });
        }
        if !(config.fov.is_finite()
            && config.fov >= 0.0
            && config.max_range.is_finite()
            && config.max_range > 0.0)
        {
            return Err(SimError::BadValue {
                what: "laser field of view or range",
                value: config.fov,
            });
        }
        let mount = r.pose.compose(&r.model.laser_pose);
        Ok(LaserShot {
            scene: self.scene().clone(),
            others: self
                .crowd()
                .bodies_near(mount.position(), config.max_range, id.0),
            balls: (self.balls().iter())
                .map(|b| (b.centre(), b.radius()))
                .collect(),
            mount,
            seed: mix_seed(&[self.config().seed, id.0 as u64, self.steps(), LASER_STREAM]),
            time: self.time(),
            config: *config,
        })
    }
}

impl LaserShot {
    /// The scan: per ray, as `World::cast_ray` gives it, the nearest wall, other robot or ball.
    pub fn scan(&self) -> LaserScan {
        let config = &self.config;
        let mut rng = Rng::new(self.seed);
        let step_angle = if config.readings > 1 {
            config.fov / (config.readings - 1) as f64
        } else {
            0.0
        };
        let start_angle = -config.fov / 2.0;
        let first = self.mount.theta + start_angle;
        let dirs: Vec<Vec2> = (0..config.readings)
            .map(|k| Vec2::from_angle(first + step_angle * k as f64))
            .collect();
        let origin = self.mount.position();
        let fan = Fan::new(origin, &dirs, first, step_angle, config.max_range);
        let walls = fan.walls(&self.scene).unwrap_or_else(|| {
            dirs.iter()
                .map(|&d| {
                    self.scene
                        .cast(origin, d, config.max_range)
                        .map_or(f64::INFINITY, |(_, t)| t)
                })
                .collect()
        });
        let robots = fan.bodies(&self.others, &walls);
        let ranges = (walls.iter().zip(&robots).zip(&dirs))
            .map(|((&wall, &robot), &dir)| {
                let t = if robot < wall { robot } else { wall };
                // A few balls at most: each tested on every ray.
                let t = (self.balls.iter())
                    .filter_map(|&(c, r)| circle_ray_hit(c, r, origin, dir))
                    .fold(t, f64::min);
                if t.is_finite() {
                    (t + rng.uniform(-config.noise, config.noise)).clamp(0.0, config.max_range)
                } else {
                    config.max_range
                }
            })
            .collect();
        LaserScan {
            start_angle,
            step_angle,
            ranges,
            time: self.time,
        }
    }
}
