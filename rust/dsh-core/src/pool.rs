//! The pool of schemas and the bookkeeping of the hierarchy: who woke whom, levels, states,
//! schedules. Everything here runs under the runtime's one lock and never calls user code.

use std::any::Any;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crossbeam_utils::sync::Unparker;

use crate::area;
use crate::board::Board;
use crate::conflict::Sibling;
use crate::error::{Error, Result};
use crate::names::ByName;
use crate::schedule::{DueQueue, Lane, Runner};
use crate::schema::{Region, Schema};
use crate::state::{Kind, State};
use crate::time::Time;
use crate::trace::{EventKind, Name, Trace};
use crate::value::Value;

/// Objects let go of under the lock; dropped after it is released (see `WorldGuard`), because
/// dropping a host object (a Python callable) may run code that calls back into the runtime.
pub(crate) type Garbage = Vec<Box<dyn Any + Send>>;

/// One schema of the pool.
pub(crate) struct Slot {
    pub name: Name,
    pub kind: Kind,
    pub schema: Arc<dyn Schema>,
    pub period: Duration,
    pub params: BTreeMap<String, Value>,
    /// Parameters (and a period) held whoever wakes it (`Runtime::fix_params`): a parameter
    /// study's way in, merged over what each waker gives.
    pub held: Vec<(String, Value)>,
    pub held_period: Option<Duration>,
    pub state: State,
    /// The motor schema's waker: the parent of its level.
    pub parent: Option<usize>,
    /// Started by the runtime itself; a level of its own.
    pub root: bool,
    /// Perceptual schemas: every awake schema that holds it (the reference count).
    pub holders: Vec<usize>,
    pub region: Option<Arc<dyn Region>>,
    /// The declarative region's text, kept from when it was set (snapshots read it often).
    pub region_text: Option<Name>,
    pub default: bool,
    /// The last value of its activation region.
    pub wants: bool,
    /// It has evaluated its region since it was woken (until then its level does not decide,
    /// so a freshly woken level does not start with a false absence).
    pub evaluated: bool,
    /// A callback failed: it does not compete or iterate until it sleeps and is woken again.
    pub faulted: bool,
    /// Schemas this one woke, in wake order; for motor children this is its level.
    pub children: Vec<usize>,
    /// The ACTIVE child of the level this schema parents.
    pub active_child: Option<usize>,
    /// When its next turn is due; `None` while it has nothing to do.
    pub due: Option<Time>,
    /// Who takes its turns: the lane, or its own thread.
    pub runner: Runner,
    /// Its callbacks need the host (the interpreter); the others run with the host released.
    pub hosted: bool,
    /// Own thread under the virtual clock: the time master granted it the current turn.
    pub granted: bool,
    pub last_start: Option<Time>,
    pub pending_activate: bool,
    pub pending_deactivate: bool,
    pub iterations: u64,
    /// Wall clock: iterations that took longer than the period.
    pub overruns: u64,
    /// Serializes the bodies of this schema's children and the arbitration of their level.
    pub level_lock: Arc<Mutex<()>>,
}

/// What a parent passes when it wakes (or re-modulates) a child.
#[derive(Default)]
pub struct WakeOptions {
    pub region: Option<Arc<dyn Region>>,
    /// Marks (or unmarks) the level's default child; `None` keeps what it was.
    pub default: Option<bool>,
    pub period: Option<Duration>,
    pub params: Vec<(String, Value)>,
}

pub(crate) struct World {
    pub slots: Vec<Slot>,
    pub by_name: ByName,
    /// Virtual clock: every due turn, lanes' and own threads' alike.
    pub queue: DueQueue,
    /// Wall clock: the lane's due turns.
    pub lane: Lane,
    pub virtual_clock: bool,
    pub stopping: bool,
    /// Virtual clock: the time the master advanced to (`Shared::set_virtual_now`).
    pub virtual_now: Time,
    /// Wall clock: the runtime's time zero. Its time is read when asked (`now`), not at each
    /// lock: most of a turn's locks never look at it, and each read is a `clock_gettime`.
    pub origin: Instant,
    /// Threads to unpark once the lock is released (see `WorldGuard`), so a woken thread does
    /// not run straight into the lock its waker still holds.
    pub wakeups: Vec<Unparker>,
    /// The one place that owns what was let go of under the lock (see `Garbage`).
    pub garbage: Garbage,
}

