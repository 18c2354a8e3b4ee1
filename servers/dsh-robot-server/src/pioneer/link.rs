//! The link thread: reads the Pioneer's packets (publishing each reading to the hub as it
//! arrives), sends the arbiter's target every 100 ms (which also feeds the robot's watchdog),
//! and after a drop reconnects once a second until stopped.
use std::io;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use dsh_base::lock_ignoring_poison;
use dsh_proto::p2os::{Command, Decoder, ServerPacket};

use super::aria::{self, Identity};
use super::readings::{Conversions, Readings};
use super::transport::{IDLE, Transport};
use crate::config::RobotServerConfig;
use crate::motors::Target;
use crate::service::Otos;

/// The motor cycle: JDE's and ARIA's 100 ms.
const CYCLE: Duration = Duration::from_millis(100);
/// Pause between reconnection attempts.
const RETRY: Duration = Duration::from_secs(1);

/// A snapshot of the link's counters.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LinkStats {
    pub connected: bool,
    /// The subclass the robot announced (`p2dx`, `p3dx`, ...).
    pub subclass: String,
    pub connections: u64,
    pub sips: u64,
    pub laser_scans: u64,
    /// Packets with a bad checksum, size or truncation, dropped.
    pub rejected_packets: u64,
    pub motor_commands: u64,
    /// Times the motor watchdog stopped the robot.
    pub watchdog_stops: u64,
    pub disconnects: u64,
}

#[derive(Default)]
struct Counters {
    connected: AtomicBool,
    connections: AtomicU64,
    sips: AtomicU64,
    laser_scans: AtomicU64,
    rejected_packets: AtomicU64,
    motor_commands: AtomicU64,
    disconnects: AtomicU64,
}

struct Shared {
    config: RobotServerConfig,
    otos: Arc<Otos>,
    stop: AtomicBool,
    counters: Counters,
    subclass: Mutex<String>,
}

/// The running link.
pub struct PioneerLink {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

/// A connected session: transport, decoder and reading state.
struct Session {
    transport: Transport,
    decoder: Decoder,
    readings: Readings,
    /// The target last sent, so ENABLE goes out only on a change of limp.
    limp: bool,
}

impl PioneerLink {
    /// Connects (failing after `connect_timeout`) and starts the link thread.
    pub fn start(config: RobotServerConfig, otos: Arc<Otos>) -> io::Result<PioneerLink> {
        let shared = Arc::new(Shared {
            config,
            otos,
            stop: AtomicBool::new(false),
            counters: Counters::default(),
            subclass: Mutex::new(String::new()),
        });
        let first = open(&shared)?;
        let thread_shared = Arc::clone(&shared);
        let thread = thread::Builder::new()
            .name("otos-pioneer".into())
            .spawn(move || run(&thread_shared, first))?;
        Ok(PioneerLink {
            shared,
            thread: Some(thread),
        })
    }

    pub fn stats(&self) -> LinkStats {
        let c = &self.shared.counters;
        let get = |a: &AtomicU64| a.load(Ordering::Relaxed);
        LinkStats {
            connected: c.connected.load(Ordering::Relaxed),
            subclass: lock_ignoring_poison(&self.shared.subclass).clone(),
            connections: get(&c.connections),
            sips: get(&c.sips),
            laser_scans: get(&c.laser_scans),
            rejected_packets: get(&c.rejected_packets),
            motor_commands: get(&c.motor_commands),
            watchdog_stops: self.shared.otos.motors().watchdog_stops,
            disconnects: get(&c.disconnects),
        }
    }

