//! The host a schema thread runs inside: nothing for Rust schemas, an interpreter for Python.

use std::time::{Duration, Instant};

/// Lets a binding keep schema threads attached to an interpreter for their whole life and
/// detach them only while they wait (attaching once costs ~5 us; re-attaching ~0.07 us).
pub trait Host: Send + Sync + 'static {
    /// Runs a hosted schema thread's whole life (e.g. inside `Python::attach`).
    fn run_thread(&self, body: &mut dyn FnMut());

    /// Runs a blocking wait with the interpreter released. Returns how long taking the
    /// interpreter back took after the wait ended (the GIL wait).
    fn blocking(&self, wait: &mut (dyn FnMut() + Send)) -> Duration;
}

/// The host of plain Rust schemas: runs everything as it is.
pub struct NoHost;

impl Host for NoHost {
    fn run_thread(&self, body: &mut dyn FnMut()) {
        body();
    }

    fn blocking(&self, wait: &mut (dyn FnMut() + Send)) -> Duration {
        wait();
        Duration::ZERO
    }
}

/// Runs `wait` and measures how long after its end the caller got control back; hosts that
/// reacquire a lock after a wait use this to report the lock wait.
pub fn measure_reacquire(
    wait: &mut (dyn FnMut() + Send),
    detach: impl FnOnce(&mut (dyn FnMut() + Send)),
) -> Duration {
    let mut ended = None;
    let mut timed = || {
        wait();
        ended = Some(Instant::now());
    };
    detach(&mut timed);
    ended.map_or(Duration::ZERO, |t| t.elapsed())
}
