//! The oculo protocol over loopback: frames on demand in each kind and byte order, file
//! sources, the pan-tilt unit, and hostile clients (vanishing mid-image, never reading,
//! garbage, hundreds of cycles) while another client keeps getting frames. The camera's pace
//! is tested in `pacing.rs`.
use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use dsh_camera_server::{
    Callback, CameraServer, CameraServerConfig, Frame, FrameSource, MAX_PENDING, Pattern, Still,
    file,
};
use dsh_net::client::OculoClient;
use dsh_proto::jde::{ImageKind, encode_name};

const WAIT: Duration = Duration::from_secs(5);

fn start(source: Box<dyn FrameSource>) -> CameraServer {
    let config = CameraServerConfig {
        bind: "127.0.0.1:0".parse().expect("addr"),
        ..CameraServerConfig::default()
    };
    CameraServer::start(config, source).expect("camera server starts")
}

fn client(server: &CameraServer) -> OculoClient {
    OculoClient::connect(server.address(), "oculoclient", WAIT).expect("connect")
}

fn raw(addr: SocketAddr) -> TcpStream {
    let mut s = TcpStream::connect_timeout(&addr, WAIT).expect("connect");
    s.write_all(&encode_name("raw")).expect("name");
    s
}

fn eventually(mut cond: impl FnMut() -> bool) -> bool {
    let deadline = Instant::now() + WAIT;
    while Instant::now() < deadline {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    cond()
}

#[test]
fn a_colour_frame_is_a_header_and_230400_bytes_in_bgr_order() {
    let server = start(Box::new(Pattern::source()));
    let c = client(&server);
    let f = c.image(ImageKind::RgbSif, 0, WAIT).expect("frame");
    let h = f.header;
    assert_eq!(
        (h.device, h.columns, h.rows, h.bytes_per_pixel),
        (0, 320, 240, 3)
    );
    assert_eq!(f.data.len(), 230_400);
    // Bar 1 of 8 (columns 40..80) is yellow: R=255, G=255, B=0, sent as B, G, R.
    let px = |row: usize, col: usize| &f.data[(row * 320 + col) * 3..][..3];
    assert_eq!(px(10, 50), &[0, 255, 255]);
    // Bar 6 is blue.
    assert_eq!(px(10, 250), &[255, 0, 0]);
    let g = c.image(ImageKind::Grey, 0, WAIT).expect("grey");
    assert_eq!((g.header.bytes_per_pixel, g.data.len()), (1, 76_800));
    assert_eq!(g.data[10 * 320 + 50], 170);
    assert!(g.header.tag > h.tag);
    c.close();
}

#[test]
fn no_frame_comes_without_a_request() {
    let server = start(Box::new(Pattern::source()));
    let mut s = raw(server.address());
    s.write_all(b"1017 0\n").expect("query");
    let mut got = vec![0u8; 0];
    let mut buf = vec![0u8; 65536];
    s.set_read_timeout(Some(Duration::from_millis(300)))
        .expect("timeout");
    while let Ok(n) = s.read(&mut buf) {
        if n == 0 {
            break;
        }
        got.extend_from_slice(&buf[..n]);
    }
    let header = b"1018 1 0 320 240 3\n";
    assert_eq!(&got[..header.len()], header);
    assert_eq!(got.len(), header.len() + 230_400, "one frame, nothing more");
    let _ = s.shutdown(Shutdown::Both);
}

#[test]
fn files_are_served_repeatedly_at_their_size_and_scaled_to_sif() {
    let dir = std::env::temp_dir().join(format!("dsh-oculo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let ppm = dir.join("tiny.ppm");
    let mut bytes = b"P6\n# two pixels\n2 1\n255\n".to_vec();
    bytes.extend_from_slice(&[255, 0, 0, 0, 0, 255]);
    std::fs::write(&ppm, &bytes).expect("write");
    let server = start(Box::new(Still::new(file::load(&ppm).expect("ppm"))));
    let c = client(&server);
    let a = c.image(ImageKind::Rgb, 0, WAIT).expect("native");
    assert_eq!((a.header.columns, a.header.rows), (2, 1));
    assert_eq!(a.data, vec![0, 0, 255, 255, 0, 0]);
    let b = c.image(ImageKind::RgbSif, 0, WAIT).expect("sif");
    assert_eq!(b.data.len(), 230_400);
    assert_eq!(&b.data[..3], &[0, 0, 255]);
    assert_eq!(&b.data[230_397..], &[255, 0, 0]);
    assert!(b.header.tag > a.header.tag);
    // Device 1 does not exist: no frame, counted.
    assert!(
        c.image(ImageKind::RgbSif, 1, Duration::from_millis(300))
            .is_err()
    );
    assert_eq!(server.stats().unsupported, 1);
    c.close();
    let _ = std::fs::remove_dir_all(&dir);
}

/// A camera whose whole image is grey level `pan + 100` (clamped), to see the pan in frames.
fn pan_camera() -> Box<dyn FrameSource> {
    Box::new(Callback::new(
        |device, pan_deg: f64| {
            let v = (pan_deg + 100.0).clamp(0.0, 255.0) as u8;
            (device == 0).then(|| Frame::new(4, 4, vec![v; 48]).expect("frame"))
        },
        true,
    ))
}

#[test]
fn the_pantilt_moves_at_its_speed_streams_encoders_and_pans_the_camera() {
    let server = start(pan_camera());
    let c = client(&server);
    let limits = c.pantilt_limits(WAIT).expect("limits");
    assert_eq!(limits, [158.0, 30.0, -158.0, -46.0, 205.89, 205.89]);
    c.subscribe_pantilt().expect("subscribe");
    let first = c.wait_pantilt(0, WAIT).expect("an encoder reading");
    assert_eq!((first.pan_deg, first.tilt_deg), (0.0, 0.0));
    c.pantilt_position(40.0, -10.0, Some((100.0, 100.0)))
        .expect("move");
    let mut last = first;
    let mut seen_between = false;
    while last.pan_deg < 40.0 {
        let r = c
            .wait_pantilt(last.tag, WAIT)
            .expect("readings keep coming");
        assert!(r.pan_deg >= last.pan_deg);
        seen_between |= r.pan_deg > 0.0 && r.pan_deg < 40.0;
        last = r;
    }
    assert!(seen_between, "the unit moves at 100 deg/s, not at once");
    assert_eq!(last.tilt_deg, -10.0);
    let f = c.image(ImageKind::Rgb, 0, WAIT).expect("frame");
    assert_eq!(f.data[0], 140, "the frame is rendered at the current pan");
    c.close();
}

#[test]
fn pantilt_messages_to_a_camera_without_one_are_unsupported() {
    let server = start(Box::new(Pattern::source()));
    let mut s = raw(server.address());
    s.write_all(b"1006 10.0 0.0 50.0 50.0\n1001\n1004\n22 100.0 0.0\n")
        .expect("send");
    assert!(eventually(|| server.stats().unsupported == 4));
    let _ = s.shutdown(Shutdown::Both);
}

/// `c` still gets whole frames.
fn still_served(c: &OculoClient, n: usize) {
    for _ in 0..n {
        let f = c.image(ImageKind::RgbSif, 0, WAIT).expect("still served");
        assert_eq!(f.data.len(), 230_400);
    }
}

#[test]
fn clients_that_vanish_mid_image_or_never_read_stall_nobody() {
    let server = start(Box::new(Pattern::source()));
    let watcher = client(&server);
    still_served(&watcher, 1);
    // Reads half a frame and disappears.
    for _ in 0..20 {
        let mut s = raw(server.address());
        s.write_all(b"1017 0\n").expect("query");
        let mut half = vec![0u8; 100_000];
        s.read_exact(&mut half).expect("half a frame");
        drop(s);
    }
    // Asks for 200 frames and never reads: four wait their turn (a few more if the camera
    // answers some while the session is still reading them), the rest are dropped.
    let mut greedy = raw(server.address());
    greedy
        .write_all("1017 0\n".repeat(200).as_bytes())
        .expect("queries");
    assert!(
        eventually(|| server.frame_stats().requests_dropped >= 190 - MAX_PENDING as u64),
        "{:?}",
        server.frame_stats()
    );
    still_served(&watcher, 5);
    // Garbage, unknown codes, an overlong line and a bad number on the same connection.
    greedy
        .write_all(b"\x00\x01\x02\n4242\n1017 zero\n")
        .expect("garbage");
    greedy.write_all(&[b'9'; 3000]).expect("overlong");
    greedy.write_all(b"\n").expect("newline");
    assert!(eventually(|| {
        let s = server.stats();
        s.unknown_codes >= 1 && s.bad_numbers >= 1 && s.overlong >= 1
    }));
    still_served(&watcher, 2);
    let _ = greedy.shutdown(Shutdown::Both);
    drop(greedy);
    assert!(
        eventually(|| server.stats().active == 1),
        "{:?}",
        server.stats()
    );
    watcher.close();
}

#[test]
fn hundreds_of_cycles_with_image_requests() {
    let server = start(Box::new(Pattern::source()));
    let watcher = client(&server);
    for i in 0..200 {
        let mut s = TcpStream::connect_timeout(&server.address(), WAIT).expect("connect");
        if i % 2 == 0 {
            let _ = s.write_all(&encode_name("cycler"));
            let _ = s.write_all(b"1017 0\n");
        }
        drop(s);
    }
    assert!(
        eventually(|| {
            let s = server.stats();
            s.connections == 201 && s.disconnects == 200 && s.active == 1
        }),
        "{:?}",
        server.stats()
    );
    still_served(&watcher, 3);
    watcher.close();
}
