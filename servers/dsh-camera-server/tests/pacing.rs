//! The camera's pace over loopback, on a short wall clock: a greedy client (asking again the
//! moment a frame lands) gets frames at the camera's rate and no faster, clients waiting
//! together share one rendered frame, requests past a client's allowance are dropped, each frame
//! goes out as two messages (header, pixels), and rate 0 answers at once. Bounds are loose
//! enough for a loaded two-core machine: the upper ones (no more than the rate allows) are what
//! pacing guarantees.
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::thread;
use std::time::{Duration, Instant};

use dsh_camera_server::{
    Callback, CameraServer, CameraServerConfig, Frame, FrameSource, MAX_PENDING, Pattern,
    ServerStats,
};
use dsh_net::client::OculoClient;
use dsh_proto::jde::{ImageKind, encode_name};

const WAIT: Duration = Duration::from_secs(5);

fn start(source: Box<dyn FrameSource>, rate_hz: f64) -> CameraServer {
    let config = CameraServerConfig {
        bind: "127.0.0.1:0".parse().expect("addr"),
        rate_hz,
        ..CameraServerConfig::default()
    };
    CameraServer::start(config, source).expect("camera server starts")
}

fn eventually(mut cond: impl FnMut() -> bool) -> bool {
    let deadline = Instant::now() + WAIT;
    while Instant::now() < deadline {
        if cond() {
            return true;
        }
        thread::sleep(Duration::from_millis(10));
    }
    cond()
}

fn client(server: &CameraServer) -> OculoClient {
    OculoClient::connect(server.address(), "greedy", WAIT).expect("connect")
}

/// A camera whose every pixel is the number of frames it has rendered (mod 256), counted in
/// `renders`.
fn counting_camera(renders: Arc<AtomicU64>) -> Box<dyn FrameSource> {
    Box::new(Callback::new(
        move |device, _pan| {
            let n = renders.fetch_add(1, Ordering::Relaxed) + 1;
            (device == 0).then(|| Frame::new(8, 8, vec![n as u8; 192]).expect("frame"))
        },
        false,
    ))
}

/// Asks for `n` frames one after the other, each the moment the last lands: (tag, first byte).
fn greedy(c: &OculoClient, n: usize) -> Vec<(u64, u8)> {
    (0..n)
        .map(|_| {
            let f = c.image(ImageKind::Rgb, 0, WAIT).expect("frame");
            (f.header.tag, f.data[0])
        })
        .collect()
}

#[test]
fn a_greedy_client_gets_frames_at_the_camera_rate_and_no_faster() {
    let rate = 40.0;
    // Small frames, so that a loaded machine measures the pace, not the copying.
    let server = start(counting_camera(Arc::new(AtomicU64::new(0))), rate);
    let c = client(&server);
    let start = Instant::now();
    let mut frames = 0u32;
    while start.elapsed() < Duration::from_secs(1) {
        c.image(ImageKind::Rgb, 0, WAIT).expect("frame");
        frames += 1;
    }
    let elapsed = start.elapsed().as_secs_f64();
    // One frame per period at most (the first may come at once, the last just past 1 s).
    assert!(
        f64::from(frames) <= elapsed * rate + 2.0,
        "{frames} in {elapsed} s"
    );
    assert!(f64::from(frames) >= 0.4 * rate, "{frames} in {elapsed} s");
    // One render per frame sent (the count of sent ones may trail the client a little).
    assert_eq!(server.frame_stats().frames_rendered, u64::from(frames));
    assert!(eventually(
        || server.frame_stats().frames_sent == u64::from(frames)
    ));
    c.close();
}

#[test]
fn clients_waiting_together_share_one_rendered_frame() {
    let renders = Arc::new(AtomicU64::new(0));
    let server = start(counting_camera(Arc::clone(&renders)), 40.0);
    let (a, b) = (client(&server), client(&server));
    let n = 20;
    let (got_a, got_b) = thread::scope(|s| {
        let other = s.spawn(|| greedy(&b, n));
        (greedy(&a, n), other.join().expect("client b"))
    });
    let mut common = 0;
    for (tag, byte) in &got_a {
        if let Some((_, other)) = got_b.iter().find(|(t, _)| t == tag) {
            assert_eq!(byte, other, "frame {tag} differs between clients");
            common += 1;
        }
    }
    assert!(common >= n / 4, "only {common} frames in common");
    // Rendered once per period, not once per request (2n requests).
    let rendered = renders.load(Ordering::Relaxed);
    assert!(
        rendered < 2 * n as u64 - 5,
        "{rendered} renders for {} requests",
        2 * n
    );
    assert_eq!(server.frame_stats().frames_rendered, rendered);
    // Each client's tags only grow: a frame newer than its last, every time.
    for got in [&got_a, &got_b] {
        assert!(got.windows(2).all(|w| w[1].0 > w[0].0), "{got:?}");
    }
    a.close();
    b.close();
}

