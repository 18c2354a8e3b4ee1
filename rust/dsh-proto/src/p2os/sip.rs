//! The standard SIP (server information packet, type 0x32/0x33): pose, velocities, battery,
//! stall and bumpers, flags, fresh sonar readings, and the optional ARCOS tail.
use super::frame::Packet;
use super::types::{SIP_MOVING, SIP_STOPPED};
use super::wire::{DecodeError, Put, Reader};

/// FLAGS bit: motors enabled.
pub const FLAG_MOTORS: u16 = 1 << 0;
/// FLAGS bits 1–4: sonar arrays 1–4 enabled (MobileSim sets all four when sonar is on).
pub const FLAG_SONAR: u16 = 0b1_1110;
/// STALL AND BUMPERS bit: left wheel stalled.
pub const STALL_LEFT: u16 = 1 << 0;
/// STALL AND BUMPERS bit: right wheel stalled.
pub const STALL_RIGHT: u16 = 1 << 8;

/// STALL AND BUMPERS bit of front bumper segment `i` (0 = ARIA's left-most, +54°), `i` < 7.
pub fn front_bumper_bit(i: u8) -> u16 {
    1u16.checked_shl(u32::from(i) + 9).unwrap_or(0) & 0xFE00
}

/// STALL AND BUMPERS bit of rear bumper segment `i`, `i` < 7.
pub fn rear_bumper_bit(i: u8) -> u16 {
    1u16.checked_shl(u32::from(i) + 1).unwrap_or(0) & 0x00FE
}

/// The fields after ANPORT..DIGOUT that ARCOS added and MobileSim sends; ARIA reads them only
/// when present.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SipTail {
    /// Battery, decivolts, two bytes.
    pub battery_x10: u16,
    /// 0 not charging … 4 balance; 255 unknown.
    pub charge_state: u8,
    /// Rotational velocity, 0.1 deg/s.
    pub rot_vel: i16,
    pub fault_flags: u16,
    /// Lateral velocity, mm/s (Seekur).
    pub lat_vel: i16,
    /// °C; −127 when there is none.
    pub temperature: i8,
    /// Percent; 0 when there is none.
    pub state_of_charge: u8,
}

/// A standard SIP. Positions are raw protocol units (mm ÷ DistConvFactor, 2π/4096 rad).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Sip {
    /// Type 0x33 when true, 0x32 otherwise.
    pub moving: bool,
    /// Odometry x counter; 15 bits are used (sent modulo 0x8000).
    pub x: u16,
    /// Odometry y counter; 15 bits are used.
    pub y: u16,
    /// Heading, −2048..2047 = −180°..180°, counter-clockwise positive.
    pub th: i16,
    /// Left wheel velocity, mm/s.
    pub left_vel: i16,
    /// Right wheel velocity, mm/s.
    pub right_vel: i16,
    /// Battery, decivolts.
    pub battery: u8,
    /// Bit 0 left stall, bits 1–7 rear bumpers; bit 8 right stall, bits 9–15 front bumpers.
    pub stall_bumpers: u16,
    /// Legacy heading set-point; MobileSim sends 0.
    pub control: i16,
    pub flags: u16,
    /// Compass heading in 2° units, 0 = none.
    pub compass: u8,
    /// Fresh sonar readings as (disc index, range in RangeConvFactor units).
    pub sonar: Vec<(u8, u16)>,
    pub grip_state: u8,
    pub anport: u8,
    pub analog: u8,
    pub digin: u8,
    pub digout: u8,
    /// The ARCOS tail (MobileSim length) or `None` for a P2OS-length SIP ending at DIGOUT.
    pub tail: Option<SipTail>,
}

impl Sip {
    /// Most sonar readings a SIP carries; more would push it past 200 bytes.
    pub const MAX_SONAR: usize = 32;

