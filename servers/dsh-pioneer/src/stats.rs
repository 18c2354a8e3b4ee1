//! Per-port counters: what each robot port accepted, refused, dropped and sent. Written by the
//! port's threads with relaxed atomics, read as a plain snapshot.
use std::sync::atomic::{AtomicU64, Ordering};

use dsh_proto::p2os::DecoderStats;

macro_rules! counters {
    ($( $(#[$doc:meta])* $name:ident ),* $(,)?) => {
        /// A snapshot of one robot port's counters.
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
        pub struct PortStats {
            $( $(#[$doc])* pub $name: u64, )*
        }

        impl PortStats {
            /// Every counter with its name, in declaration order (for bindings and logs).
            pub fn named(&self) -> Vec<(&'static str, u64)> {
                vec![$( (stringify!($name), self.$name), )*]
            }
        }

        /// The live counters behind [`PortStats`].
        #[derive(Debug, Default)]
        pub(crate) struct Counters {
            $( pub(crate) $name: AtomicU64, )*
        }

        impl Counters {
            pub(crate) fn snapshot(&self) -> PortStats {
                PortStats { $( $name: self.$name.load(Ordering::Relaxed), )* }
            }
        }
    };
}

counters! {
    /// TCP connections that became a session.
    connections,
    /// Connections closed at once because the robot already had a client.
    refused,
    /// Connections that never sent a byte, ended because a newcomer took their place.
    preempted,
    /// Sessions that completed the SYNC handshake.
    handshakes,
    /// Sessions dropped because the handshake did not finish in time.
    handshake_timeouts,
    /// Packets with a valid checksum.
    packets,
    /// Packets of a known command whose argument could not be used.
    bad_arguments,
    /// Commands this port does not implement (ignored, as the reference asks).
    unknown_commands,
    /// Simulator commands understood and deliberately ignored (SIM_CTRL, SIM_EXIT).
    ignored_sim_commands,
    /// SYNC packets that did not follow the expected number.
    out_of_sequence_syncs,
    /// Candidate packets with a wrong checksum.
    bad_checksum,
    /// Candidate packets with a count over 200.
    oversized,
    /// Candidate packets with a count below 3.
    undersized,
    /// Packets cut off by 100 ms of silence or a disconnect.
    truncated,
    /// Bytes skipped while looking for a packet header.
    garbage_bytes,
    /// SIPs sent.
    sips_sent,
    /// Laser packets sent.
    laser_packets_sent,
    /// SIMSTAT packets sent.
    simstats_sent,
    /// Times the watchdog stopped the robot after silence.
    watchdog_stops,
}

impl Counters {
    pub(crate) fn add(counter: &AtomicU64, n: u64) {
        counter.fetch_add(n, Ordering::Relaxed);
    }

    pub(crate) fn bump(counter: &AtomicU64) {
        Self::add(counter, 1);
    }

    /// Adds what a session's decoder counted since `seen`, and remembers it.
    pub(crate) fn add_decoder(&self, now: &DecoderStats, seen: &mut DecoderStats) {
        Self::add(&self.packets, now.packets - seen.packets);
        Self::add(&self.bad_checksum, now.bad_checksum - seen.bad_checksum);
        Self::add(&self.oversized, now.oversized - seen.oversized);
        Self::add(&self.undersized, now.undersized - seen.undersized);
        Self::add(&self.truncated, now.truncated - seen.truncated);
        Self::add(&self.garbage_bytes, now.garbage_bytes - seen.garbage_bytes);
        *seen = *now;
    }
}
