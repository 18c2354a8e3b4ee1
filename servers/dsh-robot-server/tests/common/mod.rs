//! Fixtures: the simulator's Pioneer port in a walled room on an ephemeral port, a robot server
//! connected to it over TCP, and a raw JDE client that writes bytes and reads lines with
//! bounded waits.
#![allow(dead_code)] // each test file uses a different part

use std::io::{ErrorKind, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use dsh_pioneer::{PioneerPort, PortConfig};
use dsh_proto::jde::{LineSplitter, Message, encode_name};
use dsh_robot_server::{RobotLink, RobotServer, RobotServerConfig};
use dsh_sim::{Pose, RobotId, RobotModel, World, WorldConfig};

/// A 10 m × 10 m room (walls at ±5 m), one robot of `model` at the centre facing +x, served
/// with SIPs every `sip_cycle`.
pub fn pioneer(model: &str, sip_cycle: Duration) -> PioneerPort {
    let map = dsh_sim::parse_map(
        "2D-Map\nLINES\n-5000 -5000 5000 -5000\n5000 -5000 5000 5000\n5000 5000 -5000 5000\n-5000 5000 -5000 -5000\n",
    )
    .expect("room map");
    let mut world = World::new(map, WorldConfig::default());
    world
        .add_robot(
            RobotModel::by_name(model).expect("model"),
            Pose::new(0.0, 0.0, 0.0),
        )
        .expect("robot");
    let config = PortConfig {
        base_port: 0,
        sip_cycle,
        watchdog: None,
        ..PortConfig::default()
    };
    PioneerPort::start(world, config).expect("port starts")
}

/// A robot server on an ephemeral port, connected to `port`'s robot 0.
pub fn server_for(port: &PioneerPort, watchdog: Duration, outbox: usize) -> RobotServer {
    let mut config = RobotServerConfig::new(RobotLink::Tcp(port.addresses()[0].to_string()));
    config.bind = "127.0.0.1:0".parse().expect("addr");
    config.watchdog = watchdog;
    config.outbox_capacity = outbox;
    RobotServer::start(config).expect("robot server starts")
}

/// The simulated robot's true pose and actual velocity.
pub fn robot_state(port: &PioneerPort) -> (Pose, (f64, f64)) {
    let world = port.world();
    let world = world.lock().expect("world");
    let r = world.robot(RobotId(0)).expect("robot");
    (r.pose(), r.velocity())
}

/// A JDE client at the byte level.
pub struct Raw {
    pub stream: TcpStream,
    splitter: LineSplitter,
    pub closed: bool,
}

impl Raw {
    pub fn connect(addr: SocketAddr) -> Raw {
        let stream = TcpStream::connect_timeout(&addr, Duration::from_secs(2)).expect("connect");
        stream.set_nodelay(true).expect("nodelay");
        Raw {
            stream,
            splitter: LineSplitter::new(),
            closed: false,
        }
    }

    /// A client on a stream that is already connected (and may have sent its name).
    pub fn from_stream(stream: TcpStream) -> Raw {
        Raw {
            stream,
            splitter: LineSplitter::new(),
            closed: false,
        }
    }

    /// Connects and sends `name`.
    pub fn named(addr: SocketAddr, name: &str) -> Raw {
        let mut c = Raw::connect(addr);
        c.send(&encode_name(name));
        c
    }

    pub fn send(&mut self, bytes: &[u8]) {
        self.stream.write_all(bytes).expect("send");
    }

    pub fn line(&mut self, text: &str) {
        self.send(format!("{text}\n").as_bytes());
    }

    /// The next line within `timeout`, or `None`.
    pub fn next_line(&mut self, timeout: Duration) -> Option<String> {
        let deadline = Instant::now() + timeout;
        let mut buf = [0u8; 8192];
        loop {
            if let Some(l) = self.splitter.next_line() {
                return Some(String::from_utf8(l).expect("server lines are text"));
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() || self.closed {
                return None;
            }
            self.stream
                .set_read_timeout(Some(left.max(Duration::from_millis(1))))
                .expect("timeout");
            match self.stream.read(&mut buf) {
                Ok(0) => self.closed = true,
                Ok(n) => self.splitter.push(&buf[..n]),
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(_) => self.closed = true,
            }
        }
    }

    /// The next message whose line starts with `code ` within `timeout`.
    pub fn next_of(&mut self, code: u32, timeout: Duration) -> Option<Message> {
        let deadline = Instant::now() + timeout;
        let prefix = format!("{code} ");
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let line = self.next_line(left)?;
            if line.starts_with(&prefix) {
                return Message::parse(line.as_bytes()).expect("server lines parse");
            }
        }
    }

    /// True when the server closes the connection within `timeout`.
    pub fn closed_within(&mut self, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        while !self.closed && Instant::now() < deadline {
            let left = deadline.saturating_duration_since(Instant::now());
            self.next_line(left);
        }
        self.closed
    }

    pub fn shutdown(&self) {
        let _ = self.stream.shutdown(Shutdown::Both);
    }
}

/// Polls `cond` for up to `timeout`.
pub fn eventually(timeout: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    cond()
}

/// The encoder tag of a message, if it is an encoder reading.
pub fn encoder_tag(m: &Message) -> Option<u64> {
    match m {
        Message::Encoders { tag, .. } => Some(*tag),
        _ => None,
    }
}

pub const SIP: Duration = Duration::from_millis(100);
pub const WAIT: Duration = Duration::from_secs(3);
