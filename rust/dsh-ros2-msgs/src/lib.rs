//! ROS 2 message types without I/O: the messages dsh speaks, as plain serde structs.
//!
//! Each struct is written from its ROS 2 interface definition (`common_interfaces`,
//! `geometry2`'s `tf2_msgs`, `rcl_interfaces`' `builtin_interfaces` and `rosgraph_msgs`, as on
//! Jazzy) with its fields **in the definition's order**: the wire format, CDR (XCDR1, little
//! endian, as every ROS 2 middleware sends it), is positional, so field order, field types and
//! fixed array lengths are the protocol. A field renamed here changes nothing on the wire; a
//! field moved or retyped breaks every peer. The DDS type name of each is given by [`Message`]
//! (`sensor_msgs::msg::dds_::LaserScan_` for `sensor_msgs/msg/LaserScan`).
//!
//! Nothing here opens a socket: serialization is serde's, and the DDS crate that sends these
//! (`dsh-ros2`) chooses the encoder. The round-trip tests encode with `cdr-encoding`, the
//! encoder RustDDS uses, and pin the byte layout of a few messages.
mod builtin;
mod covariance;
mod geometry;
mod nav;
mod sensor;
mod std_msgs;
mod tf2;

pub use builtin::{Clock, Duration, Time};
pub use covariance::Covariance;
pub use geometry::{
    Point, Pose, PoseWithCovariance, Quaternion, Transform, TransformStamped, Twist, TwistStamped,
    TwistWithCovariance, Vector3,
};
pub use nav::{MapMetaData, OccupancyGrid, Odometry};
pub use sensor::{Image, LaserScan, Range};
pub use std_msgs::{Header, StringMsg};
pub use tf2::TfMessage;

/// A ROS 2 message: its package and name, as in `package/msg/Name`.
pub trait Message {
    const PACKAGE: &'static str;
    const NAME: &'static str;
}

/// Declares the ROS 2 name of message types: `ros_name!(Twist => "geometry_msgs", "Twist")`.
macro_rules! ros_name {
    ($($ty:ty => $package:literal, $name:literal;)*) => {
        $(impl $crate::Message for $ty {
            const PACKAGE: &'static str = $package;
            const NAME: &'static str = $name;
        })*
    };
}
pub(crate) use ros_name;

#[cfg(test)]
mod tests;
