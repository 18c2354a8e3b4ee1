//! The robot link: a Pioneer that goes away and comes back on the same address. Clients stay
//! connected through the outage and are served again once the link is back.
mod common;

use std::time::Duration;

use common::{Raw, SIP, WAIT, encoder_tag, eventually, server_for};
use dsh_pioneer::{PioneerPort, PortConfig};
use dsh_robot_server::{RobotLink, RobotServer, RobotServerConfig};
use dsh_sim::{RobotModel, World, WorldConfig};

fn port_at(base_port: u16) -> PioneerPort {
    let mut world = World::office(WorldConfig::default());
    world
        .add_robot_at_home(RobotModel::by_name("p3dx").expect("model"))
        .expect("robot");
    let config = PortConfig {
        base_port,
        watchdog: None,
        ..PortConfig::default()
    };
    PioneerPort::start(world, config).expect("port starts")
}

#[test]
fn the_link_reconnects_and_clients_are_served_again() {
    let mut first = port_at(0);
    let address = first.addresses()[0];
    let server = server_for(&first, Duration::from_secs(1), 64);
    let mut c = Raw::named(server.address(), "patient");
    c.line("11");
    assert!(c.next_of(10, WAIT).is_some());
    first.stop();
    assert!(eventually(WAIT, || !server.link_stats().connected));
    assert_eq!(server.link_stats().disconnects, 1);
    // Drain what was queued before the outage.
    while c.next_line(SIP * 3).is_some() {}
    let _second = port_at(address.port());
    assert!(eventually(Duration::from_secs(10), || server
        .link_stats()
        .connected));
    let m = c
        .next_of(10, WAIT)
        .expect("served again after the reconnection");
    assert!(encoder_tag(&m).is_some());
    assert_eq!(server.link_stats().connections, 2);
    assert!(!c.closed);
    c.shutdown();
}

#[test]
fn start_fails_when_no_robot_answers() {
    // A listener that accepts and never answers the SYNC handshake.
    let silent = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let mut config = RobotServerConfig::new(RobotLink::Tcp(
        silent.local_addr().expect("addr").to_string(),
    ));
    config.bind = "127.0.0.1:0".parse().expect("addr");
    config.connect_timeout = Duration::from_millis(800);
    let err = RobotServer::start(config)
        .err()
        .expect("no robot, no server");
    assert_eq!(err.kind(), std::io::ErrorKind::TimedOut);
    let mut config = RobotServerConfig::new(RobotLink::Tcp("127.0.0.1:1".into()));
    config.connect_timeout = Duration::from_millis(500);
    assert!(RobotServer::start(config).is_err());
}
