//! A ROS 2 robot as the library's Rust schemas read and drive it (`dsh-schemas`' `Source` and
//! `Drive`): the latest `scan` and `odom` read in place, `cmd_vel` through the motors thread,
//! with no interpreter, as a robot behind otos is read.

use std::sync::Arc;

use dsh_core::{CallbackError, CallbackResult};
use dsh_schemas::Drive;
use dsh_schemas::source::{Reading, Scan, Source};
use dsh_sim::Pose;

use super::{Attention, RobotClient};

/// The robot behind `client`; its odometry in the frame whose pose `origin` is the robot's
/// start when given (as `Ros2Robot`'s), its laser at `laser_mount` on the robot.
pub struct Ros2Source {
    client: Arc<RobotClient>,
    laser_mount: Pose,
    origin: Option<Pose>,
}

impl Ros2Source {
    pub fn new(client: Arc<RobotClient>, laser_mount: Pose, origin: Option<Pose>) -> Ros2Source {
        Ros2Source {
            client,
            laser_mount,
            origin,
        }
    }
}

fn failed(e: crate::Error) -> CallbackError {
    CallbackError::new(e.to_string())
}

impl Source for Ros2Source {
    fn sonar_mounts(&self) -> Vec<Pose> {
        Vec::new() // a ROS 2 robot's ranges come as a laser scan
    }

    fn laser_mount(&self) -> Pose {
        self.laser_mount
    }

    fn read(&self, laser: bool) -> CallbackResult<Option<Reading>> {
        let Some(o) = self.client.odometry() else {
            return Ok(None);
        };
        let odometry = match self.origin {
            None => [o.x, o.y, o.theta],
            Some(origin) => {
                let p = origin.compose(&Pose::new(o.x, o.y, o.theta));
                [p.x, p.y, p.theta]
            }
        };
        // As `Ros2Robot.laser`: a beam with no return (inf, NaN, outside the scan's range)
        // reads range_max.
        let scan = (self.client.scan()).filter(|_| laser).map(|s| {
            let (lo, hi) = (f64::from(s.range_min), f64::from(s.range_max));
            let ranges = (s.ranges.iter())
                .map(|&r| f64::from(r))
                .map(|r| {
                    if r.is_finite() && r >= lo && r <= hi {
                        r
                    } else {
                        hi
                    }
                })
                .collect();
            Scan {
                ranges,
                start: f64::from(s.angle_min),
                step: f64::from(s.angle_increment),
            }
        });
        // ROS 2 tells of no link: how long odometry has been silent is its age.
        let link_age = (self.client.since_odometry()).map_or(f64::INFINITY, |d| d.as_secs_f64());
        Ok(Some(Reading {
            odometry,
            sonar: Vec::new(),
            laser: scan,
            link_age,
        }))
    }

    fn attend(&self, who: &str, laser: bool) -> CallbackResult<()> {
        let attention = Attention {
            scan: laser,
            odometry: true,
            camera: false,
            sonar: false, // the collector's mounts are fixed when it is made: the laser's
        };
        self.client.attend(who, attention).map_err(failed)
    }

    fn ignore(&self, who: &str) -> CallbackResult<()> {
        self.client.ignore(who).map_err(failed)
    }
}

/// The robot's `cmd_vel`, through the client's motors (which resend it).
pub struct Ros2Drive(pub Arc<RobotClient>);

impl Drive for Ros2Drive {
    fn set_velocity(&self, v: f64, w: f64) -> Result<(), CallbackError> {
        self.0.drive(v, w).map_err(failed)
    }
}
