//! A fault-injecting TCP proxy for tests and `dsh bench link`, on 127.0.0.1 only: it forwards
//! every connection to an upstream server, and on request
//!
//! - **cuts** the link for a while: every connection is closed at once and the listening socket
//!   too, so new connections are refused until the cut ends and it listens again (on the same
//!   port);
//! - **blackholes** one direction, or both (bytes read and thrown away: a link gone silent
//!   without a FIN), or **delays** it (each chunk forwarded that long after it arrived).
//!
//! Two forwarding threads per connection, blocked in reads (a 50 ms timeout, to see a cut or a
//! stop); the accept thread blocks in `accept` and is woken by a connection of the proxy's own.
//! Everything ends with [`FaultProxy::stop`] (or drop).
use std::io::{self, ErrorKind, Read, Write};
use std::net::{Ipv4Addr, Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use dsh_base::{ignoring_poison, lock_ignoring_poison};

/// One way through the proxy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// From the client to the upstream server.
    ToServer,
    /// From the upstream server to the client.
    ToClient,
}

/// What happens to the bytes of one direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Fault {
    #[default]
    Pass,
    /// Read and thrown away (the peer hears nothing; no FIN).
    Drop,
    /// Forwarded this long after they arrived.
    Delay(Duration),
}

/// What the proxy did, counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ProxyStats {
    /// Connections forwarded to the upstream.
    pub connections: u64,
    /// Connections the upstream refused (closed at once).
    pub upstream_failures: u64,
    pub cuts: u64,
    /// Connections closed by cuts.
    pub cut_connections: u64,
    pub bytes_to_server: u64,
    pub bytes_to_client: u64,
    pub bytes_dropped: u64,
}

impl ProxyStats {
    /// Every counter with its name, for bindings and logs.
    pub fn named(&self) -> Vec<(&'static str, u64)> {
        vec![
            ("connections", self.connections),
            ("upstream_failures", self.upstream_failures),
            ("cuts", self.cuts),
            ("cut_connections", self.cut_connections),
            ("bytes_to_server", self.bytes_to_server),
            ("bytes_to_client", self.bytes_to_client),
            ("bytes_dropped", self.bytes_dropped),
        ]
    }
}

#[derive(Default)]
struct Counters {
    connections: AtomicU64,
    upstream_failures: AtomicU64,
    cuts: AtomicU64,
    cut_connections: AtomicU64,
    bytes_to_server: AtomicU64,
    bytes_to_client: AtomicU64,
    bytes_dropped: AtomicU64,
}

struct Control {
    /// The end of the current cut.
    cut_until: Option<Instant>,
    faults: [Fault; 2],
    /// Both sockets of each live connection, to close them on a cut.
    live: Vec<(u64, TcpStream, TcpStream)>,
    next_id: u64,
}

struct Shared {
    upstream: SocketAddr,
    address: SocketAddr,
    control: Mutex<Control>,
    changed: Condvar,
    stop: AtomicBool,
    counters: Counters,
}

/// A running proxy. Dropping it stops it.
pub struct FaultProxy {
    shared: Arc<Shared>,
    accept: Mutex<Option<JoinHandle<()>>>,
}

/// How long a forwarding thread blocks in a read before it looks at the stop flag.
const READ_POLL: Duration = Duration::from_millis(50);

impl FaultProxy {
    /// Listens on 127.0.0.1 (a free port) and forwards to `upstream`, which must be on the
    /// loopback too: the proxy is for tests, never for a network.
    pub fn start(upstream: SocketAddr) -> io::Result<FaultProxy> {
        if !upstream.ip().is_loopback() {
            return Err(io::Error::new(
                ErrorKind::InvalidInput,
                format!("the fault proxy forwards to the loopback only, not {upstream}"),
            ));
        }
        let listener = TcpListener::bind((Ipv4Addr::LOCALHOST, 0))?;
        let address = listener.local_addr()?;
        let shared = Arc::new(Shared {
            upstream,
            address,
            control: Mutex::new(Control {
                cut_until: None,
                faults: [Fault::Pass; 2],
                live: Vec::new(),
                next_id: 0,
            }),
            changed: Condvar::new(),
            stop: AtomicBool::new(false),
            counters: Counters::default(),
        });
        let for_accept = Arc::clone(&shared);
        let accept = thread::Builder::new()
            .name("dsh-fault-proxy".into())
            .spawn(move || accept_loop(listener, &for_accept))?;
        Ok(FaultProxy {
            shared,
            accept: Mutex::new(Some(accept)),
        })
    }