#[test]
fn each_frame_goes_out_as_a_header_message_then_a_pixel_message() {
    let server = start(Box::new(Pattern::source()), 100.0);
    let c = client(&server);
    for _ in 0..5 {
        c.image(ImageKind::RgbSif, 0, WAIT).expect("frame");
    }
    // The writer writes each message on its own: two writes per frame. (The counters are
    // bumped just after the bytes are queued or written, so they may trail the client.)
    let whole = |s: ServerStats| s.messages_sent == 10 && s.bytes_sent == 5 * (19 + 230_400);
    assert!(eventually(|| whole(server.stats())), "{:?}", server.stats());
    c.close();
}

fn raw(addr: SocketAddr) -> TcpStream {
    let mut s = TcpStream::connect_timeout(&addr, WAIT).expect("connect");
    s.write_all(&encode_name("raw")).expect("name");
    s.set_read_timeout(Some(WAIT)).expect("timeout");
    s
}

/// Reads one grey frame: its tag, or `None` when nothing comes within the read timeout.
fn grey_frame(reader: &mut BufReader<&TcpStream>) -> Option<u64> {
    let mut header = String::new();
    reader.read_line(&mut header).ok()?;
    let fields: Vec<&str> = header.split_whitespace().collect();
    assert_eq!(fields.first(), Some(&"1016"), "{header:?}");
    let mut pixels = vec![0u8; 76_800];
    reader.read_exact(&mut pixels).expect("pixels");
    fields.get(1)?.parse().ok()
}

#[test]
fn requests_past_the_allowance_are_dropped_and_the_rest_come_one_per_period() {
    let rate = 20.0;
    let server = start(Box::new(Pattern::source()), rate);
    let s = raw(server.address());
    let mut reader = BufReader::new(&s);
    // This period's frame first, so that the next requests all wait for later periods.
    (&s).write_all(b"1015 0\n").expect("query");
    let first = grey_frame(&mut reader).expect("a first frame");
    (&s).write_all("1015 0\n".repeat(10).as_bytes())
        .expect("queries");
    let start = Instant::now();
    s.set_read_timeout(Some(Duration::from_secs(1)))
        .expect("timeout");
    let mut tags = vec![first];
    while let Some(tag) = grey_frame(&mut reader) {
        tags.push(tag);
    }
    let elapsed = start.elapsed().as_secs_f64() - 1.0;
    let served = tags.len() as u64 - 1;
    let dropped = server.frame_stats().requests_dropped;
    // Four wait, six are dropped (five if the camera took one while the session was still
    // reading the ten, at a period's turn).
    let why = format!("{tags:?} {:?} {:?}", server.frame_stats(), server.stats());
    assert_eq!(served + dropped, 10, "{why}");
    assert!(
        (MAX_PENDING as u64..=MAX_PENDING as u64 + 1).contains(&served),
        "{tags:?}"
    );
    assert!(tags.windows(2).all(|w| w[1] > w[0]), "{tags:?}");
    // One per period: the last comes at least served - 1 periods after the first of them.
    assert!(elapsed >= (served as f64 - 1.5) / rate, "{elapsed} s");
}

#[test]
fn rate_zero_answers_every_request_at_once_with_a_frame_of_its_own() {
    let renders = Arc::new(AtomicU64::new(0));
    let server = start(counting_camera(Arc::clone(&renders)), 0.0);
    let c = client(&server);
    let start = Instant::now();
    let got = greedy(&c, 30);
    // 30 frames at a 30 Hz pace would take a second.
    assert!(start.elapsed() < Duration::from_millis(700), "{got:?}");
    assert_eq!(renders.load(Ordering::Relaxed), 30);
    assert!(got.windows(2).all(|w| w[1].0 == w[0].0 + 1), "{got:?}");
    let two_each = || server.stats().messages_sent == 60;
    assert!(eventually(two_each), "unpaced too: {:?}", server.stats());
    c.close();
}

#[test]
fn a_client_waiting_for_a_frame_can_still_say_goodbye() {
    let server = start(Box::new(Pattern::source()), 1.0);
    let c = client(&server);
    c.image(ImageKind::Grey, 0, WAIT).expect("first frame");
    let mut s = raw(server.address());
    // The next frame of a 1 Hz camera is up to a second away; the goodbye is handled now.
    s.write_all(b"1015 0\n1015 0\n1000\n").expect("queries");
    let start = Instant::now();
    let mut rest = Vec::new();
    let _ = s.read_to_end(&mut rest);
    assert!(start.elapsed() < Duration::from_millis(900));
    c.close();
}

#[test]
fn bad_rates_are_refused() {
    for rate_hz in [-1.0, f64::NAN, f64::INFINITY, 1e6] {
        let config = CameraServerConfig {
            bind: "127.0.0.1:0".parse().expect("addr"),
            rate_hz,
            ..CameraServerConfig::default()
        };
        let err = CameraServer::start(config, Box::new(Pattern::source())).err();
        assert_eq!(
            err.map(|e| e.kind()),
            Some(std::io::ErrorKind::InvalidInput),
            "{rate_hz}"
        );
    }
}
