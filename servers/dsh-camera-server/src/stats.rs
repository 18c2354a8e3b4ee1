//! What the camera did, beside the socket counters every server has: frames rendered (once per
//! camera period however many clients ask) and sent, requests beyond a client's allowance, and
//! clients whose stream went out of step.
use std::sync::atomic::{AtomicU64, Ordering};

/// A snapshot of the camera's counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Frames taken from the source (one per camera period with someone waiting; one per
    /// request when unpaced).
    pub frames_rendered: u64,
    /// Frames queued whole (header and pixels) to a client.
    pub frames_sent: u64,
    /// Image requests dropped because the client already had [`crate::MAX_PENDING`] waiting.
    pub requests_dropped: u64,
    /// Image requests for a device the source does not have.
    pub unsupported: u64,
    /// Clients whose header was queued but whose pixels were dropped (a full queue): their
    /// session is ended at their next line.
    pub out_of_step: u64,
}

impl FrameStats {
    /// Every counter with its name (for bindings and logs).
    pub fn named(&self) -> Vec<(&'static str, u64)> {
        vec![
            ("frames_rendered", self.frames_rendered),
            ("frames_sent", self.frames_sent),
            ("requests_dropped", self.requests_dropped),
            ("out_of_step", self.out_of_step),
        ]
    }
}

/// The live counters behind [`FrameStats`], bumped by the camera and the sessions.
#[derive(Debug, Default)]
pub(crate) struct FrameCounters {
    pub frames_rendered: AtomicU64,
    pub frames_sent: AtomicU64,
    pub requests_dropped: AtomicU64,
    pub unsupported: AtomicU64,
    pub out_of_step: AtomicU64,
}

impl FrameCounters {
    pub fn snapshot(&self) -> FrameStats {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        FrameStats {
            frames_rendered: get(&self.frames_rendered),
            frames_sent: get(&self.frames_sent),
            requests_dropped: get(&self.requests_dropped),
            unsupported: get(&self.unsupported),
            out_of_step: get(&self.out_of_step),
        }
    }
}

/// Adds one to a counter.
pub(crate) fn bump(counter: &AtomicU64) {
    counter.fetch_add(1, Ordering::Relaxed);
}
