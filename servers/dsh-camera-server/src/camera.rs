//! The camera's pace: frames are taken on a fixed grid of camera periods (30 Hz unless
//! configured), at most one per period and only when a client is waiting, and every client
//! waiting in a period gets that period's frame, encoded once per image kind. A request is
//! answered as soon as a frame newer than the last one that client got exists: at once when the
//! period's frame is new to it, at the next period otherwise. This is the 2009 networkserver's
//! rule ("an image query blocks until a frame newer than the last one sent exists"), so a client
//! that asks for the next image the moment one lands gets every frame once, at the camera's rate,
//! instead of as many freshly rendered frames as the loopback can carry.
//!
//! One camera thread does the rendering and the sending; a session only queues its client's
//! request, so goodbyes, pan-tilt commands and bad lines are handled while the client waits.
use std::collections::{HashMap, VecDeque};
use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use dsh_base::{ignoring_poison, lock_ignoring_poison};
use dsh_net::server::{ClientId, Outbox};
use dsh_proto::jde::ImageKind;

use crate::convert::{Encoded, encode_parts};
use crate::send::{Sent, send_frame};
use crate::source::Frame;
use crate::stats::{FrameCounters, bump};

/// Image requests a client may have waiting; more are dropped and counted. JDE clients have one
/// at a time per connection; a few more allow one per device.
pub const MAX_PENDING: usize = 4;

/// How long the idle camera sleeps before looking for a stop request.
const IDLE_POLL: Duration = Duration::from_millis(100);

/// A client as the camera sees it.
struct Waiter {
    outbox: Outbox,
    /// Requests not yet answered, oldest first.
    queue: VecDeque<(u32, ImageKind)>,
    /// The sequence number of the last frame sent to it, per device.
    last: Vec<(u32, u64)>,
    /// Set when its stream went out of step; its session ends at its next line.
    out_of_step: Arc<AtomicBool>,
}

impl Waiter {
    fn last(&self, device: u32) -> u64 {
        self.last
            .iter()
            .find_map(|&(d, seq)| (d == device).then_some(seq))
            .unwrap_or(0)
    }

    fn got(&mut self, device: u32, seq: u64) {
        match self.last.iter_mut().find(|(d, _)| *d == device) {
            Some(entry) => entry.1 = seq,
            None => self.last.push((device, seq)),
        }
    }
}

/// The frame of one device in one period, and its encodings as they are asked for.
struct Shot {
    tick: u64,
    seq: u64,
    frame: Arc<Frame>,
    encoded: Vec<(ImageKind, Encoded)>,
}

impl Shot {
    fn encoded(&mut self, kind: ImageKind, device: u32) -> &Encoded {
        let i = match self.encoded.iter().position(|(k, _)| *k == kind) {
            Some(i) => i,
            None => {
                let e = encode_parts(&self.frame, kind, device, self.seq);
                self.encoded.push((kind, e));
                self.encoded.len() - 1
            }
        };
        &self.encoded[i].1
    }
}

/// One client's request being answered in this round.
struct Job {
    id: ClientId,
    device: u32,
    kind: ImageKind,
    outbox: Outbox,
}

/// The paced camera shared by the sessions (which queue requests) and the camera thread
/// ([`Camera::run`]).
pub(crate) struct Camera {
    period: Duration,
    epoch: Instant,
    waiters: Mutex<HashMap<ClientId, Waiter>>,
    wake: Condvar,
    stop: AtomicBool,
    counters: Arc<FrameCounters>,
}

impl Camera {
    /// A camera taking a frame every `period` (at least 1 µs).
    pub fn new(period: Duration, counters: Arc<FrameCounters>) -> Camera {
        Camera {
            period: period.max(Duration::from_micros(1)),
            epoch: Instant::now(),
            waiters: Mutex::new(HashMap::new()),
            wake: Condvar::new(),
            stop: AtomicBool::new(false),
            counters,
        }
    }

    /// A client arrived; `out_of_step` is raised if its stream ever goes out of step.
    pub fn join(&self, id: ClientId, outbox: Outbox, out_of_step: Arc<AtomicBool>) {
        let waiter = Waiter {
            outbox,
            queue: VecDeque::new(),
            last: Vec::new(),
            out_of_step,
        };
        lock_ignoring_poison(&self.waiters).insert(id, waiter);
    }

    pub fn leave(&self, id: ClientId) {
        lock_ignoring_poison(&self.waiters).remove(&id);
    }

    /// Queues a request of client `id`; dropped and counted past [`MAX_PENDING`].
    pub fn request(&self, id: ClientId, device: u32, kind: ImageKind) {
        let mut waiters = lock_ignoring_poison(&self.waiters);
        let Some(w) = waiters.get_mut(&id) else {
            return;
        };
        if w.out_of_step.load(Ordering::Relaxed) {
            return;
        }
        if w.queue.len() >= MAX_PENDING {
            bump(&self.counters.requests_dropped);
            return;
        }
        w.queue.push_back((device, kind));
        drop(waiters);
        self.wake.notify_one();
    }

