//! A logging shim: one stderr line per notable event (listening, clients coming and going), only
//! when verbose. Bad input is counted, not logged per line, so a flood cannot flood the log.
use std::sync::atomic::{AtomicBool, Ordering};

static VERBOSE: AtomicBool = AtomicBool::new(false);

/// Turns the log on or off for the whole process.
pub fn set_verbose(on: bool) {
    VERBOSE.store(on, Ordering::Relaxed);
}

/// Whether [`info`] lines are printed.
pub fn enabled() -> bool {
    VERBOSE.load(Ordering::Relaxed)
}

/// Prints `who: message` to stderr when verbose.
pub fn info(who: &str, message: std::fmt::Arguments<'_>) {
    if enabled() {
        eprintln!("{who}: {message}");
    }
}
