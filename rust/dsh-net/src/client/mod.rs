//! Clients of both protocols. Each connection has one background thread that reads it, keeps
//! the latest readings in a shared state, and reconnects when the link breaks; callers wait on
//! the state's condition variable, never poll.
mod connection;
mod continuity;
mod oculo;
mod otos;
mod watched;

pub use connection::{LinkOptions, LinkStats, parse_address};
pub use oculo::{Frame, OculoClient, PantiltReading};
pub use otos::{
    Encoders, OTOS_LASER_START, OTOS_LASER_STEP, OtosClient, OtosState, RECENT_ENCODERS, Reading,
    otos_odometry,
};
