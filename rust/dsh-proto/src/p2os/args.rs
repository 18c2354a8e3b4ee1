//! Command arguments: none, a signed integer (sign byte + 16-bit magnitude) or a short string.
use super::wire::{DecodeError, Reader};

const POSITIVE: u8 = 0x3B;
const NEGATIVE: u8 = 0x1B;
const STRING: u8 = 0x2B;

/// The argument of a client command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Arg {
    /// No argument bytes.
    None,
    /// An integer in −65535..=65535 (the wire carries a sign byte and a 16-bit magnitude).
    Int(i32),
    /// A string argument, raw bytes.
    Str(Vec<u8>),
}

impl Arg {
    /// Largest magnitude an integer argument can carry.
    pub const MAX_MAGNITUDE: i32 = u16::MAX as i32;
    /// Longest string ARIA will send (it refuses more than 199 characters).
    pub const MAX_STR: usize = 199;

    /// Parses the bytes after the command byte. Trailing bytes after the argument are ignored,
    /// as the reference asks ("ignore trailing bytes you do not need").
    pub fn parse(payload: &[u8]) -> Result<Arg, DecodeError> {
        let mut r = Reader::new(payload);
        if r.is_empty() {
            return Ok(Arg::None);
        }
        match r.u8("argument type")? {
            POSITIVE => Ok(Arg::Int(i32::from(r.u16("integer argument")?))),
            NEGATIVE => Ok(Arg::Int(-i32::from(r.u16("integer argument")?))),
            STRING => {
                let len = r.u8("string length")?;
                Ok(Arg::Str(
                    r.bytes(usize::from(len), "string argument")?.to_vec(),
                ))
            }
            other => Err(DecodeError::BadArgType(other)),
        }
    }

    /// The argument bytes. Integers beyond ±[`Arg::MAX_MAGNITUDE`] saturate and strings are cut
    /// at [`Arg::MAX_STR`] bytes, the limits of the wire format and of ARIA.
    pub fn encode(&self, out: &mut Vec<u8>) {
        match self {
            Arg::None => {}
            Arg::Int(v) => {
                out.push(if *v < 0 { NEGATIVE } else { POSITIVE });
                let magnitude = v.unsigned_abs().min(u32::from(u16::MAX)) as u16;
                out.extend_from_slice(&magnitude.to_le_bytes());
            }
            Arg::Str(s) => {
                let s = &s[..s.len().min(Self::MAX_STR)];
                out.push(STRING);
                out.push(s.len() as u8);
                out.extend_from_slice(s);
            }
        }
    }

    /// The integer, if this is one.
    pub fn int(&self) -> Option<i32> {
        match self {
            Arg::Int(v) => Some(*v),
            _ => None,
        }
    }
}
