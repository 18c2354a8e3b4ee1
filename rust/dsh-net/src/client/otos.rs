//! The otos client: subscribes to the robot's streams (directly, or by attention: while someone
//! attends to them), keeps the latest of each reading (sonar disc by disc, as JDE's `us[i]`)
//! and the last few encoder readings, and sends motor commands.
//!
//! The link rides out a cut (`super::connection`): while it is down the state says
//! `connected: false`, readings age (nothing is republished as new), motor commands are
//! dropped and counted, never queued, and the command kept for resending becomes a stop (the
//! server's watchdog stopped the robot; after a reconnection the robot stays stopped until the
//! next command). Back up, the client subscribes again to exactly what attention asks for, and
//! tags and odometry go on where they were (`super::continuity`).
use std::collections::{BTreeMap, HashSet, VecDeque};
use std::io;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use dsh_base::{lock_ignoring_poison, normalize_angle};
use dsh_proto::jde::{Message, Stream};

use super::connection::{Connection, Handler, Link, LinkOptions, LinkStats, Next};
use super::continuity::{Continuity, TagStream};
use super::watched::Watched;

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

/// otos's laser: the rightmost reading first, 1 degree apart (JDE's `phi = -90 + i`).
pub const OTOS_LASER_START: f64 = -std::f64::consts::FRAC_PI_2;
pub const OTOS_LASER_STEP: f64 = std::f64::consts::PI / 180.0;

/// otos's encoders (mm, degrees, in the robot's start frame) in metres and radians, the
/// heading wrapped into (-pi, pi]: the odometry a reader then places in its own frame.
pub fn otos_odometry((x_mm, y_mm, theta_deg, _): Encoders) -> (f64, f64, f64) {
    (
        x_mm / 1000.0,
        y_mm / 1000.0,
        normalize_angle(theta_deg.to_radians()),
    )
}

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
    /// The link is up now (false during a cut, until the client has reconnected).
    pub connected: bool,
    /// The client is closed for good (`close`, or the link ended with reconnection off).
    pub closed: bool,
    /// When the last reading arrived.
    pub last_reading: Option<Instant>,
}

struct OtosHandler {
    shared: Arc<Shared>,
    continuity: Continuity,
}

impl Handler for OtosHandler {
    fn message(&mut self, message: Message) -> Next {
        let now = Instant::now();
        let c = &mut self.continuity;
        self.shared.state.update(|s| {
            let seq = s.updates + 1;
            let stored = match message {
                Message::Sonars { tag, readings } => {
                    let tag = c.tag(TagStream::Sonar, tag);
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
                        tag: c.tag(TagStream::Encoders, tag),
                        value: c.encoders((x_mm, y_mm, theta_deg, time_us), now),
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
                        tag: c.tag(TagStream::Bumpers, tag),
                        value: contacts,
                        seq,
                    });
                    true
                }
                Message::Battery { tag, volts } => {
                    s.battery = Some(Reading {
                        tag: c.tag(TagStream::Battery, tag),
                        value: volts,
                        seq,
                    });
                    true
                }
                Message::Laser { tag, ranges_mm } => {
                    s.laser = Some(Reading {
                        tag: c.tag(TagStream::Laser, tag),
                        value: ranges_mm,
                        seq,
                    });
                    true
                }
                _ => false,
            };
            if stored {
                s.updates = seq;
                s.last_reading = Some(now);
            }
        });
        self.shared
            .reanchored
            .store(self.continuity.reanchored, Ordering::Relaxed);
        Next::Line
    }

    fn raw(&mut self, _bytes: Vec<u8>) {}

    fn up(&mut self, link: &Link) {
        let mut a = lock_ignoring_poison(&self.shared.attention);
        // A new connection is subscribed to nothing: ask again for what attention wants.
        a.subscribed.clear();
        let _ = a.resubscribe(link); // an error only once the client is closed
        drop(a);
        self.shared.state.update(|s| s.connected = true);
    }

    fn down(&mut self, for_good: bool) {
        lock_ignoring_poison(&self.shared.attention)
            .subscribed
            .clear();
        {
            // The watchdog stops the robot; no command survives the cut to be resent later.
            let mut c = lock_ignoring_poison(&self.shared.command);
            if (c.0, c.1) != (0.0, 0.0) {
                *c = (0.0, 0.0, Instant::now());
            }
        }
        self.shared.state.update(|s| {
            s.connected = false;
            s.closed |= for_good;
        });
    }

    fn owed(&self) -> bool {
        // Encoders, bumpers and battery come with every SIP (10 Hz); sonar and laser need not.
        let a = lock_ignoring_poison(&self.shared.attention);
        [Stream::Encoders, Stream::Bumpers, Stream::Battery]
            .iter()
            .any(|s| a.subscribed.contains(s))
    }
}

