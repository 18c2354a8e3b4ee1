//! The bottom of our crates, with no dependencies: what every crate of ours would otherwise
//! write its own copy of.
//!
//! - [`log`]: the one diagnostics shim, a `who: message` line to stderr per notable event
//!   ([`log::info!`] only when verbose, [`log::warn!`] always).
//! - [`sync`]: the one helper for poisoned locks, [`lock_ignoring_poison`] and its kin.
//! - [`angle`]: the one angle wrap, [`normalize_angle`].
//!
//! It is a crate of its own because nothing else sits below all of its users: `dsh-core` and
//! `dsh-net` share no crate, and `dsh-proto`, the one the servers and `dsh-net` share, stays
//! free of I/O (it is fuzzed and has no business printing).

pub mod angle;
pub mod log;
pub mod sync;

pub use angle::normalize_angle;
pub use sync::{ignoring_poison, lock_ignoring_poison, try_lock_ignoring_poison};
