//! Packet framing: the `FA FB` header, the count byte and the big-endian checksum.

/// The two bytes that open every packet in both directions.
pub const HEADER: [u8; 2] = [0xFA, 0xFB];

/// Largest payload a count byte can describe: 255 − type byte − 2 checksum bytes.
pub const MAX_PAYLOAD: usize = 252;

/// The P2OS checksum of the type byte and payload (the bytes between count and checksum).
pub fn checksum(bytes: &[u8]) -> u16 {
    let mut pairs = bytes.chunks_exact(2);
    let mut sum = 0u16;
    for pair in pairs.by_ref() {
        sum = sum.wrapping_add(u16::from_be_bytes([pair[0], pair[1]]));
    }
    if let [last] = pairs.remainder() {
        sum ^= u16::from(*last);
    }
    sum
}

/// One packet: its type (or command) byte and its payload, without header, count or checksum.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Packet {
    /// Packet type (server to client) or command number (client to server).
    pub kind: u8,
    /// The bytes between the type byte and the checksum.
    pub payload: Vec<u8>,
}

impl Packet {
    /// A packet of the given type with the given payload.
    pub fn new(kind: u8, payload: Vec<u8>) -> Self {
        Self { kind, payload }
    }

    /// The framed bytes. A payload longer than [`MAX_PAYLOAD`] cannot be described by the count
    /// byte and is cut at that length; every encoder in this crate stays well below it.
    pub fn to_bytes(&self) -> Vec<u8> {
        let payload = &self.payload[..self.payload.len().min(MAX_PAYLOAD)];
        let mut out = Vec::with_capacity(payload.len() + 6);
        out.extend_from_slice(&HEADER);
        // Fits: payload.len() <= 252, so the count is at most 255.
        out.push((payload.len() + 3) as u8);
        out.push(self.kind);
        out.extend_from_slice(payload);
        let sum = checksum(&out[3..]);
        out.extend_from_slice(&sum.to_be_bytes());
        out
    }
}
