//! The ROS 2 profile: its channels, and its encoder. Each message is a `dsh-ros2-msgs` type
//! in CDR, on the topic and in the frames `dsh serve --ros2` publishes it (REP 103 and 105:
//! `odom` -> `base_link`, with the simulator's ground truth as `map` -> `odom`; the laser and
//! sonar frames on `tf_static`), built by the same functions (`dsh_ros2_msgs::frames`,
//! `grid`). What has no ROS type (the contacts, navigate's plan, the trace, the hierarchy,
//! the map's walls and boxes) is the JSON profile's text in `std_msgs/String` on `/dsh/...`.
//! Stamps and log times are runtime time, as in the JSON profile.

use std::f64::consts::PI;

use dsh_ros2_msgs::frames::{self, RobotState};
use dsh_ros2_msgs::{
    CompressedImage, Header, LaserScan, Message, OccupancyGrid, Odometry, PoseArray, Range,
    StringMsg, TfMessage, Time, Twist, cdr, definitions, grid,
};
use dsh_sim::model::SonarDisc;
use dsh_sim::{LaserConfig, Pose, RobotModel};
use serde::Serialize;

use crate::messages::{self, LASER_FOV};
use crate::writer::{Sample, Sink};

/// The QoS a channel's messages were offered with, as `dsh-ros2` publishes them: what
/// `ros2 bag play` publishes them with again (a latched `/map` stays latched).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Qos {
    /// Best effort, keep last 5 (ROS 2's sensor data profile).
    Sensor,
    /// Reliable, volatile, keep last 10.
    Reliable,
    /// Reliable, transient local, keep last 1: a late subscriber still gets the last one.
    Latched,
}

/// One channel: its topic, its message type and its QoS.
#[derive(Clone, Copy, Debug)]
pub struct Channel {
    pub topic: &'static str,
    pub package: &'static str,
    pub name: &'static str,
    pub qos: Qos,
}

impl Channel {
    /// `package/msg/Name`: the schema's name, as rosbag2 names it.
    pub fn type_name(&self) -> String {
        format!("{}/msg/{}", self.package, self.name)
    }

    /// The schema's data: the type's full `ros2msg` definition.
    pub fn definition(&self) -> String {
        definitions::full_text(&self.type_name()).unwrap_or_default()
    }

    /// The channel's `offered_qos_profiles` metadata, as rosbag2 (its version 9 names)
    /// writes it; durations unspecified (zero), as in the default profiles.
    pub fn offered_qos(&self) -> String {
        let (reliability, durability, depth) = match self.qos {
            Qos::Sensor => ("best_effort", "volatile", 5),
            Qos::Reliable => ("reliable", "volatile", 10),
            Qos::Latched => ("reliable", "transient_local", 1),
        };
        let unspecified = "\n    sec: 0\n    nsec: 0";
        format!(
            "- history: keep_last\n  depth: {depth}\n  reliability: {reliability}\n  \
             durability: {durability}\n  deadline:{unspecified}\n  lifespan:{unspecified}\n  \
             liveliness: automatic\n  liveliness_lease_duration:{unspecified}\n  \
             avoid_ros_namespace_conventions: false"
        )
    }
}

macro_rules! channel {
    ($topic:literal, $ty:ty, $qos:ident) => {
        Channel {
            topic: $topic,
            package: <$ty as Message>::PACKAGE,
            name: <$ty as Message>::NAME,
            qos: Qos::$qos,
        }
    };
}

/// The topics, in the order they are registered (`Topic`'s).
pub const CHANNELS: &[Channel] = &[
    channel!("/map", OccupancyGrid, Latched),
    channel!("/tf_static", TfMessage, Latched),
    channel!("/tf", TfMessage, Reliable),
    channel!("/odom", Odometry, Reliable),
    channel!("/scan", LaserScan, Sensor),
    channel!("/sonar", Range, Sensor),
    channel!("/cmd_vel", Twist, Reliable),
    channel!("/camera/image_raw/compressed", CompressedImage, Sensor),
    channel!("/dsh/robots", PoseArray, Reliable),
    channel!("/dsh/contact", StringMsg, Reliable),
    channel!("/dsh/map", StringMsg, Latched),
    channel!("/dsh/plan", StringMsg, Latched),
    channel!("/dsh/trace", StringMsg, Reliable),
    channel!("/dsh/hierarchy", StringMsg, Latched),
];

/// A channel by its index in `CHANNELS`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Topic {
    Map,
    TfStatic,
    Tf,
    Odom,
    Scan,
    Sonar,
    CmdVel,
    Camera,
    Robots,
    Contact,
    Scene,
    Plan,
    Trace,
    Hierarchy,
}

pub(crate) struct Encoder {
    model: RobotModel,
    jpeg_quality: u8,
    /// Whether `tf_static` was written (with the first sample).
    static_written: bool,
    /// Buffers kept from message to message: the payload, a JSON text, a JPEG.
    payload: Vec<u8>,
    text: String,
    jpeg: Vec<u8>,
}

impl Encoder {
    pub(crate) fn new(jpeg_quality: u8) -> Encoder {
        Encoder {
            model: RobotModel::default(),
            jpeg_quality,
            static_written: false,
            payload: Vec::new(),
            text: String::new(),
            jpeg: Vec::new(),
        }
    }

    fn put<M: Serialize>(&mut self, sink: &mut Sink, t: f64, topic: Topic, message: &M) {
        match cdr::encode_into(message, &mut self.payload) {
            Ok(()) => sink.emit(t, topic as usize, &self.payload),
            Err(_) => sink.failed(),
        }
    }

