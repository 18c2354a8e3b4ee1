//! The JSON profile's encoder: each sample's messages as `messages` writes them, on the
//! channels of `channels`.

use dsh_sim::{Pose, RobotModel};

use crate::channels::Topic;
use crate::messages;
use crate::writer::{Sample, Sink};

pub(crate) struct Encoder {
    mounts: Vec<Pose>,
    jpeg_quality: u8,
    /// The text of the message being encoded, and a camera frame's JPEG bytes: buffers kept
    /// from message to message (growing them for each was a tenth of the writer's time).
    text: String,
    jpeg: Vec<u8>,
}

impl Encoder {
    pub(crate) fn new(jpeg_quality: u8) -> Encoder {
        Encoder {
            mounts: Vec::new(),
            jpeg_quality,
            text: String::new(),
            jpeg: Vec::new(),
        }
    }
}

fn emit(sink: &mut Sink, t: f64, topic: Topic, data: &str) {
    sink.emit(t, topic.index(), data.as_bytes());
}

impl super::Encode for Encoder {
    fn begin(&mut self, mounts: Vec<Pose>, _model: Option<RobotModel>) {
        self.mounts = mounts;
    }

    fn sample(&mut self, s: Sample, sink: &mut Sink) {
        let t = s.t;
        if let Some(map) = &s.map {
            emit(sink, t, Topic::Map, &messages::map(t, map));
        }
        for e in &s.events {
            self.text.clear();
            e.write_json(&mut self.text);
            emit(sink, t, Topic::Trace, &self.text);
        }
        if let Some(schemas) = &s.hierarchy {
            self.text.clear();
            messages::hierarchy(&mut self.text, t, schemas);
            emit(sink, t, Topic::Hierarchy, &self.text);
        }
        if let Some(plan) = &s.plan {
            emit(sink, t, Topic::Plan, plan);
        }
        let Some(reading) = &s.reading else {
            return;
        };
        messages::reading(t, reading, &self.mounts, &mut self.text, |topic, data| {
            emit(sink, t, topic, data)
        });
        if let Some(img) = &reading.camera {
            self.text.clear();
            if messages::image(&mut self.text, &mut self.jpeg, t, img, self.jpeg_quality) {
                emit(sink, t, Topic::Camera, &self.text);
            } else {
                sink.failed();
            }
        }
    }
}
