//! The life of a schema thread: wait for a turn, run one iteration, schedule the next.
//!
//! A turn of a motor schema evaluates its activation region, takes part in its level's
//! competition (calling the parent's arbitration on overlap or absence) and, if it is ACTIVE,
//! runs its body. User callbacks never run under the pool lock.

use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_utils::sync::Parker;

use crate::conflict::{Competition, Situation, compete, default_rule};
use crate::error::CallbackError;
use crate::pool::{Garbage, push, same_parent};
use crate::runtime::{ClockKind, Context, Shared};
use crate::schema::{Conflict, Decision};
use crate::state::{Kind, State};
use crate::time::Time;
use crate::trace::{Arbitration, EventKind, WallTiming};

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
            worker.turn(due, gil_wait);
            worker.finish_turn();
        }
    };
    if hosted {
        shared.host.run_thread(&mut life);
    } else {
        life();
    }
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
        let mut park = move || match wait {
            Wait::Forever => parker.park(),
            Wait::For(d) => parker.park_timeout(d),
        };
        let shared = &self.shared;
        shared.block(self.hosted, &mut park)
    }

    /// Blocks until this schema's next turn; `None` when the runtime stops.
    fn wait_turn(&mut self) -> Option<(Time, Duration)> {
        let mut gil_wait = Duration::ZERO;
        loop {
            let wait = {
                let w = self.shared.lock();
                if w.stopping {
                    return None;
                }
                let s = &w.slots[self.id];
                match self.shared.clock {
                    ClockKind::Virtual if s.granted => return Some((w.now, gil_wait)),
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

    /// The coarse-grained competition of this schema's level, with its new region value.
    fn compete(&self, parent: Option<usize>, wants: bool) -> Step {
        let Some(p) = parent else {
            self.decide_root(wants);
            return Step::Done;
        };
        {
            let mut w = self.shared.lock();
            if !same_parent(&w, self.id, parent) || w.slots[self.id].faulted {
                return Step::Done;
            }
            w.slots[self.id].wants = wants;
            w.slots[self.id].evaluated = true;
            if !matches!(self.decide(&mut w, p, false), Step::Conflict { .. }) {
                return Step::Done;
            }
        }
        // Siblings' values are from their own last iterations, so a conflict may only be an
        // artifact of their ages. Evaluate every sibling's region now, so the situation is one
        // point of the perceptual space (paper, 3.2), and decide again.
        self.refresh_siblings(p);
        let mut w = self.shared.lock();
        if !same_parent(&w, self.id, parent) || w.slots[self.id].faulted {
            return Step::Done;
        }
        self.decide(&mut w, p, true)
    }

    /// A root is a level of its own: its region alone decides.
    fn decide_root(&self, wants: bool) {
        let mut garbage = Garbage::new();
        let tr = &self.shared.trace;
        let mut w = self.shared.lock();
        let me = self.id;
        if !same_parent(&w, me, None) || w.slots[me].faulted {
            return;
        }
        w.slots[me].wants = wants;
        w.slots[me].evaluated = true;
        match (wants, w.slots[me].state == State::Active) {
            (true, false) => {
                w.slots[me].pending_activate = true;
                w.set_state(tr, me, State::Active, None);
            }
            (false, true) => w.demote(tr, me, None, &mut garbage),
            _ => {}
        }
    }

    /// One decision of level `p` on the values at hand. A conflict is returned for the
    /// parent's arbitration; with `conflicts == false` it is only reported, nothing is set.
    fn decide(&self, w: &mut crate::pool::World, p: usize, conflicts: bool) -> Step {
        let mut garbage = Garbage::new();
        let tr = &self.shared.trace;
        let me = self.id;
        let level = w.level(p);
        let outcome = w.level_evaluated(p).then(|| compete(&level));
        let step = match outcome {
            None => Step::Done, // the level is still waking up
            Some(Competition::Winner(x)) => {
                w.set_active(tr, p, Some(x), None, &mut garbage);
                Step::Done
            }
            Some(Competition::Conflict {
                situation,
                candidates,
            }) => {
                let name = |i: usize| w.slots[i].name.to_string();
                let conflict = Conflict {
                    level: name(p),
                    situation,
                    candidates: candidates.iter().map(|&c| name(c)).collect(),
                    regions: level
                        .iter()
                        .map(|s| (name(s.id), s.wants && !s.faulted))
                        .collect(),
                    active: w.slots[p].active_child.map(name),
                    reporter: name(me),
                    escalated_from: None,
                };
                Step::Conflict {
                    parent: p,
                    conflict,
                    candidates,
                    situation,
                }
            }
        };
        if conflicts || matches!(step, Step::Done) {
            self.settle_state(w);
        }
        step
    }

    /// READY or CHECKING by its region, unless it is the level's ACTIVE child.
    fn settle_state(&self, w: &mut crate::pool::World) {
        if w.slots[self.id].state != State::Active {
            let to = if w.slots[self.id].wants {
                State::Ready
            } else {
                State::Checking
            };
            w.set_state(&self.shared.trace, self.id, to, None);
        }
    }

    /// Evaluates the region of every other child of level `p` on this thread, now.
    fn refresh_siblings(&self, p: usize) {
        let siblings: Vec<_> = {
            let w = self.shared.lock();
            w.level(p)
                .iter()
                .filter(|s| s.id != self.id && !s.faulted)
                .map(|s| {
                    (
                        s.id,
                        w.slots[s.id].region.clone(),
                        w.slots[s.id].schema.clone(),
                    )
                })
                .collect()
        };
        let values: Vec<_> = siblings
            .into_iter()
            .map(|(id, region, schema)| {
                let cx = self.cx(id);
                let value = match &region {
                    Some(region) => region.matches(&cx).map_err(|e| (e, "region")),
                    None => schema.precondition(&cx).map_err(|e| (e, "precondition")),
                };
                (id, value)
            })
            .collect();
        let mut garbage = Garbage::new();
        for (id, value) in values {
            match value {
                Ok(wants) => {
                    let mut w = self.shared.lock();
                    if same_parent(&w, id, Some(p)) && !w.slots[id].faulted {
                        w.slots[id].wants = wants;
                        w.slots[id].evaluated = true;
                        if w.slots[id].state != State::Active {
                            let to = if wants { State::Ready } else { State::Checking };
                            w.set_state(&self.shared.trace, id, to, None);
                        }
                    }
                }
                Err((e, callback)) => {
                    self.shared.record_error(id, callback, e);
                    self.shared
                        .lock()
                        .fault(&self.shared.trace, id, &mut garbage);
                }
            }
        }
    }

    /// Fine-grained arbitration: the parent decides, or escalates to its own parent.
    fn arbitrate(
        &mut self,
        parent: usize,
        mut conflict: Conflict,
        candidates: Vec<usize>,
        situation: Situation,
    ) {
        let lock = self.shared.lock().slots[parent].level_lock.clone();
        let _guard = self.lock_level(&lock);
        let mut decider = parent;
        let mut escalated_by = Vec::new();
        let resolution = loop {
            let (schema, grandparent, name) = {
                let w = self.shared.lock();
                let s = &w.slots[decider];
                (s.schema.clone(), s.parent, s.name.clone())
            };
            match schema.arbitrate(&self.cx(decider), &conflict) {
                Ok(Decision::Winner(n)) => break Resolution::Winner(n),
                Ok(Decision::NoWinner) => break Resolution::NoWinner,
                Ok(Decision::Default) => break Resolution::Default,
                Ok(Decision::Escalate) => {
                    escalated_by.push(name.clone());
                    match grandparent {
                        Some(g) => {
                            conflict.escalated_from = Some(name.to_string());
                            decider = g;
                        }
                        None => break Resolution::Default,
                    }
                }
                Err(e) => {
                    self.shared.record_error(decider, "arbitrate", e);
                    let mut garbage = Garbage::new();
                    self.shared
                        .lock()
                        .fault(&self.shared.trace, decider, &mut garbage);
                    break Resolution::Default;
                }
            }
        };
        self.apply(
            parent,
            decider,
            resolution,
            candidates,
            situation,
            escalated_by,
        );
    }

    fn apply(
        &self,
        parent: usize,
        decider: usize,
        resolution: Resolution,
        candidates: Vec<usize>,
        situation: Situation,
        escalated_by: Vec<Arc<str>>,
    ) {
        let mut garbage = Garbage::new();
        let tr = &self.shared.trace;
        let mut w = self.shared.lock();
        if !same_parent(&w, self.id, Some(parent)) {
            return; // the level was reconfigured while its parent arbitrated
        }
        let level = w.level(parent);
        let by_default = |w: &crate::pool::World| {
            (
                default_rule(&level, situation, &candidates),
                w.slots[parent].name.clone(),
            )
        };
        let (winner, decided_by) = match resolution {
            Resolution::Winner(name) => {
                match w
                    .by_name
                    .get(name.as_str())
                    .copied()
                    .filter(|id| level.iter().any(|s| s.id == *id && !s.faulted))
                {
                    Some(id) => (Some(id), w.slots[decider].name.clone()),
                    None => {
                        let level_name = w.slots[parent].name.clone();
                        drop(w);
                        let message = format!(
                            "arbitrate returned {name:?}, which is not an awake child of {level_name:?}; \
                             the default rule decided instead"
                        );
                        self.shared
                            .record_error(decider, "arbitrate", CallbackError::new(message));
                        w = self.shared.lock();
                        if !same_parent(&w, self.id, Some(parent)) {
                            return;
                        }
                        let (winner, _) = by_default(&w);
                        (winner, "default".into())
                    }
                }
            }
            Resolution::NoWinner => (None, w.slots[decider].name.clone()),
            Resolution::Default => (by_default(&w).0, "default".into()),
        };
        let decider_id = (&*decided_by != "default").then_some(decider);
        w.set_active(tr, parent, winner, decider_id, &mut garbage);
        if w.slots[self.id].state != State::Active {
            let to = if w.slots[self.id].wants {
                State::Ready
            } else {
                State::Checking
            };
            w.set_state(tr, self.id, to, None);
        }
        let names = |ids: &[usize]| {
            ids.iter()
                .map(|&i| w.slots[i].name.clone())
                .collect::<Vec<_>>()
        };
        let arbitration = Arbitration {
            level: w.slots[parent].name.clone(),
            situation,
            reporter: w.slots[self.id].name.clone(),
            candidates: names(&candidates),
            regions: level
                .iter()
                .map(|s| (w.slots[s.id].name.clone(), s.wants && !s.faulted))
                .collect(),
            stimuli: w.situation(parent),
            decision: winner.map(|i| w.slots[i].name.clone()),
            decider: decided_by,
            escalated_by,
        };
        push(tr, w.now, EventKind::Arbitration(Box::new(arbitration)));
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
