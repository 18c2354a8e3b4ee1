//! Conversions at the protocol boundary: SI robot state (dsh-sim) to and from P2OS units (mm,
//! degrees, DistConvFactor position counters, 2π/4096 heading units), and the laser request
//! (start, end, increment in degrees) mapped onto dsh-sim's centred scan.
use std::f64::consts::PI;

use dsh_proto::p2os::{
    FLAG_MOTORS, FLAG_SONAR, STALL_LEFT, STALL_RIGHT, Sip, SipTail, front_bumper_bit,
    rear_bumper_bit,
};
use dsh_sim::{LaserConfig, Robot, SonarReading};

/// Heading units per radian. The SIP's THPOS is defined in 2π/4096 units whatever the model's
/// rounded AngleConvFactor says (ARIA's built-in value is 0.001534 = 2π/4096).
const TH_PER_RAD: f64 = 4096.0 / (2.0 * PI);

/// ARIA's Vel2Divisor for every Pioneer subtype: VEL2 bytes are in 20 mm/s units.
pub(crate) const VEL2_DIVISOR: f64 = 20.0;

/// Clamps and rounds into an i16 (the protocol's int).
fn to_i16(v: f64) -> i16 {
    v.round().clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16
}

/// An odometry coordinate (m) as the 15-bit wrapping SIP counter (mm ÷ DistConvFactor).
pub(crate) fn position_counter(metres: f64, dist_conv: f64) -> u16 {
    let units = (metres * 1000.0 / dist_conv).round();
    // `as i64` saturates; rem_euclid keeps both ARIA's and Player's wrap rules working.
    ((units as i64).rem_euclid(0x8000)) as u16
}

/// A heading (rad) in THPOS units, −2048..=2047.
pub(crate) fn heading_units(theta: f64) -> i16 {
    let units = (theta * TH_PER_RAD).round() as i64;
    ((units + 2048).rem_euclid(4096) - 2048) as i16
}

/// Per-session switches that show up in the SIP.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct SipFlags {
    pub motors: bool,
    pub sonar: bool,
}

/// The SIP for `robot` now, carrying `fresh` sonar readings (sent only when sonar is on).
pub(crate) fn build_sip(robot: &Robot, flags: SipFlags, fresh: &[SonarReading]) -> Sip {
    let model = robot.model();
    let conv = model.conversion;
    let odometry = robot.odometry();
    let (v, w) = robot.velocity();
    let v_mm = v * 1000.0;
    // MobileSim's rule (and ARIA's inverse): R = v + ω/DiffConv, L = v − ω/DiffConv.
    let turn = if conv.diff > 0.0 { w / conv.diff } else { 0.0 };
    let stall = robot.stall();
    let bumpers = robot.bumpers();
    let mut stall_bumpers = 0u16;
    if stall.left {
        stall_bumpers |= STALL_LEFT;
    }
    if stall.right {
        stall_bumpers |= STALL_RIGHT;
    }
    for i in 0..7u8 {
        if bumpers.front & (1 << i) != 0 {
            stall_bumpers |= front_bumper_bit(i);
        }
        if bumpers.rear & (1 << i) != 0 {
            stall_bumpers |= rear_bumper_bit(i);
        }
    }
    let mut status = 0u16;
    if flags.motors {
        status |= FLAG_MOTORS;
    }
    if flags.sonar {
        status |= FLAG_SONAR;
    }
    let range_conv = if conv.range > 0.0 { conv.range } else { 1.0 };
    let sonar = if flags.sonar {
        fresh
            .iter()
            .take(Sip::MAX_SONAR)
            .filter_map(|r| {
                let index = u8::try_from(r.disc).ok()?;
                let units = (r.range * 1000.0 / range_conv).round().clamp(0.0, 65535.0);
                Some((index, units as u16))
            })
            .collect()
    } else {
        Vec::new()
    };
    let decivolts = (robot.battery_voltage() * 10.0).round().clamp(0.0, 255.0);
    Sip {
        moving: v != 0.0 || w != 0.0,
        x: position_counter(odometry.x, conv.dist),
        y: position_counter(odometry.y, conv.dist),
        th: heading_units(odometry.theta),
        left_vel: to_i16(v_mm - turn),
        right_vel: to_i16(v_mm + turn),
        battery: decivolts as u8,
        stall_bumpers,
        control: 0,
        flags: status,
        compass: 0,
        sonar,
        grip_state: 0,
        anport: 0,
        analog: 0,
        // MobileSim's defaults: inputs and outputs all high.
        digin: 0xFF,
        digout: 0xFF,
        tail: Some(SipTail {
            battery_x10: decivolts as u16,
            charge_state: 0,
            rot_vel: to_i16(w.to_degrees() * 10.0),
            fault_flags: 0,
            lat_vel: 0,
            temperature: -127,
            state_of_charge: 0,
        }),
    }
}

