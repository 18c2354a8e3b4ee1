//! A JDE connection that rides out a broken link: connect, send the 20-byte name, then one
//! thread that reads the stream (lines, and raw image bodies when the handler asks for them)
//! and hands each parsed message to a handler; when the link dies (EOF, a read or write error,
//! or silence while a reply is owed) it tells the handler, reconnects with bounded backoff and
//! tells the handler again, which resubscribes what it needs. Sending is serialised by a mutex
//! on the write half; while the link is down nothing is sent and nothing is queued: a message
//! is dropped and counted.
use std::io::{self, ErrorKind, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use dsh_base::{ignoring_poison, lock_ignoring_poison};
use dsh_proto::jde::{LineSplitter, Message, encode_name};

use crate::keepalive::keep_alive;

/// Largest image body a client accepts (4096 × 4096 × 3), so a hostile header cannot make it
/// allocate without bound.
pub(crate) const MAX_BODY: usize = 4096 * 4096 * 3;

/// What the reader should read after a message.
pub(crate) enum Next {
    Line,
    /// Exactly this many raw bytes, then [`Handler::raw`].
    Raw(usize),
}

/// What a client does with what its link brings.
pub(crate) trait Handler: Send + 'static {
    fn message(&mut self, message: Message) -> Next;
    fn raw(&mut self, bytes: Vec<u8>);
    /// A reconnection opened: the link can send again; resubscribe. (The first connection is
    /// up when `Connection::open` returns, and its client sends on it directly.)
    fn up(&mut self, link: &Link);
    /// The connection ended; `for_good` when no reconnection follows.
    fn down(&mut self, for_good: bool);
    /// True while the server owes a message (a subscribed periodic stream, a request): silence
    /// then, past [`LinkOptions::silence`], means the link is dead.
    fn owed(&self) -> bool;
}

/// How a client's link behaves when it breaks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkOptions {
    /// Connect timeout of the first connection (a reconnection tries for at most 0.5 s of it,
    /// so that `close` never waits long).
    pub timeout: Duration,
    /// Reconnect when the link dies; otherwise the client is closed for good.
    pub reconnect: bool,
    /// Wait after the first failed reconnection; it doubles up to `max_backoff`.
    pub min_backoff: Duration,
    pub max_backoff: Duration,
    /// Silence while the server owes a message for this long ends the link (otos sends
    /// encoders at 10 Hz: 1 s is ten SIPs missed).
    pub silence: Duration,
    /// A write that cannot proceed for this long ends the link (a server that stopped reading).
    pub write_timeout: Duration,
}

impl LinkOptions {
    pub fn new(timeout: Duration) -> LinkOptions {
        LinkOptions {
            timeout,
            reconnect: true,
            min_backoff: Duration::from_millis(20),
            max_backoff: Duration::from_millis(200),
            silence: Duration::from_secs(1),
            write_timeout: Duration::from_millis(500),
        }
    }

    /// One connection, no reconnection: the client is closed when it ends.
    pub fn once(timeout: Duration) -> LinkOptions {
        LinkOptions {
            reconnect: false,
            ..LinkOptions::new(timeout)
        }
    }
}

/// What a link went through, counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// The link is up now.
    pub connected: bool,
    /// Connections made, the first included.
    pub connections: u64,
    /// Connections that ended other than by `close` (EOF, error, silence).
    pub drops: u64,
    /// Of those, ended because the server was silent while it owed a message.
    pub silences: u64,
    /// Reconnection attempts that failed.
    pub failed_attempts: u64,
    /// Messages not sent because the link was down (never queued).
    pub dropped_messages: u64,
}

impl LinkStats {
    /// The counters with their names (`connected` apart), for bindings and logs.
    pub fn named(&self) -> Vec<(&'static str, u64)> {
        vec![
            ("connections", self.connections),
            ("drops", self.drops),
            ("silences", self.silences),
            ("failed_attempts", self.failed_attempts),
            ("dropped_messages", self.dropped_messages),
        ]
    }
}

/// `HOST:PORT`, or `scheme://HOST:PORT` with the scheme ignored, resolved to one address.
pub fn parse_address(spec: &str) -> io::Result<SocketAddr> {
    let rest = spec.split_once("://").map_or(spec, |(_, r)| r);
    let rest = rest.trim_end_matches('/');
    rest.to_socket_addrs()?.next().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("no address for {spec:?}"),
        )
    })
}

#[derive(Default)]
struct Counters {
    connections: AtomicU64,
    drops: AtomicU64,
    silences: AtomicU64,
    failed_attempts: AtomicU64,
    dropped_messages: AtomicU64,
}

fn bump(c: &AtomicU64) {
    c.fetch_add(1, Ordering::Relaxed);
}

