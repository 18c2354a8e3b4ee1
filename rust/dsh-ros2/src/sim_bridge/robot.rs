//! One simulated robot's topics: its publishers, its `cmd_vel` reader and its watchdog.
use std::time::{Duration, Instant};

use dsh_ros2_msgs::frames::{self, RobotState};
use dsh_ros2_msgs::{Image, LaserScan, Odometry, Range, TfMessage, Time, Twist, TwistStamped};
use dsh_sim::{CameraConfig, LaserShot, RobotId, RobotModel, SonarCursor, SonarReading, World};
use ros2_client::Node;
use ros2_client::dds::{Publisher, Subscription};

use super::stats::Counters;
use crate::error::Result;
use crate::{qos, topics};

/// `cmd_vel` as `Twist`, or as `TwistStamped` (Nav2 on Jazzy with `enable_stamped_cmd_vel`).
enum CmdVel {
    Plain(Subscription<Twist>),
    Stamped(Subscription<TwistStamped>),
}

impl CmdVel {
    /// The next command that arrived, if any: `Some(None)` for a sample that did not decode.
    fn take(&self) -> Option<Option<Twist>> {
        let taken = match self {
            Self::Plain(s) => s.take().map(|m| m.map(|(t, _)| t)),
            Self::Stamped(s) => s.take().map(|m| m.map(|(t, _)| t.twist)),
        };
        match taken {
            Ok(Some(t)) => Some(Some(t)),
            Ok(None) => None,
            Err(_) => Some(None),
        }
    }
}

/// What the bridge holds of one robot.
pub(super) struct RobotTopics {
    pub(super) id: RobotId,
    pub(super) namespace: String,
    model: RobotModel,
    scan: Publisher<LaserScan>,
    odom: Publisher<Odometry>,
    tf: Publisher<TfMessage>,
    tf_static: Publisher<TfMessage>,
    sonar: Publisher<Range>,
    camera: Publisher<Image>,
    cmd_vel: CmdVel,
    sonar_cursor: SonarCursor,
    /// When the last good command came; `None` once the watchdog stopped the robot (or before
    /// any command), so it stops it once, not every cycle.
    last_command: Option<Instant>,
}

/// What one cycle read of a robot under the world's lock; the laser is cast after.
pub(super) struct Reading {
    state: RobotState,
    shot: Option<LaserShot>,
    sonar: Vec<SonarReading>,
    image: Option<dsh_sim::Image>,
}

impl RobotTopics {
    pub(super) fn new(
        node: &mut Node,
        id: RobotId,
        namespace: String,
        model: RobotModel,
        stamped: bool,
    ) -> Result<Self> {
        let ns = namespace.as_str();
        let cmd_vel = if stamped {
            CmdVel::Stamped(topics::subscription(node, ns, "cmd_vel", qos::default())?)
        } else {
            CmdVel::Plain(topics::subscription(node, ns, "cmd_vel", qos::default())?)
        };
        Ok(Self {
            id,
            scan: topics::publisher(node, ns, "scan", qos::sensor_data())?,
            odom: topics::publisher(node, ns, "odom", qos::default())?,
            tf: topics::publisher(node, ns, "tf", qos::default())?,
            tf_static: topics::publisher(node, ns, "tf_static", qos::latched())?,
            sonar: topics::publisher(node, ns, "sonar", qos::sensor_data())?,
            camera: topics::publisher(node, ns, "camera/image_raw", qos::sensor_data())?,
            cmd_vel,
            sonar_cursor: SonarCursor::default(),
            last_command: None,
            model,
            namespace,
        })
    }

    /// The laser's and sonars' frames, once: the topic is latched.
    pub(super) fn publish_static(&self, stamp: Time, counters: &Counters) {
        counters.sent(
            self.tf_static
                .publish(frames::tf_static(&self.model, stamp)),
        );
    }

    /// Takes every command that arrived and applies the last good one; stops the robot when
    /// none came for `watchdog`. A command that does not decode or is not finite is dropped
    /// and counted.
    pub(super) fn command(
        &mut self,
        world: &mut World,
        now: Instant,
        watchdog: Duration,
        counters: &Counters,
    ) {
        let mut last = None;
        while let Some(taken) = self.cmd_vel.take() {
            match taken {
                Some(t) if t.linear.x.is_finite() && t.angular.z.is_finite() => {
                    Counters::bump(&counters.commands);
                    last = Some(t);
                }
                _ => Counters::bump(&counters.rejected_commands),
            }
        }
        if let Some(t) = last {
            if world.set_velocity(self.id, t.linear.x, t.angular.z).is_ok() {
                self.last_command = Some(now);
            } else {
                Counters::bump(&counters.rejected_commands);
            }
        } else if self
            .last_command
            .is_some_and(|at| now.duration_since(at) >= watchdog)
        {
            if let Ok(robot) = world.robot_mut(self.id) {
                robot.stop();
            }
            self.last_command = None;
            Counters::bump(&counters.watchdog_stops);
        }
    }

    /// Copies what this cycle publishes (cheap, under the lock; the laser is cast after it),
    /// and renders the camera when `camera` (a quarter of a millisecond).
    pub(super) fn read(
        &mut self,
        world: &World,
        laser: &dsh_sim::LaserConfig,
        camera: bool,
    ) -> Reading {
        let robot = &world.robots()[self.id.0];
        Reading {
            state: RobotState {
                pose: robot.pose(),
                odometry: robot.odometry(),
                velocity: robot.velocity(),
            },
            shot: world.laser_shot(self.id, laser).ok(),
            sonar: robot.fresh_sonar(&mut self.sonar_cursor),
            image: camera
                .then(|| world.camera_image(self.id, &CameraConfig::default()).ok())
                .flatten(),
        }
    }

    /// Casts the laser and publishes the cycle (outside the lock).
    pub(super) fn publish(
        &self,
        reading: Reading,
        laser: &dsh_sim::LaserConfig,
        stamp: Time,
        map_tf: bool,
        counters: &Counters,
    ) {
        counters.sent(self.odom.publish(frames::odometry(&reading.state, stamp)));
        counters.sent(self.tf.publish(frames::tf(&reading.state, stamp, map_tf)));
        if let Some(shot) = reading.shot {
            let s = shot.scan();
            let msg = frames::scan(&s.ranges, s.start_angle, s.step_angle, laser, stamp);
            if counters.sent(self.scan.publish(msg)) {
                Counters::bump(&counters.scans);
            }
        }
        for r in &reading.sonar {
            counters.sent(
                self.sonar
                    .publish(frames::sonar(r.disc, r.range, &self.model, stamp)),
            );
        }
        if let Some(image) = reading.image {
            counters.sent(self.camera.publish(frames::image(image, stamp)));
        }
    }
}
