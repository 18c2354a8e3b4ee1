//! The runtime: owns the pool and the schema threads, runs the clock, answers queries.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use crossbeam_utils::sync::Parker;

use crate::context::Context;
use crate::error::{Error, Result};
use crate::host::Host;
use crate::pool::{Garbage, Slot, WakeOptions, World};
use crate::schema::Schema;
use crate::shared::{ClockKind, ErrorReport, Shared};
use crate::state::{Kind, State};
use crate::time::Time;
use crate::trace::Event;
use crate::value::Value;
use crate::worker;
/// A snapshot of one awake schema, for `hierarchy()`.
#[derive(Clone, Debug)]
pub struct SchemaInfo {
    pub name: String,
    pub kind: Kind,
    pub state: State,
    /// The motor parent, or for a perceptual schema its first holder; `None` for roots.
    pub parent: Option<String>,
    pub holders: Vec<String>,
    pub period: Duration,
    pub params: BTreeMap<String, Value>,
    pub default: bool,
    pub faulted: bool,
    pub iterations: u64,
    /// Depth in the hierarchy: 0 for roots.
    pub depth: usize,
}

/// The pool, its threads and its clock.
pub struct Runtime {
    shared: Arc<Shared>,
    threads: Mutex<Vec<JoinHandle<()>>>,
    seed: u64,
}

/// Stack of a schema thread: room for deep Python or Rust callbacks; only touched pages cost memory.
const STACK_BYTES: usize = 2 << 20;

impl Runtime {
    pub fn new(clock: ClockKind, seed: u64, host: Arc<dyn Host>) -> Runtime {
        let world = World {
            slots: Vec::new(),
            by_name: Default::default(),
            queue: Default::default(),
            virtual_clock: clock == ClockKind::Virtual,
            stopping: false,
            now: Time::ZERO,
            wakeups: Vec::new(),
        };
        Runtime {
            shared: Arc::new(Shared::new(clock, world, host)),
            threads: Mutex::new(Vec::new()),
            seed,
        }
    }