/// The sending side of a link, shared by the client and its link thread.
pub(crate) struct Link {
    /// The write half while the link is up.
    writer: Mutex<Option<TcpStream>>,
    closing: AtomicBool,
    /// Wakes the link thread out of its backoff when the client closes.
    wake: (Mutex<()>, Condvar),
    received: AtomicU64,
    counters: Counters,
}

impl Link {
    /// Sends `message`: Ok(true) if written, Ok(false) if dropped because the link is down
    /// (counted). A write error ends the link (the reader sees it at once). An error only once
    /// the client was closed.
    pub(crate) fn send(&self, message: &Message) -> io::Result<bool> {
        if self.closing.load(Ordering::Acquire) {
            return Err(io::Error::new(
                ErrorKind::NotConnected,
                "the client is closed",
            ));
        }
        let mut w = lock_ignoring_poison(&self.writer);
        let Some(stream) = w.as_mut() else {
            bump(&self.counters.dropped_messages);
            return Ok(false);
        };
        if stream.write_all(message.to_line().as_bytes()).is_err() {
            // Its reader sees the shutdown and reconnects; the message is not kept.
            let _ = stream.shutdown(Shutdown::Both);
            *w = None;
            bump(&self.counters.dropped_messages);
            return Ok(false);
        }
        Ok(true)
    }

    pub(crate) fn is_up(&self) -> bool {
        lock_ignoring_poison(&self.writer).is_some()
    }

    fn install(&self, stream: Option<TcpStream>) {
        let old = std::mem::replace(&mut *lock_ignoring_poison(&self.writer), stream);
        if let Some(old) = old {
            let _ = old.shutdown(Shutdown::Both);
        }
    }

    fn closing(&self) -> bool {
        self.closing.load(Ordering::Acquire)
    }

    /// Sleeps `d`, or less if the client closes meanwhile.
    fn pause(&self, d: Duration) {
        let guard = lock_ignoring_poison(&self.wake.0);
        if !self.closing() {
            let _ = ignoring_poison(self.wake.1.wait_timeout(guard, d));
        }
    }
}

/// An open connection: its link and the thread that reads and reconnects it.
pub(crate) struct Connection {
    link: Arc<Link>,
    thread: Mutex<Option<JoinHandle<()>>>,
}

/// Connects within `timeout`, sends the name, and configures the socket.
fn dial(
    addr: SocketAddr,
    name: &str,
    timeout: Duration,
    options: &LinkOptions,
) -> io::Result<TcpStream> {
    let mut stream = TcpStream::connect_timeout(&addr, timeout)?;
    stream.set_nodelay(true)?;
    stream.set_write_timeout(Some(options.write_timeout))?;
    // A server that vanished without a FIN while nothing is owed: the kernel finds out.
    keep_alive(&stream, Duration::from_secs(2));
    stream.write_all(&encode_name(name))?;
    Ok(stream)
}

impl Connection {
    /// Connects (the first connection must succeed within `options.timeout`), sends `name`,
    /// and starts the link thread with `handler`.
    pub(crate) fn open(
        addr: SocketAddr,
        name: &str,
        options: LinkOptions,
        handler: impl Handler,
    ) -> io::Result<Connection> {
        let stream = dial(addr, name, options.timeout, &options)?;
        let link = Arc::new(Link {
            writer: Mutex::new(None),
            closing: AtomicBool::new(false),
            wake: (Mutex::new(()), Condvar::new()),
            received: AtomicU64::new(0),
            counters: Counters::default(),
        });
        // Installed before the link thread starts: a send right after `open` goes out.
        link.install(Some(stream.try_clone()?));
        let thread_link = Arc::clone(&link);
        let name = name.to_owned();
        let thread = thread::Builder::new()
            .name(format!("dsh-net-{name}"))
            .spawn(move || run_link(stream, addr, &name, options, handler, &thread_link))?;
        Ok(Connection {
            link,
            thread: Mutex::new(Some(thread)),
        })
    }

    pub(crate) fn link(&self) -> &Link {
        &self.link
    }

    /// Bytes received from the server so far, over every connection.
    pub(crate) fn bytes_received(&self) -> u64 {
        self.link.received.load(Ordering::Relaxed)
    }

    pub(crate) fn send(&self, message: &Message) -> io::Result<bool> {
        self.link.send(message)
    }

    pub(crate) fn stats(&self) -> LinkStats {
        let c = &self.link.counters;
        let get = |a: &AtomicU64| a.load(Ordering::Relaxed);
        LinkStats {
            connected: self.link.is_up(),
            connections: get(&c.connections),
            drops: get(&c.drops),
            silences: get(&c.silences),
            failed_attempts: get(&c.failed_attempts),
            dropped_messages: get(&c.dropped_messages),
        }
    }

