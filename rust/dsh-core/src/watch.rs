//! `Watch`: a read-only handle on a runtime, for observers on threads of their own (a
//! recorder): the clock, the hierarchy, the trace and the stimuli, with no power to change
//! anything. It keeps the runtime's shared state alive, so it may outlive the `Runtime`.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use dsh_base::lock_ignoring_poison;

use crate::error::{Error, Result};
use crate::exec;
use crate::observe::{self, Observer};
use crate::shared::{ClockKind, Shared};
use crate::state::{Kind, State};
use crate::time::Time;
use crate::trace::{Event, Name};
use crate::value::Value;

/// A snapshot of one awake schema, for `hierarchy()`.
#[derive(Clone, Debug)]
pub struct SchemaInfo {
    pub name: Name,
    pub kind: Kind,
    pub state: State,
    /// The motor parent, or for a perceptual schema its first holder; `None` for roots.
    pub parent: Option<Name>,
    pub holders: Vec<Name>,
    pub period: Duration,
    pub params: BTreeMap<String, Value>,
    pub default: bool,
    /// Its declarative activation region as text (`None` for a callable or none).
    pub region: Option<Name>,
    /// The last value of its activation region (motor schemas).
    pub wants: bool,
    pub faulted: bool,
    pub iterations: u64,
    /// Wall clock: iterations that took longer than the period.
    pub overruns: u64,
    /// Depth in the hierarchy: 0 for roots.
    pub depth: usize,
}

/// A read-only handle on a runtime (`Runtime::watch`).
#[derive(Clone)]
pub struct Watch {
    shared: Arc<Shared>,
}

impl Watch {
    pub(crate) fn new(shared: Arc<Shared>) -> Watch {
        Watch { shared }
    }

    pub fn clock(&self) -> ClockKind {
        self.shared.clock
    }

    pub fn now(&self) -> Time {
        self.shared.now()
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
                name: s.name.clone(),
                kind: s.kind,
                state: s.state,
                parent: parent.map(|p| w.slots[p].name.clone()),
                holders: s.holders.iter().map(|&h| w.slots[h].name.clone()).collect(),
                period: s.period,
                params: s.params.clone(),
                default: s.default,
                region: s.region_text.clone(),
                wants: s.wants,
                faulted: s.faulted,
                iterations: s.iterations,
                overruns: s.overruns,
                depth,
            });
            stack.extend(s.children.iter().rev().map(|&c| (c, depth + 1)));
        }
        out
    }

    /// Has `observer` look at the runtime from `first` on (see `Observer`): under the wall
    /// clock the lane runs it (started now if no schema has started it yet), under the
    /// virtual clock the thread that runs the clock.
    pub fn observe(&self, observer: Arc<dyn Observer>, first: Time) -> Result<()> {
        let lane = {
            let mut w = self.shared.lock();
            if w.stopping {
                return Err(Error::Stopped);
            }
            exec::lane::ensure(&self.shared, &mut w)?;
            observe::add(&self.shared, observer, first);
            w.lane.unparker.clone()
        };
        if let Some(lane) = lane {
            lane.unpark(); // to count the new observer in its wait
        }
        Ok(())
    }

    /// Trace events with sequence number `>= since`.
    pub fn trace_since(&self, since: u64) -> Vec<Event> {
        lock_ignoring_poison(&self.shared.trace).since(since)
    }

    /// Trace events other than iterations (one per schema turn) with sequence number
    /// `>= since`: the decisions, without copying the turns.
    pub fn decisions_since(&self, since: u64) -> Vec<Event> {
        lock_ignoring_poison(&self.shared.trace).decisions_since(since)
    }

    /// The last value of `schema`'s stimulus `key` and when it was published.
    pub fn stimulus(&self, schema: &str, key: &str) -> Result<Option<(Value, Time)>> {
        self.shared.board.get(schema, key)
    }
}
