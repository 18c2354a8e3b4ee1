//! Measurements for `dsh bench servers` (not tests): the latency from a new reading to its line
//! at each of many subscribed clients, and the memory each connected client costs.
//!
//! A stand-in Pioneer (a P2OS server answering the SYNC handshake and CONFIG, then sending SIPs
//! whose x counter is the reading's number) feeds the server, so the send time of every
//! reading is known; latency runs from the SIP leaving the stand-in (one loopback hop before
//! the server has it) to the encoder line being parsed at each client. The baseline writes the
//! same lines from one thread straight to as many plain sockets.
use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use dsh_base::lock_ignoring_poison;
use dsh_proto::jde::{LineSplitter, Message, NAME_LEN, encode_name};
use dsh_proto::p2os::{ConfigPac, Decoder, ServerPacket, Sip, SyncReply};

use dsh_robot_server::{RobotLink, RobotServer, RobotServerConfig};

/// Latencies of every (reading, client) pair, µs, sorted.
#[derive(Debug, Clone, PartialEq)]
pub struct LatencyReport {
    pub clients: usize,
    pub readings: usize,
    pub samples_us: Vec<f64>,
    /// Lines the server dropped (full outboxes).
    pub dropped: u64,
}

impl LatencyReport {
    /// The `q` quantile (0..1) in µs.
    pub fn quantile(&self, q: f64) -> f64 {
        if self.samples_us.is_empty() {
            return f64::NAN;
        }
        let i = ((self.samples_us.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
        self.samples_us[i]
    }
}

type SendTimes = Arc<Mutex<Vec<Option<Instant>>>>;

/// A stand-in Pioneer on a free port: the handshake, then `readings` SIPs every `period`
/// once `go` is set.
struct StandIn {
    addr: SocketAddr,
    sent: SendTimes,
    go: Arc<Mutex<bool>>,
}

fn stand_in(readings: usize, period: Duration) -> io::Result<StandIn> {
    let listener = TcpListener::bind("127.0.0.1:0")?;
    let addr = listener.local_addr()?;
    let sent: SendTimes = Arc::new(Mutex::new(vec![None; readings + 1]));
    let go = Arc::new(Mutex::new(false));
    let (t_sent, t_go) = (Arc::clone(&sent), Arc::clone(&go));
    thread::spawn(move || {
        if let Ok((stream, _)) = listener.accept() {
            let _ = pioneer_session(stream, readings, period, &t_sent, &t_go);
        }
    });
    Ok(StandIn { addr, sent, go })
}

fn pioneer_session(
    mut stream: TcpStream,
    readings: usize,
    period: Duration,
    sent: &SendTimes,
    go: &Mutex<bool>,
) -> io::Result<()> {
    stream.set_nodelay(true)?;
    stream.set_read_timeout(Some(Duration::from_millis(5)))?;
    let mut decoder = Decoder::default();
    let mut buf = [0u8; 1024];
    let mut synced = false;
    let mut seq = 0usize;
    let mut next = Instant::now();
    loop {
        match stream.read(&mut buf) {
            Ok(0) => return Ok(()),
            Ok(n) => decoder.push(&buf[..n]),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) => {}
            Err(e) => return Err(e),
        }
        while let Some(p) = decoder.next_packet() {
            let reply = match (synced, p.kind) {
                (false, 0 | 1) => Some(ServerPacket::SyncEcho(p.kind)),
                (false, 2) => {
                    synced = true;
                    Some(ServerPacket::SyncReply(SyncReply {
                        name: "bench".into(),
                        class: "Pioneer".into(),
                        subclass: "bench".into(),
                    }))
                }
                (true, 18) => Some(ServerPacket::Config(Box::new(ConfigPac::mobilesim()))),
                _ => None,
            };
            if let Some(r) = reply {
                stream.write_all(&r.to_bytes())?;
            }
        }
        let started = *lock_ignoring_poison(go);
        if synced && started && seq < readings && Instant::now() >= next {
            seq += 1;
            let sip = Sip {
                x: seq as u16,
                ..Sip::default()
            };
            lock_ignoring_poison(sent)[seq] = Some(Instant::now());
            stream.write_all(&sip.to_packet().to_bytes())?;
            next = Instant::now() + period;
        }
    }
}

/// A subscriber's thread, returning (reading number, arrival) of every encoder line.
type Reader = thread::JoinHandle<Vec<(usize, Instant)>>;

/// A client that subscribes to encoders and reads until reading `until`.
fn subscriber(addr: SocketAddr, until: usize) -> io::Result<Reader> {
    let mut s = TcpStream::connect(addr)?;
    s.set_nodelay(true)?;
    s.write_all(&encode_name("bench"))?;
    s.write_all(b"11\n")?;
    s.set_read_timeout(Some(Duration::from_secs(5)))?;
    Ok(thread::spawn(move || {
        let mut got = Vec::new();
        let mut splitter = LineSplitter::new();
        let mut buf = [0u8; 4096];
        while got.last().is_none_or(|(n, _)| *n < until) {
            match s.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => splitter.push(&buf[..n]),
            }
            let now = Instant::now();
            while let Some(line) = splitter.next_line() {
                if let Ok(Some(Message::Encoders { x_mm, .. })) = Message::parse(&line) {
                    got.push((x_mm.round() as usize, now));
                }
            }
        }
        got
    }))
}

