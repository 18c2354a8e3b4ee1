//! The running port: the shared world, its real-time clock thread, and one listening socket per
//! robot with at most one client session at a time.
//!
//! A second client of a robot that already has one is accepted, told in one text line that the
//! robot is busy, and closed at once, so it sees the connection end immediately. MobileSim
//! closes its listening socket during a session (the client gets "connection refused"); keeping
//! ours open keeps the port number ours, which matters for ephemeral ports. Either way the
//! client is turned away, not queued.
//!
//! Except when the session holding the robot has not sent a byte yet (a port probe, a client
//! that crashed before its SYNC, one whose close has not been read yet): then the newcomer
//! takes its place at once, since a silent connection is no client (issue 24; MobileSim serves
//! the next client as soon as the last one has gone). A silent session is also dropped after
//! [`crate::connection::SILENT_TIMEOUT`].
use std::io::{ErrorKind, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::{self, JoinHandle};
use std::time::Duration;

use dsh_sim::{RobotId, World};

use crate::clock::run_clock;
use crate::config::{PortConfig, ServeError, SimSetup};
use crate::connection::serve_client;
use crate::stats::{Counters, PortStats};

/// How often an idle listener looks for a new client or a stop request.
const ACCEPT_POLL: Duration = Duration::from_millis(20);

/// State shared by every thread of a port.
pub(crate) struct Shared {
    pub(crate) world: Arc<Mutex<World>>,
    pub(crate) config: PortConfig,
    pub(crate) stats: Vec<Counters>,
    /// Per robot: a session holds it. Cleared by the session before it closes its socket, so a
    /// client that saw the close can reconnect at once.
    pub(crate) busy: Vec<AtomicBool>,
    /// Per robot: the session has not received a byte yet (a newcomer may take its place).
    pub(crate) silent: Vec<AtomicBool>,
    pub(crate) stop: AtomicBool,
}

/// A running Pioneer port. Dropping it stops every thread and closes every socket.
pub struct PioneerPort {
    shared: Arc<Shared>,
    addresses: Vec<SocketAddr>,
    threads: Vec<JoinHandle<()>>,
}

/// Builds the world of `setup` and serves it: the `dsh sim` entry point.
pub fn serve(setup: &SimSetup) -> Result<PioneerPort, ServeError> {
    PioneerPort::start(setup.build_world()?, setup.port.clone())
}

impl PioneerPort {
    /// Serves every robot of `world` (robot n on `base_port + n`) and runs the world in real
    /// time. All sockets are bound before any thread starts, so errors come back here.
    pub fn start(world: World, config: PortConfig) -> Result<PioneerPort, ServeError> {
        let robots = world.robot_count();
        if robots == 0 {
            return Err(ServeError::NoRobots);
        }
        let mut listeners = Vec::with_capacity(robots);
        for n in 0..robots {
            let port = match config.base_port {
                0 => 0,
                base => u16::try_from(n)
                    .ok()
                    .and_then(|n| base.checked_add(n))
                    .ok_or(ServeError::PortRange { base, robots })?,
            };
            let listener = TcpListener::bind(SocketAddr::new(config.bind, port))?;
            listener.set_nonblocking(true)?;
            listeners.push(listener);
        }
        let addresses = listeners
            .iter()
            .map(TcpListener::local_addr)
            .collect::<Result<Vec<_>, _>>()?;
        let subclasses: Vec<String> = world
            .robots()
            .iter()
            .map(|r| r.model().name.clone())
            .collect();
        dsh_base::log::set_verbose(config.verbose);
        let shared = Arc::new(Shared {
            world: Arc::new(Mutex::new(world)),
            stats: (0..robots).map(|_| Counters::default()).collect(),
            busy: (0..robots).map(|_| AtomicBool::new(false)).collect(),
            silent: (0..robots).map(|_| AtomicBool::new(false)).collect(),
            config,
            stop: AtomicBool::new(false),
        });
        let mut port = PioneerPort {
            shared: Arc::clone(&shared),
            addresses,
            threads: Vec::new(),
        };
        let spawn =
            |name: String, f: Box<dyn FnOnce() + Send>| thread::Builder::new().name(name).spawn(f);
        let clock = Arc::clone(&shared);
        port.threads.push(spawn(
            "dsh-pioneer-clock".into(),
            Box::new(move || run_clock(clock)),
        )?);
        for (n, (listener, subclass)) in listeners.into_iter().zip(subclasses).enumerate() {
            let shared = Arc::clone(&shared);
            dsh_base::log::info!(
                "dsh-pioneer",
                "robot {n} ({subclass}) listening on {}",
                port.addresses[n]
            );
            let accept = move || accept_loop(listener, RobotId(n), subclass, shared);
            port.threads
                .push(spawn(format!("dsh-pioneer-{n}"), Box::new(accept))?);
        }
        Ok(port)
    }

    /// The shared world, for in-process readers and writers (lock it briefly: the clock thread
    /// and the sessions lock it every step).
    pub fn world(&self) -> Arc<Mutex<World>> {
        Arc::clone(&self.shared.world)
    }

    /// The bound address of each robot, indexed by robot.
    pub fn addresses(&self) -> &[SocketAddr] {
        &self.addresses
    }

    /// The counters of robot `n`'s port.
    pub fn stats(&self, n: usize) -> Option<PortStats> {
        self.shared.stats.get(n).map(Counters::snapshot)
    }

    /// True until [`PioneerPort::stop`].
    pub fn is_running(&self) -> bool {
        !self.shared.stop.load(Ordering::Relaxed)
    }

    /// Ends every session (leaving the robots stopped), closes the sockets and joins the
    /// threads. Idempotent.
    pub fn stop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            t.join().ok();
        }
    }
}

