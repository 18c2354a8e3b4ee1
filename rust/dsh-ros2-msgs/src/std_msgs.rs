//! `std_msgs`: Header and String.
use serde::{Deserialize, Serialize};

use crate::Time;

/// `std_msgs/msg/Header`: when, and in which frame.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

impl Header {
    pub fn new(stamp: Time, frame_id: impl Into<String>) -> Self {
        Self {
            stamp,
            frame_id: frame_id.into(),
        }
    }
}

/// `std_msgs/msg/String` (named so as not to shadow Rust's `String`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StringMsg {
    pub data: String,
}

crate::ros_name! {
    Header => "std_msgs", "Header";
    StringMsg => "std_msgs", "String";
}
