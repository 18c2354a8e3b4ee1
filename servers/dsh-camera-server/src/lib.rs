//! oculo, the camera server of the JDE platform.
//!
//! [`CameraServer::start`] serves a [`FrameSource`] on TCP 3001 (127.0.0.1 unless configured)
//! to any number of clients speaking the oculo protocol (`jde-protocol.md`): the 20-byte name;
//! on-demand frames `1017 dev` -> `1018 tag dev 320 240 3` and 230,400 bytes B,G,R, grey
//! 1015/1016, any-size 1019/1020, at the camera's rate (`camera.rs`: a request waits for a frame
//! newer than its client's last, and clients share each rendered frame), the header and the
//! pixels in separate writes (`send.rs`, for JDE 3.x's `strncpy`); where the source has a
//! pan-tilt unit, 1001/1002 encoder subscriptions (1003), 1004 limits (1005) and 1006 absolute
//! moves; 1000 goodbye. Sources:
//! the simulator's camera through [`Callback`], image files ([`file::load`]: PPM, PGM, PNG),
//! the [`Pattern`], and any program writing raw RGB frames ([`CommandSource`]: ffmpeg or
//! GStreamer in front of a webcam). A V4L2 webcam is opened through such a program (ffmpeg's
//! `-f v4l2`): its ioctls are not in std, and this workspace's `unsafe_code = "deny"` rules
//! them out here.
mod camera;
mod command;
mod convert;
pub mod file;
mod pantilt;
mod send;
mod server;
mod service;
mod source;
mod stats;

pub use camera::MAX_PENDING;
pub use command::CommandSource;
pub use convert::{Encoded, SIF, encode, encode_parts};
pub use dsh_net::server::ServerStats;
pub use server::{CameraServer, CameraServerConfig, DEFAULT_RATE_HZ, MAX_RATE_HZ};
pub use source::{Callback, Frame, FrameSource, Pattern, Still};
pub use stats::FrameStats;
