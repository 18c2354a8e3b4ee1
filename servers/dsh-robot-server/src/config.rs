//! What the robot server serves and where its Pioneer is: the listening address, the robot link
//! (`tcp:HOST:PORT` or `serial:/dev/ttyS0[:BAUD]`), the motor watchdog and the laser's length.
use std::fmt;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::time::Duration;

/// Where the Pioneer is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RobotLink {
    /// A P2OS server over TCP: the simulator's port, MobileSim, a serial-to-TCP bridge.
    Tcp(String),
    /// A serial device and its baud rate (P2OS: 9600, ARCOS robots also 115200).
    Serial { device: PathBuf, baud: u32 },
}

impl RobotLink {
    /// Parses `tcp:HOST:PORT` or `serial:DEVICE[:BAUD]`.
    pub fn parse(spec: &str) -> Result<RobotLink, String> {
        if let Some(addr) = spec.strip_prefix("tcp:") {
            let addr = addr.trim_start_matches("//");
            if addr
                .rsplit_once(':')
                .is_none_or(|(_, p)| p.parse::<u16>().is_err())
            {
                return Err(format!("robot link {spec:?}: expected tcp:HOST:PORT"));
            }
            return Ok(RobotLink::Tcp(addr.to_owned()));
        }
        if let Some(rest) = spec.strip_prefix("serial:") {
            let (device, baud) = match rest.rsplit_once(':') {
                Some((d, b)) if b.chars().all(|c| c.is_ascii_digit()) && !b.is_empty() => {
                    let baud = b
                        .parse()
                        .map_err(|_| format!("bad baud rate in {spec:?}"))?;
                    (d, baud)
                }
                _ => (rest, 9600),
            };
            if device.is_empty() {
                return Err(format!(
                    "robot link {spec:?}: expected serial:DEVICE[:BAUD]"
                ));
            }
            return Ok(RobotLink::Serial {
                device: device.into(),
                baud,
            });
        }
        Err(format!(
            "robot link {spec:?}: expected tcp:HOST:PORT or serial:DEVICE[:BAUD]"
        ))
    }
}

impl fmt::Display for RobotLink {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RobotLink::Tcp(a) => write!(f, "tcp:{a}"),
            RobotLink::Serial { device, baud } => write!(f, "serial:{}:{baud}", device.display()),
        }
    }
}

/// Readings in a laser scan sent to clients by default. JDE 3.4 and jdeneo keep
/// `int laser[180]` and write one int past its end when a 181st arrives; the 2007 networkserver
/// sent 180. A Pioneer's SICK and the simulator's laser give 181, -90° to +90° at 1°: keeping
/// the first 180 keeps JDE's angles (`phi = -90 + i` degrees, `laser[90]` straight ahead) and
/// drops the +90° beam.
pub const JDE_LASER_READINGS: usize = 180;

/// Settings of the robot server.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotServerConfig {
    /// Where otos listens: 127.0.0.1:3000 unless told otherwise.
    pub bind: SocketAddr,
    pub robot: RobotLink,
    /// The robot stops when no client has sent a motor command for this long (JDE clients
    /// resend every 100 ms).
    pub watchdog: Duration,
    /// How long the first connection to the Pioneer may take before start fails.
    pub connect_timeout: Duration,
    /// Messages queued per client before new ones are dropped.
    pub outbox_capacity: usize,
    /// Log clients and the robot link to stderr.
    pub verbose: bool,
    /// Send every reading of a laser scan (181 from a Pioneer's SICK or the simulator) instead
    /// of JDE's first [`JDE_LASER_READINGS`], for clients that expect the whole scan.
    pub laser_181: bool,
}

impl RobotServerConfig {
    pub fn new(robot: RobotLink) -> Self {
        Self {
            bind: SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 3000),
            robot,
            watchdog: Duration::from_secs(1),
            connect_timeout: Duration::from_secs(5),
            outbox_capacity: 256,
            verbose: false,
            laser_181: false,
        }
    }

    /// The most readings a laser scan sent to clients has.
    pub(crate) fn laser_readings(&self) -> usize {
        if self.laser_181 {
            usize::MAX
        } else {
            JDE_LASER_READINGS
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_tcp_and_serial_links() {
        assert_eq!(
            RobotLink::parse("tcp:localhost:8101"),
            Ok(RobotLink::Tcp("localhost:8101".into()))
        );
        assert_eq!(
            RobotLink::parse("serial:/dev/ttyS0"),
            Ok(RobotLink::Serial {
                device: "/dev/ttyS0".into(),
                baud: 9600
            })
        );
        assert_eq!(
            RobotLink::parse("serial:/dev/ttyUSB1:115200"),
            Ok(RobotLink::Serial {
                device: "/dev/ttyUSB1".into(),
                baud: 115200
            })
        );
        assert!(RobotLink::parse("tcp:nohost").is_err());
        assert!(RobotLink::parse("udp:x:1").is_err());
        assert!(RobotLink::parse("serial:").is_err());
    }
}
