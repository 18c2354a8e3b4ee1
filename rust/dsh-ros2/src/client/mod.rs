//! The client side of a ROS 2 robot (`open_robot("ros2")`): its laser, odometry and camera
//! read from `scan`, `odom` and `camera/image_raw` while someone attends to them, its motion
//! commanded on `cmd_vel`.
//!
//! Each attended topic has a thread of its own that waits on the subscription ([`feed`]) and
//! keeps the latest message, converted to what `dsh.robot.Robot` reads; readers copy that
//! under a short lock. Nothing here holds or needs the Python interpreter.
mod feed;
mod motors;
pub mod native;
mod readers;
mod runtime_topics;
mod sonar;

use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use dsh_base::{ignoring_poison, lock_ignoring_poison};
use dsh_ros2_msgs::Message;
use dsh_ros2_msgs::{CompressedImage, Image, LaserScan, Odometry, Range, TfMessage, Time};
use ros2_client::{Context, Node};
use serde::de::DeserializeOwned;

use crate::error::{Error, Result};
use crate::participant::{Ros2Config, node};
use crate::{qos, topics};
use dsh_core::Trigger;
use feed::Feed;
use motors::{CmdPublisher, Motors};
use readers::{Readers, fire, to_fire};
use runtime_topics::RuntimeTopics;
pub use sonar::Disc;
use sonar::Ring;

fn stamp_now() -> Time {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64());
    Time::from_secs(secs)
}

/// How to reach the robot.
#[derive(Debug, Clone)]
pub struct ClientConfig {
    pub ros2: Ros2Config,
    /// The robot's namespace: "/" or "/robot0".
    pub namespace: String,
    /// Send `cmd_vel` as `TwistStamped` rather than `Twist`.
    pub stamped_cmd_vel: bool,
    /// How often a command that moves the robot is sent again.
    pub resend: Duration,
    /// Read the camera from `camera/image_raw/compressed` (`sensor_msgs/CompressedImage`,
    /// JPEG or PNG, as `image_transport` publishes it) instead of `camera/image_raw`.
    pub compressed_camera: bool,
}

impl Default for ClientConfig {
    fn default() -> Self {
        Self {
            ros2: Ros2Config::default(),
            namespace: "/".into(),
            stamped_cmd_vel: false,
            resend: Duration::from_millis(100),
            compressed_camera: false,
        }
    }
}

/// The latest scan, as it came (ROS angles: counter-clockwise from the laser's x axis).
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    pub angle_min: f32,
    pub angle_increment: f32,
    pub range_min: f32,
    pub range_max: f32,
    pub ranges: Vec<f32>,
    /// The header's stamp (s) and the laser's frame.
    pub stamp: f64,
    pub frame_id: String,
}

/// The latest odometry: the pose in the odometry frame and the twist.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometryReading {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub v: f64,
    pub w: f64,
    pub stamp: f64,
}

impl From<&Odometry> for OdometryReading {
    fn from(o: &Odometry) -> Self {
        let p = o.pose.pose;
        Self {
            x: p.position.x,
            y: p.position.y,
            theta: p.orientation.yaw(),
            v: o.twist.twist.linear.x,
            w: o.twist.twist.angular.z,
            stamp: o.header.stamp.as_secs(),
        }
    }
}

/// The latest camera image, as it came: rows of `step` bytes in `encoding` (`rgb8`, `bgr8`,
/// `mono8` ...), or, `compressed`, a whole file in `encoding` (the `format` of a
/// `CompressedImage`: `jpeg`, `png`, `rgb8; jpeg compressed bgr8` ...; no size until decoded).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub step: u32,
    pub encoding: String,
    pub data: Vec<u8>,
    pub compressed: bool,
}

/// Which topics to subscribe.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Attention {
    pub scan: bool,
    pub odometry: bool,
    pub camera: bool,
    /// `sonar` (`sensor_msgs/Range`) and the discs' mounts on `tf_static`.
    pub sonar: bool,
}

/// What the client received and sent so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ClientStats {
    pub scans: u64,
    pub odometry: u64,
    pub images: u64,
    pub ranges: u64,
    /// Samples that did not decode, or decoded to a non-finite pose.
    pub dropped: u64,
    pub commands_sent: u64,
    pub commands_failed: u64,
}

#[derive(Default)]
struct Latest {
    scan: Option<Scan>,
    odometry: Option<OdometryReading>,
    /// When the latest odometry came in.
    odometry_at: Option<Instant>,
    frame: Option<Frame>,
    ring: Ring,
    stats: ClientStats,
    /// The readers' triggers, with what each attends to (`Readers::wakes`).
    wakes: Vec<(Attention, Trigger)>,
}

