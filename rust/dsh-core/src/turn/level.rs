//! A level's decision, as seen from one child's turn: the coarse-grained competition by
//! activation regions, and on overlap or absence the parent's arbitration (or escalation).

use std::sync::Arc;

use super::{Resolution, Step, Turn};
use crate::conflict::{Competition, Situation, compete, default_rule};
use crate::error::CallbackError;
use crate::pool::{World, push, same_parent};
use crate::schema::{Conflict, Decision};
use crate::state::State;
use crate::trace::{Arbitration, EventKind};

impl Turn<'_> {
    /// The coarse-grained competition of this schema's level, with its new region value.
    pub(super) fn compete(&self, parent: Option<usize>, wants: bool) -> Step {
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
            (false, true) => w.demote(tr, me, None),
            _ => {}
        }
    }

    /// One decision of level `p` on the values at hand. A conflict is returned for the
    /// parent's arbitration; with `conflicts == false` it is only reported, nothing is set.
    fn decide(&self, w: &mut World, p: usize, conflicts: bool) -> Step {
        let tr = &self.shared.trace;
        let me = self.id;
        let level = w.level(p);
        let outcome = w.level_evaluated(p).then(|| compete(&level));
        let step = match outcome {
            None => Step::Done, // the level is still waking up
            Some(Competition::Winner(x)) => {
                w.set_active(tr, p, Some(x), None);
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
            w.settle(&self.shared.trace, self.id);
        }
        step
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
        for (id, value) in values {
            match value {
                Ok(wants) => {
                    let mut w = self.shared.lock();
                    if same_parent(&w, id, Some(p)) && !w.slots[id].faulted {
                        w.slots[id].wants = wants;
                        w.slots[id].evaluated = true;
                        w.settle(&self.shared.trace, id);
                    }
                }
                Err((e, callback)) => {
                    self.shared.record_error(id, callback, e);
                    self.shared.lock().fault(&self.shared.trace, id);
                }
            }
        }
    }

    /// Fine-grained arbitration: the parent decides, or escalates to its own parent.
    pub(super) fn arbitrate(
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
                    self.shared.lock().fault(&self.shared.trace, decider);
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
        let tr = &self.shared.trace;
        let mut w = self.shared.lock();
        if !same_parent(&w, self.id, Some(parent)) {
            return; // the level was reconfigured while its parent arbitrated
        }
        let level = w.level(parent);
        let by_default = |w: &World| {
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
                        // Not a failure of arbitrate (it returned): a warning, once
                        // (`crate::repeats`), under a name of its own.
                        self.shared.record_error(
                            decider,
                            "arbitration",
                            CallbackError::new(message),
                        );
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
        w.set_active(tr, parent, winner, decider_id);
        w.settle(tr, self.id);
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
            stimuli: w.situation(&self.shared.board, parent),
            decision: winner.map(|i| w.slots[i].name.clone()),
            decider: decided_by,
            escalated_by,
        };
        push(tr, w.now(), EventKind::Arbitration(Box::new(arbitration)));
    }
}
