//! The life of a schema thread: wait for a turn, run one iteration, schedule the next.
//!
//! A turn of a motor schema evaluates its activation region, takes part in its level's
//! competition (calling the parent's arbitration on overlap or absence) and, if it is ACTIVE,
//! runs its body. User callbacks never run under the pool lock.

use std::panic::AssertUnwindSafe;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use crossbeam_utils::sync::Parker;

mod level;

use crate::conflict::Situation;
use crate::context::Context;
use crate::error::CallbackError;
use crate::pool::Garbage;
use crate::schema::Conflict;
use crate::shared::{ClockKind, Shared};
use crate::state::{Kind, State};
use crate::time::Time;
use crate::trace::{EventKind, WallTiming};

/// One schema thread, from `Runtime::add` until `Runtime::stop`.
pub(crate) fn thread_main(shared: Arc<Shared>, id: usize, parker: Parker) {
    // Wait unhosted for the first wake: a schema that never wakes never touches the host.
    loop {
        {
            let w = shared.lock();
            if w.stopping {
                return;
            }
            if w.slots[id].due.is_some() {
                break;
            }
        }
        parker.park();
    }
    let hosted = shared.lock().slots[id].hosted;
    if shared.clock == ClockKind::Wall {
        crate::timer_slack::tighten();
    }
    let mut worker = Worker {
        shared: shared.clone(),
        id,
        parker,
        hosted,
    };
    let mut life = || {
        while let Some((due, gil_wait)) = worker.wait_turn() {
            // A panic in a callback or in the runtime must not end the thread silently, nor
            // leave the virtual clock waiting for a turn that never finishes.
            let turn = std::panic::catch_unwind(AssertUnwindSafe(|| worker.turn(due, gil_wait)));
            if let Err(payload) = turn {
                worker.fail(
                    CallbackError::new(format!("panic: {}", panic_message(&*payload))),
                    "iteration",
                );
            }
            worker.finish_turn();
        }
    };
    if hosted {
        shared.host.run_thread(&mut life);
    } else {
        life();
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("(no message)")
}

struct Worker {
    shared: Arc<Shared>,
    id: usize,
    parker: Parker,
    hosted: bool,
}

enum Wait {
    Forever,
    For(Duration),
    /// Virtual clock, right after a turn: yield the CPU in a loop for a short while (until
    /// the master's next grant) before parking, so the next worker finds this vCPU awake.
    Spin(Duration),
}

/// What the competition step decided for this turn.
enum Step {
    Done,
    Conflict {
        parent: usize,
        conflict: Conflict,
        candidates: Vec<usize>,
        situation: Situation,
    },
}

/// How an arbitration ended.
enum Resolution {
    Winner(String),
    NoWinner,
    Default,
}

impl Worker {
    fn cx(&self, id: usize) -> Context {
        Context {
            shared: self.shared.clone(),
            id,
        }
    }

    fn block(&mut self, wait: Wait) -> Duration {
        // Capture the parker as `&mut` (Send); `Parker` is not Sync, so `&Parker` would not be.
        let parker: &mut Parker = &mut self.parker;
        let grants = &self.shared.grants;
        let mut park = move || match wait {
            Wait::Forever => parker.park(),
            Wait::For(d) => parker.park_timeout(d),
            Wait::Spin(d) => {
                let (g0, until) = (grants.load(Ordering::Acquire), Instant::now() + d);
                while grants.load(Ordering::Acquire) == g0 && Instant::now() < until {
                    std::thread::yield_now();
                }
            }
        };
        let shared = &self.shared;
        shared.block(self.hosted, &mut park)
    }

    /// Blocks until this schema's next turn; `None` when the runtime stops.
    fn wait_turn(&mut self) -> Option<(Time, Duration)> {
        let mut gil_wait = Duration::ZERO;
        let mut spun = false;
        loop {
            let wait = {
                let w = self.shared.lock();
                if w.stopping {
                    return None;
                }
                let s = &w.slots[self.id];
                match self.shared.clock {
                    ClockKind::Virtual if s.granted => return Some((w.now, gil_wait)),
                    ClockKind::Virtual if !spun => {
                        spun = true;
                        Wait::Spin(Duration::from_micros(100))
                    }
                    ClockKind::Virtual => Wait::Forever,
                    ClockKind::Wall => match s.due {
                        None => Wait::Forever,
                        Some(t) if w.now >= t => return Some((t, gil_wait)),
                        Some(t) => Wait::For(t.since(w.now)),
                    },
                }
            };
            gil_wait = self.block(wait);
        }
    }

    fn finish_turn(&mut self) {
        let mut w = self.shared.lock();
        let now = w.now;
        let s = &w.slots[self.id];
        if s.due.is_none() && s.pending_deactivate {
            w.schedule_now(self.id); // a faulted schema still gets its `on_deactivate`
        }
        let s = &w.slots[self.id];
        let runs_again = s.due.is_none() && s.state != State::Slept && !s.faulted;
        if runs_again {
            let next = s.last_start.unwrap_or(now) + s.period;
            // Under the wall clock a late schema skips the missed iterations instead of bursting.
            let next = if self.shared.clock == ClockKind::Wall {
                next.max(now)
            } else {
                next
            };
            w.schedule_at(self.id, next);
        }
        if w.slots[self.id].granted {
            w.slots[self.id].granted = false;
            drop(w);
            self.shared
                .turns_finished
                .fetch_add(1, std::sync::atomic::Ordering::Release);
            if let Some(master) = &*self.shared.master.lock().unwrap_or_else(|p| p.into_inner()) {
                master.unpark();
            }
        }
    }

    fn turn(&mut self, due: Time, gil_wait: Duration) {
        let started = Instant::now();
        let (start, kind, schema, deactivate, awake, region, parent) = {
            let mut w = self.shared.lock();
            let now = w.now;
            let s = &mut w.slots[self.id];
            s.due = None;
            let awake = s.state != State::Slept && !s.faulted;
            if awake {
                s.last_start = Some(now);
                s.iterations += 1;
            }
            let deactivate = std::mem::take(&mut s.pending_deactivate);
            (
                now,
                s.kind,
                s.schema.clone(),
                deactivate,
                awake,
                s.region.clone(),
                s.parent,
            )
        };
        let cx = self.cx(self.id);
        if deactivate && let Err(e) = schema.on_deactivate(&cx) {
            self.shared.record_error(self.id, "on_deactivate", e);
        }
        if !awake {
            return;
        }
        match kind {
            Kind::Perceptual => {
                if self.take_pending_activate() {
                    let result = schema.on_activate(&cx);
                    self.check(result, "on_activate");
                }
                if self.is_awake() {
                    let result = schema.iteration(&cx);
                    self.check(result, "iteration");
                }
            }
            Kind::Motor => {
                let wants = match &region {
                    Some(region) => region.matches(&cx).map_err(|e| (e, "region")),
                    None => schema.precondition(&cx).map_err(|e| (e, "precondition")),
                };
                drop(region);
                match wants {
                    Ok(wants) => {
                        if let Step::Conflict {
                            parent,
                            conflict,
                            candidates,
                            situation,
                        } = self.compete(parent, wants)
                        {
                            self.arbitrate(parent, conflict, candidates, situation);
                        }
                        self.run_body(parent, &cx);
                    }
                    Err((e, callback)) => self.fail(e, callback),
                }
            }
        }
        let lateness = if self.shared.clock == ClockKind::Wall {
            start.since(due)
        } else {
            Duration::ZERO
        };
        let wall = WallTiming {
            lateness,
            duration: started.elapsed(),
            gil_wait,
        };
        let name = self.shared.lock().slots[self.id].name.clone();
        if let Ok(mut tr) = self.shared.trace.lock() {
            tr.push(start, EventKind::Iteration { schema: name }, Some(wall));
        }
    }

    fn is_awake(&self) -> bool {
        let w = self.shared.lock();
        w.slots[self.id].state != State::Slept && !w.slots[self.id].faulted
    }

    fn take_pending_activate(&self) -> bool {
        std::mem::take(&mut self.shared.lock().slots[self.id].pending_activate)
    }

    fn check(&self, result: Result<(), CallbackError>, callback: &'static str) {
        if let Err(e) = result {
            self.fail(e, callback);
        }
    }

    /// A callback of this schema failed: record it and take the schema out of control.
    fn fail(&self, error: CallbackError, callback: &'static str) {
        self.shared.record_error(self.id, callback, error);
        let mut garbage = Garbage::new();
        self.shared
            .lock()
            .fault(&self.shared.trace, self.id, &mut garbage);
    }

    /// Runs the body if this schema is ACTIVE, serialized with its siblings' bodies so a
    /// demoted sibling's last iteration never overlaps the winner's first.
    fn run_body(&mut self, parent: Option<usize>, cx: &Context) {
        let lock = parent.map(|p| self.shared.lock().slots[p].level_lock.clone());
        let _guard = lock.as_ref().map(|l| self.lock_level(l));
        let (active, activate, schema) = {
            let mut w = self.shared.lock();
            let s = &mut w.slots[self.id];
            let active = s.state == State::Active && s.parent == parent && !s.faulted;
            let activate = active && std::mem::take(&mut s.pending_activate);
            (active, activate, s.schema.clone())
        };
        if !active {
            return;
        }
        if activate && let Err(e) = schema.on_activate(cx) {
            self.fail(e, "on_activate");
            return;
        }
        let result = schema.iteration(cx);
        self.check(result, "iteration");
    }

    /// Takes a level's lock, released from the host while waiting for it.
    fn lock_level<'a>(&mut self, lock: &'a std::sync::Mutex<()>) -> std::sync::MutexGuard<'a, ()> {
        loop {
            match lock.try_lock() {
                Ok(guard) => return guard,
                Err(std::sync::TryLockError::Poisoned(p)) => return p.into_inner(),
                Err(std::sync::TryLockError::WouldBlock) => {
                    // Wait (without the interpreter) until the holder lets go, then try again
                    // with it: the guard cannot leave the host's wait, it is not Send.
                    self.shared.block(self.hosted, &mut || drop(lock.lock()));
                }
            }
        }
    }
}