type Shared = Arc<(Mutex<Latest>, Condvar)>;

#[derive(Default)]
struct Feeds {
    scan: Option<Feed>,
    odometry: Option<Feed>,
    camera: Option<Feed>,
    sonar: Option<(Feed, Feed)>,
    /// What each reader (a schema, Python's or Rust's) attends to: the feeds are their union.
    readers: Readers,
}

/// Starts `slot`'s feed when `on` and it has none, ends it when not `on`.
fn toggle<F>(slot: &mut Option<F>, on: bool, start: impl FnOnce() -> Result<F>) -> Result<()> {
    if !on {
        *slot = None;
    } else if slot.is_none() {
        *slot = Some(start()?);
    }
    Ok(())
}

/// A ROS 2 robot seen from dsh. Dropping it ends its threads and its participant.
pub struct RobotClient {
    // Field order is drop order: the feeds and the motors end before the node and the
    // participant they use.
    feeds: Mutex<Feeds>,
    motors: Motors,
    runtime: Mutex<Option<Arc<RuntimeTopics>>>,
    node: Mutex<Node>,
    _context: Context,
    namespace: String,
    compressed_camera: bool,
    latest: Shared,
}

impl RobotClient {
    /// Opens a participant and the `cmd_vel` writer; subscribes nothing until [`attend`].
    ///
    /// [`attend`]: RobotClient::attend
    pub fn open(config: &ClientConfig) -> Result<RobotClient> {
        let ns = config.namespace.as_str();
        if !ns.starts_with('/') {
            return Err(Error::Config(format!(
                "namespace {ns:?}: must start with '/' (\"/\" or \"/robot0\")"
            )));
        }
        let context = config.ros2.context()?;
        let mut node = node(&context, ns, &format!("dsh_robot_{}", std::process::id()))?;
        let publisher = if config.stamped_cmd_vel {
            CmdPublisher::Stamped(topics::publisher(&mut node, ns, "cmd_vel", qos::default())?)
        } else {
            CmdPublisher::Plain(topics::publisher(&mut node, ns, "cmd_vel", qos::default())?)
        };
        Ok(RobotClient {
            feeds: Mutex::new(Feeds::default()),
            motors: Motors::start(publisher, config.resend)?,
            runtime: Mutex::new(None),
            node: Mutex::new(node),
            _context: context,
            namespace: config.namespace.clone(),
            compressed_camera: config.compressed_camera,
            latest: Arc::new((Mutex::new(Latest::default()), Condvar::new())),
        })
    }

    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// Publishes the hierarchy and the trace of `watch`'s runtime on `dsh/hierarchy` and
    /// `dsh/trace` in the robot's namespace, until it stops or this client closes. A runtime
    /// attached later takes the topics over.
    pub fn publish_runtime(&self, watch: dsh_core::Watch) -> Result<()> {
        let mut slot = lock_ignoring_poison(&self.runtime);
        if slot.is_none() {
            let mut node = lock_ignoring_poison(&self.node);
            *slot = Some(Arc::new(RuntimeTopics::new(&mut node, &self.namespace)?));
        }
        let topics = slot.as_ref().map(Arc::clone);
        drop(slot);
        match topics {
            Some(t) => RuntimeTopics::observe(&t, watch),
            None => Ok(()),
        }
    }

    /// Attention: `who` reads what `attention` names from now on (instead of what it did
    /// before). `scan`, `odom` and `camera/image_raw` are subscribed while anyone attends to
    /// them and let go of when nobody does: a topic nobody reads costs the robot nothing. The
    /// latest message stays readable.
    pub fn attend(&self, who: &str, attention: Attention) -> Result<()> {
        let mut feeds = lock_ignoring_poison(&self.feeds);
        feeds.readers.attend(who, attention);
        self.apply(&mut feeds)
    }

    /// `who` (a schema that follows the robot) takes a turn at once, through `trigger`,
    /// whenever a message of what it attends to arrives, until it is ignored.
    pub fn trigger_on(&self, who: &str, trigger: Trigger) -> Result<()> {
        let mut feeds = lock_ignoring_poison(&self.feeds);
        feeds.readers.trigger_on(who, trigger);
        self.apply(&mut feeds)
    }

    /// `who` reads nothing any more (and is woken by nothing).
    pub fn ignore(&self, who: &str) -> Result<()> {
        let mut feeds = lock_ignoring_poison(&self.feeds);
        if !feeds.readers.ignore(who) {
            return Ok(());
        }
        self.apply(&mut feeds)
    }

