//! One client's session: the 20-byte name, then lines cut by dsh-proto's `LineSplitter` and
//! parsed by `Message::parse`, each bad one counted by kind and dropped, each good one handed
//! to the service. The session ends on goodbye, EOF, a socket error, half a line followed by
//! silence (`ServerOptions::half_line`), or the server's stop.
use std::io::{self, ErrorKind, Read};
use std::net::{Shutdown, SocketAddr, TcpStream};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use dsh_proto::jde::{JdeError, LineSplitter, Message, NAME_LEN, parse_name};

use super::counters::bump;
use super::outbox::start_writer;
use super::run::{ClientId, Flow, Service, Shared};

/// Read timeout of a client socket: how soon a session notices the server's stop.
const READ_POLL: Duration = Duration::from_millis(100);

pub(crate) fn run_session<S: Service>(
    stream: TcpStream,
    peer: SocketAddr,
    id: ClientId,
    shared: &Shared,
    service: &S,
) {
    let label = &shared.options.label;
    let counters = &shared.counters;
    let _ = stream.set_nodelay(true);
    if stream.set_read_timeout(Some(READ_POLL)).is_err() {
        bump(&counters.disconnects);
        return;
    }
    let mut reader = stream;
    let Some(name) = read_name(&mut reader, shared) else {
        bump(&counters.name_failures);
        bump(&counters.disconnects);
        let _ = reader.shutdown(Shutdown::Both);
        return;
    };
    bump(&counters.handshakes);
    let writer = match reader.try_clone().and_then(|w| {
        start_writer(
            w,
            shared.options.outbox_capacity,
            shared.options.write_stall,
            std::sync::Arc::clone(counters),
            format!("{label}-writer-{id}"),
        )
    }) {
        Ok(w) => w,
        Err(_) => {
            bump(&counters.disconnects);
            return;
        }
    };
    let (outbox, writer_thread) = writer;
    counters.active.fetch_add(1, Ordering::Relaxed);
    dsh_base::log::info!(label, "client {id} {name:?} from {peer}");
    let mut client = service.connected(id, &name, outbox);
    let goodbye = read_lines(&mut reader, shared, service, &mut client);
    service.disconnected(client);
    // Unblocks a writer stuck on a client that never reads; the service has dropped its
    // outbox, so the writer's queue is closed too.
    let _ = reader.shutdown(Shutdown::Both);
    let _ = writer_thread.join();
    if goodbye {
        bump(&counters.goodbyes);
    }
    counters.active.fetch_sub(1, Ordering::Relaxed);
    bump(&counters.disconnects);
    dsh_base::log::info!(label, "client {id} {name:?} left");
}

/// Reads exactly the 20-byte name field within the name timeout.
fn read_name(stream: &mut TcpStream, shared: &Shared) -> Option<String> {
    let deadline = Instant::now() + shared.options.name_timeout;
    let mut field = [0u8; NAME_LEN];
    let mut got = 0;
    while got < NAME_LEN {
        if shared.stopping() || Instant::now() >= deadline {
            return None;
        }
        match stream.read(&mut field[got..]) {
            Ok(0) => return None,
            Ok(n) => got += n,
            Err(e) if is_timeout(&e) => {}
            Err(_) => return None,
        }
    }
    Some(parse_name(&field))
}

/// The line loop; true when it ended with a goodbye.
fn read_lines<S: Service>(
    stream: &mut TcpStream,
    shared: &Shared,
    service: &S,
    client: &mut S::Client,
) -> bool {
    let counters = &shared.counters;
    let mut splitter = LineSplitter::new();
    let mut buf = [0u8; 4096];
    let mut overlong_seen = 0;
    let mut last_byte = Instant::now();
    loop {
        if shared.stopping() {
            return false;
        }
        match stream.read(&mut buf) {
            Ok(0) => return false,
            Ok(n) => {
                splitter.push(&buf[..n]);
                last_byte = Instant::now();
            }
            Err(e) if is_timeout(&e) => {
                // Half a line, then silence: the client vanished mid-line.
                if splitter.pending() > 0 && last_byte.elapsed() >= shared.options.half_line {
                    bump(&counters.half_lines);
                    return false;
                }
                continue;
            }
            Err(_) => return false,
        }
        while let Some(line) = splitter.next_line() {
            let flow = match Message::parse(&line) {
                Ok(Some(message)) => {
                    bump(&counters.lines);
                    service.message(client, message)
                }
                Ok(None) => Flow::Continue,
                Err(e) => {
                    bump(match e {
                        JdeError::UnknownCode(_) => &counters.unknown_codes,
                        JdeError::NotText => &counters.not_text,
                        JdeError::BadNumber { .. } | JdeError::Missing { .. } => {
                            &counters.bad_numbers
                        }
                    });
                    Flow::Continue
                }
            };
            match flow {
                Flow::Continue => {}
                Flow::Unsupported => bump(&counters.unsupported),
                Flow::Goodbye => return true,
            }
        }
        let overlong = splitter.stats().overlong;
        counters
            .overlong
            .fetch_add(overlong - overlong_seen, Ordering::Relaxed);
        overlong_seen = overlong;
    }
}

fn is_timeout(e: &io::Error) -> bool {
    matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut)
}
