//! The one helper for poisoned locks. A lock is poisoned when a thread panicked holding it; our
//! locks guard state that stays consistent enough to go on (a panicking session, schema or
//! camera thread must not take a server or the runtime down with it), so every crate takes the
//! guard anyway, through these functions and nowhere else (`tests/test_architecture.py`).

use std::sync::{LockResult, Mutex, MutexGuard, TryLockError};

/// Locks `m`, poisoned or not.
pub fn lock_ignoring_poison<T: ?Sized>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    ignoring_poison(m.lock())
}

/// Locks `m` if it is free, poisoned or not; None when another thread holds it.
pub fn try_lock_ignoring_poison<T: ?Sized>(m: &Mutex<T>) -> Option<MutexGuard<'_, T>> {
    match m.try_lock() {
        Ok(guard) => Some(guard),
        Err(TryLockError::Poisoned(p)) => Some(p.into_inner()),
        Err(TryLockError::WouldBlock) => None,
    }
}

/// The guard (or what comes with it) of any lock result, poisoned or not: an `RwLock`'s
/// `read()`/`write()`, a `Condvar`'s `wait()`/`wait_timeout()`.
pub fn ignoring_poison<G>(result: LockResult<G>) -> G {
    result.unwrap_or_else(|p| p.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, RwLock};

    fn poisoned<T: Send + 'static>(value: T) -> Arc<Mutex<T>> {
        let m = Arc::new(Mutex::new(value));
        let m2 = Arc::clone(&m);
        std::thread::spawn(move || {
            let _g = m2.lock().unwrap();
            panic!("poison it");
        })
        .join()
        .unwrap_err();
        assert!(m.is_poisoned());
        m
    }

    #[test]
    fn a_poisoned_lock_still_gives_its_guard() {
        let m = poisoned(7);
        assert_eq!(*lock_ignoring_poison(&m), 7);
        assert_eq!(try_lock_ignoring_poison(&m).map(|g| *g), Some(7));
        let held = lock_ignoring_poison(&m);
        assert!(try_lock_ignoring_poison(&m).is_none());
        drop(held);
        let rw = RwLock::new(1);
        *ignoring_poison(rw.write()) += 1;
        assert_eq!(*ignoring_poison(rw.read()), 2);
    }
}
