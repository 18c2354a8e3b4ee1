//! The lane: one OS thread that takes the due turns of many schemas back to back, in order of
//! due time then schema id (wall clock). Consecutive turns cost no thread hand-off; the lane
//! keeps the interpreter across hosted turns, and lets go of it for Rust schemas' turns and
//! while it waits. Before it waits, it runs the observers that are due (`crate::observe`).

use std::sync::Arc;
use std::time::Duration;

use crossbeam_utils::sync::Parker;

use super::Hold;
use crate::error::Result;
use crate::observe;
use crate::pool::World;
use crate::schedule::next_due;
use crate::shared::{ClockKind, Shared};
use crate::time::Time;
use crate::turn::HostUse;

/// While the lane is awake anyway, a turn due within a twentieth of its period (at most 5 ms)
/// is taken at once: waiting for it would cost an OS timed wake (15-45 us of CPU on these
/// machines, and the caches gone cold) to start it a moment later. Schemas of one period then
/// share one wake per period, even when they were started apart: a simulator's stepper
/// attached before the behaviour's root is started, say, which a loaded machine or one GIL
/// hand-off (Python switches every 5 ms) puts a few ms apart. With 1 ms, `dsh bench user`
/// often found the lane waking twice per 10 Hz cycle, 1.3 ms apart.
fn early(period: Duration) -> Duration {
    (period / 20).min(Duration::from_millis(5))
}

enum Next {
    Take(Time, usize, HostUse),
    Wait(Option<Duration>),
}

/// Starts the lane's thread under the wall clock, unless it runs already.
pub(crate) fn ensure(shared: &Arc<Shared>, w: &mut World) -> Result<()> {
    if shared.clock == ClockKind::Wall && w.lane.unparker.is_none() {
        w.lane.unparker = Some(super::spawn(shared, "dsh:lane".into(), main)?);
    }
    Ok(())
}

/// The lane's thread, from the first schema added to it (or observer) until `Runtime::halt`.
pub(crate) fn main(shared: Arc<Shared>, mut parker: Parker) {
    crate::timer_slack::tighten();
    let shared = &shared;
    let mut life = || {
        let mut hold = Hold::new();
        let mut gil_wait = Duration::ZERO;
        loop {
            let next = {
                let mut w = shared.lock();
                if w.stopping {
                    return;
                }
                let now = w.now();
                let World { lane, slots, .. } = &mut *w;
                lane.parked_until = None;
                match next_due(&mut lane.queue, |id| slots[id].due) {
                    Some((t, id)) if t <= now + early(slots[id].period) => {
                        lane.queue.pop();
                        // Rust schemas' turns run with the interpreter released.
                        let host = if slots[id].hosted {
                            HostUse::Holds
                        } else {
                            HostUse::LendsOut
                        };
                        Next::Take(t, id, host)
                    }
                    Some((t, _)) => {
                        lane.parked_until = Some(t);
                        Next::Wait(Some(t.since(now)))
                    }
                    None => {
                        lane.parked_until = Some(Time(u64::MAX));
                        Next::Wait(None)
                    }
                }
            };
            match next {
                Next::Take(due, id, host) => {
                    crate::turn::take(shared, id, due, gil_wait, host);
                    gil_wait = Duration::ZERO;
                    hold.yield_if_long(shared);
                }
                Next::Wait(d) => {
                    // `&mut Parker` is Send (`&Parker` is not): move it into the wait.
                    let parker = &mut parker;
                    gil_wait = shared.block(true, &mut move || {
                        // About to sleep: the observers due (or nearly) look now, before it.
                        let now = shared.now();
                        let look = observe::run_due(shared, now, true);
                        let look = look.map(|t| {
                            if t > now {
                                t.since(now)
                            } else {
                                Duration::ZERO
                            }
                        });
                        match (d, look) {
                            (Some(d), Some(l)) => parker.park_timeout(d.min(l)),
                            (Some(d), None) | (None, Some(d)) => parker.park_timeout(d),
                            (None, None) => parker.park(),
                        }
                    });
                    hold.restart();
                }
            }
        }
    };
    // Attached for life (~5 us per fresh attach, ~0.07 us to borrow it back).
    shared.host.run_thread(&mut life);
}
