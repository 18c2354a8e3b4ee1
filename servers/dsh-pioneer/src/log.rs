//! A logging shim: one line to stderr per notable event (listening, client comes and goes),
//! only when the port was started verbose. Bad input is counted, not logged per packet.
use std::sync::atomic::{AtomicBool, Ordering};

static VERBOSE: AtomicBool = AtomicBool::new(false);

pub(crate) fn set_verbose(on: bool) {
    VERBOSE.store(on, Ordering::Relaxed);
}

pub(crate) fn enabled() -> bool {
    VERBOSE.load(Ordering::Relaxed)
}

macro_rules! info {
    ($($arg:tt)*) => {
        if $crate::log::enabled() {
            eprintln!("dsh-pioneer: {}", format_args!($($arg)*));
        }
    };
}
pub(crate) use info;