impl Drop for PioneerPort {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The session serving a robot: its thread and a handle on its socket, to end it early.
struct Current {
    thread: JoinHandle<()>,
    socket: Option<TcpStream>,
}

impl Current {
    /// Ends the session (its read sees the socket shut down at once) and waits for it.
    fn end(self) {
        if let Some(socket) = &self.socket {
            socket.shutdown(Shutdown::Both).ok();
        }
        self.thread.join().ok();
    }
}

/// Accepts clients of one robot until the port stops; one session at a time.
fn accept_loop(listener: TcpListener, robot: RobotId, subclass: String, shared: Arc<Shared>) {
    let stats = &shared.stats[robot.0];
    let mut session: Option<Current> = None;
    while !shared.stop.load(Ordering::Relaxed) {
        let (mut stream, peer) = match listener.accept() {
            Ok(accepted) => accepted,
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                thread::sleep(ACCEPT_POLL);
                continue;
            }
            Err(e) => {
                // E.g. out of file descriptors: keep listening, the condition may pass.
                dsh_base::log::info!("dsh-pioneer", "robot {}: accept failed: {e}", robot.0);
                thread::sleep(ACCEPT_POLL);
                continue;
            }
        };
        let n = robot.0;
        if shared.busy[n].load(Ordering::Acquire) {
            if shared.silent[n].load(Ordering::Acquire) {
                // A connection that never spoke is no client: the newcomer takes its place.
                Counters::bump(&stats.preempted);
                dsh_base::log::info!(
                    "dsh-pioneer",
                    "robot {n}: {peer} replaces a connection that sent nothing"
                );
                if let Some(current) = session.take() {
                    current.end();
                }
            } else {
                Counters::bump(&stats.refused);
                dsh_base::log::info!(
                    "dsh-pioneer",
                    "robot {n}: refused {peer}, a client is connected"
                );
                // Best effort, on a fresh socket whose buffer is empty: one line, then close.
                let line = format!(
                    "dsh-pioneer: robot {n} is busy: another client is connected (one client at a time)\n"
                );
                let _ = stream.set_nonblocking(true);
                let _ = stream.write_all(line.as_bytes());
                let _ = stream.shutdown(Shutdown::Both);
                continue;
            }
        }
        if let Some(done) = session.take() {
            done.thread.join().ok();
        }
        if stream.set_nonblocking(false).is_err() {
            continue;
        }
        shared.silent[n].store(true, Ordering::Release);
        shared.busy[n].store(true, Ordering::Release);
        Counters::bump(&stats.connections);
        dsh_base::log::info!("dsh-pioneer", "robot {n}: client {peer} connected");
        let socket = stream.try_clone().ok();
        let (for_client, subclass) = (Arc::clone(&shared), subclass.clone());
        let spawned = thread::Builder::new()
            .name(format!("dsh-pioneer-{n}-client"))
            .spawn(move || serve_client(stream, robot, subclass, for_client));
        match spawned {
            Ok(thread) => session = Some(Current { thread, socket }),
            Err(e) => {
                shared.busy[n].store(false, Ordering::Release);
                dsh_base::log::info!("dsh-pioneer", "robot {n}: cannot start a session: {e}");
            }
        }
    }
    if let Some(s) = session {
        s.thread.join().ok();
    }
}
