//! A running server: the accept thread, one session thread (and one writer thread) per client,
//! the registry of live sockets that [`Server::stop`] shuts down, and the [`Service`] that gives
//! each protocol its meaning.
use std::collections::HashMap;
use std::io;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use dsh_base::lock_ignoring_poison;
use dsh_proto::jde::Message;

use super::counters::{ServerCounters, ServerStats, bump};
use super::outbox::Outbox;
use super::session::run_session;

/// Stack of each client thread: they hold a 4 KiB read buffer and little else, and a small
/// stack keeps hundreds of clients cheap.
pub(crate) const THREAD_STACK: usize = 128 * 1024;

/// How often the idle accept loop looks for a stop request.
const ACCEPT_POLL: Duration = Duration::from_millis(20);

/// Identifies a client for the life of a server.
pub type ClientId = u64;

/// What a service did with a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Handled; keep reading.
    Continue,
    /// A valid message this service does not serve: counted, then keep reading.
    Unsupported,
    /// The client said goodbye: end the session.
    Goodbye,
}

/// The protocol side of a server: what a client's messages mean.
pub trait Service: Send + Sync + 'static {
    /// Per-client state, owned by the client's session thread.
    type Client: Send;

    /// Called once the client has sent its name; `outbox` sends to it.
    fn connected(&self, id: ClientId, name: &str, outbox: Outbox) -> Self::Client;

    /// One parsed message from the client.
    fn message(&self, client: &mut Self::Client, message: Message) -> Flow;

    /// The session ended (goodbye, disconnect, error or server stop).
    fn disconnected(&self, client: Self::Client);
}

/// How a server listens and bounds its clients.
#[derive(Debug, Clone, PartialEq)]
pub struct ServerOptions {
    /// Where to listen (127.0.0.1 unless told otherwise; port 0 picks a free one).
    pub bind: SocketAddr,
    /// Messages queued per client before new ones are dropped.
    pub outbox_capacity: usize,
    /// How long a new client has to send its 20-byte name.
    pub name_timeout: Duration,
    /// Connections beyond this many are closed at once (each client costs two threads).
    pub max_clients: usize,
    /// A client that takes no byte for this long while messages wait for it is dropped
    /// (counted `stalled`): it stopped reading, and its writer thread is not kept waiting.
    pub write_stall: Duration,
    /// A client that sends half a line, then nothing for this long, is dropped (counted
    /// `half_lines`): it vanished mid-line.
    pub half_line: Duration,
    /// TCP keepalive after this much silence: a client that vanished without a FIN (its link
    /// gone) is found out by the kernel three probe seconds later, and its session ends.
    pub keepalive_idle: Duration,
    /// Thread names and log lines start with this.
    pub label: String,
}

impl ServerOptions {
    pub fn new(bind: SocketAddr, label: &str) -> Self {
        Self {
            bind,
            outbox_capacity: 64,
            name_timeout: Duration::from_secs(5),
            max_clients: 512,
            write_stall: Duration::from_secs(5),
            half_line: Duration::from_secs(10),
            keepalive_idle: Duration::from_secs(10),
            label: label.to_owned(),
        }
    }
}

/// State shared by the accept thread and the sessions.
pub(crate) struct Shared {
    pub(crate) options: ServerOptions,
    pub(crate) counters: Arc<ServerCounters>,
    pub(crate) stop: AtomicBool,
    /// A clone of each live client's socket, to shut it down on stop.
    clients: Mutex<HashMap<ClientId, TcpStream>>,
}

impl Shared {
    fn clients(&self) -> MutexGuard<'_, HashMap<ClientId, TcpStream>> {
        // A panicking session must not take the server down: the map stays usable.
        lock_ignoring_poison(&self.clients)
    }

    pub(crate) fn stopping(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

/// A running server. Dropping it stops it.
pub struct Server {
    shared: Arc<Shared>,
    address: SocketAddr,
    accept: Option<JoinHandle<()>>,
}

impl Server {
    /// Binds `options.bind` and serves `service` to every client that connects.
    pub fn start<S: Service>(options: ServerOptions, service: Arc<S>) -> io::Result<Server> {
        let listener = TcpListener::bind(options.bind)?;
        listener.set_nonblocking(true)?;
        let address = listener.local_addr()?;
        let shared = Arc::new(Shared {
            options,
            counters: Arc::new(ServerCounters::default()),
            stop: AtomicBool::new(false),
            clients: Mutex::new(HashMap::new()),
        });
        let label = shared.options.label.clone();
        dsh_base::log::info!(&label, "listening on {address}");
        let accept_shared = Arc::clone(&shared);
        let accept = thread::Builder::new()
            .name(format!("{label}-accept"))
            .spawn(move || accept_loop(listener, accept_shared, service))?;
        Ok(Server {
            shared,
            address,
            accept: Some(accept),
        })
    }

    /// The bound address.
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// A snapshot of the counters.
    pub fn stats(&self) -> ServerStats {
        self.shared.counters.snapshot()
    }

    /// True until [`Server::stop`].
    pub fn is_running(&self) -> bool {
        !self.shared.stopping()
    }

    /// Stops accepting, shuts every client down and waits (up to 2 s) for their threads to
    /// end. Idempotent.
    pub fn stop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(accept) = self.accept.take() {
            let _ = accept.join();
        }
        for stream in self.shared.clients().values() {
            let _ = stream.shutdown(std::net::Shutdown::Both);
        }
        let deadline = Instant::now() + Duration::from_secs(2);
        while !self.shared.clients().is_empty() && Instant::now() < deadline {
            thread::sleep(Duration::from_millis(5));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.stop();
    }
}

fn accept_loop<S: Service>(listener: TcpListener, shared: Arc<Shared>, service: Arc<S>) {
    let next_id = AtomicU64::new(1);
    while !shared.stopping() {
        match listener.accept() {
            Ok((stream, peer)) => {
                let id = next_id.fetch_add(1, Ordering::Relaxed);
                admit(stream, peer, id, &shared, &service);
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => thread::sleep(ACCEPT_POLL),
            // Out of descriptors and the like: back off rather than spin.
            Err(_) => thread::sleep(ACCEPT_POLL),
        }
    }
}

/// Registers the client and starts its session thread, or closes it when full.
fn admit<S: Service>(
    stream: TcpStream,
    peer: SocketAddr,
    id: ClientId,
    shared: &Arc<Shared>,
    service: &Arc<S>,
) {
    bump(&shared.counters.connections);
    crate::keepalive::keep_alive(&stream, shared.options.keepalive_idle);
    let registered = stream.set_nonblocking(false).is_ok()
        && stream.try_clone().is_ok_and(|clone| {
            let mut clients = shared.clients();
            if clients.len() >= shared.options.max_clients {
                return false;
            }
            clients.insert(id, clone);
            true
        });
    if !registered {
        bump(&shared.counters.disconnects);
        return;
    }
    let session_shared = Arc::clone(shared);
    let session_service = Arc::clone(service);
    let spawned = thread::Builder::new()
        .name(format!("{}-client-{id}", shared.options.label))
        .stack_size(THREAD_STACK)
        .spawn(move || {
            run_session(stream, peer, id, &session_shared, &*session_service);
            session_shared.clients().remove(&id);
        });
    if spawned.is_err() {
        shared.clients().remove(&id);
        bump(&shared.counters.disconnects);
    }
}
