//! Subscriptions and the push of readings: each new reading is formatted once and queued to
//! every client subscribed to its stream, exactly once (a full outbox drops it, counted by the
//! server). Publishing never blocks on a client.
use std::collections::{HashMap, HashSet};
use std::sync::{Arc, Mutex, MutexGuard};

use dsh_base::lock_ignoring_poison;
use dsh_net::server::{ClientId, Outbox};
use dsh_proto::jde::{Message, Stream};

/// The streams otos serves.
pub const OTOS_STREAMS: [Stream; 5] = [
    Stream::Sonar,
    Stream::Bumpers,
    Stream::Encoders,
    Stream::Battery,
    Stream::Laser,
];

struct Subscriber {
    outbox: Outbox,
    streams: HashSet<Stream>,
}

/// The clients and what each subscribed to.
#[derive(Default)]
pub struct Hub {
    clients: Mutex<HashMap<ClientId, Subscriber>>,
}

impl Hub {
    fn clients(&self) -> MutexGuard<'_, HashMap<ClientId, Subscriber>> {
        lock_ignoring_poison(&self.clients)
    }

    pub fn join(&self, id: ClientId, outbox: Outbox) {
        let streams = HashSet::new();
        self.clients().insert(id, Subscriber { outbox, streams });
    }

    /// Drops the client and its outbox.
    pub fn leave(&self, id: ClientId) {
        self.clients().remove(&id);
    }

    pub fn subscribe(&self, id: ClientId, stream: Stream, on: bool) {
        if let Some(s) = self.clients().get_mut(&id) {
            if on {
                s.streams.insert(stream);
            } else {
                s.streams.remove(&stream);
            }
        }
    }

    /// Queues `message` to every subscriber of `stream`; returns how many got it.
    pub fn publish(&self, stream: Stream, message: &Message) -> usize {
        let line: Arc<[u8]> = message.to_line().into_bytes().into();
        self.clients()
            .values()
            .filter(|s| s.streams.contains(&stream))
            .filter(|s| s.outbox.send(Arc::clone(&line)))
            .count()
    }
}
