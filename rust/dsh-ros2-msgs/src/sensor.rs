//! `sensor_msgs`: the laser scan, the single-beam ranger (a sonar disc) and camera images.
use serde::{Deserialize, Serialize};

use crate::Header;

/// `sensor_msgs/msg/LaserScan`: `ranges[i]` at `angle_min + i * angle_increment`, counter-
/// clockwise from the frame's x axis. A value outside `[range_min, range_max]`, `inf` or NaN
/// is no return (REP 117).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    pub header: Header,
    pub angle_min: f32,
    pub angle_max: f32,
    pub angle_increment: f32,
    pub time_increment: f32,
    pub scan_time: f32,
    pub range_min: f32,
    pub range_max: f32,
    pub ranges: Vec<f32>,
    pub intensities: Vec<f32>,
}

/// `sensor_msgs/msg/Range` (Jazzy's, with `variance`): one reading of a single-beam ranger.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Range {
    pub header: Header,
    /// [`Range::ULTRASOUND`] or [`Range::INFRARED`].
    pub radiation_type: u8,
    pub field_of_view: f32,
    pub min_range: f32,
    pub max_range: f32,
    pub range: f32,
    /// 0: unknown.
    pub variance: f32,
}

impl Range {
    pub const ULTRASOUND: u8 = 0;
    pub const INFRARED: u8 = 1;
}

/// `sensor_msgs/msg/Image`: `height` rows of `step` bytes, in `header.frame_id` (an optical
/// frame: z forward, x right, y down).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Image {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    /// `rgb8`, `bgr8`, `mono8`, ... (`sensor_msgs/image_encodings.hpp`).
    pub encoding: String,
    pub is_bigendian: u8,
    /// Bytes per row.
    pub step: u32,
    pub data: Vec<u8>,
}

/// `sensor_msgs/msg/CompressedImage`: an image in `format` (`jpeg`, `png`), in
/// `header.frame_id`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    pub format: String,
    pub data: Vec<u8>,
}

crate::ros_name! {
    CompressedImage => "sensor_msgs", "CompressedImage";
    LaserScan => "sensor_msgs", "LaserScan";
    Range => "sensor_msgs", "Range";
    Image => "sensor_msgs", "Image";
}
