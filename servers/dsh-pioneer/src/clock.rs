//! The real-time loop: steps the shared world at its fixed step, on a schedule kept against the
//! wall clock so steps do not drift, without bursting to catch up after a long stall.
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::thread;
use std::time::{Duration, Instant};

use dsh_base::lock_ignoring_poison;

use crate::port::Shared;

/// Further behind than this, the schedule restarts from now instead of catching up.
const MAX_LAG: Duration = Duration::from_millis(250);

pub(crate) fn run_clock(shared: Arc<Shared>) {
    let dt = Duration::from_secs_f64(lock_ignoring_poison(&shared.world).dt());
    let mut base = Instant::now();
    let mut steps: u32 = 0;
    while !shared.stop.load(Ordering::Relaxed) {
        lock_ignoring_poison(&shared.world).step();
        steps = steps.saturating_add(1);
        let due = base + dt * steps;
        let now = Instant::now();
        if now > due + MAX_LAG {
            base = now;
            steps = 0;
        } else if due > now {
            thread::sleep(due - now);
        }
    }
}
