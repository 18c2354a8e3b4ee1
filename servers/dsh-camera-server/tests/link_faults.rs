//! The oculo client over a link that breaks (issue 24), through dsh-net's fault proxy on the
//! loopback: during a cut a request fails at once (not a hang), and once the link is back
//! frames flow again with their tags still growing; a server silent mid-request ends the link.
use std::time::{Duration, Instant};

use dsh_camera_server::{CameraServer, CameraServerConfig, Pattern};
use dsh_net::client::OculoClient;
use dsh_net::fault::{Direction, Fault, FaultProxy};
use dsh_proto::jde::ImageKind;

const WAIT: Duration = Duration::from_secs(5);

fn start() -> CameraServer {
    let config = CameraServerConfig {
        bind: "127.0.0.1:0".parse().expect("addr"),
        ..CameraServerConfig::default()
    };
    CameraServer::start(config, Box::new(Pattern::source())).expect("camera server starts")
}

fn frames(c: &OculoClient, n: usize) -> Vec<u64> {
    (0..n)
        .map(|_| c.image(ImageKind::Grey, 0, WAIT).expect("frame").header.tag)
        .collect()
}

fn eventually(timeout: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    cond()
}

#[test]
fn frames_flow_again_after_a_cut() {
    let server = start();
    let proxy = FaultProxy::start(server.address()).expect("proxy");
    let c = OculoClient::connect(proxy.address(), "camera", WAIT).expect("connect");
    let before = frames(&c, 3);
    proxy.cut(Duration::from_secs(1));
    assert!(eventually(Duration::from_millis(500), || !c.connected()));
    let asked = Instant::now();
    let err = c
        .image(ImageKind::Grey, 0, WAIT)
        .expect_err("no frame during a cut");
    assert_eq!(err.kind(), std::io::ErrorKind::NotConnected, "{err}");
    assert!(
        asked.elapsed() < Duration::from_millis(50),
        "a request during a cut waits"
    );
    assert!(proxy.wait_listening(Duration::from_secs(3)));
    let back = Instant::now();
    assert!(
        eventually(Duration::from_secs(1), || c.connected()),
        "reconnected"
    );
    let after = frames(&c, 3);
    println!("first frame {:?} after the cut ended", back.elapsed());
    assert!(
        after.windows(2).all(|w| w[1] > w[0]) && after[0] > before[2],
        "tags grow: {before:?} then {after:?}"
    );
    assert!(c.link_stats().drops >= 1);
    c.close();
}

#[test]
fn a_server_silent_during_a_request_ends_the_link() {
    let server = start();
    let proxy = FaultProxy::start(server.address()).expect("proxy");
    let c = OculoClient::connect(proxy.address(), "camera", WAIT).expect("connect");
    frames(&c, 1);
    proxy.set_fault(Direction::ToClient, Fault::Drop);
    let asked = Instant::now();
    let err = c.image(ImageKind::Grey, 0, WAIT).expect_err("no frame");
    let took = asked.elapsed();
    assert_eq!(err.kind(), std::io::ErrorKind::ConnectionAborted, "{err}");
    assert!(
        took < Duration::from_secs(2),
        "the silence was noticed after {took:?}"
    );
    assert_eq!(c.link_stats().silences, 1);
    proxy.set_fault(Direction::ToClient, Fault::Pass);
    assert!(eventually(Duration::from_secs(1), || c.connected()));
    frames(&c, 2);
    c.close();
}
