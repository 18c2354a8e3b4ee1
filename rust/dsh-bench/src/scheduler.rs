//! Measurements behind `dsh bench scheduler`: the runtime beside the raw primitive it is built
//! on, measured in the same run (these machines are noisy, so only ratios mean much).

use std::hint::black_box;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crossbeam_utils::sync::Parker;

use dsh_core::{
    CallbackResult, ClockKind, Competition, Context, Error, Executor, Kind, NoHost, Placement,
    Runtime, Schema, Sibling, State, WakeOptions, compete, default_rule,
};

/// How long the waker idles between rounds, so the sleeper is really parked (not spinning).
const IDLE: Duration = Duration::from_micros(500);

/// Raw baseline: one thread parks on a `Parker`, another unparks it; latency to resumption.
pub fn raw_park_latency(rounds: usize) -> Vec<Duration> {
    let parker = Parker::new();
    let unparker = parker.unparker().clone();
    let stamp = Arc::new(Mutex::new(None::<Instant>));
    let armed = Arc::new(AtomicBool::new(false));
    let (s2, a2) = (stamp.clone(), armed.clone());
    let sleeper = std::thread::spawn(move || {
        let mut out = Vec::with_capacity(rounds);
        while out.len() < rounds {
            a2.store(true, Ordering::SeqCst);
            parker.park();
            if let Some(t0) = s2.lock().map(|mut s| s.take()).ok().flatten() {
                out.push(t0.elapsed());
            }
        }
        out
    });
    for _ in 0..rounds {
        while !armed.swap(false, Ordering::SeqCst) {
            std::thread::yield_now();
        }
        std::thread::sleep(IDLE);
        if let Ok(mut s) = stamp.lock() {
            *s = Some(Instant::now());
        }
        unparker.unpark();
    }
    sleeper.join().unwrap_or_default()
}

/// The floor of a periodic wake: `threads` bare threads that only sleep to their next due
/// time with `park_timeout` (tight timer slack, as schema threads have). Returns the number of
/// wakes and the lateness of each.
pub fn timed_wait_floor(threads: usize, period: Duration, run: Duration) -> (u64, Vec<Duration>) {
    let handles: Vec<_> = (0..threads)
        .map(|_| {
            std::thread::spawn(move || {
                dsh_core::tighten_timer_slack();
                let parker = Parker::new();
                let end = Instant::now() + run;
                let mut due = Instant::now();
                let mut late = Vec::new();
                while due < end {
                    let now = Instant::now();
                    if due > now {
                        parker.park_timeout(due - now);
                    }
                    late.push(Instant::now().saturating_duration_since(due));
                    due = (due + period).max(Instant::now());
                }
                late
            })
        })
        .collect();
    let late: Vec<Duration> = handles
        .into_iter()
        .flat_map(|h| h.join().unwrap_or_default())
        .collect();
    (late.len() as u64, late)
}

/// A perceptual schema that records how long after `woken_at` its first iteration started.
struct Probe {
    woken_at: Arc<Mutex<Option<Instant>>>,
    samples: Arc<Mutex<Vec<Duration>>>,
}

impl Schema for Probe {
    fn iteration(&self, _cx: &Context) -> CallbackResult<()> {
        if let Some(t0) = self.woken_at.lock().map(|mut s| s.take()).ok().flatten()
            && let Ok(mut samples) = self.samples.lock()
        {
            samples.push(t0.elapsed());
        }
        Ok(())
    }
}

/// A root that wakes the probe, waits for it to iterate, releases it, and repeats.
struct Waker {
    woken_at: Arc<Mutex<Option<Instant>>>,
}

impl Schema for Waker {
    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        if cx.state_of("probe")? == State::Slept {
            if let Ok(mut s) = self.woken_at.lock() {
                *s = Some(Instant::now());
            }
            cx.wake("probe", WakeOptions::default())?;
        } else if self.woken_at.lock().map(|s| s.is_none()).unwrap_or(true) {
            cx.release("probe")?;
        }
        Ok(())
    }
}

/// The runtime's wake latency: a parent wakes a SLEPT child, until the child's iteration starts.
pub fn wake_latency(rounds: usize, executor: Executor) -> Result<Vec<Duration>, Error> {
    let rt = Runtime::with_executor(ClockKind::Wall, executor, 0, Arc::new(NoHost));
    let woken_at = Arc::new(Mutex::new(None));
    let samples = Arc::new(Mutex::new(Vec::with_capacity(rounds)));
    let probe = Probe {
        woken_at: woken_at.clone(),
        samples: samples.clone(),
    };
    rt.add(
        "probe",
        Kind::Perceptual,
        Duration::from_secs(60),
        Arc::new(probe),
        Placement::default(),
    )?;
    rt.add(
        "waker",
        Kind::Motor,
        IDLE,
        Arc::new(Waker { woken_at }),
        Placement::default(),
    )?;
    rt.start("waker", vec![])?;
    let deadline = Instant::now() + Duration::from_secs(30);
    rt.run(None, &mut || {
        samples.lock().map(|s| s.len() >= rounds).unwrap_or(true) || Instant::now() > deadline
    })?;
    rt.stop();
    let mut out = samples.lock().map(|s| s.clone()).unwrap_or_default();
    out.truncate(rounds);
    Ok(out)
}

/// Nanoseconds per level decision (competition plus the default rule on conflict) among
/// `siblings` children with varying regions.
pub fn decision_nanos(siblings: usize, rounds: usize) -> f64 {
    let mut level: Vec<Sibling> = (0..siblings)
        .map(|id| Sibling {
            id,
            wants: false,
            active: id == 0,
            default: id == siblings - 1,
            faulted: false,
        })
        .collect();
    let started = Instant::now();
    for round in 0..rounds {
        // Flip one region per round so the outcome varies between winner, overlap and absence.
        let k = round % siblings;
        level[k].wants = !level[k].wants;
        let winner = match compete(black_box(&level)) {
            Competition::Winner(w) => Some(w),
            Competition::Conflict {
                situation,
                candidates,
            } => default_rule(&level, situation, &candidates),
        };
        black_box(winner);
    }
    started.elapsed().as_nanos() as f64 / rounds as f64
}

/// The `q` quantile (0..=1) of `samples`, in microseconds.
pub fn quantile_micros(samples: &[Duration], q: f64) -> f64 {
    if samples.is_empty() {
        return f64::NAN;
    }
    let mut sorted = samples.to_vec();
    sorted.sort();
    let i = ((sorted.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    sorted[i].as_nanos() as f64 / 1000.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_latency_probes_collect_their_samples() {
        assert_eq!(raw_park_latency(20).len(), 20);
        let wake = wake_latency(20, Executor::Lanes).unwrap();
        assert_eq!(wake_latency(20, Executor::Threads).unwrap().len(), 20);
        assert_eq!(wake.len(), 20);
        assert!(quantile_micros(&wake, 0.5) > 0.0);
        assert!(decision_nanos(8, 1000) > 0.0);
        assert!(quantile_micros(&[], 0.5).is_nan());
    }
}