/// Whether `id` is awake and still in the position the caller saw.
pub(crate) fn same_parent(w: &World, id: usize, parent: Option<usize>) -> bool {
    w.slots[id].state != State::Slept && w.slots[id].parent == parent
}

impl World {
    /// The runtime's time: the virtual clock's, or the wall clock's read now.
    pub fn now(&self) -> Time {
        if self.virtual_clock {
            self.virtual_now
        } else {
            Time::wall_since(self.origin)
        }
    }

    /// Keeps `object` until the lock is released, then drops it (see `Garbage`).
    pub fn discard(&mut self, object: impl Any + Send) {
        self.garbage.push(Box::new(object));
    }

    pub fn id(&self, name: &str) -> Result<usize> {
        self.by_name
            .get(name)
            .copied()
            .ok_or_else(|| Error::UnknownSchema(name.to_string()))
    }

    fn name_of(&self, id: Option<usize>) -> Option<Name> {
        id.map(|i| self.slots[i].name.clone())
    }

    pub fn set_state(&mut self, tr: &Mutex<Trace>, id: usize, to: State, by: Option<usize>) {
        let from = self.slots[id].state;
        if from == to {
            return;
        }
        self.slots[id].state = to;
        let event = EventKind::State {
            schema: self.slots[id].name.clone(),
            from,
            to,
            by: self.name_of(by),
        };
        push(tr, self.now(), event);
    }

    /// The children of `parent` that form its level, as seen by the level decision.
    /// Whether every child of `parent`'s level has evaluated its region since it was woken.
    pub fn level_evaluated(&self, parent: usize) -> bool {
        self.slots[parent].children.iter().all(|&c| {
            self.slots[c].kind != Kind::Motor || self.slots[c].evaluated || self.slots[c].faulted
        })
    }

    pub fn level(&self, parent: usize) -> Vec<Sibling> {
        let active = self.slots[parent].active_child;
        self.slots[parent]
            .children
            .iter()
            .filter(|&&c| self.slots[c].kind == Kind::Motor)
            .map(|&c| {
                let s = &self.slots[c];
                Sibling {
                    id: c,
                    wants: s.wants,
                    active: active == Some(c),
                    default: s.default,
                    faulted: s.faulted,
                }
            })
            .collect()
    }

    /// Wakes `target` on behalf of `waker` (`None`: the runtime starts a root), or re-modulates
    /// it if `waker` already holds it.
    pub fn wake(
        &mut self,
        tr: &Mutex<Trace>,
        waker: Option<usize>,
        target: usize,
        mut opts: WakeOptions,
    ) -> Result<()> {
        self.hold_fixed(target, &mut opts);
        if let Some(w) = waker {
            let ws = &self.slots[w];
            let allowed = match ws.kind {
                Kind::Motor => ws.state == State::Active,
                Kind::Perceptual => {
                    ws.state == State::Active && self.slots[target].kind == Kind::Perceptual
                }
            };
            if !allowed {
                return Err(Error::NotAllowed(format!(
                    "{} ({} schema, {}) cannot wake {:?}: only ACTIVE motor schemas wake others, \
                     and perceptual schemas wake only perceptual ones",
                    ws.name,
                    ws.kind.as_str(),
                    ws.state,
                    self.slots[target].name
                )));
            }
            if w == target {
                return Err(Error::NotAllowed(format!("{} cannot wake itself", ws.name)));
            }
        }
        let was_slept = self.slots[target].state == State::Slept;
        match self.slots[target].kind {
            Kind::Perceptual => {
                if let Some(w) = waker
                    && !self.slots[target].holders.contains(&w)
                {
                    self.slots[target].holders.push(w);
                    self.slots[w].children.push(target);
                }
                if waker.is_none() {
                    self.slots[target].root = true;
                }
                if was_slept {
                    self.slots[target].pending_activate = true;
                    self.set_state(tr, target, State::Active, waker);
                }
            }
            Kind::Motor => {
                let current = self.slots[target].parent;
                if !was_slept && (current != waker || (waker.is_none() && !self.slots[target].root))
                {
                    return Err(Error::Busy {
                        schema: self.slots[target].name.to_string(),
                        parent: self
                            .name_of(current)
                            .map_or_else(|| "the runtime".into(), |n| n.to_string()),
                    });
                }
                if was_slept {
                    self.slots[target].parent = waker;
                    self.slots[target].root = waker.is_none();
                    if let Some(w) = waker {
                        self.slots[w].children.push(target);
                    }
                    self.slots[target].wants = false;
                    self.slots[target].evaluated = false;
                    self.set_state(tr, target, State::Checking, waker);
                }
                if let Some(region) = opts.region {
                    self.set_region(tr, waker, target, region);
                }
                if let Some(default) = opts.default {
                    self.slots[target].default = default;
                }
            }
        }
        if let Some(period) = opts.period {
            self.set_period(tr, waker, target, period);
        }
        for (key, value) in opts.params {
            self.set_param(tr, waker, target, key, value);
        }
        if was_slept {
            self.schedule_now(target);
        }
        Ok(())
    }

