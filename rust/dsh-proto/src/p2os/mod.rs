//! P2OS, the Pioneer client–server protocol: framing, decoding, commands and server packets.
mod args;
mod command;
mod config;
mod decoder;
mod frame;
mod laser;
mod server;
mod simstat;
mod sip;
mod wire;

pub use args::Arg;
pub use command::{Command, LrfVia, Phase, num as cmd};
pub use config::ConfigPac;
pub use decoder::{Decoder, DecoderStats};
pub use frame::{HEADER, MAX_PAYLOAD, Packet, checksum};
pub use laser::{LaserFormat, LaserPacket, LaserReading, MAX_LASER_READINGS_PER_PACKET};
pub use server::{ServerPacket, SyncReply};
pub use simstat::{GPS_NONE, SIMSTAT_GEOREFERENCED, SIMSTAT_ODOMETRY_ERROR, SimStat};
pub use sip::{
    FLAG_MOTORS, FLAG_SONAR, STALL_LEFT, STALL_RIGHT, Sip, SipTail, front_bumper_bit,
    position_delta, rear_bumper_bit, signed_position,
};
pub use wire::DecodeError;

/// Packet type numbers of the server packets this crate knows.
pub mod types {
    /// Reply to SYNC2: name, class, subclass.
    pub const SYNC2_REPLY: u8 = 0x02;
    /// CONFIGpac, the reply to CONFIG (#18).
    pub const CONFIG: u8 = 0x20;
    /// Standard SIP, motors stopped.
    pub const SIP_STOPPED: u8 = 0x32;
    /// Standard SIP, robot moving.
    pub const SIP_MOVING: u8 = 0x33;
    /// Simulator laser packet, old format (with robot pose).
    pub const LASER_OLD: u8 = 0x60;
    /// Simulator laser packet, extended format (with reflectance).
    pub const LASER_EXTENDED: u8 = 0x61;
    /// Simulator status: true pose, timing, GPS (the reply to SIM_STAT, #237).
    pub const SIMSTAT: u8 = 0x62;
}