    /// Where clients connect.
    pub fn address(&self) -> SocketAddr {
        self.shared.address
    }

    /// Cuts the link now for `duration`: every connection is closed, and new ones are refused
    /// until the cut ends. Returns at once.
    pub fn cut(&self, duration: Duration) {
        let live = {
            let mut c = lock_ignoring_poison(&self.shared.control);
            c.cut_until = Some(Instant::now() + duration);
            std::mem::take(&mut c.live)
        };
        self.shared.counters.cuts.fetch_add(1, Ordering::Relaxed);
        (self.shared.counters.cut_connections).fetch_add(live.len() as u64, Ordering::Relaxed);
        for (_, a, b) in live {
            let _ = a.shutdown(Shutdown::Both);
            let _ = b.shutdown(Shutdown::Both);
        }
        self.wake_accept();
    }

    /// True during a cut.
    pub fn is_cut(&self) -> bool {
        lock_ignoring_poison(&self.shared.control)
            .cut_until
            .is_some_and(|t| Instant::now() < t)
    }

    /// Waits until the proxy listens again after a cut (at most `timeout`); true if it does.
    pub fn wait_listening(&self, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        let mut c = lock_ignoring_poison(&self.shared.control);
        while c.cut_until.is_some() {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return false;
            }
            c = ignoring_poison(self.shared.changed.wait_timeout(c, left)).0;
        }
        true
    }

    /// Sets what happens to the bytes of `direction` from now on, on every connection.
    pub fn set_fault(&self, direction: Direction, fault: Fault) {
        lock_ignoring_poison(&self.shared.control).faults[direction as usize] = fault;
    }

    pub fn stats(&self) -> ProxyStats {
        let c = &self.shared.counters;
        let get = |a: &AtomicU64| a.load(Ordering::Relaxed);
        ProxyStats {
            connections: get(&c.connections),
            upstream_failures: get(&c.upstream_failures),
            cuts: get(&c.cuts),
            cut_connections: get(&c.cut_connections),
            bytes_to_server: get(&c.bytes_to_server),
            bytes_to_client: get(&c.bytes_to_client),
            bytes_dropped: get(&c.bytes_dropped),
        }
    }

    /// Closes every connection and the listener, and joins the threads. Idempotent.
    pub fn stop(&self) {
        self.shared.stop.store(true, Ordering::Release);
        let live = std::mem::take(&mut lock_ignoring_poison(&self.shared.control).live);
        for (_, a, b) in live {
            let _ = a.shutdown(Shutdown::Both);
            let _ = b.shutdown(Shutdown::Both);
        }
        self.wake_accept();
        let accept = lock_ignoring_poison(&self.accept).take();
        if let Some(accept) = accept {
            let _ = accept.join();
        }
    }

    /// Wakes the accept thread: the condition variable if it waits out a cut, a connection of
    /// our own if it blocks in `accept`.
    fn wake_accept(&self) {
        self.shared.changed.notify_all();
        let _ = TcpStream::connect_timeout(&self.shared.address, Duration::from_millis(100));
    }
}

impl Drop for FaultProxy {
    fn drop(&mut self) {
        self.stop();
    }
}

fn accept_loop(mut listener: TcpListener, shared: &Arc<Shared>) {
    let mut pumps: Vec<JoinHandle<()>> = Vec::new();
    while !shared.stop.load(Ordering::Acquire) {
        let cut_until = lock_ignoring_poison(&shared.control).cut_until;
        if let Some(until) = cut_until {
            // Refuse: nobody listens until the cut ends.
            drop(listener);
            wait_out_cut(shared, until);
            match rebind(shared) {
                Some(l) => listener = l,
                None => return,
            }
            lock_ignoring_poison(&shared.control).cut_until = None;
            shared.changed.notify_all();
            continue;
        }
        let Ok((client, _)) = listener.accept() else {
            thread::sleep(Duration::from_millis(5));
            continue;
        };
        let cut = lock_ignoring_poison(&shared.control).cut_until.is_some();
        if shared.stop.load(Ordering::Acquire) || cut {
            continue; // our own wake-up, or one that came in as the cut began
        }
        pumps.retain(|p| !p.is_finished());
        if let Some(new) = forward(client, shared) {
            pumps.extend(new);
        }
    }
    for p in pumps {
        let _ = p.join();
    }
}

