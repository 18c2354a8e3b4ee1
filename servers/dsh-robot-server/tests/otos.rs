//! The otos protocol over loopback against the simulator's Pioneer port: subscriptions, the
//! formats, motors with the sign of w, arbitration, watchdog, limp, goodbye.
mod common;

use std::time::Duration;

use common::{Raw, SIP, WAIT, encoder_tag, eventually, pioneer, robot_state, server_for};
use dsh_net::client::OtosClient;
use dsh_proto::jde::{Message, Stream};
use dsh_robot_server::{RobotLink, RobotServer, RobotServerConfig};

#[test]
fn each_subscribed_stream_is_pushed_in_the_protocol_formats() {
    let port = pioneer("p3dx", SIP);
    let server = server_for(&port, Duration::from_secs(1), 64);
    assert_eq!(server.link_stats().subclass, "p3dx");
    let mut c = Raw::named(server.address(), "basicjde");
    for code in [2, 8, 11, 14, 27] {
        c.line(&code.to_string());
    }
    let Some(Message::Encoders {
        x_mm, theta_deg, ..
    }) = c.next_of(10, WAIT)
    else {
        panic!("no encoders");
    };
    assert!(x_mm.abs() < 5.0 && theta_deg.abs() < 1.0);
    let Some(Message::Sonars { readings, .. }) = c.next_of(1, WAIT) else {
        panic!("no sonar");
    };
    // The room's walls are 5 m away; the ring reads between the body and 5 m.
    assert!(
        readings
            .iter()
            .all(|(i, mm)| *i < 16 && *mm > 100.0 && *mm <= 5100.0)
    );
    let Some(Message::Bumpers { contacts, .. }) = c.next_of(7, WAIT) else {
        panic!("no bumpers");
    };
    assert_eq!(contacts.len(), 10);
    assert!(contacts.iter().all(|(_, on)| !on));
    let Some(Message::Battery { volts, .. }) = c.next_of(13, WAIT) else {
        panic!("no battery");
    };
    assert!((volts - 12.5).abs() < 0.5, "{volts}");
    let Some(Message::Laser { ranges_mm, .. }) = c.next_of(26, WAIT) else {
        panic!("no laser");
    };
    // JDE's 180: the simulator's 181st beam (+90°) is dropped.
    assert_eq!(ranges_mm.len(), 180);
    // Reading 90 looks ahead at the wall 5 m away (laser 18 mm ahead of the centre).
    assert!((ranges_mm[90] - 4982).abs() < 30, "ahead {}", ranges_mm[90]);
    c.shutdown();
}

#[test]
fn the_laser_sends_all_181_readings_when_configured() {
    let port = pioneer("p3dx", SIP);
    let mut config = RobotServerConfig::new(RobotLink::Tcp(port.addresses()[0].to_string()));
    config.bind = "127.0.0.1:0".parse().expect("addr");
    config.laser_181 = true;
    let server = RobotServer::start(config).expect("robot server starts");
    let mut c = Raw::named(server.address(), "laser181");
    c.line("27");
    let Some(Message::Laser { ranges_mm, .. }) = c.next_of(26, WAIT) else {
        panic!("no laser");
    };
    assert_eq!(ranges_mm.len(), 181);
    // Beam 180 looks left (+90°) at the wall 5 m away.
    assert!(
        (ranges_mm[180] - 5000).abs() < 60,
        "left {}",
        ranges_mm[180]
    );
    c.shutdown();
}

#[test]
fn each_reading_arrives_once_and_unsubscribe_stops_the_stream() {
    let port = pioneer("p2dx", SIP);
    let server = server_for(&port, Duration::from_secs(1), 64);
    let mut c = Raw::named(server.address(), "once");
    c.line("11");
    let mut tags = Vec::new();
    while tags.len() < 8 {
        let m = c.next_of(10, WAIT).expect("encoders");
        tags.extend(encoder_tag(&m));
    }
    assert!(tags.windows(2).all(|w| w[1] > w[0]), "tags {tags:?}");
    c.line("12");
    // Lines already queued may still come; after them, nothing.
    std::thread::sleep(SIP * 3);
    while c.next_line(Duration::from_millis(50)).is_some() {}
    assert!(c.next_line(SIP * 4).is_none());
    c.shutdown();
}

