//! The virtual clock's time master: the thread that called `Runtime::run` advances time to the
//! earliest due turn, in order of due time then schema id. It takes lane turns itself (no
//! hand-off at all) and grants own-thread turns one at a time, waiting for each to finish.
//! Each time the clock has advanced it runs the observers due (`crate::observe`).

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use crossbeam_utils::sync::Parker;

use super::{Hold, spin_while_unchanged};
use crate::error::Result;
use crate::observe;
use crate::pool::World;
use crate::schedule::{Runner, next_due};
use crate::shared::Shared;
use crate::time::Time;
use crate::turn::HostUse;

/// Runs due turns until `end` (or until nothing is due, or `poll` asks to stop). `poll` is
/// called each time the clock has advanced and the first turn at the new time is done.
pub(crate) fn run(
    shared: &Arc<Shared>,
    end: Option<Time>,
    poll: &mut dyn FnMut() -> bool,
) -> Result<()> {
    let mut parker = shared.master_parker();
    let mut last_t = None;
    let mut hold = Hold::new();
    loop {
        let (t, id, own) = {
            let mut w = shared.lock();
            if w.stopping {
                return Ok(());
            }
            let World { queue, slots, .. } = &mut *w;
            let due = next_due(queue, |i| slots[i].due);
            let Some((t, id)) = due.filter(|&(t, _)| end.is_none_or(|end| t < end)) else {
                if let Some(end) = end {
                    shared.set_virtual_now(&mut w, end);
                }
                return Ok(());
            };
            w.queue.pop();
            shared.set_virtual_now(&mut w, t);
            match w.slots[id].runner.clone() {
                Runner::Lane => (t, id, false),
                Runner::Thread(u) => {
                    w.slots[id].granted = true;
                    w.wakeups.push(u); // unparked once the lock is released
                    shared.grants.fetch_add(1, Ordering::Release);
                    (t, id, true)
                }
            }
        };
        if own {
            await_turn(shared, &mut parker, id);
            hold.restart();
        } else {
            // Rust schemas' turns too keep the interpreter here: nothing runs beside them, and
            // letting go of it and taking it back would cost more than they do.
            crate::turn::take(shared, id, t, Duration::ZERO, HostUse::Holds);
            hold.yield_if_long(shared);
        }
        if last_t != Some(t) {
            last_t = Some(t);
            observe::run_due(shared, t, false);
            if poll() {
                return Ok(());
            }
        }
    }
}

/// Waits, without the host, until the own thread granted a turn of `id` hands it back.
fn await_turn(shared: &Arc<Shared>, parker: &mut Parker, id: usize) {
    let before = shared.turns_finished.load(Ordering::Acquire);
    let mut wait = move || {
        spin_while_unchanged(&shared.turns_finished, before, Duration::from_micros(200));
        loop {
            let w = shared.lock();
            if w.stopping || !w.slots[id].granted {
                return;
            }
            drop(w);
            parker.park_timeout(Duration::from_millis(100));
        }
    };
    shared.block(true, &mut wait);
}
