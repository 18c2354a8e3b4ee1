//! A shared state with its change signal: the link thread updates it, callers wait on it.
use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use dsh_base::{ignoring_poison, lock_ignoring_poison};

pub(crate) struct Watched<T> {
    state: Mutex<T>,
    changed: Condvar,
}

impl<T> Watched<T> {
    pub(crate) fn new(state: T) -> Self {
        Self {
            state: Mutex::new(state),
            changed: Condvar::new(),
        }
    }

    pub(crate) fn lock(&self) -> MutexGuard<'_, T> {
        lock_ignoring_poison(&self.state)
    }

    /// Changes the state and wakes every waiter.
    pub(crate) fn update(&self, f: impl FnOnce(&mut T)) {
        f(&mut self.lock());
        self.changed.notify_all();
    }

    /// Waits until `done` holds or `timeout` passes; the guard either way.
    pub(crate) fn wait_until(
        &self,
        timeout: Duration,
        mut done: impl FnMut(&T) -> bool,
    ) -> MutexGuard<'_, T> {
        let deadline = Instant::now() + timeout;
        let mut guard = self.lock();
        while !done(&guard) {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            guard = ignoring_poison(self.changed.wait_timeout(guard, left)).0;
        }
        guard
    }
}
