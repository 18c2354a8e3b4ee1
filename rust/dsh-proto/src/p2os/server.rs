//! Server-to-client packets as one type: SYNC echoes and reply, SIP, CONFIGpac, laser, SIMSTAT,
//! others.
use super::config::ConfigPac;
use super::frame::Packet;
use super::laser::LaserPacket;
use super::simstat::SimStat;
use super::sip::Sip;
use super::types;
use super::wire::{DecodeError, Put, Reader};

/// The reply to SYNC2: three NUL-terminated strings.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SyncReply {
    /// Free text; `MobileSim` makes ARIA treat the server as a simulator.
    pub name: String,
    /// `Pioneer` for the whole family.
    pub class: String,
    /// Selects the client's parameters, e.g. `p3dx`.
    pub subclass: String,
}

/// A packet from the server.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ServerPacket {
    /// Echo of SYNC0 (0) or SYNC1 (1).
    SyncEcho(u8),
    SyncReply(SyncReply),
    Sip(Sip),
    Config(Box<ConfigPac>),
    Laser(LaserPacket),
    SimStat(SimStat),
    /// Any other type, kept raw.
    Other(Packet),
}

impl ServerPacket {
    /// Decodes a server packet by its type byte.
    pub fn from_packet(packet: &Packet) -> Result<ServerPacket, DecodeError> {
        Ok(match packet.kind {
            0 | 1 => ServerPacket::SyncEcho(packet.kind),
            types::SYNC2_REPLY => {
                let mut r = Reader::new(&packet.payload);
                ServerPacket::SyncReply(SyncReply {
                    name: r.cstr("name")?,
                    class: r.cstr("class")?,
                    subclass: r.cstr("subclass")?,
                })
            }
            types::SIP_STOPPED | types::SIP_MOVING => ServerPacket::Sip(Sip::from_packet(packet)?),
            types::CONFIG => {
                ServerPacket::Config(Box::new(ConfigPac::from_payload(&packet.payload)))
            }
            types::LASER_OLD | types::LASER_EXTENDED => {
                ServerPacket::Laser(LaserPacket::from_packet(packet)?)
            }
            types::SIMSTAT => ServerPacket::SimStat(SimStat::from_payload(&packet.payload)?),
            _ => ServerPacket::Other(packet.clone()),
        })
    }

    /// The packet.
    pub fn to_packet(&self) -> Packet {
        match self {
            ServerPacket::SyncEcho(n) => Packet::new(*n, Vec::new()),
            ServerPacket::SyncReply(reply) => {
                let mut p = Vec::new();
                p.put_cstr(&reply.name);
                p.put_cstr(&reply.class);
                p.put_cstr(&reply.subclass);
                Packet::new(types::SYNC2_REPLY, p)
            }
            ServerPacket::Sip(sip) => sip.to_packet(),
            ServerPacket::Config(config) => config.to_packet(),
            ServerPacket::Laser(laser) => laser.to_packet(),
            ServerPacket::SimStat(stat) => stat.to_packet(),
            ServerPacket::Other(packet) => packet.clone(),
        }
    }

    /// The framed bytes of [`ServerPacket::to_packet`].
    pub fn to_bytes(&self) -> Vec<u8> {
        self.to_packet().to_bytes()
    }
}