    /// The packet; sonar readings beyond [`Sip::MAX_SONAR`] are left out.
    pub fn to_packet(&self) -> Packet {
        let mut p = Vec::with_capacity(40 + 3 * self.sonar.len());
        p.put_u16(self.x & 0x7FFF);
        p.put_u16(self.y & 0x7FFF);
        p.put_i16(self.th);
        p.put_i16(self.left_vel);
        p.put_i16(self.right_vel);
        p.put_u8(self.battery);
        p.put_u16(self.stall_bumpers);
        p.put_i16(self.control);
        p.put_u16(self.flags);
        p.put_u8(self.compass);
        let sonar = &self.sonar[..self.sonar.len().min(Self::MAX_SONAR)];
        p.put_u8(sonar.len() as u8);
        for &(index, range) in sonar {
            p.put_u8(index);
            p.put_u16(range);
        }
        for b in [
            self.grip_state,
            self.anport,
            self.analog,
            self.digin,
            self.digout,
        ] {
            p.put_u8(b);
        }
        if let Some(t) = &self.tail {
            p.put_u16(t.battery_x10);
            p.put_u8(t.charge_state);
            p.put_i16(t.rot_vel);
            p.put_u16(t.fault_flags);
            p.put_i16(t.lat_vel);
            p.put_u8(t.temperature as u8);
            p.put_u8(t.state_of_charge);
        }
        Packet::new(if self.moving { SIP_MOVING } else { SIP_STOPPED }, p)
    }

    /// Decodes a SIP payload. A tail shorter than the full ARCOS tail is ignored, as are fields
    /// after it (uC time, FLAGS3).
    pub fn from_packet(packet: &Packet) -> Result<Sip, DecodeError> {
        let moving = match packet.kind {
            SIP_STOPPED => false,
            SIP_MOVING => true,
            other => return Err(DecodeError::UnexpectedType(other)),
        };
        let mut r = Reader::new(&packet.payload);
        let mut sip = Sip {
            moving,
            x: r.u16("XPOS")? & 0x7FFF,
            y: r.u16("YPOS")? & 0x7FFF,
            th: r.i16("THPOS")?,
            left_vel: r.i16("L VEL")?,
            right_vel: r.i16("R VEL")?,
            battery: r.u8("BATTERY")?,
            stall_bumpers: r.u16("STALL AND BUMPERS")?,
            control: r.i16("CONTROL")?,
            flags: r.u16("FLAGS")?,
            compass: r.u8("COMPASS")?,
            ..Sip::default()
        };
        let count = r.u8("SONAR COUNT")?;
        sip.sonar = (0..count)
            .map(|_| Ok((r.u8("sonar number")?, r.u16("sonar range")?)))
            .collect::<Result<_, DecodeError>>()?;
        sip.grip_state = r.u8("GRIP_STATE")?;
        sip.anport = r.u8("ANPORT")?;
        sip.analog = r.u8("ANALOG")?;
        sip.digin = r.u8("DIGIN")?;
        sip.digout = r.u8("DIGOUT")?;
        const TAIL_LEN: usize = 11;
        if r.remaining() >= TAIL_LEN {
            sip.tail = Some(SipTail {
                battery_x10: r.u16("BATTERYX10")?,
                charge_state: r.u8("CHARGESTATE")?,
                rot_vel: r.i16("ROTVEL")?,
                fault_flags: r.u16("FAULTFLAGS")?,
                lat_vel: r.i16("LATVEL")?,
                temperature: r.i8("TEMPERATURE")?,
                state_of_charge: r.u8("STATE OF CHARGE")?,
            });
        }
        Ok(sip)
    }
}

/// The change of a SIP position counter (15 bits, wrapping) from `old` to `new`, as ARIA
/// unwraps it: a jump of more than half the range is a wrap-around.
pub fn position_delta(new: u16, old: u16) -> i32 {
    let d = i32::from(new) - i32::from(old);
    if d > 0x4000 {
        d - 0x8000
    } else if d < -0x4000 {
        d + 0x8000
    } else {
        d
    }
}

/// A first SIP position counter read as a signed 15-bit value.
pub fn signed_position(v: u16) -> i32 {
    if v > 0x4000 {
        i32::from(v) - 0x8000
    } else {
        i32::from(v)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn position_counters_unwrap_across_the_15_bit_wrap() {
        assert_eq!(super::position_delta(5, 0x7ffe), 7);
        assert_eq!(super::position_delta(0x7ffe, 5), -7);
        assert_eq!(super::position_delta(300, 100), 200);
        assert_eq!(super::signed_position(0x7fff), -1);
        assert_eq!(super::signed_position(12), 12);
    }
}
