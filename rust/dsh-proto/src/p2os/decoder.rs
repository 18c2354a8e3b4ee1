//! Incremental packet decoder: arbitrary byte chunks in, checked packets out, bad input counted.
//!
//! Bytes before a header are garbage. A count below 3 (no room for type and checksum) or above
//! the limit, or a checksum mismatch, rejects the candidate: its two header bytes are discarded
//! and scanning resumes right after them, so a valid packet that follows a damaged or cut-off one
//! is still found (the rejected body is then skipped as garbage unless it holds a header).
//! A packet cut off by silence is only known as such to the caller, who has a clock: it calls
//! [`Decoder::flush_partial`] after its read timeout (ARIA uses 100 ms between bytes).
use super::frame::{HEADER, Packet, checksum};

/// Counters of a [`Decoder`]. Every byte pushed is, at any time, in exactly one of
/// `packet_bytes`, `discarded_bytes` or [`Decoder::pending`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DecoderStats {
    /// Bytes pushed in.
    pub bytes_in: u64,
    /// Packets accepted.
    pub packets: u64,
    /// Bytes of accepted packets, headers and checksums included.
    pub packet_bytes: u64,
    /// Bytes thrown away: garbage, headers of rejected packets, flushed partial packets.
    pub discarded_bytes: u64,
    /// Bytes skipped while looking for a header (a subset of `discarded_bytes`).
    pub garbage_bytes: u64,
    /// Candidates whose checksum did not match.
    pub bad_checksum: u64,
    /// Candidates whose count byte exceeded the limit.
    pub oversized: u64,
    /// Candidates whose count byte was below 3.
    pub undersized: u64,
    /// Partial packets dropped by [`Decoder::flush_partial`].
    pub truncated: u64,
}

impl DecoderStats {
    /// Number of rejected packets of any kind.
    pub fn rejected(&self) -> u64 {
        self.bad_checksum + self.oversized + self.undersized + self.truncated
    }
}

/// Splits a byte stream into checked packets.
#[derive(Debug, Clone)]
pub struct Decoder {
    buf: Vec<u8>,
    start: usize,
    max_count: u8,
    stats: DecoderStats,
}

impl Decoder {
    /// The count limit a Pioneer server applies to client commands (P2OS ignores larger ones).
    pub const SERVER_MAX_COUNT: u8 = 200;

    /// A decoder that rejects packets whose count byte exceeds `max_count`. Servers decoding
    /// commands use [`Decoder::SERVER_MAX_COUNT`]; clients may accept up to 255.
    pub fn new(max_count: u8) -> Self {
        Self {
            buf: Vec::new(),
            start: 0,
            max_count,
            stats: DecoderStats::default(),
        }
    }

    /// Appends received bytes. Call [`Decoder::next_packet`] until it returns `None` afterwards.
    pub fn push(&mut self, bytes: &[u8]) {
        // Compact only when the consumed prefix dominates, so pushing stays amortised O(n).
        if self.start > 0 && self.start * 2 >= self.buf.len() {
            self.buf.drain(..self.start);
            self.start = 0;
        }
        self.buf.extend_from_slice(bytes);
        self.stats.bytes_in += bytes.len() as u64;
    }

    /// The next complete, checked packet, or `None` when more bytes are needed.
    pub fn next_packet(&mut self) -> Option<Packet> {
        loop {
            self.skip_to_header();
            let avail = &self.buf[self.start..];
            let [_, _, count, ..] = *avail else {
                return None;
            };
            if count < 3 || count > self.max_count {
                if count < 3 {
                    self.stats.undersized += 1;
                } else {
                    self.stats.oversized += 1;
                }
                self.discard(2);
                continue;
            }
            let total = usize::from(count) + 3;
            let frame = avail.get(..total)?;
            let body = &frame[3..total - 2];
            let sent = u16::from_be_bytes([frame[total - 2], frame[total - 1]]);
            if checksum(body) != sent {
                self.stats.bad_checksum += 1;
                self.discard(2);
                continue;
            }
            let packet = Packet::new(body[0], body[1..].to_vec());
            self.start += total;
            self.stats.packets += 1;
            self.stats.packet_bytes += total as u64;
            return Some(packet);
        }
    }

    /// Drops whatever is buffered: a started packet counts as truncated, anything else as
    /// garbage. Call it when the peer has been silent past the inter-byte timeout, or at EOF.
    pub fn flush_partial(&mut self) {
        self.skip_to_header();
        let pending = self.pending();
        if pending >= 2 {
            self.stats.truncated += 1;
        } else if pending == 1 {
            // A lone 0xFA is not yet a header.
            self.stats.garbage_bytes += 1;
        }
        self.discard(pending);
        self.buf.clear();
        self.start = 0;
    }

    /// Bytes buffered but not yet part of a packet or discarded.
    pub fn pending(&self) -> usize {
        self.buf.len() - self.start
    }

    /// The counters so far.
    pub fn stats(&self) -> &DecoderStats {
        &self.stats
    }

    /// Skips bytes up to the next `FA FB`, keeping a trailing `FA` that may start one.
    fn skip_to_header(&mut self) {
        let avail = &self.buf[self.start..];
        let skip = match avail.windows(2).position(|w| w == HEADER) {
            Some(at) => at,
            None if avail.last() == Some(&HEADER[0]) => avail.len() - 1,
            None => avail.len(),
        };
        self.stats.garbage_bytes += skip as u64;
        self.discard(skip);
    }

    fn discard(&mut self, n: usize) {
        self.start += n;
        self.stats.discarded_bytes += n as u64;
    }
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new(u8::MAX)
    }
}
