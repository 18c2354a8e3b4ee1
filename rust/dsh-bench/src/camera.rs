//! Measurements for `dsh bench servers` (not tests): 320×240 colour frames per second to one
//! client asking frame after frame (the protocol's flow control), beside plain loopback TCP
//! moving the same bytes in the same request-and-reply rhythm, and streamed without requests.
//! The camera's pace, for `dsh bench camera`, is in `camera/pacing.rs`.
use std::io::{self, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::thread;
use std::time::{Duration, Instant};

use dsh_net::client::OculoClient;
use dsh_proto::jde::ImageKind;

use dsh_camera_server::{CameraServer, CameraServerConfig, Pattern, encode};

mod pacing;
pub use pacing::{PacingReport, pacing};

/// Frames (or frame-sized blocks) per second of each measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameReport {
    /// Bytes of one frame, header included.
    pub frame_bytes: usize,
    /// oculo: `1017 0`, header, 230,400 bytes, next request.
    pub oculo_fps: f64,
    /// Plain TCP: one request byte, then the frame's bytes.
    pub tcp_request_fps: f64,
    /// Plain TCP: the frame's bytes back to back, no requests.
    pub tcp_stream_fps: f64,
}

fn rate(budget: Duration, mut one: impl FnMut() -> io::Result<()>) -> io::Result<f64> {
    let start = Instant::now();
    let mut n = 0u64;
    while start.elapsed() < budget {
        one()?;
        n += 1;
    }
    Ok(n as f64 / start.elapsed().as_secs_f64())
}

/// A loopback pair: a thread writes `frame` for each request byte (or without requests when
/// `streamed`); returns the client end.
fn plain_tcp(frame: Vec<u8>, streamed: bool) -> io::Result<TcpStream> {
    let listener = TcpListener::bind("127.0.0.1:0")?;
    let client = TcpStream::connect(listener.local_addr()?)?;
    let (mut server, _) = listener.accept()?;
    server.set_nodelay(true)?;
    client.set_nodelay(true)?;
    thread::spawn(move || {
        let mut request = [0u8; 1];
        loop {
            if !streamed && !matches!(server.read(&mut request), Ok(1)) {
                return;
            }
            if server.write_all(&frame).is_err() {
                return;
            }
        }
    });
    Ok(client)
}

/// Runs each measurement for `budget`.
pub fn frames(budget: Duration) -> io::Result<FrameReport> {
    // Unpaced: this measures how fast frames can go, not the camera's rate.
    let config = CameraServerConfig {
        bind: "127.0.0.1:0".parse().map_err(io::Error::other)?,
        rate_hz: 0.0,
        ..CameraServerConfig::default()
    };
    let server = CameraServer::start(config, Box::new(Pattern::source()))?;
    let client = OculoClient::connect(server.address(), "bench", Duration::from_secs(5))?;
    let timeout = Duration::from_secs(5);
    let oculo_fps = rate(budget, || {
        client.image(ImageKind::RgbSif, 0, timeout).map(drop)
    })?;
    client.close();
    let frame = encode(&Pattern::frame(320, 240), ImageKind::RgbSif, 0, 1);
    let frame_bytes = frame.len();
    let mut buf = vec![0u8; frame_bytes];
    let mut req = plain_tcp(frame.clone(), false)?;
    let tcp_request_fps = rate(budget, || {
        req.write_all(b"1")?;
        req.read_exact(&mut buf)
    })?;
    drop(req);
    let mut stream = plain_tcp(frame, true)?;
    let tcp_stream_fps = rate(budget, || stream.read_exact(&mut buf))?;
    Ok(FrameReport {
        frame_bytes,
        oculo_fps,
        tcp_request_fps,
        tcp_stream_fps,
    })
}
