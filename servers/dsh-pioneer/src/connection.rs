//! The I/O loop of one client connection: read with a deadline, decode, hand packets and ticks
//! to the [`Session`], write its replies. Bad bytes are counted by the decoder and never stop
//! the loop; only EOF, a socket error, CLOSE, a failed handshake or the port's stop end it.
use std::io::{ErrorKind, Read, Write};
use std::net::{Shutdown, TcpStream};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use dsh_base::lock_ignoring_poison;
use dsh_proto::p2os::{Decoder, DecoderStats};
use dsh_sim::RobotId;

use crate::port::Shared;
use crate::session::{Flow, Session};

/// ARIA gives up on a packet when no byte arrives for 100 ms; so do we.
const INTER_BYTE_TIMEOUT: Duration = Duration::from_millis(100);
/// Longest sleep in a read, so a stop request is seen promptly.
const MAX_WAIT: Duration = Duration::from_millis(50);
/// A client that does not take its SIPs for this long is dropped.
const WRITE_TIMEOUT: Duration = Duration::from_secs(2);
/// A connection that sends no byte at all for this long is dropped (a port probe, a client
/// that died before its SYNC): ARIA sends SYNC0 the moment it connects. A newcomer takes the
/// place of a silent connection even sooner (`crate::port`).
pub(crate) const SILENT_TIMEOUT: Duration = Duration::from_secs(1);

/// Frees the robot's session slot when dropped, on every way out of a session (a panic
/// included), so one broken session cannot leave the robot's port refusing clients for ever.
struct Slot<'a>(&'a Shared, RobotId);

impl Drop for Slot<'_> {
    fn drop(&mut self) {
        self.0.busy[self.1.0].store(false, Ordering::Release);
    }
}

pub(crate) fn serve_client(
    mut stream: TcpStream,
    robot: RobotId,
    subclass: String,
    shared: Arc<Shared>,
) {
    let slot = Slot(&shared, robot);
    let stats = &shared.stats[robot.0];
    let peer = stream
        .peer_addr()
        .map(|a| a.to_string())
        .unwrap_or_default();
    if let Err(e) = stream
        .set_nodelay(true)
        .and_then(|()| stream.set_write_timeout(Some(WRITE_TIMEOUT)))
    {
        dsh_base::log::info!(
            "dsh-pioneer",
            "robot {}: cannot configure the socket of {peer}: {e}",
            robot.0
        );
        return;
    }
    let mut decoder = Decoder::new(Decoder::SERVER_MAX_COUNT);
    let mut seen = DecoderStats::default();
    let mut session = Session::new(robot, &subclass, &shared.config, Instant::now());
    let started = Instant::now();
    let mut last_byte = started;
    let mut buf = [0u8; 1024];
    let mut out = Vec::new();
    let reason = loop {
        if shared.stop.load(Ordering::Relaxed) {
            break "port stopped";
        }
        let now = Instant::now();
        let mut wake = now + MAX_WAIT;
        if let Some(deadline) = session.next_deadline() {
            wake = wake.min(deadline);
        }
        if decoder.pending() > 0 {
            wake = wake.min(last_byte + INTER_BYTE_TIMEOUT);
        }
        let wait = wake
            .saturating_duration_since(now)
            .max(Duration::from_millis(1));
        if stream.set_read_timeout(Some(wait)).is_err() {
            break "socket error";
        }
        match stream.read(&mut buf) {
            Ok(0) => break "client closed the connection",
            Ok(n) => {
                decoder.push(&buf[..n]);
                last_byte = Instant::now();
                shared.silent[robot.0].store(false, Ordering::Release);
            }
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                ) => {}
            Err(_) => break "socket error",
        }
        let now = Instant::now();
        let mut flow = Flow::Continue;
        {
            let mut world = lock_ignoring_poison(&shared.world);
            while let Some(packet) = decoder.next_packet() {
                flow = session.on_packet(&packet, &mut world, now, stats, &mut out);
                if flow == Flow::Close {
                    break;
                }
            }
            if decoder.pending() > 0 && now.duration_since(last_byte) >= INTER_BYTE_TIMEOUT {
                decoder.flush_partial();
            }
            if flow == Flow::Continue {
                session.on_tick(&mut world, now, stats, &mut out);
            }
        }
        stats.add_decoder(decoder.stats(), &mut seen);
        if !out.is_empty() {
            let bytes: Vec<u8> = out.drain(..).flat_map(|p| p.to_bytes()).collect();
            if stream.write_all(&bytes).is_err() {
                break "write failed";
            }
        }
        if flow == Flow::Close {
            break "client sent CLOSE";
        }
        if shared.silent[robot.0].load(Ordering::Acquire)
            && now.duration_since(started) >= SILENT_TIMEOUT
        {
            crate::stats::Counters::bump(&stats.handshake_timeouts);
            break "no byte within the handshake's first second";
        }
        if session.handshake_expired(now) {
            crate::stats::Counters::bump(&stats.handshake_timeouts);
            break "no SYNC handshake within 10 s";
        }
    };
    session.end(&mut lock_ignoring_poison(&shared.world));
    decoder.flush_partial();
    stats.add_decoder(decoder.stats(), &mut seen);
    // Free the slot before closing, so a client that sees the close can reconnect at once.
    drop(slot);
    stream.shutdown(Shutdown::Both).ok();
    dsh_base::log::info!("dsh-pioneer", "robot {}: {peer} left ({reason})", robot.0);
}
