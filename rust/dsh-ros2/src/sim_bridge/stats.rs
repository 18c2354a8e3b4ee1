//! The bridge's counters: what went out, what came in, what was dropped.
use std::sync::atomic::{AtomicU64, Ordering};

#[derive(Default)]
pub(super) struct Counters {
    pub(super) scans: AtomicU64,
    pub(super) published: AtomicU64,
    pub(super) publish_errors: AtomicU64,
    pub(super) commands: AtomicU64,
    pub(super) rejected_commands: AtomicU64,
    pub(super) watchdog_stops: AtomicU64,
}

impl Counters {
    pub(super) fn bump(c: &AtomicU64) {
        c.fetch_add(1, Ordering::Relaxed);
    }

    /// Counts a publish; a failed one (a full reliable window) is dropped, never retried,
    /// since the next cycle has newer data. Returns whether it went out.
    pub(super) fn sent<E>(&self, r: Result<(), E>) -> bool {
        let ok = r.is_ok();
        Self::bump(if ok {
            &self.published
        } else {
            &self.publish_errors
        });
        ok
    }

    pub(super) fn snapshot(&self) -> BridgeStats {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        BridgeStats {
            scans: get(&self.scans),
            published: get(&self.published),
            publish_errors: get(&self.publish_errors),
            commands: get(&self.commands),
            rejected_commands: get(&self.rejected_commands),
            watchdog_stops: get(&self.watchdog_stops),
        }
    }
}

/// The bridge's counters at one instant, over every robot.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BridgeStats {
    pub scans: u64,
    pub published: u64,
    pub publish_errors: u64,
    pub commands: u64,
    /// Commands that did not decode, were not finite or the simulator refused.
    pub rejected_commands: u64,
    pub watchdog_stops: u64,
}

impl BridgeStats {
    /// Every counter by name, in a fixed order (for the bindings).
    pub fn named(&self) -> Vec<(&'static str, u64)> {
        vec![
            ("scans", self.scans),
            ("published", self.published),
            ("publish_errors", self.publish_errors),
            ("commands", self.commands),
            ("rejected_commands", self.rejected_commands),
            ("watchdog_stops", self.watchdog_stops),
        ]
    }
}
