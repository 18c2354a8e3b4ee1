//! A client's outgoing messages: a bounded queue drained by the client's own writer thread, so a
//! client that reads slowly or never only fills its own queue. When the queue is full the new
//! message is dropped and counted; the publisher never blocks. A write that makes no progress
//! for the stall timeout (the client stopped reading and the socket's buffers are full) ends
//! the client, counted `stalled`: no writer thread waits on it for ever.
use std::io::{ErrorKind, Write};
use std::net::{Shutdown, TcpStream};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::thread::{self, JoinHandle};

use super::counters::{ServerCounters, bump};

/// The sending end of a client's queue; cheap to clone. Messages are shared bytes so that a
/// reading broadcast to many clients is formatted once.
#[derive(Clone)]
pub struct Outbox {
    tx: SyncSender<Arc<[u8]>>,
    counters: Arc<ServerCounters>,
}

impl Outbox {
    /// Queues `message` (whole lines, or a header line with its image bytes). Returns false when
    /// it was dropped: the queue is full, or the client is gone.
    pub fn send(&self, message: Arc<[u8]>) -> bool {
        match self.tx.try_send(message) {
            Ok(()) => {
                bump(&self.counters.messages_sent);
                true
            }
            Err(TrySendError::Full(_)) => {
                bump(&self.counters.messages_dropped);
                false
            }
            Err(TrySendError::Disconnected(_)) => false,
        }
    }
}

/// Starts the writer thread of `stream` with a queue of `capacity` messages; a write that
/// makes no progress for `stall` ends the client.
pub(crate) fn start_writer(
    stream: TcpStream,
    capacity: usize,
    stall: std::time::Duration,
    counters: Arc<ServerCounters>,
    name: String,
) -> std::io::Result<(Outbox, JoinHandle<()>)> {
    stream.set_write_timeout(Some(stall))?;
    let (tx, rx) = mpsc::sync_channel(capacity.max(1));
    let writer_counters = Arc::clone(&counters);
    let handle = thread::Builder::new()
        .name(name)
        .stack_size(super::run::THREAD_STACK)
        .spawn(move || write_all(stream, rx, &writer_counters))?;
    Ok((Outbox { tx, counters }, handle))
}

fn write_all(mut stream: TcpStream, rx: Receiver<Arc<[u8]>>, counters: &ServerCounters) {
    for message in rx {
        if let Err(e) = stream.write_all(&message) {
            let stalled = matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut);
            bump(if stalled {
                &counters.stalled
            } else {
                &counters.write_errors
            });
            // The reader sees the shutdown and ends the session.
            let _ = stream.shutdown(Shutdown::Both);
            return;
        }
        counters
            .bytes_sent
            .fetch_add(message.len() as u64, Ordering::Relaxed);
    }
}
