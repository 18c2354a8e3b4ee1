//! The simulator's in-band laser packets (0x60 old, 0x61 extended), as MobileSim sends them:
//! a scan split into packets of at most 32 readings, sent right after the SIP.
use super::frame::Packet;
use super::types::{LASER_EXTENDED, LASER_OLD};
use super::wire::{DecodeError, Put, Reader};

/// MobileSim's limit per packet.
pub const MAX_LASER_READINGS_PER_PACKET: usize = 32;

/// Which of the two packet layouts, with the fields only that layout has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LaserFormat {
    /// Type 0x60: the robot pose (mm, mm, degrees) leads the packet.
    Old { x: i16, y: i16, th: i16 },
    /// Type 0x61: a laser index and flags (bit 0 = robot moved since the last scan) trail it.
    Extended { laser_index: u8, moved: bool },
}

/// One laser reading; `reflectance` travels only in the extended format (0 otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LaserReading {
    pub range_mm: u16,
    pub reflectance: u8,
}

/// One packet of a laser scan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LaserPacket {
    pub format: LaserFormat,
    /// Readings in the whole scan.
    pub total: u16,
    /// Index in the scan of the first reading here.
    pub first: u16,
    pub readings: Vec<LaserReading>,
}

impl LaserPacket {
    /// Splits a scan into packets of at most [`MAX_LASER_READINGS_PER_PACKET`]. In the extended
    /// format only the first packet carries the "moved" flag, as MobileSim clears it once sent.
    pub fn split_scan(format: LaserFormat, scan: &[LaserReading]) -> Vec<LaserPacket> {
        let total = scan.len().min(usize::from(u16::MAX)) as u16;
        scan[..usize::from(total)]
            .chunks(MAX_LASER_READINGS_PER_PACKET)
            .enumerate()
            .map(|(i, chunk)| {
                let format = match format {
                    LaserFormat::Extended { laser_index, moved } => LaserFormat::Extended {
                        laser_index,
                        moved: moved && i == 0,
                    },
                    old => old,
                };
                LaserPacket {
                    format,
                    total,
                    first: (i * MAX_LASER_READINGS_PER_PACKET) as u16,
                    readings: chunk.to_vec(),
                }
            })
            .collect()
    }

    /// The packet; readings beyond [`MAX_LASER_READINGS_PER_PACKET`] are left out.
    pub fn to_packet(&self) -> Packet {
        let readings = &self.readings[..self.readings.len().min(MAX_LASER_READINGS_PER_PACKET)];
        let mut p = Vec::with_capacity(16 + 5 * readings.len());
        let kind = match self.format {
            LaserFormat::Old { x, y, th } => {
                p.put_i16(x);
                p.put_i16(y);
                p.put_i16(th);
                LASER_OLD
            }
            LaserFormat::Extended { .. } => LASER_EXTENDED,
        };
        p.put_u16(self.total);
        p.put_u16(self.first);
        p.put_u8(readings.len() as u8);
        for reading in readings {
            p.put_u16(reading.range_mm);
            if let LaserFormat::Extended { .. } = self.format {
                p.put_u8(reading.reflectance);
                p.put_u16(0);
            }
        }
        if let LaserFormat::Extended { laser_index, moved } = self.format {
            p.put_u8(laser_index);
            p.put_u8(u8::from(moved));
        }
        Packet::new(kind, p)
    }

    /// Decodes a 0x60 or 0x61 packet.
    pub fn from_packet(packet: &Packet) -> Result<LaserPacket, DecodeError> {
        let mut r = Reader::new(&packet.payload);
        let extended = match packet.kind {
            LASER_OLD => false,
            LASER_EXTENDED => true,
            other => return Err(DecodeError::UnexpectedType(other)),
        };
        let pose = if extended {
            None
        } else {
            Some((r.i16("x")?, r.i16("y")?, r.i16("theta")?))
        };
        let total = r.u16("total readings")?;
        let first = r.u16("first reading")?;
        let count = r.u8("reading count")?;
        let readings = (0..count)
            .map(|_| {
                let range_mm = r.u16("range")?;
                let reflectance = if extended {
                    let reflectance = r.u8("reflectance")?;
                    r.u16("reserved")?;
                    reflectance
                } else {
                    0
                };
                Ok(LaserReading {
                    range_mm,
                    reflectance,
                })
            })
            .collect::<Result<_, DecodeError>>()?;
        let format = match pose {
            Some((x, y, th)) => LaserFormat::Old { x, y, th },
            None => LaserFormat::Extended {
                laser_index: r.u8("laser index")?,
                moved: r.u8("flags")? & 1 != 0,
            },
        };
        Ok(LaserPacket {
            format,
            total,
            first,
            readings,
        })
    }
}
