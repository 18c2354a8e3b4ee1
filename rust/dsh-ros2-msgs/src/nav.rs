//! `nav_msgs`: Odometry and the occupancy grid map.
use serde::{Deserialize, Serialize};

use crate::{Header, Pose, PoseWithCovariance, Time, TwistWithCovariance};

/// `nav_msgs/msg/Odometry`: the pose in `header.frame_id` (odom), the twist in
/// `child_frame_id` (base_link).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: PoseWithCovariance,
    pub twist: TwistWithCovariance,
}

/// `nav_msgs/msg/MapMetaData`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct MapMetaData {
    pub map_load_time: Time,
    /// Metres per cell.
    pub resolution: f32,
    pub width: u32,
    pub height: u32,
    /// The pose of cell (0, 0)'s corner in the map frame.
    pub origin: Pose,
}

/// `nav_msgs/msg/OccupancyGrid`: row-major from the origin, x fastest; each cell 0 (free) to
/// 100 (occupied), -1 unknown.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    pub header: Header,
    pub info: MapMetaData,
    pub data: Vec<i8>,
}

crate::ros_name! {
    Odometry => "nav_msgs", "Odometry";
    MapMetaData => "nav_msgs", "MapMetaData";
    OccupancyGrid => "nav_msgs", "OccupancyGrid";
}
