//! Counters of a server: connections, bad input of each kind, messages sent and dropped. Written
//! with relaxed atomics by every client thread, read as a plain snapshot.
use std::sync::atomic::{AtomicU64, Ordering};

macro_rules! counters {
    ($( $(#[$doc:meta])* $name:ident ),* $(,)?) => {
        /// A snapshot of a server's counters.
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
        pub struct ServerStats {
            $( $(#[$doc])* pub $name: u64, )*
        }

        impl ServerStats {
            /// Every counter with its name, in declaration order (for bindings and logs).
            pub fn named(&self) -> Vec<(&'static str, u64)> {
                vec![$( (stringify!($name), self.$name), )*]
            }
        }

        /// The live counters behind [`ServerStats`].
        #[derive(Debug, Default)]
        pub struct ServerCounters {
            $( $(#[$doc])* pub $name: AtomicU64, )*
        }

        impl ServerCounters {
            pub fn snapshot(&self) -> ServerStats {
                ServerStats { $( $name: self.$name.load(Ordering::Relaxed), )* }
            }
        }
    };
}

counters! {
    /// TCP connections accepted.
    connections,
    /// Clients that sent their 20-byte name.
    handshakes,
    /// Connections closed before or while sending the name (timeout or EOF).
    name_failures,
    /// Clients currently connected.
    active,
    /// Client sessions ended (any reason).
    disconnects,
    /// Clients that said goodbye.
    goodbyes,
    /// Lines that parsed as messages.
    lines,
    /// Lines whose code no message has.
    unknown_codes,
    /// Lines with a field that is not a number of the right kind, or missing.
    bad_numbers,
    /// Lines that are not text.
    not_text,
    /// Lines over 2048 bytes, dropped.
    overlong,
    /// Valid messages this server does not serve (the other server's codes, server-to-client
    /// codes sent by a client, devices it does not have).
    unsupported,
    /// Messages queued to clients.
    messages_sent,
    /// Messages dropped because a client's outbox was full (it does not read fast enough).
    messages_dropped,
    /// Bytes written to clients.
    bytes_sent,
    /// Clients whose socket failed while a message was being written (vanished mid-message).
    write_errors,
    /// Clients dropped because they took no byte for the write stall timeout while messages
    /// waited for them (they stopped reading).
    stalled,
    /// Sessions ended because half a line then nothing came for the half-line timeout.
    half_lines,
}

/// Adds one to a counter.
pub(crate) fn bump(counter: &AtomicU64) {
    counter.fetch_add(1, Ordering::Relaxed);
}
