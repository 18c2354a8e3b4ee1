//! The otos client: subscribes to the robot's streams (directly, or by attention: while someone
//! attends to them), keeps the latest of each reading (sonar disc by disc, as JDE's `us[i]`)
//! and the last few encoder readings, and sends motor commands.
use std::collections::{BTreeMap, HashSet, VecDeque};
use std::io;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use dsh_base::lock_ignoring_poison;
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

/// An encoder reading: (x mm, y mm, theta degrees, time µs since the robot link opened).
pub type Encoders = (f64, f64, f64, u64);

/// Encoder readings kept in [`OtosState::recent_encoders`]: 5 s of SIPs.
pub const RECENT_ENCODERS: usize = 50;

/// The latest readings, in the protocol's units (mm, degrees, µs, volts).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OtosState {
    /// Latest range (mm) of each sonar disc heard from.
    pub sonar: BTreeMap<u32, Reading<f64>>,
    pub encoders: Option<Reading<Encoders>>,
    /// The last [`RECENT_ENCODERS`] encoder readings, oldest first. Sonar and laser lines carry
    /// no time; otos sends a SIP's sonar just before its encoders and a scan just after, so
    /// the `seq` of a reading finds the odometry it was taken at here.
    pub recent_encoders: VecDeque<Reading<Encoders>>,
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
                    let reading = Reading {
                        tag,
                        value: (x_mm, y_mm, theta_deg, time_us),
                        seq,
                    };
                    if s.recent_encoders.len() == RECENT_ENCODERS {
                        s.recent_encoders.pop_front();
                    }
                    s.recent_encoders.push_back(reading.clone());
                    s.encoders = Some(reading);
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

/// Who attends to which streams, and what the server has been asked to send.
#[derive(Default)]
struct Attention {
    by: BTreeMap<String, HashSet<Stream>>,
    subscribed: HashSet<Stream>,
}

/// A connection to an otos server.
pub struct OtosClient {
    connection: Connection,
    state: Arc<Watched<OtosState>>,
    /// Held while the (un)subscriptions it decides are sent, so that two threads attending at
    /// once cannot send them out of order.
    attention: Mutex<Attention>,
    /// The last motor command (mm/s, deg/s) and when it last changed: whoever drives (a
    /// Python schema, a Rust one), the one command resent and estimated from.
    command: Mutex<(f64, f64, Instant)>,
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
        Ok(OtosClient {
            connection,
            state,
            attention: Mutex::default(),
            command: Mutex::new((0.0, 0.0, Instant::now())),
        })
    }

    pub fn subscribe(&self, stream: Stream) -> io::Result<()> {
        self.connection.send(&Message::Subscribe(stream))
    }

    pub fn unsubscribe(&self, stream: Stream) -> io::Result<()> {
        self.connection.send(&Message::Unsubscribe(stream))
    }

    /// Attention (the paper's 3.3) on the wire: `who` reads `streams` from now on (instead of
    /// what it attended to before). The server sends a stream while anyone attends to it;
    /// what changes is subscribed or unsubscribed here, once. ([`Self::subscribe`] and
    /// [`Self::unsubscribe`] go around it: use one or the other.)
    pub fn attend(&self, who: &str, streams: &[Stream]) -> io::Result<()> {
        let mut a = lock_ignoring_poison(&self.attention);
        a.by.insert(who.to_owned(), streams.iter().copied().collect());
        self.resubscribe(&mut a)
    }

    /// `who` reads nothing any more.
    pub fn ignore(&self, who: &str) -> io::Result<()> {
        let mut a = lock_ignoring_poison(&self.attention);
        if a.by.remove(who).is_none() {
            return Ok(());
        }
        self.resubscribe(&mut a)
    }

    /// The streams attention has the server send now.
    pub fn subscribed(&self) -> Vec<Stream> {
        lock_ignoring_poison(&self.attention)
            .subscribed
            .iter()
            .copied()
            .collect()
    }

    fn resubscribe(&self, a: &mut Attention) -> io::Result<()> {
        let wanted: HashSet<Stream> = a.by.values().flatten().copied().collect();
        let more: Vec<Stream> = wanted.difference(&a.subscribed).copied().collect();
        let fewer: Vec<Stream> = a.subscribed.difference(&wanted).copied().collect();
        for s in more {
            self.subscribe(s)?;
            a.subscribed.insert(s);
        }
        for s in fewer {
            self.unsubscribe(s)?;
            a.subscribed.remove(&s);
        }
        Ok(())
    }

    /// Sends `22 v 0.0` and `23 w 0.0`: mm/s and deg/s, w counter-clockwise positive; the
    /// command is kept ([`Self::command`], [`Self::resend`]).
    pub fn drive(&self, v_mm_s: f64, w_deg_s: f64) -> io::Result<()> {
        {
            let mut c = lock_ignoring_poison(&self.command);
            if (c.0, c.1) != (v_mm_s, w_deg_s) {
                *c = (v_mm_s, w_deg_s, Instant::now());
            }
        }
        self.send_drive(v_mm_s, w_deg_s)
    }

    fn send_drive(&self, v_mm_s: f64, w_deg_s: f64) -> io::Result<()> {
        self.connection
            .send(&Message::DriveSpeed { v_mm_s, acc: 0.0 })?;
        self.connection
            .send(&Message::SteerSpeed { w_deg_s, acc: 0.0 })
    }

    /// Sends the last command again: otos stops a commander that goes silent, and JDE's
    /// motors schema resends every 100 ms.
    pub fn resend(&self) -> io::Result<()> {
        let (v, w, _) = *lock_ignoring_poison(&self.command);
        self.send_drive(v, w)
    }

    /// The last command (mm/s, deg/s) and how long ago it last changed.
    pub fn command(&self) -> (f64, f64, Duration) {
        let (v, w, since) = *lock_ignoring_poison(&self.command);
        (v, w, since.elapsed())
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

    /// `f` of the latest readings, read in place (the reader waits meanwhile: keep it short).
    pub fn with_state<T>(&self, f: impl FnOnce(&OtosState) -> T) -> T {
        f(&self.state.lock())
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
