//! The running camera server: the oculo listener, the camera thread that paces frames, and,
//! with a pan-tilt unit, the 100 ms poll that pushes its encoders to subscribers.
use std::io;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::{self, JoinHandle};
use std::time::Duration;

use dsh_net::server::{Server, ServerOptions, ServerStats};

use crate::service::Oculo;
use crate::source::FrameSource;
use crate::stats::FrameStats;

/// The pan-tilt poll period (the real unit's 100 ms).
const PANTILT_POLL: Duration = Duration::from_millis(100);

/// The default camera rate, frames per second: NTSC's 30, the rate of the 2009 networkserver's
/// 33 ms client loop.
pub const DEFAULT_RATE_HZ: f64 = 30.0;

/// The fastest camera rate accepted (a 1 ms period).
pub const MAX_RATE_HZ: f64 = 1000.0;

/// Settings of the camera server.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraServerConfig {
    /// 127.0.0.1:3001 unless told otherwise.
    pub bind: SocketAddr,
    /// Messages queued per client (a frame is two: its header and its pixels). The default
    /// holds the [`crate::MAX_PENDING`] frames a client may ask for at once and room for pan-tilt
    /// lines; a client that asks again before reading loses the extra frames.
    pub outbox_capacity: usize,
    /// Frames per second the camera takes ([`DEFAULT_RATE_HZ`]). A request waits for a frame
    /// newer than the last one its client got, and every client waiting shares it. 0 answers
    /// every request at once with a frame of its own, as fast as clients ask (unpaced).
    pub rate_hz: f64,
    pub verbose: bool,
}

impl Default for CameraServerConfig {
    fn default() -> Self {
        Self {
            bind: SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 3001),
            outbox_capacity: 16,
            rate_hz: DEFAULT_RATE_HZ,
            verbose: false,
        }
    }
}

impl CameraServerConfig {
    /// The camera period, `None` when unpaced; an error for a rate that is negative, not a
    /// number or over [`MAX_RATE_HZ`].
    pub fn period(&self) -> io::Result<Option<Duration>> {
        let r = self.rate_hz;
        if !(0.0..=MAX_RATE_HZ).contains(&r) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("camera rate {r} Hz: expected 0 (unpaced) to {MAX_RATE_HZ}"),
            ));
        }
        Ok((r > 0.0).then(|| Duration::from_secs_f64(1.0 / r)))
    }
}

/// A running oculo server. Dropping it stops it.
pub struct CameraServer {
    server: Server,
    oculo: Arc<Oculo>,
    stop: Arc<AtomicBool>,
    poll: Option<JoinHandle<()>>,
    camera: Option<JoinHandle<()>>,
}

impl CameraServer {
    pub fn start(
        config: CameraServerConfig,
        source: Box<dyn FrameSource>,
    ) -> io::Result<CameraServer> {
        dsh_base::log::set_verbose(config.verbose);
        let oculo = Oculo::new(source, config.period()?);
        let mut options = ServerOptions::new(config.bind, "oculo");
        options.outbox_capacity = config.outbox_capacity;
        let mut started = CameraServer {
            server: Server::start(options, Arc::clone(&oculo))?,
            oculo: Arc::clone(&oculo),
            stop: Arc::new(AtomicBool::new(false)),
            poll: None,
            camera: None,
        };
        // A thread that fails to start drops `started`, which stops what did.
        if oculo.is_paced() {
            let oculo = Arc::clone(&oculo);
            let camera = thread::Builder::new()
                .name("oculo-camera".into())
                .spawn(move || oculo.run_camera())?;
            started.camera = Some(camera);
        }
        if oculo.has_pantilt() {
            let stop = Arc::clone(&started.stop);
            let poll = thread::Builder::new()
                .name("oculo-pantilt".into())
                .spawn(move || {
                    while !stop.load(Ordering::Relaxed) {
                        thread::sleep(PANTILT_POLL);
                        oculo.publish_pantilt();
                    }
                })?;
            started.poll = Some(poll);
        }
        Ok(started)
    }

    pub fn address(&self) -> SocketAddr {
        self.server.address()
    }

    /// The socket counters; `unsupported` includes image requests for devices the source does
    /// not have, which the camera thread finds.
    pub fn stats(&self) -> ServerStats {
        let mut s = self.server.stats();
        s.unsupported += self.oculo.counters().snapshot().unsupported;
        s
    }

    /// What the camera did: frames rendered and sent, requests dropped.
    pub fn frame_stats(&self) -> FrameStats {
        self.oculo.counters().snapshot()
    }

    /// Disconnects every client and stops. Idempotent.
    pub fn stop(&mut self) {
        self.server.stop();
        self.stop.store(true, Ordering::Relaxed);
        self.oculo.stop_camera();
        for t in [self.poll.take(), self.camera.take()].into_iter().flatten() {
            let _ = t.join();
        }
    }
}

impl Drop for CameraServer {
    fn drop(&mut self) {
        self.stop();
    }
}
