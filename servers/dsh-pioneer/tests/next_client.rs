//! The port serves the next client at once (issue 24): a connection that closes without a word,
//! or stays silent, does not make the client after it fail; a second client of a busy robot is
//! told why it is turned away.
mod common;

use std::io::Read;
use std::net::{Shutdown, TcpStream};
use std::time::{Duration, Instant};

use common::{Client, Recv, start_port};
use dsh_proto::p2os::{Command, ServerPacket};

/// ARIA's first step: SYNC0, answered within 100 ms.
fn served_at_once(addr: std::net::SocketAddr) -> Duration {
    let started = Instant::now();
    let mut c = Client::connect(addr);
    c.send(&Command::Sync0);
    match c.recv(Duration::from_millis(500)) {
        Recv::Packet(ServerPacket::SyncEcho(0)) => {}
        other => panic!("no SYNC0 echo within 500 ms: {other:?}"),
    }
    let took = started.elapsed();
    // The rest of the handshake works too.
    assert_eq!(c.sync().class, "Pioneer");
    took
}

#[test]
fn a_probe_that_closes_at_once_then_a_client_three_times() {
    let port = start_port("p2dx", 1, None);
    let addr = port.addresses()[0];
    for round in 0..3 {
        let probe = TcpStream::connect(addr).expect("probe");
        probe.shutdown(Shutdown::Both).expect("close");
        drop(probe);
        let took = served_at_once(addr);
        assert!(
            took < Duration::from_millis(100),
            "round {round}: served after {took:?}"
        );
    }
    assert_eq!(port.stats(0).expect("stats").refused, 0);
}

#[test]
fn a_silent_probe_that_stays_does_not_hold_the_robot() {
    let port = start_port("p2dx", 1, None);
    let addr = port.addresses()[0];
    for round in 0..3 {
        let _probe = TcpStream::connect(addr).expect("probe");
        std::thread::sleep(Duration::from_millis(30)); // the probe's session has started
        let took = served_at_once(addr);
        assert!(
            took < Duration::from_millis(100),
            "round {round}: served after {took:?}"
        );
    }
}

#[test]
fn a_silent_client_is_dropped_after_the_short_handshake_timeout() {
    let port = start_port("p2dx", 1, None);
    let mut silent = TcpStream::connect(port.addresses()[0]).expect("connect");
    silent
        .set_read_timeout(Some(Duration::from_secs(5)))
        .expect("timeout");
    let started = Instant::now();
    let mut buf = [0u8; 16];
    let n = silent.read(&mut buf).unwrap_or(0);
    assert_eq!(n, 0, "a silent client got bytes");
    let took = started.elapsed();
    assert!(
        took < Duration::from_secs(3) && took >= Duration::from_millis(500),
        "dropped after {took:?}"
    );
    assert_eq!(port.stats(0).expect("stats").handshake_timeouts, 1);
}

#[test]
fn a_second_client_is_told_the_robot_is_busy() {
    let port = start_port("p2dx", 1, None);
    let addr = port.addresses()[0];
    let mut first = common::opened(addr);
    let mut second = TcpStream::connect(addr).expect("connect");
    second
        .set_read_timeout(Some(Duration::from_secs(2)))
        .expect("timeout");
    let mut text = String::new();
    second.read_to_string(&mut text).expect("read until closed");
    assert!(text.contains("busy"), "the second client read {text:?}");
    first.next_sip();
    assert_eq!(port.stats(0).expect("stats").refused, 1);
}
