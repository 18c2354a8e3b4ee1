//! The oculo client: asks for one frame at a time (the protocol's flow control), reads its
//! header and raw bytes, and drives and follows the pan-tilt unit. The link rides out a cut
//! (`super::connection`): a request while it is down fails at once (`NotConnected`), one in
//! flight when it breaks fails when it breaks, and once it is back frames flow again and the
//! pan-tilt encoders are subscribed again if they were.
use std::io;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use dsh_base::lock_ignoring_poison;
use dsh_proto::jde::{ImageHeader, ImageKind, Message, Stream};

use super::connection::{Connection, Handler, Link, LinkOptions, LinkStats, Next};
use super::watched::Watched;

/// A received frame: its header and `columns × rows × bytes_per_pixel` bytes (B, G, R for
/// colour).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    pub header: ImageHeader,
    pub data: Vec<u8>,
}

/// The latest pan-tilt encoder reading, degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PantiltReading {
    pub tag: u64,
    pub pan_deg: f64,
    pub tilt_deg: f64,
}

#[derive(Default)]
struct OculoState {
    /// Frames completed so far, and the last one until a request takes it.
    frames: u64,
    frame: Option<Frame>,
    /// A header whose body is being read.
    pending: Option<ImageHeader>,
    pantilt: Option<PantiltReading>,
    limits: Option<[f64; 6]>,
    connected: bool,
    closed: bool,
    /// Connections so far: a request knows if the one it was sent on ended.
    connections: u64,
    /// A request waits for its frame: the server owes one.
    requested: bool,
}

struct OculoHandler {
    state: Arc<Watched<OculoState>>,
    pantilt: Arc<AtomicBool>,
}

impl Handler for OculoHandler {
    fn message(&mut self, message: Message) -> Next {
        match message {
            Message::ImageHeader(header) => match header.body_len() {
                Some(n) => {
                    self.state.lock().pending = Some(header);
                    Next::Raw(n)
                }
                None => Next::Raw(usize::MAX),
            },
            Message::PantiltEncoders {
                tag,
                pan_deg,
                tilt_deg,
            } => {
                self.state.update(|s| {
                    s.pantilt = Some(PantiltReading {
                        tag,
                        pan_deg,
                        tilt_deg,
                    })
                });
                Next::Line
            }
            Message::PantiltLimits {
                max_pan,
                max_tilt,
                min_pan,
                min_tilt,
                max_pan_speed,
                max_tilt_speed,
            } => {
                let limits = [
                    max_pan,
                    max_tilt,
                    min_pan,
                    min_tilt,
                    max_pan_speed,
                    max_tilt_speed,
                ];
                self.state.update(|s| s.limits = Some(limits));
                Next::Line
            }
            _ => Next::Line,
        }
    }

    fn raw(&mut self, data: Vec<u8>) {
        self.state.update(|s| {
            if let Some(header) = s.pending.take() {
                s.frame = Some(Frame { header, data });
                s.frames += 1;
            }
        });
    }

    fn up(&mut self, link: &Link) {
        if self.pantilt.load(Ordering::Acquire) {
            let _ = link.send(&Message::Subscribe(Stream::PantiltEncoders));
        }
        self.state.update(|s| {
            s.connected = true;
            s.connections += 1;
        });
    }

    fn down(&mut self, for_good: bool) {
        self.state.update(|s| {
            s.connected = false;
            s.closed |= for_good;
            s.pending = None;
        });
    }

    fn owed(&self) -> bool {
        self.state.lock().requested
    }
}

/// A connection to an oculo server.
pub struct OculoClient {
    connection: Connection,
    state: Arc<Watched<OculoState>>,
    /// One image request in flight at a time.
    request: Mutex<()>,
    /// The pan-tilt encoders were subscribed to (again after a reconnection).
    pantilt: Arc<AtomicBool>,
}

fn timed_out(what: &str) -> io::Error {
    io::Error::new(
        io::ErrorKind::TimedOut,
        format!("no {what} within the timeout"),
    )
}

fn gone() -> io::Error {
    io::Error::new(io::ErrorKind::ConnectionAborted, "the camera server closed")
}

fn down() -> io::Error {
    io::Error::new(
        io::ErrorKind::NotConnected,
        "the link to the camera server is down (reconnecting)",
    )
}

