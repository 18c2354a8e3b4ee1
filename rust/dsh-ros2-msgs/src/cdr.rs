//! CDR, as ROS 2 middlewares send it and bags keep it: a 4-byte encapsulation header
//! (`CDR_LE`: 0x00 0x01, then two option bytes) and the message in little-endian XCDR1, its
//! alignment counted from after the header. The encoder is `cdr-encoding`, the one RustDDS
//! uses for the messages `dsh-ros2` publishes.
use std::fmt;

use byteorder::LittleEndian;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// The encapsulation header of little-endian plain CDR.
pub const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// A payload that is not CDR of the type asked for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CdrError(pub String);

impl fmt::Display for CdrError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "not a CDR message of that type: {}", self.0)
    }
}

impl std::error::Error for CdrError {}

/// `message` as a CDR payload (header included), written into `out` (cleared first: a buffer
/// kept from message to message).
pub fn encode_into<M: Serialize>(message: &M, out: &mut Vec<u8>) -> Result<(), CdrError> {
    out.clear();
    out.extend_from_slice(&CDR_LE);
    // The serializer counts alignment from its own first byte: after the header.
    cdr_encoding::to_writer::<M, LittleEndian, _>(&mut *out, message)
        .map_err(|e| CdrError(e.to_string()))
}

/// `message` as a CDR payload, header included.
pub fn encode<M: Serialize>(message: &M) -> Result<Vec<u8>, CdrError> {
    let mut out = Vec::new();
    encode_into(message, &mut out)?;
    Ok(out)
}

/// The message of a CDR payload (header included; little-endian only, as ROS 2 sends it).
pub fn decode<M: DeserializeOwned>(payload: &[u8]) -> Result<M, CdrError> {
    match payload {
        [0x00, 0x01, _, _, body @ ..] => cdr_encoding::from_bytes::<M, LittleEndian>(body)
            .map(|(m, _)| m)
            .map_err(|e| CdrError(e.to_string())),
        [a, b, _, _, ..] => Err(CdrError(format!(
            "encapsulation {a:#04x} {b:#04x}, not little-endian CDR"
        ))),
        _ => Err(CdrError(format!("{} bytes: no header", payload.len()))),
    }
}
