//! Pioneer world simulator: ARIA maps, differential drive, sonar, laser, bumpers, odometry,
//! camera, coloured balls.
//!
//! Plain Rust, no sockets; deterministic for a given seed; fixed step; SI units (metres,
//! radians, seconds; x forward, y left, angles counter-clockwise).
//!
//! - [`load_map`] / [`parse_map`] read ARIA `.map` files into a [`Map`] (line-numbered
//!   [`MapError`]s); [`default_world::office`] is the built-in office.
//! - A [`World`] holds one map and any number of robots ([`RobotId`] indices, [`RobotModel`]s
//!   `p2dx` (the 2002 Saphira-era P2-DX, default), `p3dx`, `p3at`) and advances by [`World::step`].
//! - Each [`Robot`] takes velocity, heading and distance commands under [`MotionLimits`] and
//!   reports its true pose, odometry (with seeded error), [`Stall`], [`Bumpers`] and sonar
//!   ([`SonarReading`]s, fresh ones through a [`SonarCursor`]); the world renders laser scans
//!   ([`World::laser_scan`]) and camera images ([`World::camera_image`]).
//! - [`World::add_ball`] adds coloured [`Ball`]s that roll along looped paths: the camera
//!   draws them as shaded spheres, the sonar and laser hear them, the robots meet them.
//! - Shapes and contacts are parry2d's: robot bodies as convex polygons, boxes as cuboids,
//!   walls as segments, in parry2d's BVH; a robot's move stops at its time of impact, so no step
//!   jumps a wall. Sonar, laser and camera rays go through uniform grids over walls and robots
//!   with exact f64 hit tests; `dsh-bench` measures the grids against parry2d's BVH and brute
//!   force on the same rays.
//!
//! ```
//! use dsh_sim::{World, WorldConfig, RobotModel};
//! let mut world = World::office(WorldConfig::default());
//! let id = world.add_robot_at_home(RobotModel::default()).unwrap();
//! world.set_velocity(id, 0.3, 0.0).unwrap();
//! world.step_n(100);
//! let robot = world.robot(id).unwrap();
//! assert!(robot.pose().x > 1.5);
//! ```

pub mod balls;
// Not API: what dsh-bench measures of the private ray structures, with its feature only.
#[cfg(feature = "bench_hooks")]
#[doc(hidden)]
pub mod bench_hooks;
mod bumpers;
pub mod camera;
mod contact;
mod crowd;
pub mod default_world;
mod drive;
mod error;
mod fan;
pub mod geometry;
mod grid;
pub mod laser;
pub mod map;
pub mod model;
pub mod odometry;
pub mod rng;
mod robot;
mod scene;
mod shapes;
mod shared;
pub mod sonar;
mod world;

pub use balls::{Ball, BallId, BallSpec};
pub use bumpers::Bumpers;
pub use camera::{CameraConfig, Image};
pub use drive::{RotCommand, TransCommand};
pub use error::SimError;
pub use geometry::{Pose, Segment, Vec2};
pub use laser::{LaserConfig, LaserScan, LaserShot};
pub use map::{Goal, Map, MapError, MapObject, load_map, parse_map};
pub use model::{ConversionFactors, MotionLimits, RobotModel, SonarDisc};
pub use odometry::{OdometryConfig, OdometryErrorMode};
pub use robot::{Robot, Stall};
pub use shared::SimWorld;
pub use sonar::{SonarConfig, SonarCursor, SonarMode, SonarReading, SonarTiming};
pub use world::{HitTarget, RayHit, RobotId, World, WorldConfig};
