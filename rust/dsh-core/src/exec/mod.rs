//! The executors that take schema turns: lanes (many schemas on one thread), a schema's own
//! thread, and the virtual clock's master. They differ only in who waits for what; the turn
//! itself is `crate::turn`.

use std::sync::Arc;
use std::time::Duration;

use crossbeam_utils::sync::{Parker, Unparker};

use crate::error::{Error, Result};
use crate::shared::Shared;

pub(crate) mod lane;
pub(crate) mod master;
pub(crate) mod thread;

/// A thread busy with hosted turns for this long lets other threads have the interpreter for
/// a moment (the user's main thread, the viewer), even when its turns never wait.
pub(crate) const HOLD: Duration = Duration::from_millis(5);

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
    shared
        .threads
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .push(handle);
    Ok(unparker)
}
