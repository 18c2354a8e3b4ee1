//! SIMSTAT (type 0x62), a simulator's answer to SIM_STAT (#237): the true pose, the step timing,
//! the GPS position of a georeferenced map and the odometry error.
//!
//! The layout is what MobileSim writes (`EmulatePioneer::sendSIMSTAT`), which ARIA's
//! `ArSimUtil` (true pose) and `ArSimulatedGPS` (latitude, longitude) read:
//!
//! | payload | field |
//! |---|---|
//! | 2 bytes | two empty strings ("compatibility with older MobileSim versions") |
//! | uint4 | flags: bit 1 map georeferenced, bit 2 odometry-error data |
//! | 3 × uint | simulated, real and last step interval, ms |
//! | 4 × int4 | true x, y, z (mm) and θ (degrees) |
//! | 4 × int4 | latitude, longitude (degrees × 10⁷), altitude (cm), GPS DOP × 100 |
//! | 3 × int4 | odometry error x, y, θ (factor × 10⁷) |
//!
//! MobileSim writes every field, whatever the flags say. The × 10⁷ scales are MobileSim's C
//! literal `10e6` (10 × 10⁶), which ARIA divides by again, so writer and readers agree.
//! `ArSimUtil` reads the GPS group only when bit 1 is set and the odometry error right after
//! the pose when only bit 2 is, so a writer should set bit 2 only together with bit 1.
//! `ArSimulatedGPS` reads the DOP as one byte: the low byte of the little-endian int4, which is
//! −1 for "no GPS" either way.
use super::frame::Packet;
use super::types::SIMSTAT;
use super::wire::{DecodeError, Put, Reader};

/// The map carries a latitude/longitude origin: the GPS fields are meaningful.
pub const SIMSTAT_GEOREFERENCED: u32 = 1 << 1;
/// The odometry-error fields are meaningful.
pub const SIMSTAT_ODOMETRY_ERROR: u32 = 1 << 2;
/// GPS DOP value meaning "no GPS" (MobileSim sends it when the map is not georeferenced).
pub const GPS_NONE: i32 = -1;

/// One SIMSTAT packet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SimStat {
    /// [`SIMSTAT_GEOREFERENCED`], [`SIMSTAT_ODOMETRY_ERROR`].
    pub flags: u32,
    /// Simulated time per step, ms.
    pub sim_interval_ms: u16,
    /// Wall time a step is meant to take, ms.
    pub real_interval_ms: u16,
    /// Wall time the last step took, ms.
    pub last_interval_ms: u16,
    /// True pose in the map frame: mm, mm, mm, degrees (counter-clockwise).
    pub x_mm: i32,
    pub y_mm: i32,
    pub z_mm: i32,
    pub th_deg: i32,
    /// Degrees × 10⁷.
    pub latitude: i32,
    /// Degrees × 10⁷.
    pub longitude: i32,
    /// Centimetres.
    pub altitude_cm: i32,
    /// DOP × 100; 0 inside a bad-GPS sector, [`GPS_NONE`] without GPS.
    pub gps_dop: i32,
    /// Odometry error factors x, y, θ, × 10⁷.
    pub odometry_error: [i32; 3],
}

impl SimStat {
    /// A packet with only the true pose and the timing (no GPS, no odometry-error data), as
    /// MobileSim sends it over a map without a georeference.
    pub fn pose_only(x_mm: i32, y_mm: i32, th_deg: i32, interval_ms: u16) -> Self {
        Self {
            flags: 0,
            sim_interval_ms: interval_ms,
            real_interval_ms: interval_ms,
            last_interval_ms: interval_ms,
            x_mm,
            y_mm,
            z_mm: 0,
            th_deg,
            latitude: 0,
            longitude: 0,
            altitude_cm: 0,
            gps_dop: GPS_NONE,
            odometry_error: [0; 3],
        }
    }

    /// Decodes the payload. The fields after the pose may be missing (readers that follow the
    /// flags stop there); they then read as "no GPS, no odometry error".
    pub fn from_payload(payload: &[u8]) -> Result<Self, DecodeError> {
        let mut r = Reader::new(payload);
        r.cstr("legacy string 1")?;
        r.cstr("legacy string 2")?;
        let mut s = Self::pose_only(0, 0, 0, 0);
        s.flags = r.u32("flags")?;
        s.sim_interval_ms = r.u16("simulated interval")?;
        s.real_interval_ms = r.u16("real interval")?;
        s.last_interval_ms = r.u16("last interval")?;
        s.x_mm = r.i32("true x")?;
        s.y_mm = r.i32("true y")?;
        s.z_mm = r.i32("true z")?;
        s.th_deg = r.i32("true theta")?;
        if r.is_empty() {
            return Ok(s);
        }
        s.latitude = r.i32("latitude")?;
        s.longitude = r.i32("longitude")?;
        s.altitude_cm = r.i32("altitude")?;
        s.gps_dop = r.i32("GPS DOP")?;
        if r.is_empty() {
            return Ok(s);
        }
        for (value, field) in s.odometry_error.iter_mut().zip([
            "odometry error x",
            "odometry error y",
            "odometry error theta",
        ]) {
            *value = r.i32(field)?;
        }
        Ok(s)
    }

    /// The packet, every field written as MobileSim does (58 bytes framed).
    pub fn to_packet(&self) -> Packet {
        let mut p = Vec::with_capacity(56);
        p.put_cstr("");
        p.put_cstr("");
        p.put_u32(self.flags);
        p.put_u16(self.sim_interval_ms);
        p.put_u16(self.real_interval_ms);
        p.put_u16(self.last_interval_ms);
        for v in [self.x_mm, self.y_mm, self.z_mm, self.th_deg] {
            p.put_i32(v);
        }
        for v in [
            self.latitude,
            self.longitude,
            self.altitude_cm,
            self.gps_dop,
        ] {
            p.put_i32(v);
        }
        for v in self.odometry_error {
            p.put_i32(v);
        }
        Packet::new(SIMSTAT, p)
    }
}
