//! End to end over loopback TCP: a client that follows ARIA's connection sequence step by step
//! (pioneer-protocol.md 4.2) connects, drives, reads odometry and sonar from SIPs, sees the
//! robot move in the world, disconnects and reconnects.
mod common;

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use common::{Client, Odometer, Recv, start_port};
use dsh_proto::p2os::{Command, FLAG_MOTORS, FLAG_SONAR};
use dsh_sim::RobotId;

#[test]
fn aria_connects_drives_disconnects_and_reconnects() {
    let port = start_port("p3dx", 1, Some(Duration::from_secs(2)));
    let addr = port.addresses()[0];
    let world = port.world();
    let start_pose = world.lock().unwrap().robot(RobotId(0)).unwrap().pose();

    // 1. Open TCP; the server says nothing until spoken to.
    let mut aria = Client::connect(addr);
    assert!(
        matches!(aria.recv(Duration::from_millis(300)), Recv::Timeout),
        "unsolicited bytes"
    );

    // 1–2. SYNC0/1/2; name, class and subclass from the SYNC2 reply.
    let reply = aria.sync();
    assert_eq!(reply.name, "MobileSim");
    assert_eq!(reply.class, "Pioneer");
    assert_eq!(reply.subclass.to_lowercase(), "p3dx");

    // No SIPs before OPEN.
    assert!(
        matches!(aria.recv(Duration::from_millis(300)), Recv::Timeout),
        "SIP before OPEN"
    );

    // 3–4. OPEN 1, CONFIG 1 until the CONFIGpac; serial SIM marks a simulator.
    let config = aria.open_and_config().expect("CONFIGpac within 1 s");
    assert_eq!(config.serial_number, "SIM");
    assert_eq!(config.robot_subtype, "p3dx");
    assert_eq!(config.watchdog_ms, 2000);
    assert_eq!(config.sip_cycle_ms, 100);
    // The p3dx model caps speed at 1 m/s; the CONFIGpac reports the limit in force.
    assert_eq!(config.trans_vel_max, 1000);

    // 6. Follow-up traffic: BATTERYINFO (must not end anything), ENABLE, the limits.
    aria.send(&Command::Unknown {
        command: 62,
        payload: vec![0x3B, 1, 0],
    });
    aria.send(&Command::Enable(true));
    aria.send(&Command::SetV(i32::from(config.trans_vel_max)));
    aria.send(&Command::SetA(i32::from(config.trans_accel)));
    aria.send(&Command::SetA(-i32::from(config.trans_decel)));
    aria.send(&Command::SetRv(i32::from(config.rot_vel_max)));
    aria.send(&Command::SetRa(i32::from(config.rot_accel)));
    aria.send(&Command::SetRa(-i32::from(config.rot_decel)));

    let first = aria.next_sip();
    assert_eq!(first.flags & FLAG_MOTORS, FLAG_MOTORS);
    assert_eq!(first.flags & FLAG_SONAR, FLAG_SONAR);
    let mut odo = Odometer::new(0.485);
    odo.update(&first);
    assert!(
        odo.x_mm.abs() < 1.0 && odo.y_mm.abs() < 1.0,
        "new session starts at 0,0"
    );

    // Drive: VEL 300 re-sent every 400 ms (ARIA refreshes at least every 500 ms).
    let mut discs = BTreeSet::new();
    let mut partial_sip = false;
    let mut sips = 0;
    let mut last_refresh = Instant::now() - Duration::from_secs(1);
    let deadline = Instant::now() + Duration::from_secs(15);
    while odo.x_mm < 300.0 && Instant::now() < deadline {
        if last_refresh.elapsed() >= Duration::from_millis(400) {
            aria.send(&Command::Vel(300));
            aria.send(&Command::RVel(0));
            last_refresh = Instant::now();
        }
        let sip = aria.next_sip();
        sips += 1;
        odo.update(&sip);
        for &(index, range) in &sip.sonar {
            assert!(index < 16, "disc {index}");
            // RangeConvFactor 1.0 on a p3dx: mm, within 0.1–5 m.
            assert!((100..=5000).contains(&range), "range {range}");
            discs.insert(index);
        }
        partial_sip |= !sip.sonar.is_empty() && sip.sonar.len() < 16;
    }
    assert!(
        odo.x_mm >= 300.0,
        "odometry reached {} mm after {sips} SIPs",
        odo.x_mm
    );
    // SIPs carry only the discs fired since the last one, yet every disc reports in time.
    assert!(partial_sip, "every SIP carried all 16 discs");
    assert_eq!(discs.len(), 16, "discs seen: {discs:?}");

    // The true pose moved forward along the robot's heading in the shared world.
    let pose = world.lock().unwrap().robot(RobotId(0)).unwrap().pose();
    let travelled = (pose.x - start_pose.x) * start_pose.theta.cos()
        + (pose.y - start_pose.y) * start_pose.theta.sin();
    assert!(travelled > 0.25, "true pose moved {travelled} m");
    let sip = aria.next_sip();
    assert!(sip.left_vel > 0 && sip.right_vel > 0, "moving: {sip:?}");

    // 7. On exit: ENABLE 0, CLOSE 1; the server ends the session and closes the socket.
    aria.send(&Command::Enable(false));
    aria.send(&Command::Close(Some(1)));
    assert!(
        aria.closed_within(Duration::from_secs(2)),
        "socket still open after CLOSE"
    );
    let v = world.lock().unwrap().robot(RobotId(0)).unwrap().commands();
    assert_eq!(
        v.0,
        dsh_sim::TransCommand::Velocity(0.0),
        "robot left driving"
    );

    // Reconnect: a new session, odometry from zero again.
    let mut again = Client::connect(addr);
    assert_eq!(again.sync().subclass, "p3dx");
    again.send(&Command::Open(Some(1)));
    let sip = again.next_sip();
    let mut odo = Odometer::new(0.485);
    odo.update(&sip);
    assert!(odo.x_mm.abs() < 1.0, "odometry not reset: {} mm", odo.x_mm);
    // It is still the same robot, still away from its start.
    let pose = world.lock().unwrap().robot(RobotId(0)).unwrap().pose();
    assert!((pose.x - start_pose.x).hypot(pose.y - start_pose.y) > 0.25);

    let stats = port.stats(0).expect("stats");
    assert_eq!(stats.connections, 2);
    assert_eq!(stats.handshakes, 2);
    assert_eq!(stats.bad_checksum + stats.truncated + stats.oversized, 0);
    assert!(
        stats.unknown_commands >= 1,
        "BATTERYINFO counted as unknown"
    );
    // Stopping the port ends the session and closes the listening socket.
    let mut port = port;
    port.stop();
    assert!(
        again.closed_within(Duration::from_secs(2)),
        "session survived stop()"
    );
    assert!(
        std::net::TcpStream::connect(addr).is_err(),
        "still listening after stop()"
    );
}
