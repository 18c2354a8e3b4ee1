//! The running camera server: the oculo listener and, with a pan-tilt unit, the 100 ms poll
//! that pushes its encoders to subscribers.
use std::io;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::{self, JoinHandle};
use std::time::Duration;

use dsh_net::server::{Server, ServerOptions, ServerStats};

use crate::service::Oculo;
use crate::source::FrameSource;

/// The pan-tilt poll period (the real unit's 100 ms).
const PANTILT_POLL: Duration = Duration::from_millis(100);

/// Settings of the camera server.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraServerConfig {
    /// 127.0.0.1:3001 unless told otherwise.
    pub bind: SocketAddr,
    /// Frames queued per client; a client that asks again before reading loses the extra ones.
    pub outbox_capacity: usize,
    pub verbose: bool,
}

impl Default for CameraServerConfig {
    fn default() -> Self {
        Self {
            bind: SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 3001),
            outbox_capacity: 4,
            verbose: false,
        }
    }
}

/// A running oculo server. Dropping it stops it.
pub struct CameraServer {
    server: Server,
    stop: Arc<AtomicBool>,
    poll: Option<JoinHandle<()>>,
}

impl CameraServer {
    pub fn start(
        config: CameraServerConfig,
        source: Box<dyn FrameSource>,
    ) -> io::Result<CameraServer> {
        dsh_net::log::set_verbose(config.verbose);
        let oculo = Oculo::new(source);
        let mut options = ServerOptions::new(config.bind, "oculo");
        options.outbox_capacity = config.outbox_capacity;
        let stop = Arc::new(AtomicBool::new(false));
        let poll = if oculo.has_pantilt() {
            let (oculo, stop) = (Arc::clone(&oculo), Arc::clone(&stop));
            Some(
                thread::Builder::new()
                    .name("oculo-pantilt".into())
                    .spawn(move || {
                        while !stop.load(Ordering::Relaxed) {
                            thread::sleep(PANTILT_POLL);
                            oculo.publish_pantilt();
                        }
                    })?,
            )
        } else {
            None
        };
        let server = Server::start(options, oculo)?;
        Ok(CameraServer { server, stop, poll })
    }

    pub fn address(&self) -> SocketAddr {
        self.server.address()
    }

    pub fn stats(&self) -> ServerStats {
        self.server.stats()
    }

    /// Disconnects every client and stops. Idempotent.
    pub fn stop(&mut self) {
        self.server.stop();
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.poll.take() {
            let _ = t.join();
        }
    }
}

impl Drop for CameraServer {
    fn drop(&mut self) {
        self.stop();
    }
}
