//! Bad input over real sockets: garbage, bad checksums, oversized counts, cut-off packets and
//! bad arguments are dropped and counted while the session keeps working; a second client is
//! turned away; the watchdog stops a silent client's robot and the next packet resumes it.
mod common;

use std::time::Duration;

use common::{Client, Recv, eventually, opened, start_port};
use dsh_proto::p2os::{Command, Packet, ServerPacket};

#[test]
fn garbage_and_bad_packets_are_counted_and_the_session_goes_on() {
    let port = start_port("p2dx", 1, None);
    let mut c = opened(port.addresses()[0]);

    // Garbage before any header.
    c.send_raw(b"hello, robot\x00\x01\xFB");
    // A VEL packet with its checksum broken.
    let mut bad = Command::Vel(500).to_bytes();
    let last = bad.len() - 1;
    bad[last] ^= 0xFF;
    c.send_raw(&bad);
    // A count over 200 and a count below 3.
    c.send_raw(&[0xFA, 0xFB, 0xF0, 0x0B, 0x3B]);
    c.send_raw(&[0xFA, 0xFB, 0x02, 0x00, 0x00]);
    // A known command with an argument it cannot use (VEL with a string).
    c.send(&Command::Unknown {
        command: 11,
        payload: vec![0x2B, 2, b'h', b'i'],
    });
    // A packet cut off, then silence past ARIA's 100 ms inter-byte limit.
    let cut = Command::Vel(500).to_bytes();
    c.send_raw(&cut[..5]);
    std::thread::sleep(Duration::from_millis(250));

    // None of that moved the robot: motion only from a good packet.
    let sip = c.next_sip();
    assert_eq!((sip.left_vel, sip.right_vel), (0, 0));
    c.send(&Command::Vel(200));
    let moving = eventually(Duration::from_secs(5), || {
        let sip = c.next_sip();
        sip.left_vel > 0 && sip.right_vel > 0
    });
    assert!(moving, "session stopped working after bad input");

    let stats = port.stats(0).expect("stats");
    assert!(stats.garbage_bytes >= 12, "{stats:?}");
    assert!(stats.bad_checksum >= 1, "{stats:?}");
    assert_eq!(stats.oversized, 1, "{stats:?}");
    assert_eq!(stats.undersized, 1, "{stats:?}");
    assert_eq!(stats.bad_arguments, 1, "{stats:?}");
    assert_eq!(stats.truncated, 1, "{stats:?}");
    // The server never answered a bad packet with something the client could not read.
    assert_eq!(c.decoder_rejects(), 0);
}

#[test]
fn random_bytes_do_not_end_the_session() {
    let port = start_port("p2dx", 1, None);
    let mut c = opened(port.addresses()[0]);
    let mut x = 0x2545_F491_4F6C_DD1Du64;
    let mut junk = Vec::with_capacity(64 * 1024);
    for _ in 0..64 * 1024 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        junk.push(x as u8);
    }
    c.send_raw(&junk);
    // A PULSE after the junk flushes any half-started candidate through the decoder.
    std::thread::sleep(Duration::from_millis(150));
    c.send(&Command::Pulse);
    let alive = eventually(Duration::from_secs(3), || {
        !matches!(
            c.recv(Duration::from_millis(200)),
            Recv::Closed | Recv::Timeout
        )
    });
    assert!(alive, "no SIPs after random bytes");
    assert!(port.stats(0).expect("stats").garbage_bytes > 60_000);
}

#[test]
fn a_second_client_is_turned_away_while_the_first_is_served() {
    let port = start_port("p2dx", 1, None);
    let addr = port.addresses()[0];
    let mut first = opened(addr);
    let mut second = Client::connect(addr);
    second.send(&Command::Sync0);
    assert!(
        second.closed_within(Duration::from_secs(2)),
        "second client was served"
    );
    first.next_sip();
    assert_eq!(port.stats(0).expect("stats").refused, 1);
    // Once the first leaves (the server notices within one read timeout), a new client is served.
    drop(first);
    let served = eventually(Duration::from_secs(3), || {
        let mut c = Client::connect(addr);
        c.send(&Command::Sync0);
        matches!(
            c.recv(Duration::from_millis(500)),
            Recv::Packet(ServerPacket::SyncEcho(0))
        )
    });
    assert!(served, "port did not take a new client");
}

#[test]
fn a_client_that_never_syncs_gets_no_answer_to_other_commands() {
    let port = start_port("p2dx", 1, None);
    let mut c = Client::connect(port.addresses()[0]);
    c.send(&Command::Vel(300));
    c.send_raw(&Packet::new(0x32, vec![1, 2, 3]).to_bytes());
    assert!(
        matches!(c.recv(Duration::from_millis(400)), Recv::Timeout),
        "answered before SYNC"
    );
    // The handshake still works afterwards.
    assert_eq!(c.sync().class, "Pioneer");
}

#[test]
fn the_watchdog_stops_a_silent_client_and_the_next_packet_resumes() {
    let port = start_port("p2dx", 1, Some(Duration::from_millis(600)));
    let mut c = opened(port.addresses()[0]);
    c.send(&Command::Vel(250));
    assert!(
        eventually(Duration::from_secs(5), || c.next_sip().left_vel > 100),
        "robot never got going"
    );
    // Silence: SIPs keep coming, the robot comes to a stop.
    assert!(
        eventually(Duration::from_secs(6), || {
            let s = c.next_sip();
            s.left_vel == 0 && s.right_vel == 0
        }),
        "watchdog did not stop the robot"
    );
    assert_eq!(port.stats(0).expect("stats").watchdog_stops, 1);
    // Any packet resumes the last set-point (ARCOS behaviour).
    c.send(&Command::Pulse);
    assert!(
        eventually(Duration::from_secs(5), || {
            c.send(&Command::Pulse);
            c.next_sip().left_vel > 100
        }),
        "set-point not resumed"
    );
    assert_eq!(port.stats(0).expect("stats").watchdog_stops, 1);
}
