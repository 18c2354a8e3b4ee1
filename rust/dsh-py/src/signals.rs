//! Lets a wall-clock `Runtime.run` sleep until something happens instead of waking on a timer
//! to look for Ctrl-C.
//!
//! Python's own C signal handler writes the signal's number to the interpreter's wakeup fd
//! (`signal.set_wakeup_fd`), whichever thread the signal landed on. While a run waits on the
//! main thread, that fd is the write end of a socket pair whose other end one thread of ours
//! reads, blocked, for the life of the process: each byte wakes the waiting runs, which then
//! check the signals (running the handlers, raising KeyboardInterrupt). The timer this
//! replaces woke the run every 200 ms, at 50-80 us of CPU a wake on these VMs (the thread's
//! CPU clock): 7-15% of a small all-Python behaviour's 10 Hz cycle (`dsh bench user`).
//!
//! A program that has a wakeup fd of its own (asyncio's loop does) keeps it: the run then
//! polls every 200 ms as before. A run on another thread needs neither: Python runs signal
//! handlers on the main thread only.

use std::io::Read;
use std::os::fd::AsRawFd;
use std::os::unix::net::UnixStream;
use std::sync::{Mutex, OnceLock};

use dsh_base::lock_ignoring_poison;
use dsh_core::RunWaker;
use pyo3::prelude::*;

/// The socket pair and the runs waiting on it.
struct Watcher {
    /// The end Python's signal handler writes to (non-blocking, as `set_wakeup_fd` demands).
    write: UnixStream,
    waiting: Mutex<Vec<(u64, RunWaker)>>,
}

static WATCHER: OnceLock<Option<Watcher>> = OnceLock::new();

/// The process's watcher, started on first use; `None` if it could not be.
fn watcher() -> Option<&'static Watcher> {
    WATCHER
        .get_or_init(|| {
            let (mut read, write) = UnixStream::pair().ok()?;
            write.set_nonblocking(true).ok()?;
            std::thread::Builder::new()
                // Not "dsh:" as the runtimes' threads: it outlives them all, blocked in `read`.
                .name("dsh-signals".into())
                .spawn(move || {
                    let mut bytes = [0u8; 64];
                    while matches!(read.read(&mut bytes), Ok(n) if n > 0) {
                        if let Some(w) = WATCHER.get().and_then(Option::as_ref) {
                            lock_ignoring_poison(&w.waiting)
                                .iter()
                                .for_each(|(_, waker)| waker.wake());
                        }
                    }
                })
                .ok()?;
            Some(Watcher {
                write,
                waiting: Mutex::new(Vec::new()),
            })
        })
        .as_ref()
}

/// How the run that holds it hears of signals; restores the wakeup fd when dropped.
pub enum Watch {
    /// Our fd is Python's wakeup fd while this lives: a signal wakes the run.
    Woken { restore: i32, id: u64 },
    /// Not on the main thread: signals are not this thread's to handle.
    NotMainThread,
    /// Someone else's wakeup fd is set, or ours could not be: poll on a timer.
    Poll,
}

impl Watch {
    /// Whether the run must look for signals on a timer.
    pub fn needs_polling(&self) -> bool {
        matches!(self, Watch::Poll)
    }
}

/// Makes signals wake the run that `waker` belongs to, while the result lives.
pub fn watch(py: Python<'_>, waker: RunWaker) -> Watch {
    if !on_main_thread(py).unwrap_or(true) {
        return Watch::NotMainThread;
    }
    let Some(w) = watcher() else {
        return Watch::Poll;
    };
    let fd = w.write.as_raw_fd();
    let Ok(signal) = py.import("signal") else {
        return Watch::Poll;
    };
    let set = |fd: i32| -> PyResult<i32> { signal.call_method1("set_wakeup_fd", (fd,))?.extract() };
    match set(fd) {
        // Ours already (a run inside a run's `until`), or nobody's.
        Ok(old) if old == fd || old == -1 => {
            static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
            let id = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            lock_ignoring_poison(&w.waiting).push((id, waker));
            Watch::Woken { restore: old, id }
        }
        Ok(theirs) => {
            let _ = set(theirs);
            Watch::Poll
        }
        Err(_) => Watch::Poll,
    }
}

fn on_main_thread(py: Python<'_>) -> PyResult<bool> {
    let threading = py.import("threading")?;
    let current = threading.call_method0("current_thread")?;
    Ok(current.is(&threading.call_method0("main_thread")?))
}

impl Drop for Watch {
    fn drop(&mut self) {
        let Watch::Woken { restore, id } = *self else {
            return;
        };
        let Some(w) = watcher() else { return };
        lock_ignoring_poison(&w.waiting).retain(|(i, _)| *i != id);
        let ours = w.write.as_raw_fd();
        Python::attach(|py| {
            let Ok(signal) = py.import("signal") else {
                return;
            };
            // What was there before this run: nothing, or ours for an outer run. A wakeup fd
            // that a callback set meanwhile stays.
            let set = |fd: i32| {
                signal
                    .call_method1("set_wakeup_fd", (fd,))?
                    .extract::<i32>()
            };
            if let Ok(current) = set(restore)
                && current != ours
            {
                let _ = set(current);
            }
        });
    }
}