    fn apply(&self, feeds: &mut Feeds) -> Result<()> {
        lock_ignoring_poison(&self.latest.0).wakes = feeds.readers.wakes();
        let wanted = feeds.readers.wanted();
        toggle(&mut feeds.scan, wanted.scan, || self.scan_feed())?;
        toggle(&mut feeds.odometry, wanted.odometry, || {
            self.odometry_feed()
        })?;
        toggle(&mut feeds.camera, wanted.camera, || self.camera_feed())?;
        toggle(&mut feeds.sonar, wanted.sonar, || self.sonar_feeds())
    }

    /// Which topics are subscribed now.
    pub fn attended(&self) -> Attention {
        let feeds = lock_ignoring_poison(&self.feeds);
        Attention {
            scan: feeds.scan.is_some(),
            odometry: feeds.odometry.is_some(),
            camera: feeds.camera.is_some(),
            sonar: feeds.sonar.is_some(),
        }
    }

    fn scan_feed(&self) -> Result<Feed> {
        let sub = {
            let mut node = lock_ignoring_poison(&self.node);
            topics::subscription::<LaserScan>(
                &mut node,
                &self.namespace,
                "scan",
                qos::sensor_data(),
            )?
        };
        let (keep, drop_) = (Arc::clone(&self.latest), Arc::clone(&self.latest));
        Feed::start(
            "scan",
            sub,
            move |m: LaserScan| {
                let scan = Scan {
                    angle_min: m.angle_min,
                    angle_increment: m.angle_increment,
                    range_min: m.range_min,
                    range_max: m.range_max,
                    ranges: m.ranges,
                    stamp: m.header.stamp.as_secs(),
                    frame_id: m.header.frame_id,
                };
                let woken = {
                    let mut l = lock_ignoring_poison(&keep.0);
                    l.scan = Some(scan);
                    l.stats.scans += 1;
                    to_fire(&l.wakes, |a| a.scan)
                };
                fire(&woken);
            },
            move || lock_ignoring_poison(&drop_.0).stats.dropped += 1,
        )
    }

    fn odometry_feed(&self) -> Result<Feed> {
        let sub = {
            let mut node = lock_ignoring_poison(&self.node);
            // Reliable, as ROS 2 robots publish it; a best-effort writer would not match, but
            // none is known to publish odometry so.
            topics::subscription::<Odometry>(
                &mut node,
                &self.namespace,
                "odom",
                qos::sensor_data(),
            )?
        };
        let (keep, drop_) = (Arc::clone(&self.latest), Arc::clone(&self.latest));
        Feed::start(
            "odom",
            sub,
            move |m: Odometry| {
                let reading = OdometryReading::from(&m);
                let (lock, wake) = &*keep;
                let mut l = lock_ignoring_poison(lock);
                if [reading.x, reading.y, reading.theta]
                    .iter()
                    .all(|v| v.is_finite())
                {
                    l.odometry = Some(reading);
                    l.odometry_at = Some(Instant::now());
                    l.stats.odometry += 1;
                    wake.notify_all();
                    let woken = to_fire(&l.wakes, |a| a.odometry);
                    drop(l);
                    fire(&woken);
                } else {
                    l.stats.dropped += 1;
                }
            },
            move || lock_ignoring_poison(&drop_.0).stats.dropped += 1,
        )
    }