    /// Ends [`Camera::run`].
    pub fn stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
        let _guard = lock_ignoring_poison(&self.waiters);
        self.wake.notify_all();
    }

    /// The period `now` falls in.
    fn tick(&self, now: Instant) -> u64 {
        let n = now.saturating_duration_since(self.epoch).as_nanos() / self.period.as_nanos();
        u64::try_from(n).unwrap_or(u64::MAX)
    }

    /// When period `tick + 1` begins.
    fn next_tick(&self, tick: u64) -> Instant {
        let nanos = self.period.as_nanos().saturating_mul(u128::from(tick) + 1);
        self.epoch + Duration::from_nanos(u64::try_from(nanos).unwrap_or(u64::MAX))
    }

    /// The camera thread: answers requests until [`Camera::stop`]. `capture` takes a frame of a
    /// device (`None` when it has none).
    pub fn run(&self, mut capture: impl FnMut(u32) -> Option<Arc<Frame>>) {
        let mut shots: HashMap<u32, Shot> = HashMap::new();
        let mut seq = 0u64;
        let mut waiters = lock_ignoring_poison(&self.waiters);
        while !self.stop.load(Ordering::Relaxed) {
            let now = Instant::now();
            let tick = self.tick(now);
            let jobs = take_due(&mut waiters, &shots, tick);
            if jobs.is_empty() {
                let waiting = waiters.values().any(|w| !w.queue.is_empty());
                let nap = if waiting {
                    self.next_tick(tick).saturating_duration_since(now)
                } else {
                    IDLE_POLL
                };
                waiters = ignoring_poison(self.wake.wait_timeout(waiters, nap)).0;
                continue;
            }
            // Render and send without the lock, so sessions can queue meanwhile.
            drop(waiters);
            let mut missing: Vec<u32> = Vec::new();
            let mut outcomes = Vec::with_capacity(jobs.len());
            for job in jobs {
                let fresh = shots.get(&job.device).is_some_and(|s| s.tick == tick);
                if !fresh && !missing.contains(&job.device) {
                    // A source that panics loses that frame, not the thread every client waits on.
                    let taken = panic::catch_unwind(AssertUnwindSafe(|| capture(job.device)));
                    match taken.ok().flatten() {
                        Some(frame) => {
                            seq += 1;
                            bump(&self.counters.frames_rendered);
                            let shot = Shot {
                                tick,
                                seq,
                                frame,
                                encoded: Vec::new(),
                            };
                            shots.insert(job.device, shot);
                        }
                        None => missing.push(job.device),
                    }
                }
                let outcome = match shots.get_mut(&job.device) {
                    Some(shot) if !missing.contains(&job.device) => {
                        let sent = send_frame(&job.outbox, shot.encoded(job.kind, job.device));
                        Some((shot.seq, sent))
                    }
                    _ => None,
                };
                outcomes.push((job.id, job.device, outcome));
            }
            waiters = lock_ignoring_poison(&self.waiters);
            for (id, device, outcome) in outcomes {
                self.settle(&mut waiters, id, device, outcome);
            }
        }
    }

    /// Records what became of a request of client `id` (`None`: no such device).
    fn settle(
        &self,
        waiters: &mut HashMap<ClientId, Waiter>,
        id: ClientId,
        device: u32,
        outcome: Option<(u64, Sent)>,
    ) {
        let c = &self.counters;
        let Some(w) = waiters.get_mut(&id) else {
            return; // It left meanwhile.
        };
        match outcome {
            None => bump(&c.unsupported),
            Some((seq, Sent::Whole)) => {
                w.got(device, seq);
                bump(&c.frames_sent);
            }
            // Counted as a dropped message by the outbox; the request is answered with nothing,
            // as a client that asks faster than it reads loses frames.
            Some((_, Sent::Dropped)) => {}
            Some((_, Sent::OutOfStep)) => {
                w.out_of_step.store(true, Ordering::Relaxed);
                w.queue.clear();
                bump(&c.out_of_step);
            }
        }
    }
}

/// Takes each waiting client's oldest request that can be answered in period `tick`: its
/// device has no frame of this period yet, or has one this client has not had. (Taken now, not
/// once answered, so that a client asking again the moment its frame lands finds its whole
/// allowance free.)
fn take_due(
    waiters: &mut HashMap<ClientId, Waiter>,
    shots: &HashMap<u32, Shot>,
    tick: u64,
) -> Vec<Job> {
    waiters
        .iter_mut()
        .filter(|(_, w)| !w.out_of_step.load(Ordering::Relaxed))
        .filter_map(|(&id, w)| {
            let &(device, kind) = w.queue.front()?;
            let had = shots
                .get(&device)
                .is_some_and(|s| s.tick == tick && s.seq <= w.last(device));
            if had {
                return None;
            }
            w.queue.pop_front();
            Some(Job {
                id,
                device,
                kind,
                outbox: w.outbox.clone(),
            })
        })
        .collect()
}
