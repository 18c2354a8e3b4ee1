//! Recording runs into MCAP files (issue 12): what the robot sensed, where it was, and why
//! each schema won, on channels that Foxglove and the `mcap` readers open.
//!
//! - [`profile`]: the encodings a file is written in: JSON (the default) or ROS 2 (CDR with
//!   `ros2msg` schemas, what `ros2 bag` and rosbags read);
//! - [`channels`]: the JSON profile's topics and their JSON schemas (Foxglove's where the
//!   field has one);
//! - [`messages`]: the JSON of one message of each channel;
//! - [`source`]: where robot readings come from (the simulator directly, or the bindings');
//! - [`recorder`]: sampling, off the schemas' path, at fixed runtime times;
//! - `writer`: the thread that encodes and writes, so a slow disk never delays a schema turn.
//!
//! Replay and the determinism check read the files back in Python (`dsh.record.recording`).

pub mod channels;
mod error;
mod json;
pub mod messages;
pub mod profile;
pub mod recorder;
pub mod source;
mod writer;

pub use channels::{CHANNELS, Channel, Topic};
pub use error::RecordError;
pub use profile::Profile;
pub use recorder::{Options, Recorder};
pub use source::{MapGeometry, Reading, SimSource, Source, Want, world_map};
