//! State shared by the runtime, its executors and the contexts: the pool behind its lock, the
//! trace, the clock and the error reports.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crossbeam_utils::sync::{Parker, Unparker};
use dsh_base::{lock_ignoring_poison, try_lock_ignoring_poison};

use crate::board::Board;
use crate::error::CallbackError;
use crate::host::Host;
use crate::observe::Watcher;
use crate::pool::{World, push};
use crate::repeats::{Repeats, Verdict};
use crate::time::Time;
use crate::trace::{EventKind, Trace};
use crate::trigger::Follows;

/// Which clock drives the schedule.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum ClockKind {
    /// Real time: each executor sleeps until its next turn is due.
    Wall,
    /// Simulated time: the thread calling `run` grants due iterations one at a time, in order
    /// of due time then schema id, so a run is deterministic and as fast as the callbacks.
    Virtual,
}

/// A failure of a user callback, as reported to the user.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ErrorReport {
    pub t: Time,
    pub schema: String,
    pub callback: &'static str,
    pub error: CallbackError,
}

/// Who takes the schemas' turns (DESIGN section 3, Execution).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Executor {
    /// Schema turns are tasks: lanes run the due turns of many schemas back to back on one OS
    /// thread (one lane keeps the interpreter for hosted schemas, one runs plain Rust schemas);
    /// under the virtual clock the thread calling `run` takes them itself. A schema added with
    /// `own_thread` still gets its own OS thread.
    Lanes,
    /// One OS thread per schema, as the paper ran them (kept to compare).
    Threads,
}

pub(crate) struct Shared {
    pub world: Mutex<World>,
    /// The stimuli, apart from the pool lock.
    pub board: Board,
    pub trace: Mutex<Trace>,
    pub clock: ClockKind,
    pub executor: Executor,
    /// Every thread the runtime started (lanes, own threads), joined by `halt`.
    pub threads: Mutex<Vec<JoinHandle<()>>>,
    origin: Instant,
    virtual_now: AtomicU64,
    pub host: Arc<dyn Host>,
    pub errors: Mutex<Vec<ErrorReport>>,
    /// Failures already reported, and their repeats since (`crate::repeats`).
    repeats: Mutex<Repeats>,
    pub master: Mutex<Option<Unparker>>,
    /// Virtual clock: turns handed back to the time master, so it can spin on a counter for a
    /// short while instead of sleeping (waking a halted vCPU costs ~20 us on these machines).
    pub turns_finished: AtomicU64,
    /// Observers (`crate::observe`) and when each is next due.
    pub observers: Mutex<Vec<Watcher>>,
    /// Virtual clock: turns granted so far; a worker that just finished spins on it briefly,
    /// which keeps its vCPU awake for the next worker.
    pub grants: AtomicU64,
    /// Who follows whom: a publisher's followers take a turn at once (`crate::trigger`).
    pub follows: Follows,
}

impl Shared {
    pub fn new(clock: ClockKind, executor: Executor, world: World, host: Arc<dyn Host>) -> Shared {
        let origin = world.origin;
        Shared {
            world: Mutex::new(world),
            board: Board::default(),
            // Decisions: a million events in memory; iterations: the last 65,536.
            trace: Mutex::new(Trace::new(1 << 20, 1 << 16)),
            clock,
            executor,
            threads: Mutex::new(Vec::new()),
            origin,
            virtual_now: AtomicU64::new(0),
            host,
            errors: Mutex::new(Vec::new()),
            repeats: Mutex::new(Repeats::default()),
            master: Mutex::new(None),
            turns_finished: AtomicU64::new(0),
            grants: AtomicU64::new(0),
            observers: Mutex::new(Vec::new()),
            follows: Follows::default(),
        }
    }

    pub fn now(&self) -> Time {
        match self.clock {
            ClockKind::Wall => Time::wall_since(self.origin),
            ClockKind::Virtual => Time(self.virtual_now.load(Ordering::Acquire)),
        }
    }

