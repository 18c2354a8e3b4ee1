//! The otos client over a link that breaks (issue 24), through dsh-net's fault proxy on the
//! loopback: a 3 s cut, a server restart, a link gone silent. The client notices at once,
//! drops commands meanwhile (counted, not raised, not queued), reconnects, subscribes again to
//! what attention asks for, and its tags and odometry go on; the server's watchdog stopped the
//! robot during the cut.
mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use common::{SIP, WAIT, eventually, pioneer, robot_state, server_for};
use dsh_net::client::OtosClient;
use dsh_net::fault::{Direction, Fault, FaultProxy};
use dsh_proto::jde::Stream;
use dsh_robot_server::{RobotLink, RobotServer, RobotServerConfig};

const WATCHDOG: Duration = Duration::from_millis(500);

fn encoders(c: &OtosClient) -> (u64, (f64, f64, f64, u64)) {
    let e = c.state().encoders.expect("encoders");
    (e.tag, e.value)
}

/// Resends the client's command every 100 ms, as a JDE motors schema (and `NetworkRobot`) do.
struct Resender(Arc<AtomicBool>, Option<JoinHandle<()>>);

impl Resender {
    fn start(c: &Arc<OtosClient>) -> Resender {
        let stop = Arc::new(AtomicBool::new(false));
        let (c, flag) = (Arc::clone(c), Arc::clone(&stop));
        let t = thread::spawn(move || {
            while !flag.load(Ordering::Relaxed) {
                c.resend().expect("a resend is no error, link up or not");
                thread::sleep(Duration::from_millis(100));
            }
        });
        Resender(stop, Some(t))
    }
}

impl Drop for Resender {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
        if let Some(t) = self.1.take() {
            let _ = t.join();
        }
    }
}

/// Waits for a reading newer than the current one; the time it took.
fn fresh_reading(c: &OtosClient, timeout: Duration) -> Option<Duration> {
    let started = Instant::now();
    let before = c.state().updates;
    let s = c.wait_for(timeout, |s| s.updates > before);
    (s.updates > before).then(|| started.elapsed())
}

#[test]
fn a_three_second_cut_is_ridden_out() {
    let port = pioneer("p2dx", SIP);
    let server = server_for(&port, WATCHDOG, 64);
    let proxy = FaultProxy::start(server.address()).expect("proxy");
    let c = Arc::new(OtosClient::connect(proxy.address(), "cut", WAIT).expect("connect"));
    let resender = Resender::start(&c);
    c.attend("test", &[Stream::Encoders, Stream::Sonar])
        .expect("attend");
    assert!(fresh_reading(&c, WAIT).is_some(), "readings before the cut");
    c.drive(300.0, 0.0).expect("drive");
    assert!(
        eventually(WAIT, || robot_state(&port).1.0 > 0.2),
        "the robot moves"
    );
    let (tag_before, _) = encoders(&c);

    proxy.cut(Duration::from_secs(3));
    let cut_at = Instant::now();
    assert!(
        eventually(Duration::from_millis(500), || !c.connected()),
        "the cut is noticed at once"
    );
    let noticed = cut_at.elapsed();
    // Commands during the cut are dropped and counted, never an error, never kept.
    for _ in 0..5 {
        c.drive(400.0, 10.0)
            .expect("a command during a cut is no error");
    }
    assert_eq!(c.dropped_commands(), 5);
    assert_eq!(c.command().0, 0.0, "no command survives the cut");
    assert!(
        c.subscribed().is_empty(),
        "nothing is subscribed while down"
    );
    // The robot server saw its commander go (the proxy closed the connection) and stopped the
    // robot (without a FIN its watchdog does: `a_link_gone_silent...`).
    std::thread::sleep(WATCHDOG + Duration::from_millis(600));
    assert!(proxy.is_cut());
    let (_, (v, w)) = robot_state(&port);
    assert!(v.abs() < 1e-3 && w.abs() < 1e-3, "still moving: {v} {w}");
    let stale = c.since_last_reading().expect("a reading");
    assert!(stale > Duration::from_secs(1), "readings age: {stale:?}");

    assert!(proxy.wait_listening(Duration::from_secs(5)), "the cut ends");
    let back = Instant::now();
    assert!(
        eventually(Duration::from_secs(1), || c.connected()),
        "reconnected"
    );
    let took = fresh_reading(&c, Duration::from_secs(2)).expect("readings flow again");
    let recovery = back.elapsed();
    println!(
        "cut noticed in {noticed:?}, first fresh reading {recovery:?} after the cut ended ({took:?} after connected)"
    );
    assert!(
        recovery < Duration::from_millis(1000),
        "recovered in {recovery:?}"
    );
    let mut now = c.subscribed();
    now.sort_by_key(|s| format!("{s:?}"));
    assert_eq!(
        now,
        [Stream::Encoders, Stream::Sonar],
        "exactly what attention asked for"
    );
    // The first fresh update may be a sonar reading: the encoders' next one comes soon after.
    assert!(
        eventually(Duration::from_secs(1), || encoders(&c).0 > tag_before),
        "tags go on: {tag_before} then {}",
        encoders(&c).0
    );
    assert_eq!(
        c.reanchored(),
        0,
        "the same server's odometry did not restart"
    );
    let stats = c.link_stats();
    // (A reconnection can land in the proxy's backlog as the cut begins, and end at once.)
    assert!(
        stats.connected && stats.connections >= 2 && stats.drops >= 1,
        "{stats:?}"
    );
    assert!(stats.failed_attempts >= 5, "refused meanwhile: {stats:?}");
    assert!(stats.failed_attempts <= 25, "no busy retry: {stats:?}");
    // The robot stays stopped until commanded again, then moves.
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        robot_state(&port).1.0.abs() < 1e-3,
        "an old command was replayed"
    );
    c.drive(200.0, 0.0).expect("drive");
    assert!(
        eventually(WAIT, || robot_state(&port).1.0 > 0.1),
        "commands work again"
    );
    drop(resender);
    c.close();
}

