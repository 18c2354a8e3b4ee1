//! TCP keepalive on a socket, so that a peer that vanished without a FIN (a cable pulled, a
//! laptop asleep, a wireless link gone) is noticed by the kernel even when neither side has
//! anything to send: after `idle` of silence, three probes a second apart, then the socket
//! errors and its reader ends.
use std::net::TcpStream;
use std::time::Duration;

use socket2::{SockRef, TcpKeepalive};

/// Probes sent after `idle` before the peer is declared gone.
const PROBES: u32 = 3;
const PROBE_INTERVAL: Duration = Duration::from_secs(1);

/// Turns keepalive on (best effort: a socket that refuses keeps working without it).
pub fn keep_alive(stream: &TcpStream, idle: Duration) {
    let params = TcpKeepalive::new()
        .with_time(idle)
        .with_interval(PROBE_INTERVAL)
        .with_retries(PROBES);
    let _ = SockRef::from(stream).set_tcp_keepalive(&params);
}
