//! A schema on its own OS thread: parked while SLEPT, sleeping until its turn is due (wall
//! clock) or until the time master grants it (virtual clock).

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use crossbeam_utils::sync::Parker;
use dsh_base::lock_ignoring_poison;

use super::spin_while_unchanged;
use crate::shared::{ClockKind, Shared};
use crate::time::Time;
use crate::turn::HostUse;

/// One schema's thread, from `Runtime::add` until `Runtime::halt`.
pub(crate) fn main(shared: Arc<Shared>, id: usize, hosted: bool, parker: Parker) {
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
    if shared.clock == ClockKind::Wall {
        crate::timer_slack::tighten();
    }
    let mut own = OwnThread {
        shared: shared.clone(),
        id,
        parker,
        hosted,
    };
    let mut life = || {
        while let Some((due, gil_wait)) = own.wait_turn() {
            let host = if hosted {
                HostUse::Holds
            } else {
                HostUse::Free
            };
            crate::turn::take(&own.shared, id, due, gil_wait, host);
            own.hand_back();
        }
    };
    if hosted {
        shared.host.run_thread(&mut life);
    } else {
        life();
    }
}

struct OwnThread {
    shared: Arc<Shared>,
    id: usize,
    parker: Parker,
    hosted: bool,
}

enum Wait {
    Forever,
    For(Duration),
    /// Virtual clock, right after a turn: yield the CPU in a loop for a short while (until
    /// the master's next grant) before parking, so the next worker finds this vCPU awake.
    Spin(Duration),
}

impl OwnThread {
    fn block(&mut self, wait: Wait) -> Duration {
        // Capture the parker as `&mut` (Send); `Parker` is not Sync, so `&Parker` would not be.
        let parker: &mut Parker = &mut self.parker;
        let grants = &self.shared.grants;
        let mut park = move || match wait {
            Wait::Forever => parker.park(),
            Wait::For(d) => parker.park_timeout(d),
            Wait::Spin(d) => spin_while_unchanged(grants, grants.load(Ordering::Acquire), d),
        };
        self.shared.block(self.hosted, &mut park)
    }

    /// Blocks until this schema's next turn; `None` when the runtime stops.
    fn wait_turn(&mut self) -> Option<(Time, Duration)> {
        let mut gil_wait = Duration::ZERO;
        let mut spun = false;
        loop {
            let wait = {
                let w = self.shared.lock();
                if w.stopping {
                    return None;
                }
                let s = &w.slots[self.id];
                match self.shared.clock {
                    ClockKind::Virtual if s.granted => return Some((w.now(), gil_wait)),
                    ClockKind::Virtual if !spun => {
                        spun = true;
                        Wait::Spin(Duration::from_micros(100))
                    }
                    ClockKind::Virtual => Wait::Forever,
                    ClockKind::Wall => match s.due {
                        None => Wait::Forever,
                        Some(t) if w.now() >= t => return Some((t, gil_wait)),
                        Some(t) => Wait::For(t.since(w.now())),
                    },
                }
            };
            gil_wait = self.block(wait);
        }
    }

    /// Virtual clock: tells the time master that the granted turn is over.
    fn hand_back(&mut self) {
        let mut w = self.shared.lock();
        if !w.slots[self.id].granted {
            return;
        }
        w.slots[self.id].granted = false;
        drop(w);
        self.shared.turns_finished.fetch_add(1, Ordering::Release);
        if let Some(master) = &*lock_ignoring_poison(&self.shared.master) {
            master.unpark();
        }
    }
}
