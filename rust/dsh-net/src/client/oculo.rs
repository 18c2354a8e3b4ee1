//! The oculo client: asks for one frame at a time (the protocol's flow control), reads its
//! header and raw bytes, and drives and follows the pan-tilt unit.
use std::io;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use dsh_base::lock_ignoring_poison;
use dsh_proto::jde::{ImageHeader, ImageKind, Message, Stream};

use super::connection::{Connection, Handler, Next, Watched};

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
}

struct OculoHandler(Arc<Watched<OculoState>>);

impl Handler for OculoHandler {
    fn message(&mut self, message: Message) -> Next {
        match message {
            Message::ImageHeader(header) => match header.body_len() {
                Some(n) => {
                    self.0.lock().pending = Some(header);
                    Next::Raw(n)
                }
                None => Next::Raw(usize::MAX),
            },
            Message::PantiltEncoders {
                tag,
                pan_deg,
                tilt_deg,
            } => {
                self.0.update(|s| {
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
                self.0.update(|s| s.limits = Some(limits));
                Next::Line
            }
            _ => Next::Line,
        }
    }

    fn raw(&mut self, data: Vec<u8>) {
        self.0.update(|s| {
            if let Some(header) = s.pending.take() {
                s.frame = Some(Frame { header, data });
                s.frames += 1;
            }
        });
    }

    fn closed(&mut self) {
        self.0.update(|s| s.connected = false);
    }
}

/// A connection to an oculo server.
pub struct OculoClient {
    connection: Connection,
    state: Arc<Watched<OculoState>>,
    /// One image request in flight at a time.
    request: Mutex<()>,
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

impl OculoClient {
    pub fn connect(addr: SocketAddr, name: &str, timeout: Duration) -> io::Result<OculoClient> {
        let state = Watched::new(OculoState {
            connected: true,
            ..OculoState::default()
        });
        let handler = OculoHandler(Arc::clone(&state));
        let connection = Connection::open(addr, name, timeout, handler)?;
        Ok(OculoClient {
            connection,
            state,
            request: Mutex::new(()),
        })
    }

    /// Asks for one frame of `device` and waits for all of it.
    pub fn image(&self, kind: ImageKind, device: u32, timeout: Duration) -> io::Result<Frame> {
        let _one = lock_ignoring_poison(&self.request);
        let before = self.state.lock().frames;
        self.connection
            .send(&Message::ImageQuery { kind, device })?;
        let mut s = self
            .state
            .wait_until(timeout, |s| s.frames > before || !s.connected);
        let fresh = s.frames > before;
        match s.frame.take() {
            Some(frame) if fresh => Ok(frame),
            _ if !s.connected => Err(gone()),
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
        self.connection.send(&Message::PantiltPosition {
            pan_deg,
            tilt_deg,
            speeds,
        })
    }

    pub fn subscribe_pantilt(&self) -> io::Result<()> {
        self.connection
            .send(&Message::Subscribe(Stream::PantiltEncoders))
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
        self.connection.send(&Message::PantiltLimitsQuery)?;
        self.state
            .wait_until(timeout, |s| s.limits.is_some() || !s.connected)
            .limits
            .ok_or_else(|| timed_out("pan-tilt limits"))
    }

    /// True until the server closes the connection.
    pub fn connected(&self) -> bool {
        self.state.lock().connected
    }

    /// Says goodbye and closes (idempotent).
    pub fn close(&self) {
        self.connection.close(&[Message::OculoGoodbye]);
    }
}
