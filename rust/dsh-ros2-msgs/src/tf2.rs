//! `tf2_msgs/TFMessage`: what `tf` and `tf_static` carry.
use serde::{Deserialize, Serialize};

use crate::TransformStamped;

/// `tf2_msgs/msg/TFMessage`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TfMessage {
    pub transforms: Vec<TransformStamped>,
}

crate::ros_name! {
    TfMessage => "tf2_msgs", "TFMessage";
}