    /// The camera topic this client reads.
    pub fn camera_topic(&self) -> &'static str {
        if self.compressed_camera {
            "camera/image_raw/compressed"
        } else {
            "camera/image_raw"
        }
    }

    fn camera_feed(&self) -> Result<Feed> {
        if self.compressed_camera {
            return self.camera_feed_of(|m: CompressedImage| {
                // A file to decode: its size is not known here; an empty one is no image.
                (!m.data.is_empty()).then_some(Frame {
                    width: 0,
                    height: 0,
                    step: 0,
                    encoding: m.format,
                    data: m.data,
                    compressed: true,
                })
            });
        }
        self.camera_feed_of(|m: Image| {
            // Rows of `step` bytes: a message that does not hold them is dropped.
            ((m.step as usize).saturating_mul(m.height as usize) <= m.data.len()).then_some(Frame {
                width: m.width,
                height: m.height,
                step: m.step,
                encoding: m.encoding,
                data: m.data,
                compressed: false,
            })
        })
    }

    /// The camera's feed of messages of type `M`, each made a frame by `frame` (None: dropped
    /// and counted).
    fn camera_feed_of<M>(&self, frame: fn(M) -> Option<Frame>) -> Result<Feed>
    where
        M: Message + DeserializeOwned + Send + 'static,
    {
        let sub = {
            let mut node = lock_ignoring_poison(&self.node);
            let ns = &self.namespace;
            topics::subscription::<M>(&mut node, ns, self.camera_topic(), qos::sensor_data())?
        };
        let (keep, drop_) = (Arc::clone(&self.latest), Arc::clone(&self.latest));
        Feed::start(
            "camera",
            sub,
            move |m: M| {
                let mut l = lock_ignoring_poison(&keep.0);
                match frame(m) {
                    Some(f) => {
                        l.frame = Some(f);
                        l.stats.images += 1;
                        let woken = to_fire(&l.wakes, |a| a.camera);
                        drop(l);
                        fire(&woken);
                    }
                    None => l.stats.dropped += 1,
                }
            },
            move || lock_ignoring_poison(&drop_.0).stats.dropped += 1,
        )
    }

    /// The sonar readings (`sonar`) and the discs' mounts (`tf_static`), both subscribed
    /// while someone attends to the sonar.
    fn sonar_feeds(&self) -> Result<(Feed, Feed)> {
        let (ranges, mounts) = {
            let mut node = lock_ignoring_poison(&self.node);
            let ns = &self.namespace;
            (
                topics::subscription::<Range>(&mut node, ns, "sonar", qos::sensor_data())?,
                topics::subscription::<TfMessage>(&mut node, ns, "tf_static", qos::latched())?,
            )
        };
        let (keep, drop_) = (Arc::clone(&self.latest), Arc::clone(&self.latest));
        let readings = Feed::start(
            "sonar",
            ranges,
            move |m: Range| {
                let mut l = lock_ignoring_poison(&keep.0);
                if l.ring.reading(&m) {
                    l.stats.ranges += 1;
                    let woken = to_fire(&l.wakes, |a| a.sonar);
                    drop(l);
                    fire(&woken);
                } else {
                    l.stats.dropped += 1;
                }
            },
            move || lock_ignoring_poison(&drop_.0).stats.dropped += 1,
        )?;
        let (keep, drop_) = (Arc::clone(&self.latest), Arc::clone(&self.latest));
        let mounts = Feed::start(
            "tf_static",
            mounts,
            move |m: TfMessage| lock_ignoring_poison(&keep.0).ring.mounts(&m),
            move || lock_ignoring_poison(&drop_.0).stats.dropped += 1,
        )?;
        Ok((readings, mounts))
    }

    /// The sonar discs known so far (a mount on `tf_static` and a reading each), in frame order.
    pub fn sonar(&self) -> Vec<Disc> {
        lock_ignoring_poison(&self.latest.0).ring.discs()
    }

    /// How long ago the latest odometry came in; None before the first.
    pub fn since_odometry(&self) -> Option<Duration> {
        lock_ignoring_poison(&self.latest.0)
            .odometry_at
            .map(|t| t.elapsed())
    }

    pub fn frame(&self) -> Option<Frame> {
        lock_ignoring_poison(&self.latest.0).frame.clone()
    }

    pub fn scan(&self) -> Option<Scan> {
        lock_ignoring_poison(&self.latest.0).scan.clone()
    }

    pub fn odometry(&self) -> Option<OdometryReading> {
        lock_ignoring_poison(&self.latest.0).odometry
    }

    /// Waits up to `timeout` for odometry messages beyond the first `after` received.
    pub fn wait_odometry(&self, after: u64, timeout: Duration) -> Result<OdometryReading> {
        let deadline = Instant::now() + timeout;
        let (lock, wake) = &*self.latest;
        let mut l = lock_ignoring_poison(lock);
        loop {
            if l.stats.odometry > after
                && let Some(o) = l.odometry
            {
                return Ok(o);
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(Error::TimedOut(format!(
                    "no odometry on {}odom within {:.1} s",
                    topic_prefix(&self.namespace),
                    timeout.as_secs_f64()
                )));
            }
            l = ignoring_poison(wake.wait_timeout(l, left)).0;
        }
    }

    /// Commands forward `v` (m/s) and counter-clockwise `w` (rad/s); refuses non-finite ones.
    pub fn drive(&self, v: f64, w: f64) -> Result<()> {
        if !(v.is_finite() && w.is_finite()) {
            return Err(Error::Config(format!("velocity ({v}, {w}) is not finite")));
        }
        self.motors.drive(v, w);
        Ok(())
    }

    /// The last command (m/s, rad/s), whoever gave it (a Python schema, a Rust one), and how
    /// long ago it last changed.
    pub fn command(&self) -> ((f64, f64), Option<Duration>) {
        self.motors.command()
    }

    pub fn stats(&self) -> ClientStats {
        let mut s = lock_ignoring_poison(&self.latest.0).stats;
        (s.commands_sent, s.commands_failed) = self.motors.counts();
        s
    }
}

/// "/robot0" as "/robot0/", "/" as "/": what a topic name starts with.
fn topic_prefix(ns: &str) -> String {
    if ns.ends_with('/') {
        ns.to_owned()
    } else {
        format!("{ns}/")
    }
}