    /// Merges the parameters held for `target` over what its waker gives: a held key takes
    /// the waker's place (one param event, not two each wake), the others follow in order.
    fn hold_fixed(&mut self, target: usize, opts: &mut WakeOptions) {
        let slot = &self.slots[target];
        let mut replaced = Vec::new();
        for (key, value) in &slot.held {
            match opts.params.iter_mut().find(|(k, _)| k == key) {
                Some((_, given)) => replaced.push(std::mem::replace(given, value.clone())),
                None => opts.params.push((key.clone(), value.clone())),
            }
        }
        if slot.held_period.is_some() {
            opts.period = slot.held_period;
        }
        if !replaced.is_empty() {
            self.discard(replaced); // the waker's values: dropped once the lock is released
        }
    }

    /// Gives `target` a new activation region; the same declarative area again changes
    /// nothing, and a new area is a trace event (callables are not: they come every wake).
    fn set_region(
        &mut self,
        tr: &Mutex<Trace>,
        by: Option<usize>,
        target: usize,
        region: Arc<dyn Region>,
    ) {
        let old = self.slots[target].region.as_deref();
        if old.is_some_and(|old| area::same(old, &*region)) {
            self.discard(region);
            return;
        }
        let text: Option<Name> = region.describe().map(Into::into);
        if let Some(text) = &text
            && self.slots[target].region_text.as_ref() != Some(text)
        {
            let event = EventKind::Region {
                schema: self.slots[target].name.clone(),
                by: self.name_of(by),
                region: text.to_string(),
            };
            push(tr, self.now(), event);
        }
        self.slots[target].region_text = text;
        if let Some(old) = self.slots[target].region.replace(region) {
            self.discard(old);
        }
    }

    pub fn set_param(
        &mut self,
        tr: &Mutex<Trace>,
        by: Option<usize>,
        target: usize,
        key: String,
        value: Value,
    ) {
        if self.slots[target].params.get(&key) == Some(&value) {
            self.discard(value);
            return;
        }
        let event = EventKind::Param {
            schema: self.slots[target].name.clone(),
            by: self.name_of(by),
            key: key.clone(),
            value: value.for_trace(),
        };
        push(tr, self.now(), event);
        if let Some(old) = self.slots[target].params.insert(key, value) {
            self.discard(old);
        }
    }

    /// Changes a schema's period; a waiting schema is rescheduled from its last start.
    pub fn set_period(
        &mut self,
        tr: &Mutex<Trace>,
        by: Option<usize>,
        target: usize,
        period: Duration,
    ) {
        if self.slots[target].period == period {
            return;
        }
        self.slots[target].period = period;
        let event = EventKind::Period {
            schema: self.slots[target].name.clone(),
            by: self.name_of(by),
            period,
        };
        push(tr, self.now(), event);
        let slot = &self.slots[target];
        if slot.state != State::Slept
            && !slot.granted
            && let (Some(due), Some(last)) = (slot.due, slot.last_start)
        {
            let next = (last + period).max(self.now());
            if next != due {
                self.schedule_at(target, next);
            }
        }
    }

    /// `holder` lets go of `target`; the target sleeps when nobody holds it any more.
    pub fn release(&mut self, tr: &Mutex<Trace>, holder: Option<usize>, target: usize) {
        if let Some(h) = holder {
            self.slots[h].children.retain(|&c| c != target);
        }
        let slot = &mut self.slots[target];
        let keep_awake = match slot.kind {
            Kind::Perceptual => {
                match holder {
                    Some(h) => slot.holders.retain(|&x| x != h),
                    None => slot.root = false,
                }
                slot.root || !slot.holders.is_empty()
            }
            Kind::Motor => slot.parent != holder || (holder.is_none() && !slot.root),
        };
        if !keep_awake {
            self.sleep(tr, target, holder);
        }
    }

