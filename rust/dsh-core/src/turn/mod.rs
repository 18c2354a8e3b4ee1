//! One turn of a schema: whoever takes it (a lane, the schema's own thread, the virtual
//! clock's master) runs this same code, so every executor keeps the same semantics.
//!
//! A turn of a motor schema evaluates its activation region, takes part in its level's
//! competition (calling the parent's arbitration on overlap or absence) and, if it is ACTIVE,
//! runs its body. User callbacks never run under the pool lock.

use std::panic::AssertUnwindSafe;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

mod level;

use crate::conflict::Situation;
use crate::context::Context;
use crate::error::CallbackError;
use crate::pool::World;
use crate::schema::Conflict;
use crate::shared::{ClockKind, Shared};
use crate::state::{Kind, State};
use crate::time::Time;
use crate::trace::{EventKind, WallTiming};

/// What the thread taking a turn does with the host (the interpreter); its caller knows.
#[derive(Copy, Clone, PartialEq, Eq)]
pub(crate) enum HostUse {
    /// It holds the host and the turn runs with it, letting go of it only while it waits for
    /// a level's lock (hosted schemas; every turn under the virtual clock's master).
    Holds,
    /// It holds the host, and the turn (a Rust schema's, on the lane) runs with it released.
    LendsOut,
    /// It does not hold the host (the own thread of a Rust schema).
    Free,
}

/// Runs the turn of `id` that was due at `due`, then schedules its next one. A panic in a
/// callback or in the runtime faults the schema; it never ends the executor's thread.
pub(crate) fn take(shared: &Arc<Shared>, id: usize, due: Time, gil_wait: Duration, host: HostUse) {
    let run = || {
        let mut turn = Turn {
            shared,
            id,
            hosted: host == HostUse::Holds,
        };
        let result = std::panic::catch_unwind(AssertUnwindSafe(|| turn.run(due, gil_wait)));
        let ran = result.unwrap_or_else(|payload| {
            let message = format!("panic: {}", panic_message(&*payload));
            turn.fail(CallbackError::new(message), "iteration");
            None
        });
        turn.finish(ran);
    };
    if host == HostUse::LendsOut {
        shared.block(true, &mut || run());
    } else {
        run();
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("(no message)")
}

pub(crate) struct Turn<'a> {
    shared: &'a Arc<Shared>,
    id: usize,
    /// The thread holds the host: it lets go of it while the turn waits for a level's lock.
    hosted: bool,
}

/// A turn whose schema was awake: when it started and its wall-clock timing.
#[derive(Copy, Clone)]
struct Ran {
    start: Time,
    wall: WallTiming,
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

impl Turn<'_> {
    fn cx(&self, id: usize) -> Context {
        Context {
            shared: self.shared.clone(),
            id,
        }
    }

    /// Schedules the next turn: one period after this one was due (so schemas woken together
    /// stay in phase), or at once when a deactivation is pending. An iteration that ran is
    /// counted and traced here too, in the same lock as the schedule (one lock fewer a turn).
    fn finish(&mut self, ran: Option<Ran>) {
        let clock = self.shared.clock;
        let (iteration, overrun) = {
            let mut w = self.shared.lock();
            let s = &mut w.slots[self.id];
            let overrun =
                ran.is_some_and(|r| clock == ClockKind::Wall && r.wall.duration > s.period);
            s.overruns += u64::from(overrun);
            let traced = ran.map(|r| (r, s.name.clone(), s.period));
            if s.due.is_none() && s.pending_deactivate {
                w.schedule_now(self.id); // a faulted schema still gets its `on_deactivate`
            }
            let s = &w.slots[self.id];
            if s.due.is_none() && s.state != State::Slept && !s.faulted {
                let now = w.now(); // read once, and only to schedule
                let next = s.last_start.unwrap_or(now) + s.period;
                // Under the wall clock a late schema skips the missed iterations instead of
                // bursting.
                let next = if clock == ClockKind::Wall {
                    next.max(now)
                } else {
                    next
                };
                w.schedule_at(self.id, next);
            }
            (traced, overrun)
        };
        let Some((ran, name, period)) = iteration else {
            return;
        };
        if let Ok(mut tr) = self.shared.trace.lock() {
            let schema = name.clone();
            tr.push(ran.start, EventKind::Iteration { schema }, Some(ran.wall));
            if overrun {
                tr.push(
                    ran.start,
                    EventKind::Overrun {
                        schema: name,
                        period,
                    },
                    Some(ran.wall),
                );
            }
        }
    }

    /// The turn's callbacks; what ran is returned for `finish` to count and trace.
    fn run(&mut self, due: Time, gil_wait: Duration) -> Option<Ran> {
        let started = Instant::now();
        let (start, kind, schema, deactivate, awake, region, parent, level_lock, activate) = {
            let mut w = self.shared.lock();
            let now = w.now();
            let World { slots, .. } = &mut *w;
            let s = &mut slots[self.id];
            s.due = None;
            let awake = s.state != State::Slept && !s.faulted;
            if awake {
                // The due time, not the start: the schedule keeps its phase (virtual: equal).
                s.last_start = Some(due);
                s.iterations += 1;
            }
            let deactivate = std::mem::take(&mut s.pending_deactivate);
            // A perceptual schema's activation is taken here, in the same lock, unless an
            // `on_deactivate` runs first (a wake during it belongs to this turn too).
            let activate = (awake && s.kind == Kind::Perceptual && !deactivate)
                .then(|| std::mem::take(&mut s.pending_activate));
            let (kind, schema, region, parent) =
                (s.kind, s.schema.clone(), s.region.clone(), s.parent);
            let level_lock = parent.map(|p| slots[p].level_lock.clone());
            (
                now, kind, schema, deactivate, awake, region, parent, level_lock, activate,
            )
        };
        let cx = self.cx(self.id);
        if deactivate && let Err(e) = schema.on_deactivate(&cx) {
            self.shared.record_error(self.id, "on_deactivate", e);
        }
        if !awake {
            return None;
        }
        match kind {
            Kind::Perceptual => {
                let activate = activate.unwrap_or_else(|| self.take_pending_activate());
                if activate {
                    let result = schema.on_activate(&cx);
                    self.check(result, "on_activate");
                }
                // Awake as of the lock above; a callback since may have slept or faulted it.
                if !(activate || deactivate) || self.is_awake() {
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
                        self.run_body(parent, level_lock.as_deref(), &cx);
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
        Some(Ran { start, wall })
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
        self.shared.lock().fault(&self.shared.trace, self.id);
    }

    /// Runs the body if this schema is ACTIVE, serialized with its siblings' bodies so a
    /// demoted sibling's last iteration never overlaps the winner's first.
    fn run_body(&mut self, parent: Option<usize>, level_lock: Option<&Mutex<()>>, cx: &Context) {
        let _guard = level_lock.map(|l| self.lock_level(l));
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

    /// Takes a level's lock, released from the host while waiting for it (an own-thread
    /// sibling may hold it, and need the host to finish).
    fn lock_level<'a>(&mut self, lock: &'a Mutex<()>) -> std::sync::MutexGuard<'a, ()> {
        loop {
            if let Some(guard) = dsh_base::try_lock_ignoring_poison(lock) {
                return guard;
            }
            // Wait (without the interpreter) until the holder lets go, then try again with it:
            // the guard cannot leave the host's wait, it is not Send.
            self.shared.block(self.hosted, &mut || drop(lock.lock()));
        }
    }
}
