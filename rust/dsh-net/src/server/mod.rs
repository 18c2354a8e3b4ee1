//! The server side shared by otos and oculo: a [`Server`] runs a [`Service`] for every client.
mod counters;
mod outbox;
mod run;
mod session;

pub use counters::{ServerCounters, ServerStats};
pub use outbox::Outbox;
pub use run::{ClientId, Flow, Server, ServerOptions, Service};
