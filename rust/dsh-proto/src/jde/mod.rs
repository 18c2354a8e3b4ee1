//! The JDE otos/oculo protocol: a 20-byte client name, then one ASCII line per message.
mod lines;
mod message;
mod name;

pub use lines::{LineSplitter, LineStats, MAX_LINE};
pub use message::{ImageHeader, ImageKind, JdeError, Message, Stream};
pub use name::{NAME_LEN, encode_name, parse_name};
