//! The schedule: when each awake schema's next turn is due, and who runs it.
//!
//! Every turn has a due time. Who takes it depends on the schema's runner: the *lane* (one OS
//! thread that runs the due turns of many schemas back to back, in order of due time then
//! schema id), or the schema's *own thread*. Under the virtual clock there are no lane threads:
//! the thread that called `Runtime::run` takes lane turns itself, and grants own-thread turns
//! one at a time, both from one queue in (due time, schema id) order.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crossbeam_utils::sync::Unparker;

use crate::pool::World;
use crate::time::Time;

/// Due turns as (due time, schema id), earliest first, ties by id. Entries whose schema has
/// since been rescheduled or put to sleep are stale and skipped when met.
pub(crate) type DueQueue = BinaryHeap<Reverse<(Time, usize)>>;

/// Which executor takes a schema's turns.
#[derive(Clone)]
pub(crate) enum Runner {
    /// The runtime's lane.
    Lane,
    /// The schema's own OS thread, woken through this handle.
    Thread(Unparker),
}

/// The lane's schedule (wall clock; under the virtual clock the global queue is used instead).
pub(crate) struct Lane {
    pub queue: DueQueue,
    /// Wakes the lane's thread; `None` until the thread is started (at the first schema added).
    pub unparker: Option<Unparker>,
    /// While the lane's thread waits: until when (`Time(u64::MAX)`: until woken). A new turn
    /// due earlier must wake it; one due later need not.
    pub parked_until: Option<Time>,
}

impl Lane {
    pub fn new() -> Lane {
        Lane {
            queue: DueQueue::new(),
            unparker: None,
            parked_until: None,
        }
    }
}

/// What the next due entry of a queue is, once stale entries are dropped.
pub(crate) fn next_due(
    queue: &mut DueQueue,
    w_due: impl Fn(usize) -> Option<Time>,
) -> Option<(Time, usize)> {
    while let Some(&Reverse((t, id))) = queue.peek() {
        if w_due(id) == Some(t) {
            return Some((t, id));
        }
        queue.pop();
    }
    None
}

impl World {
    /// Makes `id` take a turn now.
    pub fn schedule_now(&mut self, id: usize) {
        let now = self.now();
        self.schedule_at(id, now);
    }

    /// Makes `id`'s next turn due at `t`, and wakes whoever must take it.
    pub fn schedule_at(&mut self, id: usize, t: Time) {
        self.slots[id].due = Some(t);
        if self.virtual_clock {
            // The time master takes (or grants) it in order: nobody to wake.
            self.queue.push(Reverse((t, id)));
            return;
        }
        match &self.slots[id].runner {
            Runner::Thread(u) => self.wakeups.push(u.clone()),
            Runner::Lane => {
                let lane = &mut self.lane;
                lane.queue.push(Reverse((t, id)));
                if lane.parked_until.is_some_and(|until| t < until)
                    && let Some(u) = &lane.unparker
                {
                    lane.parked_until = None;
                    self.wakeups.push(u.clone());
                }
            }
        }
    }

    /// `id` has nothing left to do: its pending turn (if any) is dropped.
    pub fn unschedule(&mut self, id: usize) {
        self.slots[id].due = None;
        // A lane's queue entry is now stale; an own thread must stop waiting for its due time.
        if let Runner::Thread(u) = &self.slots[id].runner {
            self.wakeups.push(u.clone());
        }
    }
}