    /// Locks the pool. A poisoned lock means a bug in the runtime itself panicked; the pool
    /// is still consistent enough to shut down, so go on.
    pub fn lock(&self) -> WorldGuard<'_> {
        WorldGuard(Some(lock_ignoring_poison(&self.world)))
    }

    /// The pool if nobody holds its lock now (for the garbage collector, which must not wait).
    pub fn try_lock(&self) -> Option<WorldGuard<'_>> {
        try_lock_ignoring_poison(&self.world).map(|w| WorldGuard(Some(w)))
    }

    /// A parker for the thread running the clock (`Runtime::run`), which `stop` and finished
    /// own-thread turns unpark.
    pub fn master_parker(&self) -> Parker {
        let parker = Parker::new();
        *lock_ignoring_poison(&self.master) = Some(parker.unparker().clone());
        parker
    }

    /// Wakes the thread running the clock (`Runtime::run`), if one waits.
    pub fn wake_master(&self) {
        if let Some(master) = &*lock_ignoring_poison(&self.master) {
            master.unpark();
        }
    }

    pub fn set_virtual_now(&self, w: &mut World, t: Time) {
        w.virtual_now = t;
        self.virtual_now.store(t.0, Ordering::Release);
    }

    /// A callback of schema `id` failed: reported (into the trace and the error list, waking
    /// `run`) the first time, counted when it is the same failure again (`crate::repeats`).
    pub fn record_error(&self, id: usize, callback: &'static str, error: CallbackError) {
        let (t, schema) = {
            let w = self.lock();
            (w.now(), w.slots[id].name.clone())
        };
        let verdict = lock_ignoring_poison(&self.repeats).judge(id, callback, error, t);
        match verdict {
            Verdict::Report(error) | Verdict::Summary(error) => {
                self.report(t, schema.to_string(), callback, error);
            }
            Verdict::Counted => {}
        }
    }

    /// Reports the repeats not reported yet (a run ends).
    pub fn flush_repeats(&self) {
        let (t, pending) = {
            let t = self.lock().now();
            (t, lock_ignoring_poison(&self.repeats).flush(t))
        };
        for (id, callback, error) in pending {
            let schema = self.lock().slots[id].name.to_string();
            self.report(t, schema, callback, error);
        }
    }

    fn report(&self, t: Time, schema: String, callback: &'static str, error: CallbackError) {
        push(
            &self.trace,
            t,
            EventKind::Error {
                schema: schema.as_str().into(),
                callback,
                message: error.message.clone(),
                traceback: error.traceback.clone(),
            },
        );
        let report = ErrorReport {
            t,
            schema,
            callback,
            error,
        };
        lock_ignoring_poison(&self.errors).push(report);
        // `run` reports failures as they happen: it need not poll for them.
        self.wake_master();
    }

    /// A blocking wait, released from the host if the thread is hosted.
    pub fn block(&self, hosted: bool, wait: &mut (dyn FnMut() + Send)) -> Duration {
        if hosted {
            self.host.blocking(wait)
        } else {
            wait();
            Duration::ZERO
        }
    }
}

/// The locked pool. Threads woken while it was held are unparked, and what was let go of is
/// dropped, after it is released: a woken thread does not run into the lock its waker holds,
/// and a finalizer that calls back into the runtime does not find it locked.
pub(crate) struct WorldGuard<'a>(Option<MutexGuard<'a, World>>);

impl std::ops::Deref for WorldGuard<'_> {
    type Target = World;
    fn deref(&self) -> &World {
        self.0.as_deref().expect("held until drop")
    }
}

impl std::ops::DerefMut for WorldGuard<'_> {
    fn deref_mut(&mut self) -> &mut World {
        self.0.as_deref_mut().expect("held until drop")
    }
}

impl Drop for WorldGuard<'_> {
    fn drop(&mut self) {
        let Some(mut w) = self.0.take() else { return };
        if w.wakeups.is_empty() && w.garbage.is_empty() {
            return;
        }
        let wakeups = std::mem::take(&mut w.wakeups);
        let garbage = std::mem::take(&mut w.garbage);
        drop(w);
        for u in wakeups {
            u.unpark();
        }
        drop(garbage);
    }
}
