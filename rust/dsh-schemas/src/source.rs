//! Where the native collector reads a robot, whatever the robot: a simulated world read in
//! place ([`SimSource`]), or a robot behind an otos server through its client's latest
//! readings ([`OtosSource`]), with no interpreter either way; a ROS 2 robot the same way.

use std::sync::Arc;

use dsh_core::{CallbackError, CallbackResult};
use dsh_net::client::{Encoders, OTOS_LASER_START, OTOS_LASER_STEP, OtosClient, otos_odometry};
use dsh_proto::jde::Stream;
use dsh_sim::{LaserConfig, Pose, RobotId, SimWorld};

/// What one read gives the collector.
#[derive(Clone, Debug, PartialEq)]
pub struct Reading {
    /// The odometry pose [x, y, theta].
    pub odometry: [f64; 3],
    /// The latest range (m) of each sonar disc, the longest where none was heard.
    pub sonar: Vec<f64>,
    /// The laser's latest scan, when asked for and there is one.
    pub laser: Option<Scan>,
    /// Seconds since the robot's last reading came in; infinite while its link is down (0 for
    /// a robot in the process). The behaviours stop the robot when it grows stale.
    pub link_age: f64,
}

/// A laser scan: ranges (m) from `start` (rad, laser frame) every `step`.
#[derive(Clone, Debug, PartialEq)]
pub struct Scan {
    pub ranges: Vec<f64>,
    pub start: f64,
    pub step: f64,
}

/// A robot's sensors as the native collector reads them.
pub trait Source: Send + Sync + 'static {
    /// The sonar discs' mounts (robot frame), none for a robot without a ring.
    fn sonar_mounts(&self) -> Vec<Pose>;
    /// The laser's mount (robot frame).
    fn laser_mount(&self) -> Pose;
    /// The readings now, the laser's with `laser`; None while there is no odometry yet.
    fn read(&self, laser: bool) -> CallbackResult<Option<Reading>>;
    /// `who` (the collector) woke and reads the laser too with `laser`: a robot over the
    /// network has the streams sent from now on.
    fn attend(&self, _who: &str, _laser: bool) -> CallbackResult<()> {
        Ok(())
    }
    /// `who` went to sleep.
    fn ignore(&self, _who: &str) -> CallbackResult<()> {
        Ok(())
    }
}

/// Robot `robot` of a simulated world shared with its other users.
pub struct SimSource {
    sim: Arc<dyn SimWorld>,
    robot: RobotId,
    mounts: Vec<Pose>,
    laser_mount: Pose,
}

impl SimSource {
    pub fn new(sim: Arc<dyn SimWorld>, robot: RobotId) -> Result<SimSource, String> {
        let (mounts, laser_mount) = crate::read_robot(&*sim, robot, |r| {
            let m = r.model();
            (m.sonar.iter().map(|d| d.pose).collect(), m.laser_pose)
        })
        .map_err(|e| e.message)?;
        Ok(SimSource {
            sim,
            robot,
            mounts,
            laser_mount,
        })
    }
}

impl Source for SimSource {
    fn sonar_mounts(&self) -> Vec<Pose> {
        self.mounts.clone()
    }

    fn laser_mount(&self) -> Pose {
        self.laser_mount
    }

    fn read(&self, laser: bool) -> CallbackResult<Option<Reading>> {
        let mut out = Err(format!("no robot {} in the world", self.robot.0));
        self.sim.with_world(&mut |w| {
            out = (|| {
                let r = w.robot(self.robot).map_err(|e| e.to_string())?;
                let o = r.odometry();
                let scan = if laser {
                    let s = w.laser_scan(self.robot, &LaserConfig::default());
                    let s = s.map_err(|e| e.to_string())?;
                    Some(Scan {
                        ranges: s.ranges,
                        start: s.start_angle,
                        step: s.step_angle,
                    })
                } else {
                    None
                };
                Ok(Reading {
                    odometry: [o.x, o.y, o.theta],
                    sonar: r.sonar_ranges(),
                    laser: scan,
                    link_age: 0.0,
                })
            })();
        });
        out.map(Some).map_err(CallbackError::new)
    }
}

/// The range (m) of a sonar disc not heard from yet: the Pioneer's 5 m.
const SONAR_MAX_RANGE: f64 = 5.0;
/// The pose of otos's encoders in the frame whose pose `origin` is the robot's start, as this
/// crate's otos readers (the source, the camera) place them.
pub fn otos_pose(origin: &Pose, encoders: Encoders) -> Pose {
    let (x, y, theta) = otos_odometry(encoders);
    origin.compose(&Pose::new(x, y, theta))
}

/// A robot behind an otos server, its odometry in the frame of `origin` (as `NetworkRobot`'s).
pub struct OtosSource {
    client: Arc<OtosClient>,
    origin: Pose,
    mounts: Vec<Pose>,
}

impl OtosSource {
    pub fn new(client: Arc<OtosClient>, origin: Pose, mounts: Vec<Pose>) -> OtosSource {
        OtosSource {
            client,
            origin,
            mounts,
        }
    }
}

impl Source for OtosSource {
    fn sonar_mounts(&self) -> Vec<Pose> {
        self.mounts.clone()
    }

    fn laser_mount(&self) -> Pose {
        Pose::default() // otos gives a scan as from the robot's centre
    }

    fn read(&self, laser: bool) -> CallbackResult<Option<Reading>> {
        self.client.with_state(|s| {
            // During a cut (`!s.connected`) the readings age; only a closed client is an error.
            if s.closed {
                return Err(CallbackError::new(
                    "the robot server (otos) closed the connection",
                ));
            }
            let Some(encoders) = &s.encoders else {
                return Ok(None);
            };
            let o = otos_pose(&self.origin, encoders.value);
            let mut sonar = vec![SONAR_MAX_RANGE; self.mounts.len()];
            for (&disc, r) in &s.sonar {
                if let Some(slot) = sonar.get_mut(disc as usize) {
                    *slot = r.value / 1000.0;
                }
            }
            let scan = (s.laser.as_ref()).filter(|_| laser).map(|l| Scan {
                ranges: l.value.iter().map(|&mm| f64::from(mm) / 1000.0).collect(),
                start: OTOS_LASER_START,
                step: OTOS_LASER_STEP,
            });
            let link_age = match (s.connected, s.last_reading) {
                (true, Some(at)) => at.elapsed().as_secs_f64(),
                _ => f64::INFINITY, // a cut: the readings are old, however recent the last
            };
            Ok(Some(Reading {
                odometry: [o.x, o.y, o.theta],
                sonar,
                laser: scan,
                link_age,
            }))
        })
    }

    fn attend(&self, who: &str, laser: bool) -> CallbackResult<()> {
        let mut streams = vec![Stream::Sonar, Stream::Encoders];
        if laser {
            streams.push(Stream::Laser);
        }
        (self.client.attend(who, &streams)).map_err(|e| {
            CallbackError::new(format!(
                "cannot subscribe to the robot server's streams: {e}"
            ))
        })
    }

    fn ignore(&self, who: &str) -> CallbackResult<()> {
        (self.client.ignore(who)).map_err(|e| {
            CallbackError::new(format!(
                "cannot unsubscribe from the robot server's streams: {e}"
            ))
        })
    }
}
