//! ARIA's connection sequence as a client: SYNC0, SYNC1, SYNC2 (each answered by its echo, the
//! last by the robot's name, class and subclass; anything else restarts at SYNC0), OPEN, CONFIG
//! until a CONFIGpac, motors on, sonar on, and on a simulator the in-band laser
//! (-90..90 degrees at 1 degree, extended packets), as AriaCoda asks MobileSim.
use std::io;
use std::time::{Duration, Instant};

use dsh_proto::p2os::{Command, ConfigPac, Decoder, LrfVia, ServerPacket, SyncReply};

use super::transport::{IDLE, Transport};

/// What the robot said about itself.
pub(crate) struct Identity {
    pub reply: SyncReply,
    pub config: Option<ConfigPac>,
}

impl Identity {
    /// ARIA's test: the simulator calls itself MobileSim, or SIM in its serial number.
    pub fn is_simulator(&self) -> bool {
        self.reply.name == "MobileSim"
            || self
                .config
                .as_ref()
                .is_some_and(|c| c.serial_number == "SIM")
    }
}

pub(crate) fn send(t: &mut Transport, command: &Command) -> io::Result<()> {
    t.write_all(&command.to_bytes())
}

/// The next server packet within `timeout`; `None` on silence. Undecodable packets are skipped.
pub(crate) fn recv(
    t: &mut Transport,
    decoder: &mut Decoder,
    timeout: Duration,
) -> io::Result<Option<ServerPacket>> {
    let deadline = Instant::now() + timeout;
    let mut buf = [0u8; 512];
    loop {
        while let Some(p) = decoder.next_packet() {
            if let Ok(packet) = ServerPacket::from_packet(&p) {
                return Ok(Some(packet));
            }
        }
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Ok(None);
        }
        match t.read(&mut buf, left)? {
            IDLE => {}
            n => decoder.push(&buf[..n]),
        }
    }
}

/// Runs the sequence within `timeout`; the transport is then streaming SIPs.
pub(crate) fn connect(
    t: &mut Transport,
    decoder: &mut Decoder,
    timeout: Duration,
) -> io::Result<Identity> {
    let deadline = Instant::now() + timeout;
    let step = Duration::from_millis(500);
    let mut k = 0u8;
    let reply = loop {
        if Instant::now() >= deadline {
            return Err(io::Error::new(
                io::ErrorKind::TimedOut,
                "no robot answered the SYNC handshake",
            ));
        }
        send(
            t,
            &[Command::Sync0, Command::Sync1, Command::Sync2][usize::from(k)],
        )?;
        match recv(t, decoder, step)? {
            Some(ServerPacket::SyncEcho(n)) if n == k && k < 2 => k += 1,
            Some(ServerPacket::SyncReply(reply)) if k == 2 => break reply,
            Some(_) => k = 0,
            None => {}
        }
    };
    send(t, &Command::Open(Some(1)))?;
    let mut config = None;
    let config_deadline = (Instant::now() + Duration::from_secs(1)).min(deadline);
    while config.is_none() && Instant::now() < config_deadline {
        send(t, &Command::Config(Some(1)))?;
        let wait = Instant::now() + Duration::from_millis(200);
        while Instant::now() < wait {
            let left = wait.saturating_duration_since(Instant::now());
            match recv(t, decoder, left)? {
                Some(ServerPacket::Config(c)) => {
                    config = Some(*c);
                    break;
                }
                Some(_) => {}
                None => break,
            }
        }
    }
    let identity = Identity { reply, config };
    send(t, &Command::Enable(true))?;
    send(t, &Command::Sonar(1))?;
    if identity.is_simulator() {
        for c in [
            Command::LrfFovStart {
                deg: -90,
                via: LrfVia::Old,
            },
            Command::LrfFovEnd {
                deg: 90,
                via: LrfVia::Old,
            },
            Command::LrfRes {
                centideg: 100,
                via: LrfVia::Old,
            },
            Command::LrfEnable {
                mode: 2,
                via: LrfVia::Old,
            },
        ] {
            send(t, &c)?;
        }
    }
    Ok(identity)
}
