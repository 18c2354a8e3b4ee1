//! The server plumbing under link faults (issue 24): a client that stops reading is dropped
//! once its writes stall (counted, its threads end), one that sends half a line and goes
//! silent is dropped after the half-line timeout, and everyone else is served meanwhile.
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::Arc;
use std::time::{Duration, Instant};

use dsh_net::server::{ClientId, Flow, Outbox, Server, ServerOptions, Service};
use dsh_proto::jde::{Message, encode_name};

/// Answers every message with a 256 KiB message: a client that stops reading fills its
/// socket's buffers in a few lines.
struct Flood;

impl Service for Flood {
    type Client = Outbox;

    fn connected(&self, _id: ClientId, _name: &str, outbox: Outbox) -> Outbox {
        outbox
    }

    fn message(&self, outbox: &mut Outbox, _message: Message) -> Flow {
        let mut big = vec![b'x'; 256 * 1024];
        big.push(b'\n');
        outbox.send(big.into());
        Flow::Continue
    }

    fn disconnected(&self, _outbox: Outbox) {}
}

fn start() -> Server {
    let mut options = ServerOptions::new("127.0.0.1:0".parse().expect("addr"), "faults");
    options.write_stall = Duration::from_millis(300);
    options.half_line = Duration::from_millis(500);
    Server::start(options, Arc::new(Flood)).expect("server starts")
}

fn named(addr: SocketAddr) -> TcpStream {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.write_all(&encode_name("test")).expect("name");
    s
}

fn eventually(timeout: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    cond()
}

/// A well-behaved client gets its answer.
fn served(addr: SocketAddr) -> bool {
    let mut s = named(addr);
    s.write_all(b"1000\n").expect("line");
    s.set_read_timeout(Some(Duration::from_secs(3)))
        .expect("timeout");
    let mut got = 0;
    let mut buf = vec![0u8; 64 * 1024];
    while got < 256 * 1024 {
        match s.read(&mut buf) {
            Ok(0) | Err(_) => return false,
            Ok(n) => got += n,
        }
    }
    true
}

#[test]
fn a_client_that_stops_reading_is_dropped_once_its_writes_stall() {
    let server = start();
    let mut deaf = named(server.address());
    // Asks for 64 MiB and reads none of it.
    for _ in 0..256 {
        if deaf.write_all(b"1000\n").is_err() {
            break;
        }
    }
    assert!(
        eventually(Duration::from_secs(5), || server.stats().stalled == 1),
        "{:?}",
        server.stats()
    );
    assert!(
        eventually(Duration::from_secs(2), || server.stats().active == 0),
        "its session ended"
    );
    assert!(served(server.address()), "the next client is served");
}

#[test]
fn half_a_line_then_silence_ends_the_session() {
    let server = start();
    let mut half = named(server.address());
    half.write_all(b"10").expect("half a line");
    assert!(eventually(Duration::from_secs(1), || server.stats().active == 1));
    let started = Instant::now();
    assert!(
        eventually(Duration::from_secs(3), || server.stats().half_lines == 1),
        "{:?}",
        server.stats()
    );
    let took = started.elapsed();
    assert!(took >= Duration::from_millis(350), "too soon: {took:?}");
    assert!(eventually(Duration::from_secs(1), || server.stats().active == 0));
    // A client that is silent between whole lines is not dropped.
    let mut quiet = named(server.address());
    quiet.write_all(b"1000\n").expect("line");
    std::thread::sleep(Duration::from_millis(900));
    assert_eq!(server.stats().half_lines, 1);
    assert!(served(server.address()));
}
