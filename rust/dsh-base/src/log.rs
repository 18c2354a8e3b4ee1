//! The diagnostics shim every crate of ours logs through: one line to stderr per notable event
//! (a server listening, a client coming or going, a robot link lost), written `who: message`.
//!
//! - [`info!`](crate::log::info) lines are printed only when verbose ([`set_verbose`],
//!   process-wide: a server started with `verbose` turns it on). Bad input is counted, not
//!   logged per line or packet, so a flood of it cannot flood the log.
//! - [`warn!`](crate::log::warn) lines are always printed: something went wrong that nobody
//!   else will report.
//!
//! The `log` facade crate would still need a logger installed by each binary and by the
//! bindings; this is smaller and does what the servers need.
//!
//! ```
//! dsh_base::log::set_verbose(false);
//! dsh_base::log::info!("otos", "client {} left", 7); // not printed
//! assert!(!dsh_base::log::enabled());
//! ```

use std::fmt;
use std::io::Write as _;
use std::sync::atomic::{AtomicBool, Ordering};

static VERBOSE: AtomicBool = AtomicBool::new(false);

/// Turns `info!` lines on or off for the whole process.
pub fn set_verbose(on: bool) {
    VERBOSE.store(on, Ordering::Relaxed);
}

/// Whether `info!` lines are printed.
pub fn enabled() -> bool {
    VERBOSE.load(Ordering::Relaxed)
}

/// Prints `who: message` to stderr when verbose (what `info!` calls).
pub fn info(who: &str, message: fmt::Arguments<'_>) {
    if enabled() {
        line(who, message);
    }
}

/// Prints `who: message` to stderr, verbose or not (what `warn!` calls).
pub fn warn(who: &str, message: fmt::Arguments<'_>) {
    line(who, message);
}

/// One whole line in one write, so lines from many threads do not interleave; a closed stderr
/// is not worth a panic.
fn line(who: &str, message: fmt::Arguments<'_>) {
    let text = format!("{who}: {message}\n");
    std::io::stderr().lock().write_all(text.as_bytes()).ok();
}

#[doc(hidden)]
#[macro_export]
macro_rules! __log_info {
    ($who:expr, $($arg:tt)*) => {
        if $crate::log::enabled() {
            $crate::log::info($who, format_args!($($arg)*));
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __log_warn {
    ($who:expr, $($arg:tt)*) => {
        $crate::log::warn($who, format_args!($($arg)*))
    };
}

/// `info!(who, "format", args...)`: a line when verbose, formatted only then.
pub use crate::__log_info as info;
/// `warn!(who, "format", args...)`: a line always.
pub use crate::__log_warn as warn;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_verbose_switch_is_process_wide() {
        set_verbose(true);
        assert!(enabled());
        info!("test", "printed {}", 1);
        set_verbose(false);
        assert!(!enabled());
        info!("test", "not printed {}", 2);
        warn!("test", "printed {}", 3);
    }
}
