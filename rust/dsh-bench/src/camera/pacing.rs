//! The camera's pace under greedy clients, for `dsh bench camera` (a measurement, not a test):
//! N clients each ask for the next 320×240 colour frame the moment the last one has landed, as
//! JDE's clients do, for a while; the figures are the server's CPU share (the CPU time of its
//! threads, read from `/proc/self/task`, over the wall time: the clients' own threads are left
//! out) and the frames each client got per second, and, paced, the frames a client missed
//! (gaps in the frame tags it saw, which every client shares).
use std::fs;
use std::io::{self, BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread;
use std::time::{Duration, Instant};

use dsh_proto::jde::encode_name;

use dsh_camera_server::{CameraServer, CameraServerConfig, FrameSource};

/// Thread names of the server start with this (its label).
const SERVER_THREADS: &str = "oculo-";
/// Bytes of a `1018` frame's pixels.
const SIF_BYTES: usize = 320 * 240 * 3;

/// What one run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct PacingReport {
    /// The camera rate (0: unpaced, every request answered at once).
    pub rate_hz: f64,
    pub clients: usize,
    /// Wall time measured, seconds.
    pub seconds: f64,
    /// CPU time of the server's threads over the wall time (1.0 = one core busy).
    pub server_cpu: f64,
    /// Frames per second each client got.
    pub fps: Vec<f64>,
    /// Frames each client did not get: gaps between the tags it saw (meaningful paced, where
    /// every client sees the same sequence; unpaced, the clients' tags interleave).
    pub missed: Vec<u64>,
    /// Frames the camera took per second.
    pub rendered_per_s: f64,
    /// Bytes the server wrote per second.
    pub bytes_per_s: f64,
}

/// CPU time (ns) of this process's threads whose name starts with `prefix`, from each
/// thread's `schedstat` (time on the CPU, in ns).
fn threads_cpu_ns(prefix: &str) -> io::Result<u64> {
    let mut total = 0;
    for task in fs::read_dir("/proc/self/task")? {
        let dir = task?.path();
        let Ok(name) = fs::read_to_string(dir.join("comm")) else {
            continue; // It ended meanwhile.
        };
        if !name.starts_with(prefix) {
            continue;
        }
        let Ok(stat) = fs::read_to_string(dir.join("schedstat")) else {
            continue;
        };
        total += stat
            .split_whitespace()
            .next()
            .and_then(|ns| ns.parse::<u64>().ok())
            .unwrap_or(0);
    }
    Ok(total)
}

/// One greedy client: the tags of the frames it got while `measuring`, until `stop`.
fn greedy(
    addr: SocketAddr,
    ready: &AtomicBool,
    measuring: &AtomicBool,
    stop: &AtomicBool,
) -> io::Result<Vec<u64>> {
    let stream = TcpStream::connect(addr)?;
    stream.set_nodelay(true)?;
    stream.set_read_timeout(Some(Duration::from_secs(5)))?;
    (&stream).write_all(&encode_name("greedy"))?;
    let mut reader = BufReader::with_capacity(SIF_BYTES, &stream);
    let mut pixels = vec![0u8; SIF_BYTES];
    let mut header = String::new();
    let mut tags = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        (&stream).write_all(b"1017 0\n")?;
        header.clear();
        reader.read_line(&mut header)?;
        let tag = header
            .split_whitespace()
            .nth(1)
            .and_then(|t| t.parse().ok())
            .ok_or_else(|| io::Error::other(format!("not a frame header: {header:?}")))?;
        reader.read_exact(&mut pixels)?;
        ready.store(true, Ordering::Relaxed);
        if measuring.load(Ordering::Relaxed) {
            tags.push(tag);
        }
    }
    (&stream).write_all(b"1000\n")?;
    Ok(tags)
}

/// Frames a client missed: the gaps between the tags it saw.
fn gaps(tags: &[u64]) -> u64 {
    tags.windows(2).map(|w| w[1].saturating_sub(w[0] + 1)).sum()
}

/// Serves `source` at `rate_hz` (0: unpaced) to `clients` greedy clients and measures for
/// `budget` once each has had its first frame.
pub fn pacing(
    source: Box<dyn FrameSource>,
    rate_hz: f64,
    clients: usize,
    budget: Duration,
) -> io::Result<PacingReport> {
    let config = CameraServerConfig {
        bind: "127.0.0.1:0".parse().map_err(io::Error::other)?,
        rate_hz,
        ..CameraServerConfig::default()
    };
    let server = CameraServer::start(config, source)?;
    let addr = server.address();
    let flags = |n| (0..n).map(|_| AtomicBool::new(false)).collect::<Vec<_>>();
    let ready = flags(clients);
    let (measuring, stop) = (AtomicBool::new(false), AtomicBool::new(false));
    let (tags, measured) = thread::scope(|s| -> io::Result<_> {
        let handles: Vec<_> = ready
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let (m, st) = (&measuring, &stop);
                thread::Builder::new()
                    .name(format!("bench-greedy-{i}"))
                    .spawn_scoped(s, move || greedy(addr, r, m, st))
            })
            .collect::<io::Result<_>>()?;
        let deadline = Instant::now() + Duration::from_secs(10);
        while !ready.iter().all(|r| r.load(Ordering::Relaxed)) && Instant::now() < deadline {
            thread::sleep(Duration::from_millis(5));
        }
        let (cpu0, frames0, bytes0) = (
            threads_cpu_ns(SERVER_THREADS)?,
            server.frame_stats().frames_rendered,
            server.stats().bytes_sent,
        );
        let t0 = Instant::now();
        measuring.store(true, Ordering::Relaxed);
        thread::sleep(budget);
        measuring.store(false, Ordering::Relaxed);
        let seconds = t0.elapsed().as_secs_f64();
        let cpu = threads_cpu_ns(SERVER_THREADS)?.saturating_sub(cpu0);
        let rendered = server.frame_stats().frames_rendered - frames0;
        let bytes = server.stats().bytes_sent.saturating_sub(bytes0);
        stop.store(true, Ordering::Relaxed);
        let tags = handles
            .into_iter()
            .map(|h| {
                h.join()
                    .map_err(|_| io::Error::other("a client panicked"))?
            })
            .collect::<io::Result<Vec<_>>>()?;
        Ok((tags, (seconds, cpu, rendered, bytes)))
    })?;
    let (seconds, cpu_ns, rendered, bytes) = measured;
    Ok(PacingReport {
        rate_hz,
        clients,
        seconds,
        server_cpu: cpu_ns as f64 / 1e9 / seconds,
        fps: tags.iter().map(|t| t.len() as f64 / seconds).collect(),
        missed: tags.iter().map(|t| gaps(t)).collect(),
        rendered_per_s: rendered as f64 / seconds,
        bytes_per_s: bytes as f64 / seconds,
    })
}
