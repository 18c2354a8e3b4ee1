//! A P2OS test client written with dsh-proto, following ARIA's connection steps, with bounded
//! waits everywhere; and helpers to start a port on ephemeral ports.
#![allow(dead_code)] // each test file uses a different part

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use dsh_pioneer::{PioneerPort, PortConfig};
use dsh_proto::p2os::{Command, ConfigPac, Decoder, ServerPacket, Sip, SyncReply};
use dsh_sim::{RobotModel, World, WorldConfig};

/// A port over the office world with `robots` robots of `model` on free spots around its
/// home (as `dsh sim` places them), on ephemeral ports.
pub fn start_port(model: &str, robots: usize, watchdog: Option<Duration>) -> PioneerPort {
    let mut world = World::office(WorldConfig::default());
    let model = RobotModel::by_name(model).expect("model");
    for _ in 0..robots {
        world.add_robot_at_home(model.clone()).expect("robot");
    }
    let config = PortConfig {
        base_port: 0,
        watchdog,
        ..PortConfig::default()
    };
    PioneerPort::start(world, config).expect("port starts")
}

pub struct Client {
    stream: TcpStream,
    decoder: Decoder,
    closed: bool,
}

/// What happened while waiting for a packet.
#[derive(Debug)]
pub enum Recv {
    Packet(ServerPacket),
    Timeout,
    Closed,
}

impl Client {
    pub fn connect(addr: SocketAddr) -> Client {
        let stream = TcpStream::connect_timeout(&addr, Duration::from_secs(2)).expect("connect");
        stream.set_nodelay(true).expect("nodelay");
        Client {
            stream,
            decoder: Decoder::default(),
            closed: false,
        }
    }

    pub fn send(&mut self, command: &Command) {
        self.send_raw(&command.to_bytes());
    }

    pub fn send_raw(&mut self, bytes: &[u8]) {
        self.stream.write_all(bytes).expect("send");
    }

    /// The next server packet within `timeout`.
    pub fn recv(&mut self, timeout: Duration) -> Recv {
        let deadline = Instant::now() + timeout;
        let mut buf = [0u8; 512];
        loop {
            if let Some(p) = self.decoder.next_packet() {
                return Recv::Packet(ServerPacket::from_packet(&p).expect("server packet decodes"));
            }
            if self.closed {
                return Recv::Closed;
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Recv::Timeout;
            }
            self.stream
                .set_read_timeout(Some(left.max(Duration::from_millis(1))))
                .expect("timeout");
            match self.stream.read(&mut buf) {
                Ok(0) => self.closed = true,
                Ok(n) => self.decoder.push(&buf[..n]),
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(e) if e.kind() == ErrorKind::ConnectionReset => self.closed = true,
                Err(e) => panic!("read: {e}"),
            }
        }
    }

