//! otos, the robot server of the JDE platform, on a Pioneer.
//!
//! [`RobotServer::start`] connects to a Pioneer over P2OS as ARIA does (`tcp:HOST:PORT` for the
//! simulator's port, MobileSim or a serial-to-TCP bridge; `serial:DEVICE[:BAUD]` for a robot on
//! a serial line) and serves it on TCP 3000 (127.0.0.1 unless configured) to any number of
//! clients speaking the otos protocol (`jde-protocol.md`): the 20-byte name; subscriptions to
//! sonar (1-3), bumpers (7-9), encoders (10-12), battery (13-15) and laser (26-28, JDE's 180
//! readings unless [`RobotServerConfig::laser_181`]), each new reading pushed once; motors
//! `22 v acc` (mm/s) and `23 w acc` (deg/s, counter-clockwise positive), last command wins, the robot stopped when the last commanding client leaves or
//! falls silent past the watchdog; `24` limp; `0` goodbye. Bad input is dropped and counted.
mod config;
mod hub;
mod motors;
mod pioneer;
mod server;
mod service;

pub use config::{JDE_LASER_READINGS, RobotLink, RobotServerConfig};
pub use dsh_net::server::ServerStats;
pub use motors::{Motors, Target};
pub use pioneer::LinkStats;
pub use server::RobotServer;