impl OculoClient {
    /// Connects within `timeout` and sends `name`; the link reconnects when it breaks.
    pub fn connect(addr: SocketAddr, name: &str, timeout: Duration) -> io::Result<OculoClient> {
        Self::connect_with(addr, name, LinkOptions::new(timeout))
    }

    /// Connects with the link behaving as `options` say.
    pub fn connect_with(
        addr: SocketAddr,
        name: &str,
        options: LinkOptions,
    ) -> io::Result<OculoClient> {
        let state = Arc::new(Watched::new(OculoState {
            connected: true,
            ..OculoState::default()
        }));
        let pantilt = Arc::new(AtomicBool::new(false));
        let handler = OculoHandler {
            state: Arc::clone(&state),
            pantilt: Arc::clone(&pantilt),
        };
        let connection = Connection::open(addr, name, options, handler)?;
        Ok(OculoClient {
            connection,
            state,
            request: Mutex::new(()),
            pantilt,
        })
    }

    /// Asks for one frame of `device` and waits for all of it. While the link is down, an
    /// error at once (`NotConnected`); when it breaks during the wait, `ConnectionAborted`.
    pub fn image(&self, kind: ImageKind, device: u32, timeout: Duration) -> io::Result<Frame> {
        let _one = lock_ignoring_poison(&self.request);
        let (before, on) = {
            let mut s = self.state.lock();
            if !s.connected {
                return Err(if s.closed { gone() } else { down() });
            }
            s.requested = true;
            (s.frames, s.connections)
        };
        let sent = self.connection.send(&Message::ImageQuery { kind, device });
        if !matches!(sent, Ok(true)) {
            self.state.lock().requested = false;
            return Err(sent.err().unwrap_or_else(down));
        }
        let mut s = self.state.wait_until(timeout, |s| {
            s.frames > before || !s.connected || s.connections != on
        });
        s.requested = false;
        let fresh = s.frames > before;
        match s.frame.take() {
            Some(frame) if fresh => Ok(frame),
            _ if s.closed => Err(gone()),
            _ if !s.connected || s.connections != on => Err(io::Error::new(
                io::ErrorKind::ConnectionAborted,
                "the link to the camera server broke during the request",
            )),
            _ => Err(timed_out("frame")),
        }
    }

    /// Sends `1006 pan tilt [pan_speed tilt_speed]` (degrees, deg/s).
    pub fn pantilt_position(
        &self,
        pan_deg: f64,
        tilt_deg: f64,
        speeds: Option<(f64, f64)>,
    ) -> io::Result<()> {
        self.connection
            .send(&Message::PantiltPosition {
                pan_deg,
                tilt_deg,
                speeds,
            })
            .map(drop)
    }

    /// Subscribes to the pan-tilt encoders, again after every reconnection.
    pub fn subscribe_pantilt(&self) -> io::Result<()> {
        self.pantilt.store(true, Ordering::Release);
        self.connection
            .send(&Message::Subscribe(Stream::PantiltEncoders))
            .map(drop)
    }

    /// The latest pan-tilt reading (after [`OculoClient::subscribe_pantilt`]).
    pub fn pantilt(&self) -> Option<PantiltReading> {
        self.state.lock().pantilt
    }

    /// Waits until a pan-tilt reading newer than `after_tag` arrives.
    pub fn wait_pantilt(&self, after_tag: u64, timeout: Duration) -> Option<PantiltReading> {
        self.state
            .wait_until(timeout, |s| s.pantilt.is_some_and(|p| p.tag > after_tag))
            .pantilt
            .filter(|p| p.tag > after_tag)
    }

    /// Asks for the limits: (max_pan, max_tilt, min_pan, min_tilt, max_pan_speed,
    /// max_tilt_speed).
    pub fn pantilt_limits(&self, timeout: Duration) -> io::Result<[f64; 6]> {
        self.state.update(|s| s.limits = None);
        if !self.connection.send(&Message::PantiltLimitsQuery)? {
            return Err(down());
        }
        self.state
            .wait_until(timeout, |s| s.limits.is_some() || !s.connected)
            .limits
            .ok_or_else(|| timed_out("pan-tilt limits"))
    }

    /// The link is up now.
    pub fn connected(&self) -> bool {
        self.state.lock().connected
    }

    /// What the link went through: connections, drops, silences, messages dropped.
    pub fn link_stats(&self) -> LinkStats {
        self.connection.stats()
    }

    /// Says goodbye and closes (idempotent).
    pub fn close(&self) {
        self.connection.close(&[Message::OculoGoodbye]);
    }
}
