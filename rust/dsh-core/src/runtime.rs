//! The runtime: owns the pool and its executors, runs the clock, answers queries.

use std::any::Any;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, Weak};
use std::time::{Duration, Instant};

use crossbeam_utils::sync::Unparker;
use dsh_base::lock_ignoring_poison;

use crate::context::Context;
use crate::error::{Error, Result};
use crate::exec;
use crate::host::Host;
use crate::pool::{Slot, WakeOptions, World};
use crate::schedule::{Lane, Runner};
use crate::schema::{CallbackResult, Schema};
use crate::shared::{ClockKind, ErrorReport, Executor, Shared};
use crate::state::{Kind, State};
use crate::time::Time;
use crate::trace::Event;
use crate::trigger::Trigger;
use crate::value::Value;
use crate::watch::{SchemaInfo, Watch};
/// How a schema's turns are run.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct Placement {
    /// Its callbacks need the host (the Python interpreter): its turns run with the host held
    /// (the others run with it released), and its own thread, if any, is attached to it.
    pub hosted: bool,
    /// It gets an OS thread of its own (a schema that blocks on I/O, or computes for long with
    /// the interpreter released), whatever the executor.
    pub own_thread: bool,
}

/// The pool, its executors and its clock.
pub struct Runtime {
    shared: Arc<Shared>,
    seed: u64,
}

/// What a retired schema becomes: the runtime let go of the user's object.
struct Retired;

impl Schema for Retired {
    fn iteration(&self, _cx: &Context) -> CallbackResult<()> {
        Ok(())
    }
}

impl Runtime {
    /// A runtime whose schemas' turns are tasks on lanes (`Executor::Lanes`).
    pub fn new(clock: ClockKind, seed: u64, host: Arc<dyn Host>) -> Runtime {
        Runtime::with_executor(clock, Executor::Lanes, seed, host)
    }

    pub fn with_executor(
        clock: ClockKind,
        executor: Executor,
        seed: u64,
        host: Arc<dyn Host>,
    ) -> Runtime {
        let world = World {
            slots: Vec::new(),
            by_name: Default::default(),
            queue: Default::default(),
            lane: Lane::new(),
            virtual_clock: clock == ClockKind::Virtual,
            stopping: false,
            virtual_now: Time::ZERO,
            origin: Instant::now(),
            wakeups: Vec::new(),
            garbage: Vec::new(),
        };
        Runtime {
            shared: Arc::new(Shared::new(clock, executor, world, host)),
            seed,
        }
    }

    pub fn clock(&self) -> ClockKind {
        self.shared.clock
    }