    /// Waits up to `timeout` for a packet that `pick` accepts, skipping others.
    pub fn wait_for<T>(
        &mut self,
        timeout: Duration,
        mut pick: impl FnMut(&ServerPacket) -> Option<T>,
    ) -> Option<T> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.recv(left) {
                Recv::Packet(p) => {
                    if let Some(t) = pick(&p) {
                        return Some(t);
                    }
                }
                Recv::Timeout | Recv::Closed => return None,
            }
        }
    }

    /// The next SIMSTAT within 2 s, skipping other packets.
    pub fn next_simstat(&mut self) -> Option<dsh_proto::p2os::SimStat> {
        self.wait_for(Duration::from_secs(2), |p| match p {
            ServerPacket::SimStat(s) => Some(*s),
            _ => None,
        })
    }

    pub fn next_sip(&mut self) -> Sip {
        self.wait_for(Duration::from_secs(2), |p| match p {
            ServerPacket::Sip(s) => Some(s.clone()),
            _ => None,
        })
        .expect("a SIP within 2 s")
    }

    /// Step 1–2 of ARIA's sequence (pioneer-protocol.md 4.2): send SYNCk, wait up to 1 s for one
    /// packet; the right echo moves on, anything else restarts at SYNC0; at most 50 attempts.
    pub fn sync(&mut self) -> SyncReply {
        let mut k = 0u8;
        for _ in 0..50 {
            let command = [Command::Sync0, Command::Sync1, Command::Sync2][usize::from(k)].clone();
            self.send(&command);
            match self.recv(Duration::from_millis(1000)) {
                Recv::Packet(ServerPacket::SyncEcho(n)) if n == k && k < 2 => k += 1,
                Recv::Packet(ServerPacket::SyncReply(reply)) if k == 2 => return reply,
                Recv::Packet(_) => k = 0,
                Recv::Timeout => {}
                Recv::Closed => panic!("server closed during sync"),
            }
        }
        panic!("no robot responding");
    }

    /// Steps 3–4: OPEN 1, then CONFIG 1 every 200 ms until a CONFIGpac or 1 s.
    pub fn open_and_config(&mut self) -> Option<ConfigPac> {
        std::thread::sleep(Duration::from_millis(100));
        self.send(&Command::Open(Some(1)));
        let deadline = Instant::now() + Duration::from_millis(1000);
        while Instant::now() < deadline {
            self.send(&Command::Config(Some(1)));
            let found = self.wait_for(Duration::from_millis(200), |p| match p {
                ServerPacket::Config(c) => Some((**c).clone()),
                _ => None,
            });
            if found.is_some() {
                return found;
            }
        }
        None
    }

    /// True when the server ends the connection within `timeout`.
    pub fn closed_within(&mut self, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.recv(left) {
                Recv::Closed => return true,
                Recv::Timeout => return false,
                Recv::Packet(_) => {}
            }
        }
    }

    pub fn decoder_rejects(&self) -> u64 {
        self.decoder.stats().rejected()
    }
}

/// Polls `cond` for up to `timeout`; true as soon as it holds.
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

/// ARIA's reading of SIP positions: 15-bit counters unwrapped from their deltas, times
/// DistConvFactor; heading from 2π/4096 units.
pub struct Odometer {
    dist_conv: f64,
    last: Option<(u16, u16)>,
    pub x_mm: f64,
    pub y_mm: f64,
    pub th_rad: f64,
}

impl Odometer {
    pub fn new(dist_conv: f64) -> Self {
        Odometer {
            dist_conv,
            last: None,
            x_mm: 0.0,
            y_mm: 0.0,
            th_rad: 0.0,
        }
    }

    pub fn update(&mut self, sip: &Sip) {
        let delta = dsh_proto::p2os::position_delta;
        match self.last {
            None => {
                let signed = dsh_proto::p2os::signed_position;
                self.x_mm = f64::from(signed(sip.x)) * self.dist_conv;
                self.y_mm = f64::from(signed(sip.y)) * self.dist_conv;
            }
            Some((x, y)) => {
                self.x_mm += f64::from(delta(sip.x, x)) * self.dist_conv;
                self.y_mm += f64::from(delta(sip.y, y)) * self.dist_conv;
            }
        }
        self.last = Some((sip.x, sip.y));
        self.th_rad = f64::from(sip.th) * 2.0 * std::f64::consts::PI / 4096.0;
    }
}

/// A port over a 4 m × 4 m walled room (walls at ±2 m), one robot of `model` at the centre
/// facing +x.
pub fn start_port_in_room(model: &str) -> PioneerPort {
    let map = dsh_sim::parse_map(
        "2D-Map\nLINES\n-2000 -2000 2000 -2000\n2000 -2000 2000 2000\n2000 2000 -2000 2000\n-2000 2000 -2000 -2000\n",
    )
    .expect("room map");
    let mut world = World::new(map, WorldConfig::default());
    let model = RobotModel::by_name(model).expect("model");
    world
        .add_robot(model, dsh_sim::Pose::new(0.0, 0.0, 0.0))
        .expect("robot");
    let config = PortConfig {
        base_port: 0,
        watchdog: None,
        ..PortConfig::default()
    };
    PioneerPort::start(world, config).expect("port starts")
}

/// SYNC, OPEN, first SIP.
pub fn opened(addr: SocketAddr) -> Client {
    let mut c = Client::connect(addr);
    c.sync();
    c.send(&Command::Open(Some(1)));
    c.next_sip();
    c
}