#[test]
fn drive_moves_forward_and_positive_w_turns_counter_clockwise() {
    let port = pioneer("p3dx", SIP);
    let server = server_for(&port, Duration::from_secs(1), 64);
    let client = OtosClient::connect(server.address(), "driver", WAIT).expect("connect");
    client.subscribe(Stream::Encoders).expect("subscribe");
    for _ in 0..15 {
        client.drive(300.0, 0.0).expect("drive");
        std::thread::sleep(SIP);
    }
    let (pose, _) = robot_state(&port);
    assert!(
        pose.x > 0.2 && pose.y.abs() < 0.05,
        "after driving: {pose:?}"
    );
    let s = client.wait_for(WAIT, |s| {
        s.encoders.as_ref().is_some_and(|e| e.value.0 > 150.0)
    });
    assert!(s.encoders.expect("encoders").value.0 > 150.0);
    for _ in 0..15 {
        client.drive(0.0, 45.0).expect("turn");
        std::thread::sleep(SIP);
    }
    let (pose, _) = robot_state(&port);
    assert!(pose.theta > 0.3, "positive w turns left: {pose:?}");
    let s = client.wait_for(WAIT, |s| {
        s.encoders.as_ref().is_some_and(|e| e.value.2 > 15.0)
    });
    assert!(s.encoders.expect("encoders").value.2 > 15.0);
    client.close();
    assert!(eventually(WAIT, || robot_state(&port).1 == (0.0, 0.0)));
}

#[test]
fn last_command_wins_and_the_last_commander_leaving_stops_the_robot() {
    let port = pioneer("p3dx", SIP);
    let server = server_for(&port, Duration::from_secs(5), 64);
    let mut a = Raw::named(server.address(), "a");
    let mut b = Raw::named(server.address(), "b");
    a.line("22 200.0 0.0");
    assert!(eventually(WAIT, || robot_state(&port).1.0 > 0.15));
    b.line("22 -100.0 0.0");
    assert!(eventually(WAIT, || robot_state(&port).1.0 < -0.05));
    b.shutdown();
    // a still commands: the last value stays.
    std::thread::sleep(SIP * 5);
    assert!(robot_state(&port).1.0 < -0.05);
    a.line("0");
    assert!(a.closed_within(WAIT), "goodbye closes the connection");
    assert!(eventually(WAIT, || robot_state(&port).1.0.abs() < 1e-9));
    assert!(eventually(WAIT, || server.stats().goodbyes == 1));
}

#[test]
fn a_silent_commander_is_stopped_by_the_watchdog() {
    let port = pioneer("p3dx", SIP);
    let server = server_for(&port, Duration::from_millis(700), 64);
    let mut c = Raw::named(server.address(), "silent");
    c.line("22 250.0 0.0");
    c.line("23 10.0 0.0");
    assert!(eventually(WAIT, || robot_state(&port).1.0 > 0.1));
    assert!(eventually(WAIT, || robot_state(&port).1 == (0.0, 0.0)));
    assert_eq!(server.link_stats().watchdog_stops, 1);
    // The client is still connected and commands again.
    c.line("22 300.0 0.0");
    assert!(eventually(WAIT, || robot_state(&port).1.0 > 0.05));
    c.shutdown();
}

#[test]
fn limp_releases_the_motors_until_the_next_command() {
    let port = pioneer("p3dx", SIP);
    let mut server = server_for(&port, Duration::from_secs(5), 64);
    let mut c = Raw::named(server.address(), "limp");
    c.line("22 300.0 0.0");
    assert!(eventually(WAIT, || robot_state(&port).1.0 > 0.1));
    c.line("24");
    assert!(eventually(WAIT, || robot_state(&port).1.0.abs() < 1e-9));
    c.line("22 200.0 0.0");
    assert!(eventually(WAIT, || robot_state(&port).1.0 > 0.1));
    server.stop();
    // Stopping the server stops the robot.
    assert!(eventually(WAIT, || robot_state(&port).1.0.abs() < 1e-9));
    assert!(c.closed_within(WAIT));
}