    pub fn executor(&self) -> Executor {
        self.shared.executor
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    pub fn now(&self) -> Time {
        self.shared.now()
    }

    /// Adds a schema to the pool, SLEPT: no timer entry, and no thread of its own running.
    pub fn add(
        &self,
        name: &str,
        kind: Kind,
        period: Duration,
        schema: Arc<dyn Schema>,
        placement: Placement,
    ) -> Result<Context> {
        if period.is_zero() {
            return Err(Error::Invalid(format!(
                "schema {name:?}: the period must be positive"
            )));
        }
        let own = placement.own_thread || self.shared.executor == Executor::Threads;
        let hosted = placement.hosted;
        let mut w = self.shared.lock();
        if w.stopping {
            return Err(Error::Stopped);
        }
        if w.by_name.contains_key(name) {
            return Err(Error::DuplicateName(name.to_string()));
        }
        let id = w.slots.len();
        // Threads start under the lock; they take it first thing, so they wait for the slot.
        let runner = if own {
            let body = move |shared, parker| exec::thread::main(shared, id, hosted, parker);
            Runner::Thread(exec::spawn(&self.shared, format!("dsh:{name}"), body)?)
        } else {
            exec::lane::ensure(&self.shared, &mut w)?;
            Runner::Lane
        };
        let name: Arc<str> = name.into();
        w.by_name.insert(name.clone(), id);
        self.shared.board.add(id, name.clone());
        w.slots.push(Slot {
            name,
            kind,
            schema,
            period,
            params: BTreeMap::new(),
            held: Vec::new(),
            held_period: None,
            state: State::Slept,
            parent: None,
            root: false,
            holders: Vec::new(),
            region: None,
            region_text: None,
            default: false,
            wants: false,
            evaluated: false,
            faulted: false,
            children: Vec::new(),
            active_child: None,
            due: None,
            runner,
            hosted,
            granted: false,
            last_start: None,
            pending_activate: false,
            pending_deactivate: false,
            iterations: 0,
            overruns: 0,
            level_lock: Default::default(),
        });
        Ok(Context {
            shared: self.shared.clone(),
            id,
        })
    }

    /// A context acting as the runtime itself on `name` (for queries from outside schemas).
    pub fn context(&self, name: &str) -> Result<Context> {
        let id = self.shared.lock().id(name)?;
        Ok(Context {
            shared: self.shared.clone(),
            id,
        })
    }

    /// A handle that makes `name`'s next turn due at once whenever it is fired, from any
    /// thread (a robot's message arrived), while the schema is awake (`crate::trigger`).
    pub fn trigger(&self, name: &str) -> Result<Trigger> {
        let id = self.shared.lock().id(name)?;
        Ok(Trigger::new(&self.shared, id))
    }

    /// `follower` takes a turn at once whenever `publisher` publishes, while it is awake
    /// (between its periodic turns): it reacts to the stimuli as they come.
    pub fn follow(&self, follower: &str, publisher: &str) -> Result<()> {
        let (f, p) = {
            let w = self.shared.lock();
            (w.id(follower)?, w.id(publisher)?)
        };
        if f == p {
            return Err(Error::Invalid(format!(
                "schema {follower:?} cannot follow itself"
            )));
        }
        self.shared.follows.add(p, f);
        Ok(())
    }

    /// Wakes `name` as a root of the hierarchy, with its parameters.
    pub fn start(&self, name: &str, params: Vec<(String, Value)>) -> Result<()> {
        let tr = &self.shared.trace;
        let mut w = self.shared.lock();
        if w.stopping {
            return Err(Error::Stopped);
        }
        let id = w.id(name)?;
        w.wake(
            tr,
            None,
            id,
            WakeOptions {
                params,
                ..Default::default()
            },
        )
    }

    /// Holds parameters of schema `name` (and its period, when given) at a value whoever wakes
    /// it, and `start`: every wake carries them over what the waker gives, so the schema
    /// reads them as its parameters and the trace shows them as modulation. Values given again
    /// replace the held ones; the others stay.
    pub fn fix_params(
        &self,
        name: &str,
        params: Vec<(String, Value)>,
        period: Option<Duration>,
    ) -> Result<()> {
        let mut w = self.shared.lock();
        let id = w.id(name)?;
        let slot = &mut w.slots[id];
        let mut replaced = Vec::new();
        for (key, value) in params {
            match slot.held.iter_mut().find(|(k, _)| *k == key) {
                Some((_, held)) => replaced.push(std::mem::replace(held, value)),
                None => slot.held.push((key, value)),
            }
        }
        if period.is_some() {
            slot.held_period = period;
        }
        w.discard(replaced); // user objects: dropped once the lock is released
        Ok(())
    }

    /// Puts a root back in the pool, with its whole subtree.
    pub fn release(&self, name: &str) -> Result<()> {
        let tr = &self.shared.trace;
        let mut w = self.shared.lock();
        let id = w.id(name)?;
        if !w.slots[id].root {
            return Err(Error::NotAllowed(format!(
                "{name:?} was not started by the runtime"
            )));
        }
        w.release(tr, None, id);
        Ok(())
    }

    pub fn state(&self, name: &str) -> Result<State> {
        let w = self.shared.lock();
        Ok(w.slots[w.id(name)?].state)
    }

    /// Runs the hierarchy for `duration` (forever if `None`), calling `poll` between steps; the
    /// run ends early when `poll` returns true, when the runtime stops, or (virtual clock) when
    /// no schema has anything left to do.
    pub fn run(&self, duration: Option<Duration>, poll: &mut dyn FnMut() -> bool) -> Result<()> {
        self.run_polling(duration, Some(Duration::from_millis(10)), poll)
    }

    /// `run`, with `poll` called every `every` under the wall clock (each time the clock
    /// advances under the virtual clock). The calling thread takes the virtual clock's turns
    /// itself; under the wall clock it only waits, with the host released. With `every` `None`
    /// it polls only when woken: by `stop`, a callback's failure, or a `RunWaker`.
    /// Repeated failures not reported yet are reported when it returns (`crate::repeats`).
    pub fn run_polling(
        &self,
        duration: Option<Duration>,
        every: Option<Duration>,
        poll: &mut dyn FnMut() -> bool,
    ) -> Result<()> {
        let result = self.run_until(duration, every, poll);
        self.shared.flush_repeats();
        result
    }

    fn run_until(
        &self,
        duration: Option<Duration>,
        every: Option<Duration>,
        poll: &mut dyn FnMut() -> bool,
    ) -> Result<()> {
        let end = duration.map(|d| self.now() + d);
        if self.shared.clock == ClockKind::Virtual {
            return exec::master::run(&self.shared, end, poll);
        }
        let mut parker = self.shared.master_parker();
        loop {
            if self.shared.lock().stopping || poll() {
                return Ok(());
            }
            let now = self.now();
            let step = match end {
                Some(end) if now >= end => return Ok(()),
                Some(end) => Some(every.map_or(end.since(now), |e| end.since(now).min(e))),
                None => every,
            };
            // `stop` unparks it, so a run ends as soon as the runtime stops.
            let parker = &mut parker;
            self.shared.block(true, &mut move || match step {
                Some(step) => parker.park_timeout(step),
                None => parker.park(),
            });
        }
    }

    /// A handle that wakes this runtime's `run_polling` wherever it waits, from any thread.
    pub fn run_waker(&self) -> RunWaker {
        RunWaker(Arc::downgrade(&self.shared))
    }

    /// Stops every executor, waits for their threads and lets go of every user object.
    /// Idempotent.
    pub fn stop(&self) {
        self.halt();
        drop(self.retire());
        let _ = self.flush_trace();
    }

    /// Stops every executor and waits for their threads (the first half of `stop`). A thread
    /// that stops the runtime from its own callback is not waited for: it ends on its own when
    /// the callback returns.
    pub fn halt(&self) {
        let unparkers: Vec<Unparker> = {
            let mut w = self.shared.lock();
            w.stopping = true;
            let own = w.slots.iter().filter_map(|s| match &s.runner {
                Runner::Thread(u) => Some(u.clone()),
                Runner::Lane => None,
            });
            own.chain(w.lane.unparker.clone()).collect()
        };
        for u in unparkers {
            u.unpark();
        }
        self.shared.wake_master();
        let threads = std::mem::take(&mut *lock_ignoring_poison(&self.shared.threads));
        let me = std::thread::current().id();
        for t in threads {
            if t.thread().id() == me {
                continue;
            }
            // A thread that panicked has already reported through its own error path.
            let _ = t.join();
        }
    }

    /// Takes every user object out of the pool (schemas, regions, parameters, stimuli) and
    /// hands them to the caller, who drops them outside any lock (the second half of `stop`).
    /// Names, states and the trace stay readable.
    pub fn retire(&self) -> Vec<Box<dyn Any + Send>> {
        let mut w = self.shared.lock();
        w.stopping = true;
        let mut out: Vec<Box<dyn Any + Send>> = Vec::with_capacity(w.slots.len() * 4);
        for s in &mut w.slots {
            out.push(Box::new(std::mem::replace(
                &mut s.schema,
                Arc::new(Retired) as Arc<dyn Schema>,
            )));
            out.push(Box::new(s.region.take()));
            out.push(Box::new(std::mem::take(&mut s.params)));
        }
        out.extend(
            self.shared
                .board
                .take_all()
                .into_iter()
                .map(|b| Box::new(b) as Box<dyn Any + Send>),
        );
        out
    }

    /// Calls `f` with each user object the pool holds (schemas and regions), for a garbage
    /// collector's traversal. Returns false, having visited nothing, when the pool is locked
    /// right now: the collector must not wait, and seeing nothing only keeps objects alive.
    pub fn visit_user_objects(&self, f: &mut dyn FnMut(&dyn Any)) -> bool {
        let Some(w) = self.shared.try_lock() else {
            return false;
        };
        for s in &w.slots {
            f(&*s.schema as &dyn Any);
            if let Some(region) = &s.region {
                f(&**region as &dyn Any);
            }
        }
        true
    }

    pub fn is_stopped(&self) -> bool {
        self.shared.lock().stopping
    }

    /// Each awake schema, roots first, children under their parent in wake order.
    pub fn hierarchy(&self) -> Vec<SchemaInfo> {
        self.watch().hierarchy()
    }

    /// A read-only handle on this runtime for observers on other threads.
    pub fn watch(&self) -> Watch {
        Watch::new(self.shared.clone())
    }

    /// Trace events with sequence number `>= since`.
    pub fn trace_since(&self, since: u64) -> Vec<Event> {
        self.watch().trace_since(since)
    }

    /// Events dropped from memory because the trace exceeded its capacity: (decisions,
    /// iterations). The iterations are a ring of the last 65,536; decisions keep a million.
    pub fn trace_dropped(&self) -> (u64, u64) {
        lock_ignoring_poison(&self.shared.trace).dropped()
    }

    /// Writes the trace so far to `path` as JSON Lines and keeps appending to it.
    pub fn trace_to(&self, path: &Path) -> std::io::Result<()> {
        lock_ignoring_poison(&self.shared.trace).write_to(path)
    }

    pub fn flush_trace(&self) -> std::result::Result<(), String> {
        lock_ignoring_poison(&self.shared.trace).flush()
    }

    /// Callback failures since the last call (each also in the trace).
    pub fn take_errors(&self) -> Vec<ErrorReport> {
        std::mem::take(&mut *lock_ignoring_poison(&self.shared.errors))
    }

    /// Number of schemas in the pool.
    pub fn len(&self) -> usize {
        self.shared.lock().slots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Names of the schemas in the pool, in the order they were added.
    pub fn names(&self) -> Vec<String> {
        self.shared
            .lock()
            .slots
            .iter()
            .map(|s| s.name.to_string())
            .collect()
    }
}

impl Drop for Runtime {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Wakes the thread in `Runtime::run_polling`, which then polls at once: how a binding lets a
/// run hear of what comes from outside the runtime (a signal) without polling for it. Holds
/// the runtime weakly.
#[derive(Clone)]
pub struct RunWaker(Weak<Shared>);

impl RunWaker {
    pub fn wake(&self) {
        if let Some(shared) = self.0.upgrade() {
            shared.wake_master();
        }
    }
}
