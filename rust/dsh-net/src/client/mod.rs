//! Clients of both protocols. Each connection has one background reader thread that keeps the
//! latest readings in a shared state; callers wait on its condition variable, never poll.
mod connection;
mod oculo;
mod otos;

pub use connection::parse_address;
pub use oculo::{Frame, OculoClient, PantiltReading};
pub use otos::{Encoders, OtosClient, OtosState, RECENT_ENCODERS, Reading};
