//! `OtosSensors` against a hand-written otos server: what it subscribes to while awake, where
//! it places the sonar and laser readings (at the odometry of the SIP they came with, in the
//! origin's frame), and its errors (a closed connection, a robot with no laser).

use std::f64::consts::FRAC_PI_2;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, channel};
use std::thread;
use std::time::Duration;

use dsh_localize::{LocalizeConfig, Mcl, OtosSensors, Reading, SensorModel, Sensors};
use dsh_net::client::{LinkOptions, OtosClient};
use dsh_proto::jde::NAME_LEN;
use dsh_sim::Pose;

const WAIT: Duration = Duration::from_secs(3);

/// An otos server for one client: what the client sends comes out of the receiver, what the
/// test writes to the stream goes to the client.
fn server() -> (Arc<OtosClient>, TcpStream, Receiver<String>) {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let addr = listener.local_addr().expect("addr");
    let (sent, lines) = channel();
    let (give, stream) = channel();
    thread::spawn(move || {
        let (mut s, _) = listener.accept().expect("accept");
        s.read_exact(&mut [0u8; NAME_LEN]).expect("name");
        give.send(s.try_clone().expect("clone")).expect("stream");
        for line in BufReader::new(s).lines().map_while(Result::ok) {
            let _ = sent.send(line);
        }
    });
    // One connection, closed when the test closes it; the test writes readings when it likes.
    let options = LinkOptions {
        silence: Duration::from_secs(3600),
        ..LinkOptions::once(WAIT)
    };
    let client = OtosClient::connect_with(addr, "test", options).expect("connect");
    (Arc::new(client), stream.recv().expect("stream"), lines)
}

fn lines(heard: &Receiver<String>, n: usize) -> Vec<String> {
    let mut got: Vec<String> = (0..n)
        .map(|_| heard.recv_timeout(WAIT).expect("a line"))
        .collect();
    got.sort();
    got
}

/// Sends `text` and waits until the client has stored `updates` readings.
fn send(client: &OtosClient, to: &mut TcpStream, text: &str, updates: u64) {
    to.write_all(text.as_bytes()).expect("write");
    let s = client.wait_for(WAIT, |s| s.updates >= updates);
    assert_eq!(s.updates, updates, "after {text:?}");
}

fn mcl(model: SensorModel) -> Mcl {
    let config = LocalizeConfig::at(model, Pose::new(2.0, 2.0, 0.0), [0.1, 0.1, 0.05]);
    Mcl::new(&dsh_sim::default_world::office(), false, config).expect("filter")
}

fn read(sensors: &mut OtosSensors, mcl: &Mcl) -> Reading {
    sensors.read(mcl).expect("read").expect("odometry")
}

fn close(a: &Pose, b: &Pose) -> bool {
    (a.x - b.x).abs() < 1e-9 && (a.y - b.y).abs() < 1e-9 && (a.theta - b.theta).abs() < 1e-9
}

const ORIGIN: Pose = Pose {
    x: 1.0,
    y: 2.0,
    theta: FRAC_PI_2,
};

#[test]
fn sonar_readings_are_placed_at_the_encoders_of_their_sip() {
    let (client, mut to, heard) = server();
    let mut sensors = OtosSensors::new(Arc::clone(&client), ORIGIN);
    let mcl = mcl(SensorModel::Sonar);
    sensors
        .attend("localize", SensorModel::Sonar)
        .expect("attend");
    assert_eq!(lines(&heard, 2), ["11", "2"], "encoders and sonar");
    assert!(
        sensors.read(&mcl).expect("read").is_none(),
        "no odometry yet"
    );
    // One SIP (its sonar, then its encoders), and the next one's sonar without its encoders.
    let sips = "10 1 0.0 0.0 0.0 1000000\n1 1 0 1000.0 3 2000.0\n10 2 100.0 0.0 0.0 1100000\n\
                1 2 5 3000.0\n";
    send(&client, &mut to, sips, 4);
    let r = read(&mut sensors, &mcl);
    assert!(close(
        &r.odometry,
        &ORIGIN.compose(&Pose::new(0.1, 0.0, 0.0))
    ));
    assert!((r.time - 1.1).abs() < 1e-9);
    let fresh: Vec<_> = r.fresh.iter().map(|f| (f.disc, f.range, f.time)).collect();
    assert_eq!(fresh, [(0, 1.0, 1.1), (3, 2.0, 1.1)]);
    send(&client, &mut to, "10 3 200.0 0.0 0.0 1200000\n", 5);
    let fresh: Vec<_> = read(&mut sensors, &mcl)
        .fresh
        .iter()
        .map(|f| (f.disc, f.range, f.time))
        .collect();
    assert_eq!(
        fresh,
        [(5, 3.0, 1.2)],
        "the waiting reading, once its encoders came"
    );
    assert!(
        read(&mut sensors, &mcl).fresh.is_empty(),
        "each reading once"
    );
    sensors.ignore("localize").expect("ignore");
    assert_eq!(lines(&heard, 2), ["12", "3"]);
    to.shutdown(Shutdown::Both).expect("close");
    client.wait_for(WAIT, |s| s.closed);
    let err = sensors.read(&mcl).expect_err("closed");
    assert!(err.contains("closed"), "{err}");
}

#[test]
fn a_scan_is_placed_at_the_encoders_before_it() {
    let (client, mut to, heard) = server();
    let mut sensors = OtosSensors::new(Arc::clone(&client), ORIGIN);
    let mcl = mcl(SensorModel::Laser);
    sensors
        .attend("localize", SensorModel::Laser)
        .expect("attend");
    assert_eq!(lines(&heard, 2), ["11", "27"], "encoders and laser");
    let scan = format!("26 1{}\n", " 1500".repeat(180));
    let sip = format!("10 1 0.0 0.0 0.0 1000000\n{scan}10 2 100.0 0.0 0.0 1100000\n");
    send(&client, &mut to, &sip, 3);
    let r = read(&mut sensors, &mcl);
    let scan = r.scan.expect("a scan: the filter is due its first update");
    assert!(close(&r.odometry, &ORIGIN), "at the first SIP's odometry");
    assert_eq!(
        (scan.ranges.len(), scan.ranges[0], scan.time),
        (180, 1.5, 1.0)
    );
    assert!((scan.start_angle + FRAC_PI_2).abs() < 1e-12);
    assert!((scan.step_angle - 1f64.to_radians()).abs() < 1e-12);
    let r = read(&mut sensors, &mcl);
    assert!(r.scan.is_none(), "each scan once");
    assert!(close(
        &r.odometry,
        &ORIGIN.compose(&Pose::new(0.1, 0.0, 0.0))
    ));
}

#[test]
fn a_robot_with_no_laser_is_an_error_once_the_wait_is_over() {
    let (client, mut to, _heard) = server();
    let mut sensors = OtosSensors::new(Arc::clone(&client), Pose::default());
    let mcl = mcl(SensorModel::Laser);
    sensors
        .attend("localize", SensorModel::Laser)
        .expect("attend");
    send(&client, &mut to, "10 1 0.0 0.0 0.0 1000000\n", 1);
    assert!(read(&mut sensors, &mcl).scan.is_none());
    send(&client, &mut to, "10 2 0.0 0.0 0.0 3500000\n", 2);
    assert!(
        sensors.read(&mcl).is_ok(),
        "2.5 s without a scan: still waiting"
    );
    send(&client, &mut to, "10 3 0.0 0.0 0.0 4500000\n", 3);
    let err = sensors.read(&mcl).expect_err("no laser");
    assert!(err.contains("no laser") && err.contains("sonar"), "{err}");
}
