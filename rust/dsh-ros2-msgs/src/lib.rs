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
//! Nothing here opens a socket. The DDS crate that sends these (`dsh-ros2`) serializes them
//! with RustDDS's encoder, `cdr-encoding`; [`cdr`] is the same encoder with the payload's
//! header, as a ROS 2 recording stores messages, [`definitions`] their `.msg` definitions as
//! a recording's schemas carry them, and [`json`] a payload as JSON by its type name, for
//! readers of recordings. [`frames`] and [`grid`] are the simulator's robots and map as these
//! messages (REP 103 and 105), what `dsh serve --ros2` publishes and a recording writes. The
//! tests pin the byte layout of a few messages and the field order of each against its
//! definition.
mod builtin;
pub mod cdr;
mod covariance;
pub mod definitions;
pub mod frames;
mod geometry;
pub mod grid;
pub mod json;
mod nav;
mod sensor;
mod std_msgs;
mod tf2;

pub use builtin::{Clock, Duration, Time};
pub use covariance::Covariance;
pub use geometry::{
    Point, Pose, PoseArray, PoseWithCovariance, Quaternion, Transform, TransformStamped, Twist,
    TwistStamped, TwistWithCovariance, Vector3,
};
pub use nav::{MapMetaData, OccupancyGrid, Odometry};
pub use sensor::{CompressedImage, Image, LaserScan, Range};
pub use std_msgs::{Header, StringMsg};
pub use tf2::TfMessage;

/// A ROS 2 message: its package and name, as in `package/msg/Name`.
pub trait Message {
    const PACKAGE: &'static str;
    const NAME: &'static str;

    /// `package/msg/Name`, as ROS 2 tools and bags name the type.
    fn type_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::NAME)
    }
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
