//! Hostile and careless clients over loopback: garbage, unknown codes, overlong lines, bad
//! numbers, a client that never reads, hundreds of connect/disconnect cycles. Each is counted
//! and every other client keeps being served.
mod common;

use std::time::{Duration, Instant};

use common::{Raw, SIP, WAIT, encoder_tag, eventually, pioneer, server_for};

/// A client subscribed to encoders gets `n` fresh readings within the wait.
fn still_served(c: &mut Raw, n: usize) {
    let mut last = 0;
    for _ in 0..n {
        let m = c.next_of(10, WAIT).expect("the watcher is still served");
        let tag = encoder_tag(&m).expect("encoders");
        assert!(tag > last);
        last = tag;
    }
}

#[test]
fn bad_lines_are_counted_and_dropped_and_everyone_is_still_served() {
    let port = pioneer("p2dx", SIP);
    let server = server_for(&port, Duration::from_secs(1), 64);
    let mut watcher = Raw::named(server.address(), "watcher");
    watcher.line("11");
    still_served(&mut watcher, 2);
    let mut bad = Raw::named(server.address(), "bad");
    bad.line("999");
    bad.line("4711 1 2 3");
    bad.line("22 fast 0.0");
    bad.line("23 nan 0.0");
    bad.line("22");
    bad.send(b"\xff\xfe\x00garbage\x01\n");
    bad.line("hello world");
    bad.send(&vec![b'7'; 5000]);
    bad.send(b"\n");
    bad.send(&vec![b'x'; 3000]); // no newline yet
    std::thread::sleep(Duration::from_millis(50));
    bad.send(b"still the same line\n");
    // After all that the same client is served normally.
    bad.line("11");
    let m = bad
        .next_of(10, WAIT)
        .expect("the bad client is still served");
    assert!(encoder_tag(&m).is_some());
    let s = server.stats();
    assert_eq!(s.unknown_codes, 2, "{s:?}");
    assert_eq!(s.bad_numbers, 4, "{s:?}"); // fast, nan, missing v, 'hello'
    assert_eq!(s.not_text, 1, "{s:?}");
    assert_eq!(s.overlong, 2, "{s:?}");
    still_served(&mut watcher, 2);
    // None of it moved the robot.
    assert_eq!(common::robot_state(&port).1, (0.0, 0.0));
    bad.shutdown();
    watcher.shutdown();
}

#[test]
fn codes_of_the_other_server_are_unsupported_not_fatal() {
    let port = pioneer("p2dx", SIP);
    let server = server_for(&port, Duration::from_secs(1), 64);
    let mut c = Raw::named(server.address(), "confused");
    c.line("1017 0");
    c.line("1001");
    c.line("10 1 0.0 0.0 0.0 0"); // a server-to-client message
    c.line("11");
    assert!(c.next_of(10, WAIT).is_some());
    assert_eq!(server.stats().unsupported, 3);
    c.shutdown();
}

#[test]
fn a_client_that_never_reads_loses_its_own_readings_only() {
    // SIPs (and laser scans of 180 readings) every 2 ms fill a stalled client's socket buffers
    // and then its outbox within seconds.
    let port = pioneer("p3dx", Duration::from_millis(2));
    let server = server_for(&port, Duration::from_secs(1), 8);
    let mut stalled = Raw::named(server.address(), "stalled");
    for code in [2, 8, 11, 14, 27] {
        stalled.line(&code.to_string());
    }
    let mut watcher = Raw::named(server.address(), "watcher");
    watcher.line("11");
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut received = 0u64;
    while server.stats().messages_dropped == 0 && Instant::now() < deadline {
        if watcher.next_of(10, WAIT).is_some() {
            received += 1;
        }
    }
    assert!(server.stats().messages_dropped > 0, "{:?}", server.stats());
    assert!(received > 0);
    // The watcher keeps up while the stalled one is dropping.
    still_served(&mut watcher, 20);
    stalled.shutdown();
    watcher.shutdown();
}

#[test]
fn hundreds_of_connect_disconnect_cycles_leave_no_client_behind() {
    let port = pioneer("p2dx", SIP);
    let server = server_for(&port, Duration::from_secs(1), 64);
    let mut watcher = Raw::named(server.address(), "watcher");
    watcher.line("11");
    for i in 0..300 {
        let mut c = Raw::connect(server.address());
        match i % 4 {
            // Gone before the name.
            0 => {}
            // Half a name.
            1 => c.send(b"half"),
            // A name, a subscription, gone without goodbye.
            2 => {
                c.send(&dsh_proto::jde::encode_name("cycler"));
                c.line("2");
                c.line("22 100.0 0.0");
            }
            // A polite goodbye.
            _ => {
                c.send(&dsh_proto::jde::encode_name("polite"));
                c.line("0");
            }
        }
        c.shutdown();
    }
    assert!(
        eventually(Duration::from_secs(10), || {
            let s = server.stats();
            s.connections == 301 && s.disconnects == 300 && s.active == 1
        }),
        "{:?}",
        server.stats()
    );
    let s = server.stats();
    assert_eq!(s.handshakes, 1 + 150);
    assert_eq!(s.name_failures, 150);
    still_served(&mut watcher, 3);
    // Every commander left: the robot is stopped.
    assert!(eventually(WAIT, || common::robot_state(&port).1.0.abs() < 1e-9));
    watcher.shutdown();
}
