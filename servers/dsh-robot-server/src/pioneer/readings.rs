//! SIPs and laser packets turned into otos readings in the protocol's units: odometry from the
//! 15-bit wrapping position counters (unwrapped from their deltas, as ARIA does) times the
//! model's DistConvFactor, heading in degrees, sonar in mm (RangeConvFactor), battery in volts,
//! bumpers as 5 front then 5 rear segments; laser scans assembled from their packets and cut to
//! JDE's 180 readings unless the configuration asks for all of them.
use std::time::Instant;

use dsh_proto::jde::Message;
use dsh_proto::p2os::{LaserPacket, Sip, front_bumper_bit, rear_bumper_bit};
use dsh_sim::RobotModel;

/// Heading units per turn in THPOS.
const TH_UNITS: f64 = 4096.0;
/// Bumper segments per ring reported to clients (dsh-sim and the Pioneer 2/3 rings have 5).
const BUMPERS: u8 = 5;
/// JDE's laser range: 8 m means nothing was seen.
const LASER_MAX_MM: i32 = 8000;

/// The model's conversion factors: by the subclass the robot announced, ARIA's generic 1.0
/// otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Conversions {
    pub dist: f64,
    pub range: f64,
}

impl Conversions {
    pub(crate) fn for_subclass(subclass: &str) -> Conversions {
        RobotModel::by_name(subclass).map_or(
            Conversions {
                dist: 1.0,
                range: 1.0,
            },
            |m| Conversions {
                dist: m.conversion.dist,
                range: if m.conversion.range > 0.0 {
                    m.conversion.range
                } else {
                    1.0
                },
            },
        )
    }
}

/// The last tag of each stream: a per-stream reading number.
#[derive(Debug, Default)]
struct Tags {
    sonar: u64,
    encoders: u64,
    bumpers: u64,
    battery: u64,
    laser: u64,
}

fn next(tag: &mut u64) -> u64 {
    *tag += 1;
    *tag
}

/// Decodes a session's SIPs and laser packets; its state is the odometry unwrap, the scan being
/// assembled and the tags.
pub(crate) struct Readings {
    conv: Conversions,
    start: Instant,
    last_counters: Option<(u16, u16)>,
    x_mm: f64,
    y_mm: f64,
    scan: Vec<i32>,
    /// A finished scan is cut to this many readings.
    laser_readings: usize,
    tags: Tags,
}

/// The otos messages of one SIP or laser packet, with the stream each belongs to.
pub(crate) type Out = Vec<(dsh_proto::jde::Stream, Message)>;

impl Readings {
    /// `laser_readings` caps each scan sent (JDE's 180 unless told otherwise).
    pub(crate) fn new(conv: Conversions, start: Instant, laser_readings: usize) -> Self {
        Self {
            conv,
            start,
            last_counters: None,
            x_mm: 0.0,
            y_mm: 0.0,
            scan: Vec::new(),
            laser_readings,
            tags: Tags::default(),
        }
    }

    pub(crate) fn on_sip(&mut self, sip: &Sip, now: Instant) -> Out {
        use dsh_proto::jde::Stream::*;
        match self.last_counters {
            None => {
                self.x_mm = f64::from(dsh_proto::p2os::signed_position(sip.x)) * self.conv.dist;
                self.y_mm = f64::from(dsh_proto::p2os::signed_position(sip.y)) * self.conv.dist;
            }
            Some((x, y)) => {
                self.x_mm += f64::from(dsh_proto::p2os::position_delta(sip.x, x)) * self.conv.dist;
                self.y_mm += f64::from(dsh_proto::p2os::position_delta(sip.y, y)) * self.conv.dist;
            }
        }
        self.last_counters = Some((sip.x, sip.y));
        let time_us = u64::try_from(now.saturating_duration_since(self.start).as_micros())
            .unwrap_or(u64::MAX);
        let mut out = Vec::with_capacity(4);
        if !sip.sonar.is_empty() {
            let readings = sip
                .sonar
                .iter()
                .map(|&(i, units)| (u32::from(i), f64::from(units) * self.conv.range))
                .collect();
            let tag = next(&mut self.tags.sonar);
            out.push((Sonar, Message::Sonars { tag, readings }));
        }
        out.push((
            Encoders,
            Message::Encoders {
                tag: next(&mut self.tags.encoders),
                x_mm: self.x_mm,
                y_mm: self.y_mm,
                theta_deg: f64::from(sip.th) * 360.0 / TH_UNITS,
                time_us,
            },
        ));
        let bits = sip.stall_bumpers;
        let contacts = (0..BUMPERS)
            .map(|i| (u32::from(i), bits & front_bumper_bit(i) != 0))
            .chain((0..BUMPERS).map(|i| (u32::from(BUMPERS + i), bits & rear_bumper_bit(i) != 0)))
            .collect();
        out.push((
            Bumpers,
            Message::Bumpers {
                tag: next(&mut self.tags.bumpers),
                contacts,
            },
        ));
        let volts = sip
            .tail
            .map_or(f64::from(sip.battery), |t| f64::from(t.battery_x10))
            / 10.0;
        out.push((
            Battery,
            Message::Battery {
                tag: next(&mut self.tags.battery),
                volts,
            },
        ));
        out
    }