/// VEL2 wheel bytes to (v m/s, ω rad/s): v = (L + R)/2, ω = (R − L)/2 × DiffConvFactor.
pub(crate) fn vel2_to_si(left: i8, right: i8, diff_conv: f64) -> (f64, f64) {
    let l = f64::from(left) * VEL2_DIVISOR;
    let r = f64::from(right) * VEL2_DIVISOR;
    ((l + r) / 2000.0, (r - l) / 2.0 * diff_conv)
}

/// What the client asked of the laser (commands 35–38 / 230–233), in the protocol's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LaserRequest {
    /// 0 off, 1 old packets (0x60), 2 extended packets (0x61).
    pub mode: i32,
    pub start_deg: f64,
    pub end_deg: f64,
    pub increment_deg: f64,
}

impl Default for LaserRequest {
    fn default() -> Self {
        Self {
            mode: 0,
            start_deg: -90.0,
            end_deg: 90.0,
            increment_deg: 1.0,
        }
    }
}

/// Most readings a scan may hold (0.25° over 360°).
const MAX_LASER_READINGS: usize = 1441;

impl LaserRequest {
    /// The centred dsh-sim scan that covers the requested field, and which readings of it
    /// (first index, count) the client asked for. dsh-sim scans symmetrically about the laser
    /// axis, so an asymmetric request is cut out of a wider scan.
    pub(crate) fn plan(&self) -> (LaserConfig, usize, usize) {
        let inc = if self.increment_deg.is_finite() {
            self.increment_deg.clamp(0.25, 90.0)
        } else {
            1.0
        };
        let clamp = |d: f64| {
            if d.is_finite() {
                d.clamp(-180.0, 180.0)
            } else {
                0.0
            }
        };
        let (lo, hi) = {
            let (a, b) = (clamp(self.start_deg), clamp(self.end_deg));
            if a <= b { (a, b) } else { (b, a) }
        };
        let half = lo.abs().max(hi.abs());
        let readings = (((2.0 * half / inc).round() as usize) + 1).min(MAX_LASER_READINGS);
        let first = (((lo + half) / inc).round() as usize).min(readings - 1);
        let count = (((hi - lo) / inc).round() as usize + 1).min(readings - first);
        let config = LaserConfig {
            readings,
            fov: (inc * (readings - 1) as f64).to_radians(),
            ..LaserConfig::default()
        };
        (config, first, count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn position_counter_wraps_and_scales() {
        assert_eq!(position_counter(0.485, 0.485), 1000);
        assert_eq!(position_counter(-0.001, 1.0), 0x7FFF);
        assert_eq!(position_counter(32.768, 1.0), 0);
    }

    #[test]
    fn heading_units_cover_the_circle() {
        assert_eq!(heading_units(PI / 2.0), 1024);
        assert_eq!(heading_units(-PI / 2.0), -1024);
        assert_eq!(heading_units(PI), -2048);
        assert_eq!(heading_units(3.0 * PI / 2.0), -1024);
    }

    #[test]
    fn vel2_recomposes_translation_and_rotation() {
        let (v, w) = vel2_to_si(10, 10, 0.0056);
        assert!((v - 0.2).abs() < 1e-12 && w == 0.0);
        let (v, w) = vel2_to_si(-5, 5, 0.0056);
        assert!(v.abs() < 1e-12);
        assert!((w - 100.0 * 0.0056).abs() < 1e-12);
    }

    #[test]
    fn laser_plan_for_aria_and_asymmetric_fields() {
        let (config, first, count) = LaserRequest::default().plan();
        assert_eq!((config.readings, first, count), (181, 0, 181));
        assert!((config.fov - PI).abs() < 1e-12);
        let asym = LaserRequest {
            mode: 2,
            start_deg: -30.0,
            end_deg: 90.0,
            increment_deg: 0.5,
        };
        let (config, first, count) = asym.plan();
        assert_eq!(config.readings, 361);
        assert_eq!(first, 120);
        assert_eq!(count, 241);
        let silly = LaserRequest {
            mode: 2,
            start_deg: f64::NAN,
            end_deg: 1e9,
            increment_deg: 0.0,
        };
        let (config, first, count) = silly.plan();
        assert!(config.readings <= MAX_LASER_READINGS && first + count <= config.readings);
    }
}
