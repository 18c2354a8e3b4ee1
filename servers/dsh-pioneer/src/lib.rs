//! The simulator's Pioneer port: serves each simulated robot over TCP with the P2OS protocol.
//!
//! [`serve`] builds a world from a [`SimSetup`] (map, robots, model) and starts a [`PioneerPort`]:
//! one thread steps the world in real time at its fixed step, and robot *n* listens on
//! `base_port + n` (8101 + n by default, 127.0.0.1 unless configured) for one client at a time,
//! speaking P2OS as `pioneer-protocol.md` describes and as MobileSim does: SYNC0/1/2 (name
//! `MobileSim`, class `Pioneer`, the model as subclass), OPEN, a SIP every 100 ms with only fresh
//! sonar readings, the CONFIGpac, the motion commands (HEAD and DHEAD with MobileSim's easing
//! turn), the simulator commands (SIM_SET_POSE, SIM_RESET, SIM_STAT with the SIMSTAT packet,
//! SIM_MESSAGE), the in-band laser (0x60 / 0x61 after each SIP when asked for), and a 2 s
//! watchdog that stops the robot and resumes its set-points on the next packet. Bad input is
//! dropped and counted ([`PioneerPort::stats`]).
//!
//! Units: the world is SI (dsh-sim); millimetres, degrees and protocol counters exist only in
//! this crate's `units` module.
mod clock;
mod config;
mod connection;
mod heading;
mod port;
mod session;
mod stats;
mod units;

pub use config::{PortConfig, ServeError, SimSetup};
pub use port::{PioneerPort, serve};
pub use stats::PortStats;