    /// The JSON in `self.text` as a `std_msgs/String`.
    fn put_text(&mut self, sink: &mut Sink, t: f64, topic: Topic) {
        let message = StringMsg {
            data: std::mem::take(&mut self.text),
        };
        self.put(sink, t, topic, &message);
        self.text = message.data;
    }
}

impl super::Encode for Encoder {
    /// The model's frames when the source knows it; else a Pioneer's, with the sonar discs
    /// where the robot says they are.
    fn begin(&mut self, mounts: Vec<Pose>, model: Option<RobotModel>) {
        self.model = model.unwrap_or_else(|| {
            let mut m = RobotModel::default();
            if !mounts.is_empty() {
                m.sonar = mounts.into_iter().map(|pose| SonarDisc { pose }).collect();
            }
            m
        });
    }

    fn sample(&mut self, s: Sample, sink: &mut Sink) {
        let t = s.t;
        let stamp = Time::from_secs(t);
        if !self.static_written {
            self.static_written = true;
            let tf_static = frames::tf_static(&self.model, stamp);
            self.put(sink, t, Topic::TfStatic, &tf_static);
        }
        if let Some(map) = &s.map {
            let grid = grid::occupancy_of(&map.lines, &map.boxes, &map.points, stamp);
            self.put(sink, t, Topic::Map, &grid);
            self.text = messages::map(t, map);
            self.put_text(sink, t, Topic::Scene);
        }
        for e in &s.events {
            self.text.clear();
            e.write_json(&mut self.text);
            self.put_text(sink, t, Topic::Trace);
        }
        if let Some(schemas) = &s.hierarchy {
            self.text.clear();
            messages::hierarchy(&mut self.text, t, schemas);
            self.put_text(sink, t, Topic::Hierarchy);
        }
        if let Some(plan) = s.plan {
            self.text = plan;
            self.put_text(sink, t, Topic::Plan);
        }
        let Some(r) = &s.reading else {
            return;
        };
        let state = RobotState {
            pose: r.true_pose.unwrap_or(r.odometry),
            odometry: r.odometry,
            velocity: r.velocity.unwrap_or_default(),
        };
        self.put(
            sink,
            t,
            Topic::Tf,
            &frames::tf(&state, stamp, r.true_pose.is_some()),
        );
        self.put(sink, t, Topic::Odom, &frames::odometry(&state, stamp));
        for (disc, &range) in r.sonar.iter().enumerate() {
            let sonar = frames::sonar(disc, range, &self.model, stamp);
            self.put(sink, t, Topic::Sonar, &sonar);
        }
        if let Some(ranges) = &r.laser {
            // Right to left over the field of view, as the JSON profile's scan.
            let step = LASER_FOV / (ranges.len().max(2) - 1) as f64;
            let scan = frames::scan(ranges, -PI / 2.0, step, &LaserConfig::default(), stamp);
            self.put(sink, t, Topic::Scan, &scan);
        }
        self.text.clear();
        messages::contact(&mut self.text, t, &r.bumpers, r.stalled);
        self.put_text(sink, t, Topic::Contact);
        if let Some((v, w)) = r.command {
            self.put(sink, t, Topic::CmdVel, &Twist::planar(v, w));
        }
        if !r.others.is_empty() {
            let others = PoseArray {
                header: Header::new(stamp, frames::MAP),
                poses: r
                    .others
                    .iter()
                    .map(|p| dsh_ros2_msgs::Pose::planar(p.x, p.y, p.theta))
                    .collect(),
            };
            self.put(sink, t, Topic::Robots, &others);
        }
        if let Some(img) = &r.camera {
            if messages::jpeg(&mut self.jpeg, img, self.jpeg_quality) {
                let image = CompressedImage {
                    header: Header::new(stamp, frames::CAMERA_OPTICAL),
                    format: "jpeg".into(),
                    data: std::mem::take(&mut self.jpeg),
                };
                self.put(sink, t, Topic::Camera, &image);
                self.jpeg = image.data;
            } else {
                sink.failed();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_topic_names_its_channel_and_every_type_has_its_definition() {
        let named = [
            (Topic::Map, "/map"),
            (Topic::TfStatic, "/tf_static"),
            (Topic::Tf, "/tf"),
            (Topic::Odom, "/odom"),
            (Topic::Scan, "/scan"),
            (Topic::Sonar, "/sonar"),
            (Topic::CmdVel, "/cmd_vel"),
            (Topic::Camera, "/camera/image_raw/compressed"),
            (Topic::Robots, "/dsh/robots"),
            (Topic::Contact, "/dsh/contact"),
            (Topic::Scene, "/dsh/map"),
            (Topic::Plan, "/dsh/plan"),
            (Topic::Trace, "/dsh/trace"),
            (Topic::Hierarchy, "/dsh/hierarchy"),
        ];
        assert_eq!(named.len(), CHANNELS.len());
        for (topic, name) in named {
            assert_eq!(CHANNELS[topic as usize].topic, name);
        }
        for c in CHANNELS {
            let text = c.definition();
            assert!(!text.is_empty(), "{} has no definition", c.type_name());
        }
        assert_eq!(CHANNELS[0].type_name(), "nav_msgs/msg/OccupancyGrid");
        let latched = CHANNELS[0].offered_qos();
        assert!(
            latched.starts_with("- history: keep_last\n  depth: 1\n"),
            "{latched}"
        );
        assert!(
            latched.contains("\n  durability: transient_local\n"),
            "{latched}"
        );
        assert!(latched.ends_with("\n  avoid_ros_namespace_conventions: false"));
    }
}
