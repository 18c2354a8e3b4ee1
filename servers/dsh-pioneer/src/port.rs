//! The running port: the shared world, its real-time clock thread, and one listening socket per
//! robot with at most one client session at a time.
//!
//! A second client of a robot that already has one is accepted and closed at once, so it sees
//! the connection end immediately. MobileSim closes its listening socket during a session (the
//! client gets "connection refused"); keeping ours open keeps the port number ours, which matters
//! for ephemeral ports. Either way the client is turned away, not queued.
use std::io::ErrorKind;
use std::net::{SocketAddr, TcpListener};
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

/// Accepts clients of one robot until the port stops; one session at a time.
fn accept_loop(listener: TcpListener, robot: RobotId, subclass: String, shared: Arc<Shared>) {
    let stats = &shared.stats[robot.0];
    let mut session: Option<JoinHandle<()>> = None;
    while !shared.stop.load(Ordering::Relaxed) {
        let (stream, peer) = match listener.accept() {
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
        if shared.busy[robot.0].load(Ordering::Acquire) {
            Counters::bump(&stats.refused);
            dsh_base::log::info!(
                "dsh-pioneer",
                "robot {}: refused {peer}, a client is connected",
                robot.0
            );
            continue;
        }
        if let Some(done) = session.take() {
            done.join().ok();
        }
        if stream.set_nonblocking(false).is_err() {
            continue;
        }
        shared.busy[robot.0].store(true, Ordering::Release);
        Counters::bump(&stats.connections);
        dsh_base::log::info!("dsh-pioneer", "robot {}: client {peer} connected", robot.0);
        let (for_client, subclass) = (Arc::clone(&shared), subclass.clone());
        let spawned = thread::Builder::new()
            .name(format!("dsh-pioneer-{}-client", robot.0))
            .spawn(move || serve_client(stream, robot, subclass, for_client));
        match spawned {
            Ok(handle) => session = Some(handle),
            Err(e) => {
                shared.busy[robot.0].store(false, Ordering::Release);
                dsh_base::log::info!(
                    "dsh-pioneer",
                    "robot {}: cannot start a session: {e}",
                    robot.0
                );
            }
        }
    }
    if let Some(s) = session {
        s.join().ok();
    }
}