    /// Sends `goodbye` (best effort), closes the socket, stops reconnecting and joins the link
    /// thread. Idempotent; a send after it fails.
    pub(crate) fn close(&self, goodbye: &[Message]) {
        {
            let mut w = lock_ignoring_poison(&self.link.writer);
            if let Some(stream) = w.as_mut() {
                for m in goodbye {
                    if stream.write_all(m.to_line().as_bytes()).is_err() {
                        break;
                    }
                }
            }
            // Under the writer lock: a send after this sees `closing`.
            self.link.closing.store(true, Ordering::Release);
            if let Some(stream) = w.take() {
                let _ = stream.shutdown(Shutdown::Both);
            }
        }
        {
            let _guard = lock_ignoring_poison(&self.link.wake.0);
            self.link.wake.1.notify_all();
        }
        let thread = lock_ignoring_poison(&self.thread).take();
        if let Some(thread) = thread {
            let _ = thread.join();
        }
    }
}

impl Drop for Connection {
    fn drop(&mut self) {
        self.close(&[]);
    }
}

/// The link thread: read the connection until it dies, then reconnect, until closed.
fn run_link(
    mut stream: TcpStream,
    addr: SocketAddr,
    name: &str,
    options: LinkOptions,
    mut handler: impl Handler,
    link: &Link,
) {
    let attempt_timeout = options.timeout.min(Duration::from_millis(500));
    bump(&link.counters.connections);
    loop {
        let silent = read_connection(&mut stream, &mut handler, link, &options);
        link.install(None);
        let _ = stream.shutdown(Shutdown::Both);
        if link.closing() || !options.reconnect {
            handler.down(true);
            return;
        }
        bump(&link.counters.drops);
        if silent {
            bump(&link.counters.silences);
        }
        handler.down(false);
        // Reconnect at once, then back off: min_backoff doubling up to max_backoff.
        let mut backoff = options.min_backoff;
        stream = loop {
            if link.closing() {
                handler.down(true);
                return;
            }
            match dial(addr, name, attempt_timeout, &options).and_then(|s| Ok((s.try_clone()?, s)))
            {
                Ok((writer, s)) => {
                    if link.closing() {
                        let _ = s.shutdown(Shutdown::Both);
                        handler.down(true);
                        return;
                    }
                    link.install(Some(writer));
                    bump(&link.counters.connections);
                    handler.up(link);
                    break s;
                }
                Err(_) => {
                    bump(&link.counters.failed_attempts);
                    link.pause(backoff);
                    backoff = (backoff * 2).min(options.max_backoff);
                }
            }
        };
    }
}

/// Reads one connection until it ends; true if it ended because the server went silent while
/// it owed a message.
fn read_connection(
    stream: &mut TcpStream,
    handler: &mut impl Handler,
    link: &Link,
    options: &LinkOptions,
) -> bool {
    // Wake this often to look at the silence, never busy: a few times per silence limit.
    let tick = (options.silence / 4).clamp(Duration::from_millis(20), Duration::from_millis(250));
    if stream.set_read_timeout(Some(tick)).is_err() {
        return false;
    }
    let mut splitter = LineSplitter::new();
    let mut buf = vec![0u8; 64 * 1024];
    let mut raw: Option<(usize, Vec<u8>)> = None;
    let mut heard = Instant::now();
    // Since when the server has owed a message (None while it owes none).
    let mut owed_since: Option<Instant> = None;
    'read: loop {
        if link.closing() {
            return false;
        }
        match stream.read(&mut buf) {
            Ok(0) => return false,
            Ok(n) => {
                link.received.fetch_add(n as u64, Ordering::Relaxed);
                splitter.push(&buf[..n]);
                heard = Instant::now();
            }
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                let now = Instant::now();
                owed_since = if handler.owed() || raw.is_some() {
                    Some(owed_since.unwrap_or(now))
                } else {
                    None
                };
                let quiet_since = owed_since.map(|o| o.max(heard));
                if quiet_since.is_some_and(|q| now.duration_since(q) >= options.silence) {
                    return true;
                }
                continue;
            }
            Err(e) if e.kind() == ErrorKind::Interrupted => continue,
            Err(_) => return false,
        }
        loop {
            if let Some((want, body)) = raw.as_mut() {
                let more = splitter.take_raw(*want - body.len());
                body.extend_from_slice(&more);
                if body.len() < *want {
                    continue 'read;
                }
                if let Some((_, body)) = raw.take() {
                    handler.raw(body);
                }
            }
            let Some(line) = splitter.next_line() else {
                continue 'read;
            };
            // Bad lines from a server are skipped, as JDE clients do.
            if let Ok(Some(message)) = Message::parse(&line) {
                match handler.message(message) {
                    Next::Line => {}
                    Next::Raw(n) if n <= MAX_BODY => raw = Some((n, Vec::with_capacity(n))),
                    // A header no client could take: a broken server, end this connection.
                    Next::Raw(_) => return false,
                }
            }
        }
    }
}
