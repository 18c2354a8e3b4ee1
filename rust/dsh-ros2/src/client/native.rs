//! A ROS 2 robot as the library's Rust schemas read and drive it (`dsh-schemas`' `Source`,
//! `Camera` and `Drive`): the latest `scan`, `odom` and camera image read in place, `cmd_vel`
//! through the motors thread, with no interpreter, as a robot behind otos is read.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use dsh_core::{CallbackError, CallbackResult};
use dsh_schemas::Drive;
use dsh_schemas::source::{Reading, Scan, Source};
use dsh_schemas::vision::{Camera, Optics};
use dsh_sim::{Image, Pose};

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
        let Some(odometry) = odometry(&self.client, self.origin) else {
            return Ok(None);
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

/// The client's latest odometry pose, in the frame whose pose `origin` is the robot's start
/// when given.
fn odometry(client: &RobotClient, origin: Option<Pose>) -> Option<[f64; 3]> {
    let o = client.odometry()?;
    Some(match origin {
        None => [o.x, o.y, o.theta],
        Some(origin) => {
            let p = origin.compose(&Pose::new(o.x, o.y, o.theta));
            [p.x, p.y, p.theta]
        }
    })
}

/// The robot's camera behind `client` for the colour schemas: each new raw image (`rgb8` or
/// `bgr8`) once, with the odometry then, the camera topic subscribed while a schema attends
/// to it (attention: asleep, no image crosses the wire). An image already grabbed is no
/// frame: placed by the odometry of later, it would put the ball where the robot has moved.
pub struct Ros2Camera {
    client: Arc<RobotClient>,
    origin: Option<Pose>,
    optics: Optics,
    frames: AtomicU64,
    /// The client's image count at the last grab.
    seen: AtomicU64,
}

impl Ros2Camera {
    pub fn new(client: Arc<RobotClient>, origin: Option<Pose>, optics: Optics) -> Ros2Camera {
        Ros2Camera {
            client,
            origin,
            optics,
            frames: AtomicU64::new(0),
            seen: AtomicU64::new(0),
        }
    }
}

impl Camera for Ros2Camera {
    fn optics(&self) -> Optics {
        self.optics
    }

    fn grab(&self, image: &mut Image) -> CallbackResult<Option<[f64; 3]>> {
        let images = self.client.stats().images;
        let Some(f) = self.client.frame() else {
            return Ok(None); // none in yet
        };
        if self.seen.swap(images, Ordering::Relaxed) == images {
            return Ok(None); // no new image since the last grab
        }
        let swap = match f.encoding.as_str() {
            _ if f.compressed => {
                return Err(CallbackError::new(format!(
                    "the camera sends compressed images ({}): the Rust colour blob reads raw \
                     rgb8 or bgr8 (camera/image_raw); use ColourBlob, which decodes them",
                    f.encoding
                )));
            }
            "rgb8" => false,
            "bgr8" => true,
            other => {
                return Err(CallbackError::new(format!(
                    "camera images in {other}: the Rust colour blob reads rgb8 or bgr8"
                )));
            }
        };
        let (w, h, step) = (f.width as usize, f.height as usize, f.step as usize);
        if step < w * 3 || f.data.len() < step * h {
            return Ok(None); // a malformed message: dropped
        }
        let Some(pose) = odometry(&self.client, self.origin) else {
            return Ok(None);
        };
        image.width = w;
        image.height = h;
        image.data.clear();
        for row in f.data.chunks_exact(step).take(h) {
            for p in row[..w * 3].chunks_exact(3) {
                image.data.extend(if swap {
                    [p[2], p[1], p[0]]
                } else {
                    [p[0], p[1], p[2]]
                });
            }
        }
        self.frames.fetch_add(1, Ordering::Relaxed);
        Ok(Some(pose))
    }

    fn attend(&self, who: &str) -> CallbackResult<()> {
        let attention = Attention {
            camera: true,
            odometry: true,
            ..Attention::default()
        };
        self.client.attend(who, attention).map_err(failed)
    }

    fn ignore(&self, who: &str) -> CallbackResult<()> {
        self.client.ignore(who).map_err(failed)
    }

    fn frames(&self) -> u64 {
        self.frames.load(Ordering::Relaxed)
    }
}

/// The robot's `cmd_vel`, through the client's motors (which resend it).
pub struct Ros2Drive(pub Arc<RobotClient>);

impl Drive for Ros2Drive {
    fn set_velocity(&self, v: f64, w: f64) -> Result<(), CallbackError> {
        self.0.drive(v, w).map_err(failed)
    }
}