fn server_for(addr: SocketAddr) -> io::Result<RobotServer> {
    let mut config = RobotServerConfig::new(RobotLink::Tcp(addr.to_string()));
    config.bind = "127.0.0.1:0".parse().map_err(io::Error::other)?;
    RobotServer::start(config)
}

/// Latencies (µs, sorted) of every reading at every reader, from the send times.
fn latencies(readers: Vec<Reader>, sent: &SendTimes) -> Vec<f64> {
    let mut samples = Vec::new();
    for r in readers {
        let got = r.join().unwrap_or_default();
        let sent = lock_ignoring_poison(sent);
        for (n, at) in got {
            if let Some(Some(t)) = sent.get(n) {
                samples.push(at.saturating_duration_since(*t).as_secs_f64() * 1e6);
            }
        }
    }
    samples.sort_by(f64::total_cmp);
    samples
}

/// Sends `readings` SIPs every `period` to a server with `clients` encoder subscribers.
pub fn latency(clients: usize, readings: usize, period: Duration) -> io::Result<LatencyReport> {
    let pioneer = stand_in(readings, period)?;
    let server = server_for(pioneer.addr)?;
    let readers = (0..clients)
        .map(|_| subscriber(server.address(), readings))
        .collect::<io::Result<Vec<_>>>()?;
    // Every subscription must be in before the first reading.
    let deadline = Instant::now() + Duration::from_secs(5);
    while server.stats().lines < clients as u64 && Instant::now() < deadline {
        thread::sleep(Duration::from_millis(5));
    }
    *lock_ignoring_poison(&pioneer.go) = true;
    Ok(LatencyReport {
        clients,
        readings,
        samples_us: latencies(readers, &pioneer.sent),
        dropped: server.stats().messages_dropped,
    })
}

/// The baseline: one thread writing the same encoder lines straight to `clients` accepted
/// sockets (no P2OS hop, no server), read by the same subscribers.
pub fn fanout_baseline(
    clients: usize,
    readings: usize,
    period: Duration,
) -> io::Result<LatencyReport> {
    let listener = TcpListener::bind("127.0.0.1:0")?;
    let addr = listener.local_addr()?;
    // Accepting in its own thread, so that any number of clients can connect.
    let acceptor = thread::spawn(move || -> io::Result<Vec<TcpStream>> {
        (0..clients)
            .map(|_| {
                let (mut s, _) = listener.accept()?;
                s.set_nodelay(true)?;
                // The name and the subscription line.
                let mut hello = [0u8; NAME_LEN + 3];
                s.read_exact(&mut hello)?;
                Ok(s)
            })
            .collect()
    });
    let readers = (0..clients)
        .map(|_| subscriber(addr, readings))
        .collect::<io::Result<Vec<_>>>()?;
    let mut sockets = acceptor
        .join()
        .map_err(|_| io::Error::other("acceptor panicked"))??;
    let sent: SendTimes = Arc::new(Mutex::new(vec![None; readings + 1]));
    for n in 1..=readings {
        let line = Message::Encoders {
            tag: n as u64,
            x_mm: n as f64,
            y_mm: 0.0,
            theta_deg: 0.0,
            time_us: 0,
        }
        .to_line();
        lock_ignoring_poison(&sent)[n] = Some(Instant::now());
        for s in &mut sockets {
            s.write_all(line.as_bytes())?;
        }
        thread::sleep(period);
    }
    Ok(LatencyReport {
        clients,
        readings,
        samples_us: latencies(readers, &sent),
        dropped: 0,
    })
}

/// This process's resident memory in bytes (Linux), if known.
pub fn resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Resident memory added per connected, named, encoder-subscribed client, in bytes, over
/// `clients` clients (both ends live in this process; the client ends hold only sockets).
pub fn memory_per_client(clients: usize) -> io::Result<f64> {
    let pioneer = stand_in(0, Duration::from_millis(100))?;
    let server = server_for(pioneer.addr)?;
    let before = resident_bytes().unwrap_or(0);
    let mut streams = Vec::with_capacity(clients);
    for _ in 0..clients {
        let mut s = TcpStream::connect(server.address())?;
        s.write_all(&encode_name("idle"))?;
        s.write_all(b"11\n")?;
        streams.push(s);
    }
    let deadline = Instant::now() + Duration::from_secs(10);
    while server.stats().lines < clients as u64 && Instant::now() < deadline {
        thread::sleep(Duration::from_millis(10));
    }
    let after = resident_bytes().unwrap_or(0);
    drop(streams);
    Ok(after.saturating_sub(before) as f64 / clients.max(1) as f64)
}
