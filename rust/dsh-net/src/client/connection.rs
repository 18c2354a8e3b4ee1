//! A JDE connection: connect, send the 20-byte name, then one reader thread that cuts the
//! stream into lines (and raw image bodies when the handler asks for them) and hands each parsed
//! message to a handler. Sending is serialised by a mutex on the write half.
use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use dsh_base::{ignoring_poison, lock_ignoring_poison};
use dsh_proto::jde::{LineSplitter, Message, encode_name};

/// Largest image body a client accepts (4096 × 4096 × 3), so a hostile header cannot make it
/// allocate without bound.
pub(crate) const MAX_BODY: usize = 4096 * 4096 * 3;

/// What the reader should read after a message.
pub(crate) enum Next {
    Line,
    /// Exactly this many raw bytes, then [`Handler::raw`].
    Raw(usize),
}

/// What a client does with what its reader receives.
pub(crate) trait Handler: Send + 'static {
    fn message(&mut self, message: Message) -> Next;
    fn raw(&mut self, bytes: Vec<u8>);
    /// The connection ended.
    fn closed(&mut self);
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

/// A shared state with its change signal.
pub(crate) struct Watched<T> {
    state: Mutex<T>,
    changed: Condvar,
}

impl<T> Watched<T> {
    pub(crate) fn new(state: T) -> Arc<Self> {
        Arc::new(Self {
            state: Mutex::new(state),
            changed: Condvar::new(),
        })
    }

    pub(crate) fn lock(&self) -> MutexGuard<'_, T> {
        lock_ignoring_poison(&self.state)
    }

    /// Changes the state and wakes every waiter.
    pub(crate) fn update(&self, f: impl FnOnce(&mut T)) {
        f(&mut self.lock());
        self.changed.notify_all();
    }

    /// Waits until `done` holds or `timeout` passes; the guard either way.
    pub(crate) fn wait_until(
        &self,
        timeout: Duration,
        mut done: impl FnMut(&T) -> bool,
    ) -> MutexGuard<'_, T> {
        let deadline = Instant::now() + timeout;
        let mut guard = self.lock();
        while !done(&guard) {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            guard = ignoring_poison(self.changed.wait_timeout(guard, left)).0;
        }
        guard
    }
}

/// An open connection: its write half, its reader thread, and the bytes the reader received
/// (what a client costs on the wire, the measure of attention).
pub(crate) struct Connection {
    writer: Mutex<TcpStream>,
    reader: Mutex<Option<JoinHandle<()>>>,
    received: Arc<AtomicU64>,
}

impl Connection {
    /// Connects within `timeout`, sends `name`, and starts the reader with `handler`.
    pub(crate) fn open(
        addr: SocketAddr,
        name: &str,
        timeout: Duration,
        handler: impl Handler,
    ) -> io::Result<Connection> {
        let mut stream = TcpStream::connect_timeout(&addr, timeout)?;
        stream.set_nodelay(true)?;
        stream.write_all(&encode_name(name))?;
        let read_half = stream.try_clone()?;
        let received = Arc::new(AtomicU64::new(0));
        let counter = Arc::clone(&received);
        let reader = thread::Builder::new()
            .name(format!("dsh-net-{name}"))
            .spawn(move || read_loop(read_half, handler, &counter))?;
        Ok(Connection {
            writer: Mutex::new(stream),
            reader: Mutex::new(Some(reader)),
            received,
        })
    }

    /// Bytes received from the server so far.
    pub(crate) fn bytes_received(&self) -> u64 {
        self.received.load(Ordering::Relaxed)
    }

    pub(crate) fn send(&self, message: &Message) -> io::Result<()> {
        let mut w = lock_ignoring_poison(&self.writer);
        w.write_all(message.to_line().as_bytes())
    }

    /// Sends `goodbye` (best effort), closes the socket and joins the reader. Idempotent; a
    /// send after it fails.
    pub(crate) fn close(&self, goodbye: &[Message]) {
        {
            let mut w = lock_ignoring_poison(&self.writer);
            for m in goodbye {
                if w.write_all(m.to_line().as_bytes()).is_err() {
                    break;
                }
            }
            let _ = w.shutdown(Shutdown::Both);
        }
        let reader = lock_ignoring_poison(&self.reader).take();
        if let Some(reader) = reader {
            let _ = reader.join();
        }
    }
}

fn read_loop(mut stream: TcpStream, mut handler: impl Handler, received: &AtomicU64) {
    let mut splitter = LineSplitter::new();
    let mut buf = vec![0u8; 64 * 1024];
    let mut raw: Option<(usize, Vec<u8>)> = None;
    'read: loop {
        match stream.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => {
                received.fetch_add(n as u64, Ordering::Relaxed);
                splitter.push(&buf[..n]);
            }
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
                    Next::Raw(_) => break 'read,
                }
            }
        }
    }
    let _ = stream.shutdown(Shutdown::Both);
    handler.closed();
}

impl Drop for Connection {
    fn drop(&mut self) {
        self.close(&[]);
    }
}
