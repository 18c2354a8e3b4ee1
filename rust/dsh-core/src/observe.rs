//! Observers: code that looks at the runtime at times of its choosing (a recorder sampling at
//! 10 Hz) without being a schema: no state, no trace events, no thread of its own.
//!
//! Under the wall clock the lane runs them, and only when it is about to sleep: a turn due
//! then is never delayed by one, and an observer due soon (within half its interval, at most
//! `EARLY`) is run at once rather than costing the lane a wake of its own, which costs these
//! machines tens of microseconds (the observer stamps what it saw with the time it saw it). Under the virtual clock the time master runs them each time the clock advances, at
//! their due times exactly, so that what they see is the same in every run.

use std::sync::Arc;
use std::time::Duration;

use dsh_base::lock_ignoring_poison;

use crate::shared::Shared;
use crate::time::Time;

/// Wall clock: at most how early a due observer may be run by a lane that is awake anyway.
pub(crate) const EARLY: Duration = Duration::from_millis(50);

/// Looks at the runtime (through a `Watch`) without changing it, and only copies what it needs:
/// it runs on the lane (with the interpreter released) or on the virtual clock's master.
pub trait Observer: Send + Sync {
    /// Looks at `now`; returns when it wants to look next, or None when it is done.
    fn observe(&self, now: Time) -> Option<Time>;
}

/// An observer, when it is due, and how early it may be run.
pub(crate) struct Watcher {
    observer: Arc<dyn Observer>,
    due: Time,
    early: Duration,
}

/// Adds `observer`, first due at `due`.
pub(crate) fn add(shared: &Shared, observer: Arc<dyn Observer>, due: Time) {
    lock_ignoring_poison(&shared.observers).push(Watcher {
        observer,
        due,
        early: Duration::ZERO,
    });
}

/// Runs the observers due at `now`, or within their allowance when `early` (the lane, which is
/// awake anyway); returns when the next is due.
pub(crate) fn run_due(shared: &Shared, now: Time, early: bool) -> Option<Time> {
    // Taken out while they run: an observer may take locks (the interpreter) that a thread
    // adding another observer holds.
    let mut watchers = std::mem::take(&mut *lock_ignoring_poison(&shared.observers));
    watchers.retain_mut(|w| {
        let allowance = if early { w.early } else { Duration::ZERO };
        if w.due > now + allowance {
            return true;
        }
        match w.observer.observe(now) {
            Some(due) => {
                // Half the interval it asked for: never so early that it runs again at once.
                w.early = if due > now {
                    (due.since(now) / 2).min(EARLY)
                } else {
                    Duration::ZERO
                };
                w.due = due;
                true
            }
            None => false,
        }
    });
    let mut kept = lock_ignoring_poison(&shared.observers);
    watchers.append(&mut kept); // any added meanwhile
    *kept = watchers;
    kept.iter().map(|w| w.due).min()
}
