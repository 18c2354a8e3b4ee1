//! The executors that take schema turns: lanes (many schemas on one thread), a schema's own
//! thread, and the virtual clock's master. They differ only in who waits for what; the turn
//! itself is `crate::turn`.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use crossbeam_utils::sync::{Parker, Unparker};
use dsh_base::lock_ignoring_poison;

use crate::error::{Error, Result};
use crate::shared::Shared;

pub(crate) mod lane;
pub(crate) mod master;
pub(crate) mod thread;

/// A thread busy with hosted turns for this long lets other threads have the interpreter for
/// a moment (the user's main thread, the viewer), even when its turns never wait.
const HOLD: Duration = Duration::from_millis(5);

/// How long a thread that holds the interpreter has kept it without a pause (lane, master).
pub(crate) struct Hold(Instant);

impl Hold {
    pub fn new() -> Hold {
        Hold(Instant::now())
    }

    /// The thread has just waited (with the interpreter released): the count starts again.
    pub fn restart(&mut self) {
        self.0 = Instant::now();
    }

    /// After a turn: lets other threads have the interpreter if it was kept for `HOLD`.
    pub fn yield_if_long(&mut self, shared: &Shared) {
        if self.0.elapsed() > HOLD {
            shared.block(true, &mut std::thread::yield_now);
            self.restart();
        }
    }
}

/// Yields the CPU in a loop until `counter` moves from `from` or `window` passes: waking a
/// halted vCPU costs ~20 us on these machines, so a hand-off expected soon is waited for awake.
pub(crate) fn spin_while_unchanged(counter: &AtomicU64, from: u64, window: Duration) {
    let until = Instant::now() + window;
    while counter.load(Ordering::Acquire) == from && Instant::now() < until {
        std::thread::yield_now();
    }
}

/// Stack of a runtime thread: room for deep Python or Rust callbacks; only touched pages cost.
const STACK_BYTES: usize = 2 << 20;

/// Starts a thread running `body` with a parker of its own; returns its unparker.
pub(crate) fn spawn(
    shared: &Arc<Shared>,
    name: String,
    body: impl FnOnce(Arc<Shared>, Parker) + Send + 'static,
) -> Result<Unparker> {
    let parker = Parker::new();
    let unparker = parker.unparker().clone();
    let for_thread = shared.clone();
    let handle = std::thread::Builder::new()
        .name(name.clone())
        .stack_size(STACK_BYTES)
        .spawn(move || body(for_thread, parker))
        .map_err(|e| Error::Invalid(format!("cannot start thread {name:?}: {e}")))?;
    lock_ignoring_poison(&shared.threads).push(handle);
    Ok(unparker)
}