/// Who attends to which streams, and what the server has been asked to send.
#[derive(Default)]
struct Attention {
    by: BTreeMap<String, HashSet<Stream>>,
    subscribed: HashSet<Stream>,
}

/// Who [`OtosClient::subscribe`] attends for.
const DIRECT: &str = "(subscribe)";

impl Attention {
    /// Subscribes and unsubscribes what changed; what could not be sent (the link is down) is
    /// left for the next connection's resubscription.
    fn resubscribe(&mut self, link: &Link) -> io::Result<()> {
        let wanted: HashSet<Stream> = self.by.values().flatten().copied().collect();
        let more: Vec<Stream> = wanted.difference(&self.subscribed).copied().collect();
        let fewer: Vec<Stream> = self.subscribed.difference(&wanted).copied().collect();
        for s in more {
            if link.send(&Message::Subscribe(s))? {
                self.subscribed.insert(s);
            }
        }
        for s in fewer {
            if link.send(&Message::Unsubscribe(s))? {
                self.subscribed.remove(&s);
            }
        }
        Ok(())
    }
}

/// What the client and its link thread share.
struct Shared {
    state: Watched<OtosState>,
    /// Held while the (un)subscriptions it decides are sent, so that two threads attending at
    /// once cannot send them out of order.
    attention: Mutex<Attention>,
    /// The last motor command (mm/s, deg/s) and when it last changed: whoever drives (a
    /// Python schema, a Rust one), the one command resent and estimated from.
    command: Mutex<(f64, f64, Instant)>,
    dropped_commands: AtomicU64,
    reanchored: AtomicU64,
}

/// A connection to an otos server.
pub struct OtosClient {
    connection: Connection,
    shared: Arc<Shared>,
}

impl OtosClient {
    /// Connects within `timeout` and sends `name`; the link reconnects when it breaks.
    pub fn connect(addr: SocketAddr, name: &str, timeout: Duration) -> io::Result<OtosClient> {
        Self::connect_with(addr, name, LinkOptions::new(timeout))
    }

    /// Connects with the link behaving as `options` say.
    pub fn connect_with(
        addr: SocketAddr,
        name: &str,
        options: LinkOptions,
    ) -> io::Result<OtosClient> {
        let shared = Arc::new(Shared {
            // Up from the start: `open` returns only once connected.
            state: Watched::new(OtosState {
                connected: true,
                ..OtosState::default()
            }),
            attention: Mutex::default(),
            command: Mutex::new((0.0, 0.0, Instant::now())),
            dropped_commands: AtomicU64::new(0),
            reanchored: AtomicU64::new(0),
        });
        let handler = OtosHandler {
            shared: Arc::clone(&shared),
            continuity: Continuity::default(),
        };
        let connection = Connection::open(addr, name, options, handler)?;
        Ok(OtosClient { connection, shared })
    }

    /// Has the server send `stream` (kept across reconnections, as attention is).
    pub fn subscribe(&self, stream: Stream) -> io::Result<()> {
        let mut a = lock_ignoring_poison(&self.shared.attention);
        a.by.entry(DIRECT.to_owned()).or_default().insert(stream);
        a.resubscribe(self.connection.link())
    }

    pub fn unsubscribe(&self, stream: Stream) -> io::Result<()> {
        let mut a = lock_ignoring_poison(&self.shared.attention);
        if let Some(direct) = a.by.get_mut(DIRECT) {
            direct.remove(&stream);
        }
        a.resubscribe(self.connection.link())
    }

    /// Attention (the paper's 3.3) on the wire: `who` reads `streams` from now on (instead of
    /// what it attended to before). The server sends a stream while anyone attends to it;
    /// what changes is subscribed or unsubscribed here, once, and everything again after a
    /// reconnection. An error only once the client is closed.
    pub fn attend(&self, who: &str, streams: &[Stream]) -> io::Result<()> {
        let mut a = lock_ignoring_poison(&self.shared.attention);
        a.by.insert(who.to_owned(), streams.iter().copied().collect());
        a.resubscribe(self.connection.link())
    }