#[test]
fn a_server_restart_is_ridden_out_and_the_odometry_goes_on() {
    let port = pioneer("p2dx", SIP);
    let mut server = server_for(&port, WATCHDOG, 64);
    let at = server.address();
    let c = Arc::new(OtosClient::connect(at, "restart", WAIT).expect("connect"));
    let resender = Resender::start(&c);
    c.attend("test", &[Stream::Encoders]).expect("attend");
    c.drive(400.0, 0.0).expect("drive");
    assert!(eventually(WAIT, || c
        .state()
        .encoders
        .is_some_and(|e| e.value.0 > 300.0)));
    c.drive(0.0, 0.0).expect("stop");
    std::thread::sleep(Duration::from_millis(500));
    let (tag_before, (x_before, y_before, _, t_before)) = encoders(&c);

    server.stop();
    assert!(eventually(Duration::from_millis(500), || !c.connected()));
    std::thread::sleep(Duration::from_millis(300));
    let mut config = RobotServerConfig::new(RobotLink::Tcp(port.addresses()[0].to_string()));
    config.bind = at;
    config.watchdog = WATCHDOG;
    let restarted = RobotServer::start(config).expect("the server starts again on its port");
    assert!(
        eventually(Duration::from_secs(3), || c.connected()),
        "reconnected"
    );
    assert!(fresh_reading(&c, WAIT).is_some(), "readings flow again");
    assert!(
        eventually(WAIT, || c.reanchored() == 1),
        "the new odometry is re-anchored"
    );
    let (tag_after, (x, y, _, t)) = encoders(&c);
    assert!(
        tag_after > tag_before,
        "tags go on: {tag_before} then {tag_after}"
    );
    assert!(t > t_before, "time goes on");
    assert!(
        (x - x_before).abs() < 20.0 && (y - y_before).abs() < 20.0,
        "odometry jumped: ({x_before}, {y_before}) then ({x}, {y})"
    );
    drop(resender);
    c.close();
    drop(restarted);
}

#[test]
fn a_link_gone_silent_is_noticed_and_reconnected() {
    let port = pioneer("p2dx", SIP);
    let server = server_for(&port, WATCHDOG, 64);
    let proxy = FaultProxy::start(server.address()).expect("proxy");
    let c = Arc::new(OtosClient::connect(proxy.address(), "silent", WAIT).expect("connect"));
    let resender = Resender::start(&c);
    c.attend("test", &[Stream::Encoders]).expect("attend");
    assert!(fresh_reading(&c, WAIT).is_some());
    c.drive(300.0, 0.0).expect("drive");
    assert!(
        eventually(WAIT, || robot_state(&port).1.0 > 0.2),
        "the robot moves"
    );
    // No FIN, no error: the bytes just stop coming, both ways.
    proxy.set_fault(Direction::ToClient, Fault::Drop);
    proxy.set_fault(Direction::ToServer, Fault::Drop);
    let started = Instant::now();
    // The server hears no command: its watchdog stops the robot within its timeout.
    assert!(
        eventually(WATCHDOG + Duration::from_millis(300), || server
            .link_stats()
            .watchdog_stops
            >= 1),
        "the watchdog stopped the robot within its timeout"
    );
    assert!(
        eventually(WAIT, || robot_state(&port).1.0.abs() < 1e-3),
        "the robot stands"
    );
    // It reconnects at once (through the same silent proxy): count the drops.
    assert!(
        eventually(Duration::from_secs(3), || c.link_stats().silences >= 1),
        "silence past the limit ends the link"
    );
    let noticed = started.elapsed();
    assert!(
        noticed >= Duration::from_millis(900),
        "too soon: {noticed:?}"
    );
    proxy.set_fault(Direction::ToClient, Fault::Pass);
    proxy.set_fault(Direction::ToServer, Fault::Pass);
    assert!(eventually(Duration::from_secs(2), || c.connected()));
    assert!(fresh_reading(&c, WAIT).is_some(), "readings flow again");
    assert!(c.link_stats().drops >= 1);
    drop(resender);
    c.close();
}

#[test]
fn a_delayed_link_stays_up() {
    let port = pioneer("p2dx", SIP);
    let server = server_for(&port, WATCHDOG, 64);
    let proxy = FaultProxy::start(server.address()).expect("proxy");
    let c = OtosClient::connect(proxy.address(), "slow", WAIT).expect("connect");
    c.attend("test", &[Stream::Encoders]).expect("attend");
    proxy.set_fault(
        Direction::ToClient,
        Fault::Delay(Duration::from_millis(300)),
    );
    std::thread::sleep(Duration::from_secs(2));
    assert!(
        c.connected() && c.link_stats().drops == 0,
        "a slow link is no dead link"
    );
    assert!(fresh_reading(&c, WAIT).is_some());
    c.close();
}
