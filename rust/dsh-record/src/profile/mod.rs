//! The profiles a recording is written in. **JSON** (the default): every message JSON with a
//! JSON schema per channel, Foxglove's where one fits (`channels`, `messages`). **ROS 2**: the
//! MCAP `ros2` profile, what `ros2 bag` writes and reads: CDR messages (`dsh-ros2-msgs`'
//! types, the encoding ROS 2 middlewares send) with `ros2msg` schemas (the full interface
//! definitions), on the topics and in the frames of `dsh serve --ros2` (`ros2`).
//!
//! The sampler copies the same things whatever the profile; only the writer's encoder
//! (`Encode`) differs.

mod json;
pub mod ros2;

use std::collections::BTreeMap;

use dsh_sim::{Pose, RobotModel};

use crate::channels::CHANNELS;
use crate::error::RecordError;
use crate::writer::{Sample, Sink};

/// How a recording's messages are encoded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Profile {
    /// JSON messages with JSON schemas (Foxglove's well-known ones where they fit).
    #[default]
    Json,
    /// The MCAP `ros2` profile: CDR messages with `ros2msg` schemas, as rosbag2 writes them.
    Ros2,
}

/// One channel as the file registers it.
pub(crate) struct Registration {
    pub topic: &'static str,
    pub schema_name: String,
    pub schema_encoding: &'static str,
    pub schema_data: String,
    pub message_encoding: &'static str,
    pub metadata: BTreeMap<String, String>,
}

/// The messages of one profile: what the writer's thread turns each sample into.
pub(crate) trait Encode: Send {
    /// The run's first news: the sonar mounts, and the robot's model when the source knows it.
    fn begin(&mut self, mounts: Vec<Pose>, model: Option<RobotModel>);
    /// Encodes `sample` and writes its messages into `sink`, by channel index.
    fn sample(&mut self, sample: Sample, sink: &mut Sink);
}

impl Profile {
    /// `json` or `ros2`.
    pub fn parse(name: &str) -> Result<Profile, RecordError> {
        match name {
            "json" => Ok(Profile::Json),
            "ros2" => Ok(Profile::Ros2),
            _ => Err(RecordError::Invalid(format!(
                "profile must be \"json\" or \"ros2\", not {name:?}"
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Profile::Json => "json",
            Profile::Ros2 => "ros2",
        }
    }

    /// The profile of the file's header: none for JSON (it is no ROS profile), `ros2`.
    pub(crate) fn header(self) -> &'static str {
        match self {
            Profile::Json => "",
            Profile::Ros2 => "ros2",
        }
    }

    /// The topics, in the order they are registered (a channel's index is its place here).
    pub fn topics(self) -> Vec<&'static str> {
        match self {
            Profile::Json => CHANNELS.iter().map(|c| c.topic).collect(),
            Profile::Ros2 => ros2::CHANNELS.iter().map(|c| c.topic).collect(),
        }
    }

    pub(crate) fn channels(self) -> Vec<Registration> {
        match self {
            Profile::Json => CHANNELS
                .iter()
                .map(|c| Registration {
                    topic: c.topic,
                    schema_name: c.schema.to_string(),
                    schema_encoding: "jsonschema",
                    schema_data: c.schema_json.to_string(),
                    message_encoding: "json",
                    metadata: BTreeMap::new(),
                })
                .collect(),
            Profile::Ros2 => ros2::CHANNELS
                .iter()
                .map(|c| Registration {
                    topic: c.topic,
                    schema_name: c.type_name(),
                    schema_encoding: "ros2msg",
                    schema_data: c.definition(),
                    message_encoding: "cdr",
                    metadata: BTreeMap::from([(
                        "offered_qos_profiles".to_string(),
                        c.offered_qos(),
                    )]),
                })
                .collect(),
        }
    }

    pub(crate) fn encoder(self, jpeg_quality: u8) -> Box<dyn Encode> {
        match self {
            Profile::Json => Box::new(json::Encoder::new(jpeg_quality)),
            Profile::Ros2 => Box::new(ros2::Encoder::new(jpeg_quality)),
        }
    }
}
