//! The channels of a recording: each topic with the JSON schema of its messages.
//!
//! Where the field has a well-known schema, the channel uses Foxglove's (by name, with its
//! fields: Foxglove, and tools that read its schemas, show these channels without being told
//! how): poses, the laser scan, camera images, frame transforms and scene entities for the map.
//! The DSH-specific ones (sonar with its echo points, contacts, the commanded velocity, the
//! plan, trace events and the hierarchy) are named `dsh.*`. Every message is JSON; bytes are
//! base64, as Foxglove's JSON encoding has them. The schemas are the files in `schemas/`.

/// One channel: its topic, and its schema's name and JSON text.
#[derive(Clone, Copy, Debug)]
pub struct Channel {
    pub topic: &'static str,
    pub schema: &'static str,
    pub schema_json: &'static str,
}

macro_rules! channel {
    ($topic:literal, $schema:literal) => {
        Channel {
            topic: $topic,
            schema: $schema,
            schema_json: include_str!(concat!("../schemas/", $schema, ".json")),
        }
    };
}

/// The topics, in the order they are registered.
pub const CHANNELS: &[Channel] = &[
    channel!("/map", "foxglove.SceneUpdate"),
    channel!("/robot/true_pose", "foxglove.PoseInFrame"),
    channel!("/robot/odometry", "foxglove.PoseInFrame"),
    channel!("/tf", "foxglove.FrameTransform"),
    channel!("/robot/sonar", "dsh.Sonar"),
    channel!("/robot/laser", "foxglove.LaserScan"),
    channel!("/robot/contact", "dsh.Contact"),
    channel!("/robot/cmd_vel", "dsh.Velocity"),
    channel!("/robot/camera", "foxglove.CompressedImage"),
    channel!("/world/robots", "foxglove.PosesInFrame"),
    channel!("/world/balls", "foxglove.PosesInFrame"),
    channel!("/navigate/plan", "dsh.Plan"),
    channel!("/dsh/trace", "dsh.TraceEvent"),
    channel!("/dsh/hierarchy", "dsh.Hierarchy"),
];

/// A channel by its index in `CHANNELS`, named for the messages' code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Topic {
    Map,
    TruePose,
    Odometry,
    Transform,
    Sonar,
    Laser,
    Contact,
    Velocity,
    Camera,
    Robots,
    Balls,
    Plan,
    Trace,
    Hierarchy,
}

impl Topic {
    pub fn index(self) -> usize {
        self as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_topic_names_its_channel_and_every_schema_is_titled_by_its_name() {
        let named = [
            (Topic::Map, "/map"),
            (Topic::TruePose, "/robot/true_pose"),
            (Topic::Odometry, "/robot/odometry"),
            (Topic::Transform, "/tf"),
            (Topic::Sonar, "/robot/sonar"),
            (Topic::Laser, "/robot/laser"),
            (Topic::Contact, "/robot/contact"),
            (Topic::Velocity, "/robot/cmd_vel"),
            (Topic::Camera, "/robot/camera"),
            (Topic::Robots, "/world/robots"),
            (Topic::Balls, "/world/balls"),
            (Topic::Plan, "/navigate/plan"),
            (Topic::Trace, "/dsh/trace"),
            (Topic::Hierarchy, "/dsh/hierarchy"),
        ];
        assert_eq!(named.len(), CHANNELS.len());
        for (topic, name) in named {
            assert_eq!(CHANNELS[topic.index()].topic, name);
        }
        for c in CHANNELS {
            let title = format!("\"title\": \"{}\"", c.schema);
            assert!(
                c.schema_json.contains(&title),
                "{} is titled {}",
                c.topic,
                c.schema
            );
        }
    }
}
