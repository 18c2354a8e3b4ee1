//! The simulator as ROS 2 robots: every robot of a shared world published on its own topics,
//! driven by its own `cmd_vel`.
//!
//! One thread serves every robot: each 10 ms it takes the commands that arrived (and stops a
//! robot whose commander went silent for the watchdog's time), and each 100 ms it copies the
//! robots' state under the world's lock, lets go of it, casts the laser shots and publishes.
//! The world is stepped by whoever owns it (the Pioneer port's real-time clock under
//! `dsh serve --ros2`); the bridge only reads it and sets velocities.
//!
//! Names: one robot is at the root (`/scan`, `/odom`, `/tf`, `/cmd_vel`), as a single ROS 2
//! robot is; with several, robot *n* is under `/robotN` (`/robot0/scan`, `/robot0/tf`, ...),
//! the namespaced `tf` of Nav2's multi-robot bringup, with unprefixed frame names. The map is
//! one for the world: `/map`, latched.
mod robot;
mod stats;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use dsh_base::lock_ignoring_poison;
use dsh_ros2_msgs::{OccupancyGrid, Time, grid};
use dsh_sim::{LaserConfig, RobotId, World};
use ros2_client::Node;
use ros2_client::dds::Publisher;

use robot::RobotTopics;
pub use stats::BridgeStats;
use stats::Counters;

use crate::error::{Error, Result};
use crate::participant::{Ros2Config, node};
use crate::{qos, topics};

/// How often commands are taken and the watchdog checked.
const COMMAND_TICK: Duration = Duration::from_millis(10);
/// Command ticks per publishing cycle (100 ms: [`dsh_ros2_msgs::frames::SCAN_PERIOD_S`]).
const TICKS_PER_CYCLE: u32 = 10;
/// Publishing cycles per camera image (2 Hz: an image is 230 kB and a quarter of a
/// millisecond to render, under the world's lock).
const CYCLES_PER_IMAGE: u32 = 5;

/// How to publish the world.
#[derive(Debug, Clone)]
pub struct BridgeConfig {
    pub ros2: Ros2Config,
    /// Stop a robot whose commands stopped this long ago.
    pub watchdog: Duration,
    /// Publish the ground truth `map` -> `odom` on `tf` (off to run a localizer of your own).
    pub map_tf: bool,
    /// Read `cmd_vel` as `TwistStamped` rather than `Twist`.
    pub stamped_cmd_vel: bool,
    pub laser: LaserConfig,
}

impl Default for BridgeConfig {
    fn default() -> Self {
        Self {
            ros2: Ros2Config::default(),
            watchdog: Duration::from_secs(1),
            map_tf: true,
            stamped_cmd_vel: false,
            laser: LaserConfig::default(),
        }
    }
}

/// The namespace of robot `n` of `robots`.
pub fn namespace(n: usize, robots: usize) -> String {
    if robots == 1 {
        "/".into()
    } else {
        format!("/robot{n}")
    }
}

/// A running bridge; dropping it stops its thread and the robots.
pub struct SimBridge {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    counters: Arc<Counters>,
    namespaces: Vec<String>,
    domain: u16,
}

/// What the bridge's thread owns.
struct Served {
    // The node owns the participant's entities; it must outlive the publishers.
    _node: Node,
    _map: Publisher<OccupancyGrid>,
    robots: Vec<RobotTopics>,
}

impl SimBridge {
    /// Opens the participant and every topic (errors come back here), publishes the latched
    /// map and static frames, and starts serving.
    pub fn start(world: Arc<Mutex<World>>, config: BridgeConfig) -> Result<SimBridge> {
        if config.watchdog.is_zero() {
            return Err(Error::Config("the watchdog must be positive".into()));
        }
        let context = config.ros2.context()?;
        let mut node = node(&context, "/", "dsh_sim")?;
        let (models, grid) = {
            let w = lock_ignoring_poison(&world);
            let models: Vec<_> = w.robots().iter().map(|r| r.model().clone()).collect();
            (models, grid::occupancy(w.map(), now()))
        };
        let count = models.len();
        let mut robots = Vec::with_capacity(count);
        for (n, model) in models.into_iter().enumerate() {
            let ns = namespace(n, count);
            robots.push(RobotTopics::new(
                &mut node,
                RobotId(n),
                ns,
                model,
                config.stamped_cmd_vel,
            )?);
        }
        let map = topics::publisher(&mut node, "/", "map", qos::latched())?;
        let counters = Arc::new(Counters::default());
        counters.sent(map.publish(grid));
        let stamp = now();
        for r in &robots {
            r.publish_static(stamp, &counters);
        }
        let namespaces = robots.iter().map(|r| r.namespace.clone()).collect();
        let domain = config.ros2.domain;
        let stop = Arc::new(AtomicBool::new(false));
        let served = Served {
            _node: node,
            _map: map,
            robots,
        };
        let (s, c) = (Arc::clone(&stop), Arc::clone(&counters));
        let thread = thread::Builder::new()
            .name("dsh-ros2-sim".into())
            .spawn(move || serve(served, &world, &config, &s, &c))
            .map_err(|e| Error::Dds(format!("cannot start the bridge's thread: {e}")))?;
        Ok(SimBridge {
            stop,
            thread: Some(thread),
            counters,
            namespaces,
            domain,
        })
    }

    /// Each robot's namespace, by robot index.
    pub fn namespaces(&self) -> &[String] {
        &self.namespaces
    }

    pub fn domain(&self) -> u16 {
        self.domain
    }

    pub fn stats(&self) -> BridgeStats {
        self.counters.snapshot()
    }

    pub fn is_running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// Stops serving and stops every robot. Idempotent.
    pub fn stop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            t.join().ok();
        }
    }
}

impl Drop for SimBridge {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Now, as a ROS stamp: the bridge serves a real-time simulation, so the wall clock.
fn now() -> Time {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64());
    Time::from_secs(secs)
}

fn serve(
    mut served: Served,
    world: &Mutex<World>,
    config: &BridgeConfig,
    stop: &AtomicBool,
    counters: &Counters,
) {
    let start = Instant::now();
    let mut tick: u32 = 0;
    while !stop.load(Ordering::Relaxed) {
        let now_i = Instant::now();
        let readings = {
            let mut w = lock_ignoring_poison(world);
            for r in &mut served.robots {
                r.command(&mut w, now_i, config.watchdog, counters);
            }
            tick.is_multiple_of(TICKS_PER_CYCLE).then(|| {
                let camera = tick.is_multiple_of(TICKS_PER_CYCLE * CYCLES_PER_IMAGE);
                served
                    .robots
                    .iter_mut()
                    .map(|r| r.read(&w, &config.laser, camera))
                    .collect::<Vec<_>>()
            })
        };
        if let Some(readings) = readings {
            let stamp = now();
            for (r, reading) in served.robots.iter().zip(readings) {
                r.publish(reading, &config.laser, stamp, config.map_tf, counters);
            }
        }
        tick = tick.wrapping_add(1);
        // On a schedule against the start, so the cycle does not drift by the work done.
        let due = start + COMMAND_TICK * tick;
        if let Some(nap) = due.checked_duration_since(Instant::now()) {
            thread::sleep(nap);
        } else {
            tick = u32::try_from(start.elapsed().as_millis() / 10).unwrap_or(0);
        }
    }
    let mut w = lock_ignoring_poison(world);
    for r in &served.robots {
        if let Ok(robot) = w.robot_mut(r.id) {
            robot.stop();
        }
    }
}
