//! The clients against hand-written servers over loopback: what a JDE server sends is read
//! correctly, and what a broken or hostile one sends (garbage, huge image headers, a close
//! mid-image) ends in an error, never a hang or a panic.
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::thread;
use std::time::Duration;

use dsh_net::client::{OculoClient, OtosClient, parse_address};
use dsh_proto::jde::{ImageKind, NAME_LEN, Stream};

const WAIT: Duration = Duration::from_secs(3);

/// A one-client server that reads the name and the first line, then runs `script`.
fn server(script: impl FnOnce(TcpStream, String) + Send + 'static) -> std::net::SocketAddr {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let addr = listener.local_addr().expect("addr");
    thread::spawn(move || {
        let (mut s, _) = listener.accept().expect("accept");
        let mut name = [0u8; NAME_LEN];
        s.read_exact(&mut name).expect("name");
        let mut line = Vec::new();
        let mut b = [0u8; 1];
        while s.read(&mut b).is_ok_and(|n| n == 1) && b[0] != b'\n' {
            line.push(b[0]);
        }
        script(s, String::from_utf8_lossy(&line).into_owned());
    });
    addr
}

#[test]
fn addresses_parse_with_or_without_a_scheme() {
    let a = parse_address("otos://127.0.0.1:3000").expect("otos");
    assert_eq!(a.port(), 3000);
    assert_eq!(
        parse_address("127.0.0.1:3001/").expect("plain").port(),
        3001
    );
    assert!(parse_address("otos://nohost").is_err());
}

#[test]
fn otos_readings_are_kept_per_disc_and_bad_lines_skipped() {
    let addr = server(|mut s, first| {
        assert_eq!(first, "2");
        s.write_all(b"garbage\n1 5 0 1000.0 3 250.5\n\xff\xff\n1 6 3 300.0\n")
            .expect("write");
        s.write_all(b"10 9 1.5 -2.0 90.00000 123\n26 1 10 20 30\n")
            .expect("write");
        thread::sleep(Duration::from_millis(300));
    });
    let c = OtosClient::connect(addr, "test", WAIT).expect("connect");
    c.subscribe(Stream::Sonar).expect("subscribe");
    let s = c.wait_for(WAIT, |s| s.laser.is_some());
    assert_eq!(s.sonar[&0].value, 1000.0);
    assert_eq!((s.sonar[&3].value, s.sonar[&3].tag), (300.0, 6));
    assert_eq!(s.encoders.expect("encoders").value, (1.5, -2.0, 90.0, 123));
    assert_eq!(s.laser.expect("laser").value, vec![10, 20, 30]);
    assert_eq!(s.updates, 4);
    let s = c.wait_for(WAIT, |s| !s.connected);
    assert!(!s.connected, "the close is seen");
    c.close();
}

#[test]
fn a_huge_image_header_or_a_close_mid_image_is_an_error_not_a_hang() {
    let addr = server(|mut s, first| {
        assert_eq!(first, "1017 0");
        let _ = s.write_all(b"1018 1 0 100000 100000 3\n");
        thread::sleep(Duration::from_millis(500));
    });
    let c = OculoClient::connect(addr, "test", WAIT).expect("connect");
    let err = c.image(ImageKind::RgbSif, 0, WAIT).expect_err("refused");
    assert_eq!(err.kind(), std::io::ErrorKind::ConnectionAborted);
    c.close();
    let addr = server(|mut s, _| {
        let _ = s.write_all(b"1018 1 0 320 240 3\n");
        let _ = s.write_all(&[0u8; 1000]);
    });
    let c = OculoClient::connect(addr, "test", WAIT).expect("connect");
    assert!(c.image(ImageKind::RgbSif, 0, WAIT).is_err());
    c.close();
}

#[test]
fn an_image_split_across_reads_and_followed_by_lines_arrives_whole() {
    let addr = server(|mut s, first| {
        assert_eq!(first, "1019 2");
        let mut bytes = b"1020 7 2 2 2 3\n".to_vec();
        bytes.extend(1..=12u8);
        bytes.extend_from_slice(b"1003 1 10.0 -5.0\n");
        for chunk in bytes.chunks(5) {
            s.write_all(chunk).expect("write");
            thread::sleep(Duration::from_millis(5));
        }
        thread::sleep(Duration::from_millis(300));
    });
    let c = OculoClient::connect(addr, "test", WAIT).expect("connect");
    let f = c.image(ImageKind::Rgb, 2, WAIT).expect("frame");
    assert_eq!((f.header.tag, f.header.columns, f.header.rows), (7, 2, 2));
    assert_eq!(f.data, (1..=12).collect::<Vec<u8>>());
    let p = c.wait_pantilt(0, WAIT).expect("the line after the image");
    assert_eq!((p.pan_deg, p.tilt_deg), (10.0, -5.0));
    c.close();
}

#[test]
fn attention_subscribes_a_stream_while_anyone_attends_to_it() {
    let (lines, heard) = std::sync::mpsc::channel();
    let addr = server(move |s, first| {
        let _ = lines.send(first);
        for line in std::io::BufRead::lines(std::io::BufReader::new(s)) {
            let Ok(line) = line else { break };
            let _ = lines.send(line);
        }
    });
    let c = OtosClient::connect(addr, "test", WAIT).expect("connect");
    let next = |n: usize| -> Vec<String> {
        let mut got: Vec<String> = (0..n)
            .map(|_| heard.recv_timeout(WAIT).expect("a line"))
            .collect();
        got.sort();
        got
    };
    c.attend("localize", &[Stream::Encoders, Stream::Laser])
        .expect("attend");
    assert_eq!(next(2), ["11", "27"]);
    c.attend("collector", &[Stream::Encoders, Stream::Sonar])
        .expect("attend");
    assert_eq!(next(1), ["2"], "encoders are subscribed already");
    c.ignore("localize").expect("ignore");
    assert_eq!(next(1), ["28"], "the collector still reads the encoders");
    let mut now = c.subscribed();
    now.sort_by_key(|s| format!("{s:?}"));
    assert_eq!(now, [Stream::Encoders, Stream::Sonar]);
    c.ignore("localize")
        .expect("ignoring twice changes nothing");
    c.attend("collector", &[]).expect("attend to nothing");
    assert_eq!(next(2), ["12", "3"]);
    assert!(c.subscribed().is_empty());
    c.close();
    assert_eq!(
        next(3),
        ["0", "22 0.0 0.0", "23 0.0 0.0"],
        "goodbye, and nothing more"
    );
}