    pub fn clock(&self) -> ClockKind {
        self.shared.clock
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    pub fn now(&self) -> Time {
        self.shared.now()
    }

    /// Adds a schema to the pool, SLEPT, with its thread parked. `hosted` runs its thread
    /// inside the host (for schemas whose callbacks need the interpreter).
    pub fn add(
        &self,
        name: &str,
        kind: Kind,
        period: Duration,
        schema: Arc<dyn Schema>,
        hosted: bool,
    ) -> Result<Context> {
        if period.is_zero() {
            return Err(Error::Invalid(format!(
                "schema {name:?}: the period must be positive"
            )));
        }
        let parker = Parker::new();
        let id = {
            let mut w = self.shared.lock();
            if w.stopping {
                return Err(Error::Stopped);
            }
            if w.by_name.contains_key(name) {
                return Err(Error::DuplicateName(name.to_string()));
            }
            let id = w.slots.len();
            let name: Arc<str> = name.into();
            w.by_name.insert(name.clone(), id);
            w.slots.push(Slot {
                name,
                kind,
                schema,
                hosted,
                period,
                params: BTreeMap::new(),
                state: State::Slept,
                parent: None,
                root: false,
                holders: Vec::new(),
                region: None,
                default: false,
                wants: false,
                evaluated: false,
                faulted: false,
                children: Vec::new(),
                active_child: None,
                due: None,
                granted: false,
                last_start: None,
                pending_activate: false,
                pending_deactivate: false,
                stimuli: BTreeMap::new(),
                iterations: 0,
                unparker: parker.unparker().clone(),
                level_lock: Default::default(),
            });
            id
        };
        let shared = self.shared.clone();
        let handle = std::thread::Builder::new()
            .name(format!("dsh:{name}"))
            .stack_size(STACK_BYTES)
            .spawn(move || worker::thread_main(shared, id, parker))
            .map_err(|e| Error::Invalid(format!("cannot start a thread for {name:?}: {e}")))?;
        self.threads
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(handle);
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

    /// Wakes `name` as a root of the hierarchy, with its parameters.
    pub fn start(&self, name: &str, params: Vec<(String, Value)>) -> Result<()> {
        let mut garbage = Garbage::new();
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
            &mut garbage,
        )
    }

    /// Puts a root back in the pool, with its whole subtree.
    pub fn release(&self, name: &str) -> Result<()> {
        let mut garbage = Garbage::new();
        let tr = &self.shared.trace;
        let mut w = self.shared.lock();
        let id = w.id(name)?;
        if !w.slots[id].root {
            return Err(Error::NotAllowed(format!(
                "{name:?} was not started by the runtime"
            )));
        }
        w.release(tr, None, id, &mut garbage);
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
        let end = duration.map(|d| self.now() + d);
        match self.shared.clock {
            ClockKind::Virtual => self.run_virtual(end, poll),
            ClockKind::Wall => loop {
                if self.shared.lock().stopping || poll() {
                    return Ok(());
                }
                let now = self.now();
                let step = Duration::from_millis(10);
                match end {
                    Some(end) if now >= end => return Ok(()),
                    Some(end) => std::thread::sleep(end.since(now).min(step)),
                    None => std::thread::sleep(step),
                }
            },
        }
    }

    fn run_virtual(&self, end: Option<Time>, poll: &mut dyn FnMut() -> bool) -> Result<()> {
        let parker = Parker::new();
        *self.shared.master.lock().unwrap_or_else(|p| p.into_inner()) =
            Some(parker.unparker().clone());
        let mut last_t = None;
        loop {
            let granted = {
                let mut w = self.shared.lock();
                if w.stopping {
                    return Ok(());
                }
                let Some(&std::cmp::Reverse((t, id))) = w.queue.peek() else {
                    if let Some(end) = end {
                        self.shared.set_virtual_now(&mut w, end);
                    }
                    return Ok(());
                };
                if end.is_some_and(|end| t >= end) {
                    if let Some(end) = end {
                        self.shared.set_virtual_now(&mut w, end);
                    }
                    return Ok(());
                }
                w.queue.pop();
                if w.slots[id].due != Some(t) {
                    continue; // stale: rescheduled or put to sleep since
                }
                self.shared.set_virtual_now(&mut w, t);
                w.slots[id].granted = true;
                w.wakeups.push(id); // unparked once the lock is released
                self.shared.grants.fetch_add(1, Ordering::Release);
                (t, id)
            };
            let before = self.shared.turns_finished.load(Ordering::Acquire);
            let spin_until = std::time::Instant::now() + Duration::from_micros(200);
            while self.shared.turns_finished.load(Ordering::Acquire) == before
                && std::time::Instant::now() < spin_until
            {
                std::thread::yield_now();
            }
            loop {
                let w = self.shared.lock();
                if w.stopping {
                    return Ok(()); // stopped from another thread while a turn ran
                }
                if !w.slots[granted.1].granted {
                    break;
                }
                drop(w);
                parker.park_timeout(Duration::from_millis(100));
            }
            if last_t != Some(granted.0) {
                last_t = Some(granted.0);
                if poll() {
                    return Ok(());
                }
            }
        }
    }

    /// Ends every schema thread and waits for them. Idempotent.
    pub fn stop(&self) {
        {
            let mut w = self.shared.lock();
            w.stopping = true;
            for slot in &w.slots {
                slot.unparker.unpark();
            }
        }
        let threads = std::mem::take(&mut *self.threads.lock().unwrap_or_else(|p| p.into_inner()));
        let me = std::thread::current().id();
        for t in threads {
            // A schema that stops the runtime from its own callback cannot wait for itself:
            // its thread ends on its own when the callback returns.
            if t.thread().id() == me {
                continue;
            }
            // A thread that panicked has already reported through its own error path.
            let _ = t.join();
        }
        let _ = self.flush_trace();
    }

    pub fn is_stopped(&self) -> bool {
        self.shared.lock().stopping
    }

    /// Each awake schema, roots first, children under their parent in wake order.
    pub fn hierarchy(&self) -> Vec<SchemaInfo> {
        let w = self.shared.lock();
        let mut out = Vec::new();
        let mut seen = vec![false; w.slots.len()];
        let roots: Vec<usize> = (0..w.slots.len()).filter(|&i| w.slots[i].root).collect();
        let mut stack: Vec<(usize, usize)> = roots.into_iter().rev().map(|r| (r, 0)).collect();
        while let Some((id, depth)) = stack.pop() {
            if std::mem::replace(&mut seen[id], true) {
                continue;
            }
            let s = &w.slots[id];
            let parent = s.parent.or_else(|| s.holders.first().copied());
            out.push(SchemaInfo {
                name: s.name.to_string(),
                kind: s.kind,
                state: s.state,
                parent: parent.map(|p| w.slots[p].name.to_string()),
                holders: s
                    .holders
                    .iter()
                    .map(|&h| w.slots[h].name.to_string())
                    .collect(),
                period: s.period,
                params: s.params.clone(),
                default: s.default,
                faulted: s.faulted,
                iterations: s.iterations,
                depth,
            });
            stack.extend(s.children.iter().rev().map(|&c| (c, depth + 1)));
        }
        out
    }

    /// Trace events with sequence number `>= since`.
    pub fn trace_since(&self, since: u64) -> Vec<Event> {
        self.shared
            .trace
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .since(since)
    }

    /// Events dropped from memory because the trace exceeded its capacity.
    pub fn trace_dropped(&self) -> u64 {
        self.shared
            .trace
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .dropped()
    }

    /// Writes the trace so far to `path` as JSON Lines and keeps appending to it.
    pub fn trace_to(&self, path: &Path) -> std::io::Result<()> {
        self.shared
            .trace
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .write_to(path)
    }

    pub fn flush_trace(&self) -> std::result::Result<(), String> {
        self.shared
            .trace
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .flush()
    }

    /// Callback failures since the last call (each also in the trace).
    pub fn take_errors(&self) -> Vec<ErrorReport> {
        std::mem::take(&mut *self.shared.errors.lock().unwrap_or_else(|p| p.into_inner()))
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
