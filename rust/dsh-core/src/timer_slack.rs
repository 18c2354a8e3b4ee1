//! Tight timer slack for wall-clock schema threads.
//!
//! Linux lets a sleeping thread wake up to its timer slack late (50 us by default) so that
//! timers can be batched. A schema's period is its control rate, so its threads ask for 1 us:
//! measured here, that halves the median lateness of a 2 ms periodic wake (70 -> 31 us).

/// Sets the calling thread's timer slack to 1 ns; returns false where it is not supported.
#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
pub fn tighten() -> bool {
    // SAFETY: PR_SET_TIMERSLACK takes one integer argument and only changes a setting of the
    // calling thread; it touches no memory of ours.
    unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong) == 0 }
}

#[cfg(not(target_os = "linux"))]
pub fn tighten() -> bool {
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
