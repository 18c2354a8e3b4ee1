//! Timer slack: how late Linux may wake a sleeping thread so that timers can be batched
//! (50 us by default).
//!
//! A schema's period is its control rate, so its wall-clock threads ask for 1 ns (`tighten`):
//! measured here, that halves the median lateness of a 2 ms periodic wake (70 -> 31 us). A
//! thread that only watches (a recorder sampling at 10 Hz) asks for more (`set`), so that its
//! wake-ups ride on others' and cost less.

use std::time::Duration;

/// Sets the calling thread's timer slack to 1 ns; returns false where it is not supported.
pub fn tighten() -> bool {
    set(Duration::from_nanos(1))
}

/// Sets the calling thread's timer slack; returns false where it is not supported.
#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
pub fn set(slack: Duration) -> bool {
    let ns = libc::c_ulong::try_from(slack.as_nanos())
        .unwrap_or(libc::c_ulong::MAX)
        .max(1);
    // SAFETY: PR_SET_TIMERSLACK takes one integer argument and only changes a setting of the
    // calling thread; it touches no memory of ours.
    unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, ns) == 0 }
}

#[cfg(not(target_os = "linux"))]
pub fn set(_slack: Duration) -> bool {
    false
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    #[test]
    fn the_slack_of_the_calling_thread_becomes_one_nanosecond() {
        let read = || {
            std::fs::read_to_string("/proc/thread-self/timerslack_ns")
                .ok()
                .map(|s| s.trim().to_string())
        };
        std::thread::spawn(move || {
            let before = read();
            assert!(super::tighten());
            if let Some(before) = before {
                assert_ne!(before, "1", "threads start with the default slack");
                assert_eq!(read().as_deref(), Some("1"));
            }
        })
        .join()
        .unwrap();
    }
}