    /// `who` reads nothing any more.
    pub fn ignore(&self, who: &str) -> io::Result<()> {
        let mut a = lock_ignoring_poison(&self.shared.attention);
        if a.by.remove(who).is_none() {
            return Ok(());
        }
        a.resubscribe(self.connection.link())
    }

    /// The streams attention has the server send now (none while the link is down).
    pub fn subscribed(&self) -> Vec<Stream> {
        lock_ignoring_poison(&self.shared.attention)
            .subscribed
            .iter()
            .copied()
            .collect()
    }

    /// Sends `22 v 0.0` and `23 w 0.0`: mm/s and deg/s, w counter-clockwise positive; the
    /// command is kept ([`Self::command`], [`Self::resend`]). While the link is down it is
    /// dropped and counted ([`Self::dropped_commands`]), not kept: Ok all the same, an error
    /// only once the client is closed.
    pub fn drive(&self, v_mm_s: f64, w_deg_s: f64) -> io::Result<()> {
        let mut c = lock_ignoring_poison(&self.shared.command);
        if self.send_drive(v_mm_s, w_deg_s)? {
            if (c.0, c.1) != (v_mm_s, w_deg_s) {
                *c = (v_mm_s, w_deg_s, Instant::now());
            }
        } else {
            self.shared.dropped_commands.fetch_add(1, Ordering::Relaxed);
        }
        Ok(())
    }

    /// True if both lines were written.
    fn send_drive(&self, v_mm_s: f64, w_deg_s: f64) -> io::Result<bool> {
        let link = self.connection.link();
        Ok(link.send(&Message::DriveSpeed { v_mm_s, acc: 0.0 })?
            && link.send(&Message::SteerSpeed { w_deg_s, acc: 0.0 })?)
    }

    /// Sends the last command again: otos stops a commander that goes silent, and JDE's
    /// motors schema resends every 100 ms. Nothing while the link is down.
    pub fn resend(&self) -> io::Result<()> {
        let c = lock_ignoring_poison(&self.shared.command);
        self.send_drive(c.0, c.1).map(drop)
    }

    /// The last command (mm/s, deg/s) and how long ago it last changed.
    pub fn command(&self) -> (f64, f64, Duration) {
        let (v, w, since) = *lock_ignoring_poison(&self.shared.command);
        (v, w, since.elapsed())
    }

    /// Motor commands dropped because the link was down.
    pub fn dropped_commands(&self) -> u64 {
        self.shared.dropped_commands.load(Ordering::Relaxed)
    }

    /// Times the server's odometry restarted (a restarted server) and was re-anchored at the
    /// last pose ([`super::continuity`]).
    pub fn reanchored(&self) -> u64 {
        self.shared.reanchored.load(Ordering::Relaxed)
    }

    /// The link is up now.
    pub fn connected(&self) -> bool {
        self.shared.state.lock().connected
    }

    /// How long ago the last reading arrived (None before the first).
    pub fn since_last_reading(&self) -> Option<Duration> {
        self.shared.state.lock().last_reading.map(|t| t.elapsed())
    }

    /// What the link went through: connections, drops, silences, messages dropped.
    pub fn link_stats(&self) -> LinkStats {
        self.connection.stats()
    }

    /// Bytes received from the server so far.
    pub fn bytes_received(&self) -> u64 {
        self.connection.bytes_received()
    }

    /// Sends `24`: release the motors.
    pub fn limp(&self) -> io::Result<()> {
        self.connection.send(&Message::Limp).map(drop)
    }

    /// A copy of the latest readings.
    pub fn state(&self) -> OtosState {
        self.shared.state.lock().clone()
    }

    /// `f` of the latest readings, read in place (the reader waits meanwhile: keep it short).
    pub fn with_state<T>(&self, f: impl FnOnce(&OtosState) -> T) -> T {
        f(&self.shared.state.lock())
    }

    /// Waits up to `timeout` until `done` holds for the state, then returns a copy of it.
    pub fn wait_for(&self, timeout: Duration, done: impl FnMut(&OtosState) -> bool) -> OtosState {
        self.shared.state.wait_until(timeout, done).clone()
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
