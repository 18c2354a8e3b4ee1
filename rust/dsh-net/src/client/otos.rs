//! The otos client: subscribes to the robot's streams, keeps the latest of each reading (sonar
//! disc by disc, as JDE's `us[i]`), and sends motor commands.
use std::collections::BTreeMap;
use std::io;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use dsh_proto::jde::{Message, Stream};

use super::connection::{Connection, Handler, Next, Watched};

/// One reading with its tag and the client's update count when it arrived.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading<T> {
    pub tag: u64,
    pub value: T,
    /// [`OtosState::updates`] just after this reading was stored.
    pub seq: u64,
}

/// The latest readings, in the protocol's units (mm, degrees, µs, volts).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OtosState {
    /// Latest range (mm) of each sonar disc heard from.
    pub sonar: BTreeMap<u32, Reading<f64>>,
    /// (x mm, y mm, theta degrees, time µs).
    pub encoders: Option<Reading<(f64, f64, f64, u64)>>,
    /// (segment, contact) pairs.
    pub bumpers: Option<Reading<Vec<(u32, bool)>>>,
    pub battery: Option<Reading<f64>>,
    /// Ranges in mm, rightmost first.
    pub laser: Option<Reading<Vec<i32>>>,
    /// Messages received so far (each stored reading counts one).
    pub updates: u64,
    /// False once the server has closed the connection.
    pub connected: bool,
}

struct OtosHandler(Arc<Watched<OtosState>>);

impl Handler for OtosHandler {
    fn message(&mut self, message: Message) -> Next {
        self.0.update(|s| {
            let seq = s.updates + 1;
            let stored = match message {
                Message::Sonars { tag, readings } => {
                    for (i, mm) in readings {
                        s.sonar.insert(
                            i,
                            Reading {
                                tag,
                                value: mm,
                                seq,
                            },
                        );
                    }
                    true
                }
                Message::Encoders {
                    tag,
                    x_mm,
                    y_mm,
                    theta_deg,
                    time_us,
                } => {
                    let value = (x_mm, y_mm, theta_deg, time_us);
                    s.encoders = Some(Reading { tag, value, seq });
                    true
                }
                Message::Bumpers { tag, contacts } => {
                    s.bumpers = Some(Reading {
                        tag,
                        value: contacts,
                        seq,
                    });
                    true
                }
                Message::Battery { tag, volts } => {
                    s.battery = Some(Reading {
                        tag,
                        value: volts,
                        seq,
                    });
                    true
                }
                Message::Laser { tag, ranges_mm } => {
                    s.laser = Some(Reading {
                        tag,
                        value: ranges_mm,
                        seq,
                    });
                    true
                }
                _ => false,
            };
            if stored {
                s.updates = seq;
            }
        });
        Next::Line
    }

    fn raw(&mut self, _bytes: Vec<u8>) {}

    fn closed(&mut self) {
        self.0.update(|s| s.connected = false);
    }
}

/// A connection to an otos server.
pub struct OtosClient {
    connection: Connection,
    state: Arc<Watched<OtosState>>,
}

impl OtosClient {
    /// Connects within `timeout` and sends `name`.
    pub fn connect(addr: SocketAddr, name: &str, timeout: Duration) -> io::Result<OtosClient> {
        let state = Watched::new(OtosState {
            connected: true,
            ..OtosState::default()
        });
        let handler = OtosHandler(Arc::clone(&state));
        let connection = Connection::open(addr, name, timeout, handler)?;
        Ok(OtosClient { connection, state })
    }

    pub fn subscribe(&self, stream: Stream) -> io::Result<()> {
        self.connection.send(&Message::Subscribe(stream))
    }

    pub fn unsubscribe(&self, stream: Stream) -> io::Result<()> {
        self.connection.send(&Message::Unsubscribe(stream))
    }

    /// Sends `22 v 0.0` and `23 w 0.0`: mm/s and deg/s, w counter-clockwise positive.
    pub fn drive(&self, v_mm_s: f64, w_deg_s: f64) -> io::Result<()> {
        self.connection
            .send(&Message::DriveSpeed { v_mm_s, acc: 0.0 })?;
        self.connection
            .send(&Message::SteerSpeed { w_deg_s, acc: 0.0 })
    }

    /// Bytes received from the server so far.
    pub fn bytes_received(&self) -> u64 {
        self.connection.bytes_received()
    }

    /// Sends `24`: release the motors.
    pub fn limp(&self) -> io::Result<()> {
        self.connection.send(&Message::Limp)
    }

    /// A copy of the latest readings.
    pub fn state(&self) -> OtosState {
        self.state.lock().clone()
    }

    /// Waits up to `timeout` until `done` holds for the state, then returns a copy of it.
    pub fn wait_for(&self, timeout: Duration, done: impl FnMut(&OtosState) -> bool) -> OtosState {
        self.state.wait_until(timeout, done).clone()
    }

    /// Stops the motors, says goodbye and closes (idempotent), as a JDE client does on exit.
    pub fn close(&self) {
        self.connection.close(&[
            Message::DriveSpeed {
                v_mm_s: 0.0,
                acc: 0.0,
            },
            Message::SteerSpeed {
                w_deg_s: 0.0,
                acc: 0.0,
            },
            Message::Goodbye,
        ]);
    }
}
