//! Turns made due by events instead of the clock alone: a schema's next turn comes at once
//! when a robot's message arrives (a [`Trigger`] fired from the thread that received it), or
//! when a schema it follows publishes (`Runtime::follow`). Between events it runs on its
//! period as before, and a slept schema ignores them: attention still decides what runs.
//!
//! A reaction then takes the path's time, not up to a period per level: a scan in, the
//! perceptual schema that reads it at once, and its follower (the motor schema that reads
//! its stimuli) right after it, in the same wake of the lane.

use std::sync::{Arc, RwLock, Weak};

use dsh_base::ignoring_poison;

use crate::pool::World;
use crate::shared::Shared;
use crate::state::State;

/// Makes schema `id`'s next turn due now, if it is awake and not due sooner; true if so.
pub(crate) fn due_now(w: &mut World, id: usize) -> bool {
    let now = w.now();
    let s = &w.slots[id];
    let awake = s.state != State::Slept && !s.faulted;
    // A schema in its turn has no due time: this makes it take another right after.
    if awake && s.due.is_none_or(|d| d > now) {
        w.schedule_at(id, now);
        return true;
    }
    false
}

/// Who follows whom: (publisher, follower) schema ids.
#[derive(Default)]
pub(crate) struct Follows(RwLock<Vec<(usize, usize)>>);

impl Follows {
    pub fn add(&self, publisher: usize, follower: usize) {
        let mut pairs = ignoring_poison(self.0.write());
        if !pairs.contains(&(publisher, follower)) {
            pairs.push((publisher, follower));
        }
    }

    /// The followers of `publisher` (none, without taking the pool lock, in most pools).
    pub fn of(&self, publisher: usize) -> Vec<usize> {
        let pairs = ignoring_poison(self.0.read());
        (pairs.iter())
            .filter(|&&(p, _)| p == publisher)
            .map(|&(_, f)| f)
            .collect()
    }
}

/// Makes one schema's next turn due at once, from any thread (`Runtime::trigger`). It does
/// not keep the runtime alive: fired after the runtime is gone, it does nothing.
#[derive(Clone)]
pub struct Trigger {
    shared: Weak<Shared>,
    id: usize,
}

impl Trigger {
    pub(crate) fn new(shared: &Arc<Shared>, id: usize) -> Trigger {
        Trigger {
            shared: Arc::downgrade(shared),
            id,
        }
    }

    /// The schema's next turn is due now, if it is awake (true) and the runtime runs.
    pub fn fire(&self) -> bool {
        let Some(shared) = self.shared.upgrade() else {
            return false;
        };
        let mut w = shared.lock();
        !w.stopping && due_now(&mut w, self.id)
    }
}

impl std::fmt::Debug for Trigger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trigger").field("id", &self.id).finish()
    }
}