    /// Stops the robot, closes the P2OS session and joins the thread. Idempotent.
    pub fn stop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for PioneerLink {
    fn drop(&mut self) {
        self.stop();
    }
}

fn open(shared: &Shared) -> io::Result<Session> {
    let timeout = shared.config.connect_timeout;
    let mut transport = Transport::open(&shared.config.robot, timeout)?;
    let mut decoder = Decoder::default();
    let identity: Identity = aria::connect(&mut transport, &mut decoder, timeout)?;
    let subclass = identity.reply.subclass.clone();
    dsh_base::log::info!(
        "otos",
        "connected to {} ({} {subclass}) at {}",
        identity.reply.name,
        identity.reply.class,
        shared.config.robot
    );
    *lock_ignoring_poison(&shared.subclass) = subclass.clone();
    shared.counters.connections.fetch_add(1, Ordering::Relaxed);
    shared.counters.connected.store(true, Ordering::Relaxed);
    Ok(Session {
        transport,
        decoder,
        readings: Readings::new(
            Conversions::for_subclass(&subclass),
            Instant::now(),
            shared.config.laser_readings(),
        ),
        limp: false,
    })
}

fn run(shared: &Shared, first: Session) {
    let mut session = Some(first);
    while !shared.stop.load(Ordering::Relaxed) {
        let Some(mut s) = session.take() else {
            thread::sleep(RETRY);
            session = open(shared).ok();
            continue;
        };
        let ended = serve(shared, &mut s);
        let c = &shared.counters;
        c.connected.store(false, Ordering::Relaxed);
        if ended.is_err() {
            c.disconnects.fetch_add(1, Ordering::Relaxed);
            dsh_base::log::info!("otos", "robot link lost; reconnecting");
        }
    }
}

/// Runs one session until the link fails (`Err`) or the server stops (`Ok`).
fn serve(shared: &Shared, s: &mut Session) -> io::Result<()> {
    let mut next_cycle = Instant::now();
    let mut buf = [0u8; 2048];
    loop {
        if shared.stop.load(Ordering::Relaxed) {
            // Best effort: the robot may be gone already.
            let _ = aria::send(&mut s.transport, &Command::Vel(0));
            let _ = aria::send(&mut s.transport, &Command::RVel(0));
            let _ = aria::send(&mut s.transport, &Command::Close(None));
            return Ok(());
        }
        let now = Instant::now();
        if now >= next_cycle {
            send_target(shared, s, now)?;
            next_cycle = now + CYCLE;
        }
        let wait = next_cycle.saturating_duration_since(Instant::now());
        match s.transport.read(&mut buf, wait)? {
            IDLE => {}
            n => s.decoder.push(&buf[..n]),
        }
        drain(shared, s);
    }
}

fn drain(shared: &Shared, s: &mut Session) {
    let c = &shared.counters;
    let before = s.decoder.stats().rejected();
    while let Some(packet) = s.decoder.next_packet() {
        let out = match ServerPacket::from_packet(&packet) {
            Ok(ServerPacket::Sip(sip)) => {
                c.sips.fetch_add(1, Ordering::Relaxed);
                s.readings.on_sip(&sip, Instant::now())
            }
            Ok(ServerPacket::Laser(laser)) => {
                let out = s.readings.on_laser(&laser);
                c.laser_scans.fetch_add(out.len() as u64, Ordering::Relaxed);
                out
            }
            Ok(_) => Vec::new(),
            Err(_) => {
                c.rejected_packets.fetch_add(1, Ordering::Relaxed);
                Vec::new()
            }
        };
        for (stream, message) in out {
            shared.otos.hub.publish(stream, &message);
        }
    }
    let rejected = s.decoder.stats().rejected() - before;
    c.rejected_packets.fetch_add(rejected, Ordering::Relaxed);
}

fn send_target(shared: &Shared, s: &mut Session, now: Instant) -> io::Result<()> {
    let target = shared.otos.motors().target(now);
    let commands: Vec<Command> = match target {
        Target::Limp if s.limp => Vec::new(),
        Target::Limp => vec![Command::Vel(0), Command::RVel(0), Command::Enable(false)],
        Target::Drive { v_mm_s, w_deg_s } => {
            let mut c = Vec::with_capacity(3);
            if s.limp {
                c.push(Command::Enable(true));
            }
            c.push(Command::Vel(v_mm_s.round() as i32));
            c.push(Command::RVel(w_deg_s.round() as i32));
            c
        }
    };
    s.limp = matches!(target, Target::Limp);
    for command in &commands {
        aria::send(&mut s.transport, command)?;
    }
    if commands.is_empty() {
        // Keep-alive while limp.
        aria::send(&mut s.transport, &Command::Pulse)?;
    }
    shared
        .counters
        .motor_commands
        .fetch_add(commands.len() as u64, Ordering::Relaxed);
    Ok(())
}
