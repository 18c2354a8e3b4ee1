//! The robot side: a P2OS client of the Pioneer. It connects as ARIA does, keeps the link
//! alive with a motor command every 100 ms, decodes SIPs and laser packets into otos readings,
//! and reconnects when the link drops.
mod aria;
mod link;
mod readings;
mod transport;

pub use link::{LinkStats, PioneerLink};