    /// Adds a laser packet; a finished scan comes back as one reading, cut to the configured
    /// length.
    pub(crate) fn on_laser(&mut self, packet: &LaserPacket) -> Out {
        if packet.first == 0 {
            self.scan.clear();
        }
        if usize::from(packet.first) != self.scan.len() {
            // A packet was lost: wait for the next scan.
            self.scan.clear();
            return Vec::new();
        }
        self.scan.extend(
            packet
                .readings
                .iter()
                .map(|r| i32::from(r.range_mm).min(LASER_MAX_MM)),
        );
        if self.scan.len() < usize::from(packet.total) || packet.total == 0 {
            return Vec::new();
        }
        let mut ranges_mm = std::mem::take(&mut self.scan);
        ranges_mm.truncate(self.laser_readings);
        let tag = next(&mut self.tags.laser);
        vec![(
            dsh_proto::jde::Stream::Laser,
            Message::Laser { tag, ranges_mm },
        )]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::JDE_LASER_READINGS;
    use dsh_proto::p2os::{LaserFormat, LaserReading};

    fn sip(x: u16, y: u16, th: i16) -> Sip {
        Sip {
            x,
            y,
            th,
            battery: 125,
            ..Sip::default()
        }
    }

    fn encoders(out: &Out) -> (f64, f64, f64) {
        out.iter()
            .find_map(|(_, m)| match m {
                Message::Encoders {
                    x_mm,
                    y_mm,
                    theta_deg,
                    ..
                } => Some((*x_mm, *y_mm, *theta_deg)),
                _ => None,
            })
            .expect("encoders")
    }

    #[test]
    fn odometry_unwraps_the_15_bit_counters_and_scales() {
        let conv = Conversions::for_subclass("p3dx");
        assert_eq!(conv.dist, 0.485);
        let t = Instant::now();
        let mut r = Readings::new(conv, t, JDE_LASER_READINGS);
        let (x, y, th) = encoders(&r.on_sip(&sip(0x7FF0, 10, 1024), t));
        assert!((x - -16.0 * 0.485).abs() < 1e-9, "{x}");
        assert!((y - 4.85).abs() < 1e-9 && (th - 90.0).abs() < 1e-9);
        // Crossing the wrap forwards adds 32 counts, not -32736.
        let (x, _, _) = encoders(&r.on_sip(&sip(0x0010, 10, 0), t));
        assert!((x - 16.0 * 0.485).abs() < 1e-9, "{x}");
    }

    #[test]
    fn sonar_bumpers_and_battery_in_protocol_units() {
        let t = Instant::now();
        let mut r = Readings::new(Conversions::for_subclass("p2dx"), t, JDE_LASER_READINGS);
        let mut s = sip(0, 0, 0);
        s.sonar = vec![(3, 1000)];
        s.stall_bumpers = front_bumper_bit(0) | rear_bumper_bit(4);
        let out = r.on_sip(&s, t);
        let line = |code: &str| {
            out.iter()
                .map(|(_, m)| m.to_line())
                .find(|l| l.starts_with(code))
                .expect("line")
        };
        assert_eq!(line("1 "), "1 1 3 268.0\n");
        assert_eq!(line("7 "), "7 1 0 1 1 0 2 0 3 0 4 0 5 0 6 0 7 0 8 0 9 1\n");
        assert_eq!(line("13 "), "13 1 12.5\n");
        // No fresh sonar: no sonar line at all.
        let out = r.on_sip(&sip(0, 0, 0), t);
        assert!(out.iter().all(|(_, m)| !m.to_line().starts_with("1 ")));
    }

    #[test]
    fn laser_scans_are_assembled_and_a_gap_drops_the_scan() {
        let t = Instant::now();
        let mut r = Readings::new(Conversions::for_subclass("p3dx"), t, JDE_LASER_READINGS);
        let readings = |n: usize, mm: u16| {
            vec![
                LaserReading {
                    range_mm: mm,
                    reflectance: 0
                };
                n
            ]
        };
        let format = LaserFormat::Extended {
            laser_index: 0,
            moved: false,
        };
        let packet = |first: u16, n: usize, mm: u16| LaserPacket {
            format,
            total: 40,
            first,
            readings: readings(n, mm),
        };
        assert!(r.on_laser(&packet(0, 32, 1000)).is_empty());
        let out = r.on_laser(&packet(32, 8, 20000));
        let Some((_, Message::Laser { ranges_mm, .. })) = out.first() else {
            panic!("no scan: {out:?}");
        };
        assert_eq!(ranges_mm.len(), 40);
        assert_eq!((ranges_mm[0], ranges_mm[39]), (1000, 8000));
        assert!(r.on_laser(&packet(32, 8, 1)).is_empty());
    }

    /// A Pioneer's 181-beam scan in the packets ARIA's simulator sends (32 readings each).
    fn scan_181(r: &mut Readings) -> Vec<i32> {
        let format = LaserFormat::Extended {
            laser_index: 0,
            moved: false,
        };
        let mut out = Vec::new();
        for first in (0..181u16).step_by(32) {
            let n = (181 - first).min(32);
            let packet = LaserPacket {
                format,
                total: 181,
                first,
                readings: (first..first + n)
                    .map(|i| LaserReading {
                        range_mm: 1000 + i,
                        reflectance: 0,
                    })
                    .collect(),
            };
            out = r.on_laser(&packet);
        }
        match out.first() {
            Some((_, Message::Laser { ranges_mm, .. })) => ranges_mm.clone(),
            _ => panic!("no scan: {out:?}"),
        }
    }

    #[test]
    fn a_181_beam_scan_is_cut_to_jde_180_unless_all_are_asked_for() {
        let t = Instant::now();
        let conv = Conversions::for_subclass("p3dx");
        let jde = scan_181(&mut Readings::new(conv, t, JDE_LASER_READINGS));
        assert_eq!(jde.len(), 180);
        // The first 180 are kept: reading 90 still looks straight ahead, the +90° beam goes.
        assert_eq!((jde[0], jde[90], jde[179]), (1000, 1090, 1179));
        let all = scan_181(&mut Readings::new(conv, t, usize::MAX));
        assert_eq!((all.len(), all[180]), (181, 1180));
    }
}