fn wait_out_cut(shared: &Shared, until: Instant) {
    let mut c = lock_ignoring_poison(&shared.control);
    loop {
        if shared.stop.load(Ordering::Acquire) {
            return;
        }
        let until = c.cut_until.unwrap_or(until);
        let left = until.saturating_duration_since(Instant::now());
        if left.is_zero() {
            break;
        }
        c = ignoring_poison(shared.changed.wait_timeout(c, left)).0;
    }
}

/// Listens on the same port again (std sets SO_REUSEADDR); a few tries over 1 s.
fn rebind(shared: &Shared) -> Option<TcpListener> {
    for _ in 0..100 {
        if shared.stop.load(Ordering::Acquire) {
            return None;
        }
        if let Ok(l) = TcpListener::bind(shared.address) {
            return Some(l);
        }
        thread::sleep(Duration::from_millis(10));
    }
    None
}

/// Connects `client` to the upstream and starts its two forwarding threads.
fn forward(client: TcpStream, shared: &Arc<Shared>) -> Option<Vec<JoinHandle<()>>> {
    let Ok(server) = TcpStream::connect_timeout(&shared.upstream, Duration::from_secs(1)) else {
        shared
            .counters
            .upstream_failures
            .fetch_add(1, Ordering::Relaxed);
        let _ = client.shutdown(Shutdown::Both);
        return None;
    };
    let _ = client.set_nodelay(true);
    let _ = server.set_nodelay(true);
    let clones = (client.try_clone().ok()?, server.try_clone().ok()?);
    let reg = (client.try_clone().ok()?, server.try_clone().ok()?);
    let id = {
        let mut c = lock_ignoring_poison(&shared.control);
        let id = c.next_id;
        c.next_id += 1;
        c.live.push((id, reg.0, reg.1));
        id
    };
    shared.counters.connections.fetch_add(1, Ordering::Relaxed);
    let spawn = |from: TcpStream, to: TcpStream, dir: Direction| {
        let shared = Arc::clone(shared);
        thread::Builder::new()
            .name("dsh-fault-pump".into())
            .spawn(move || {
                pump(from, to, dir, &shared);
                lock_ignoring_poison(&shared.control)
                    .live
                    .retain(|(i, _, _)| *i != id);
            })
            .ok()
    };
    let up = spawn(client, server, Direction::ToServer);
    let down = spawn(clones.1, clones.0, Direction::ToClient);
    Some(up.into_iter().chain(down).collect())
}

/// Copies `from` to `to` through the fault of `dir` until either end closes.
fn pump(mut from: TcpStream, mut to: TcpStream, dir: Direction, shared: &Shared) {
    let _ = from.set_read_timeout(Some(READ_POLL));
    let mut buf = vec![0u8; 64 * 1024];
    let counter = match dir {
        Direction::ToServer => &shared.counters.bytes_to_server,
        Direction::ToClient => &shared.counters.bytes_to_client,
    };
    while !shared.stop.load(Ordering::Acquire) {
        let n = match from.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => continue,
            Err(e) if e.kind() == ErrorKind::Interrupted => continue,
            Err(_) => break,
        };
        let arrived = Instant::now();
        let fault = lock_ignoring_poison(&shared.control).faults[dir as usize];
        match fault {
            Fault::Drop => {
                shared
                    .counters
                    .bytes_dropped
                    .fetch_add(n as u64, Ordering::Relaxed);
                continue;
            }
            Fault::Delay(d) => {
                thread::sleep((arrived + d).saturating_duration_since(Instant::now()));
            }
            Fault::Pass => {}
        }
        if to.write_all(&buf[..n]).is_err() {
            break;
        }
        counter.fetch_add(n as u64, Ordering::Relaxed);
    }
    let _ = from.shutdown(Shutdown::Both);
    let _ = to.shutdown(Shutdown::Both);
}