    /// Puts `id` in the pool, releasing everything it woke.
    pub fn sleep(&mut self, tr: &Mutex<Trace>, id: usize, by: Option<usize>) {
        if self.slots[id].state == State::Slept {
            return;
        }
        let was_active = self.slots[id].state == State::Active;
        if let Some(p) = self.slots[id].parent.take() {
            if self.slots[p].active_child == Some(id) {
                self.slots[p].active_child = None;
            }
            self.slots[p].children.retain(|&c| c != id);
        }
        for h in std::mem::take(&mut self.slots[id].holders) {
            self.slots[h].children.retain(|&c| c != id);
        }
        let slot = &mut self.slots[id];
        slot.root = false;
        slot.wants = false;
        slot.faulted = false;
        slot.default = false;
        slot.pending_activate = false;
        slot.region_text = None;
        if let Some(region) = slot.region.take() {
            self.discard(region);
        }
        self.set_state(tr, id, State::Slept, by);
        self.release_children(tr, id);
        if was_active {
            self.slots[id].pending_deactivate = true;
        }
        if self.slots[id].pending_deactivate {
            // One more turn, so `on_deactivate` runs in the schema's own thread.
            self.schedule_now(id);
        } else {
            self.unschedule(id);
        }
    }

    pub fn release_children(&mut self, tr: &Mutex<Trace>, id: usize) {
        for child in std::mem::take(&mut self.slots[id].children) {
            self.release(tr, Some(id), child);
        }
        self.slots[id].active_child = None;
    }

    /// The state an awake child that is not ACTIVE has by its region: READY or CHECKING.
    fn waiting_state(&self, id: usize) -> State {
        if self.slots[id].wants && !self.slots[id].faulted {
            State::Ready
        } else {
            State::Checking
        }
    }

    /// Sets `id` to READY or CHECKING by its last region value, unless it is ACTIVE.
    pub fn settle(&mut self, tr: &Mutex<Trace>, id: usize) {
        if self.slots[id].state != State::Active {
            let to = self.waiting_state(id);
            self.set_state(tr, id, to, None);
        }
    }

    /// Takes `id` out of ACTIVE but keeps it awake: its subtree is released.
    pub fn demote(&mut self, tr: &Mutex<Trace>, id: usize, by: Option<usize>) {
        if self.slots[id].state != State::Active {
            return;
        }
        if let Some(p) = self.slots[id].parent
            && self.slots[p].active_child == Some(id)
        {
            self.slots[p].active_child = None;
        }
        let to = self.waiting_state(id);
        self.set_state(tr, id, to, by);
        self.release_children(tr, id);
        self.slots[id].pending_activate = false;
        // `on_deactivate` runs at its next turn: every awake schema has one scheduled, or is
        // in its turn now and gets one when it finishes.
        self.slots[id].pending_deactivate = true;
    }

    /// Gives the control of `parent`'s level to `winner` (or to nobody).
    pub fn set_active(
        &mut self,
        tr: &Mutex<Trace>,
        parent: usize,
        winner: Option<usize>,
        by: Option<usize>,
    ) {
        let old = self.slots[parent].active_child;
        if old == winner {
            return;
        }
        if let Some(o) = old {
            self.demote(tr, o, by);
        }
        if let Some(w) = winner {
            self.slots[parent].active_child = Some(w);
            self.slots[w].pending_activate = true;
            self.set_state(tr, w, State::Active, by);
        }
    }

    /// Marks `id` as failed: it leaves control and stops competing until it sleeps.
    pub fn fault(&mut self, tr: &Mutex<Trace>, id: usize) {
        self.slots[id].faulted = true;
        self.slots[id].wants = false;
        match self.slots[id].kind {
            Kind::Motor => self.demote(tr, id, None),
            Kind::Perceptual => {}
        }
    }

    /// The scalar stimuli of the perceptual schemas `parent` holds: the situation of its level.
    pub fn situation(&self, board: &Board, parent: usize) -> Vec<(Name, String, Value)> {
        let mut out = Vec::new();
        for &c in &self.slots[parent].children {
            if self.slots[c].kind == Kind::Perceptual {
                let name = &self.slots[c].name;
                out.extend(
                    board
                        .scalars(c)
                        .into_iter()
                        .map(|(k, v)| (name.clone(), k, v)),
                );
            }
        }
        out
    }
}

pub(crate) fn push(tr: &Mutex<Trace>, t: Time, kind: EventKind) {
    if let Ok(mut trace) = tr.lock() {
        trace.push(t, kind, None);
    }
}
