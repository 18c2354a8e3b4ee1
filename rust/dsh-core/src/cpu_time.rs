//! The calling thread's CPU time: what work on it costs the process. Wall time overstates that
//! on a busy machine, where a thread also waits for a core (a recorder's cost, measured both
//! ways with two sweeps running beside it, came out a tenth higher by the wall clock).

use std::time::Duration;

/// CPU time the calling thread has used so far; None where the platform has no such clock.
#[cfg(unix)]
#[allow(unsafe_code)]
pub fn thread_cpu_time() -> Option<Duration> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes the one timespec it is given, which lives on this stack
    // frame for the whole call; it touches no other memory of ours.
    if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) } != 0 {
        return None;
    }
    Some(Duration::new(
        u64::try_from(ts.tv_sec).ok()?,
        u32::try_from(ts.tv_nsec).ok()?,
    ))
}

#[cfg(not(unix))]
pub fn thread_cpu_time() -> Option<Duration> {
    None
}

#[cfg(all(test, unix))]
mod tests {
    use std::time::{Duration, Instant};

    use super::thread_cpu_time;

    #[test]
    fn work_counts_and_sleep_does_not() {
        let before = thread_cpu_time().expect("a thread CPU clock on unix");
        let spin = Instant::now();
        let mut x = 0_u64;
        while spin.elapsed() < Duration::from_millis(30) {
            x = std::hint::black_box(x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1));
        }
        let worked = thread_cpu_time().unwrap() - before;
        std::thread::sleep(Duration::from_millis(60));
        let slept = thread_cpu_time().unwrap() - before - worked;
        // Spinning for 30 ms of wall time is at most 30 ms of CPU, and at least a good part of
        // it even on a loaded machine; sleeping 60 ms is next to none.
        assert!(worked <= Duration::from_millis(31), "{worked:?}");
        assert!(worked >= Duration::from_millis(3), "{worked:?}");
        assert!(slept < Duration::from_millis(5), "{slept:?}");
    }
}
