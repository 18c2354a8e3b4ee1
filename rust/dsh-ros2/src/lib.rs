//! ROS 2 over DDS for dsh: the simulator published as ROS 2 robots ([`SimBridge`], behind
//! `dsh serve --ros2`), and the client side of any ROS 2 robot ([`RobotClient`], behind
//! `open_robot("ros2")`).
//!
//! The participant is ros2-client's on RustDDS (pure Rust, no ROS installation), built by
//! [`participant`] on the loopback interface unless `ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`
//! (or the config's [`Range::Subnet`]) says otherwise, in the domain of `ROS_DOMAIN_ID`.
//! Message types are `dsh-ros2-msgs`'; QoS profiles are ROS 2's ([`qos`]). Every thread here
//! is plain Rust: none holds the Python interpreter. Input from the network (a command, a
//! scan) that does not decode or is not finite is dropped and counted, never a panic.
mod client;
mod error;
pub mod participant;
pub mod qos;
mod sim_bridge;
mod topics;

pub use client::native::{Ros2Drive, Ros2Source};
pub use client::{Attention, ClientConfig, ClientStats, Frame, OdometryReading, RobotClient, Scan};
pub use error::{Error, Result};
pub use participant::{Range, Ros2Config};
pub use sim_bridge::{BridgeConfig, BridgeStats, SimBridge, namespace};
