//! The handle a schema's callbacks act through: wake, release, modulate, publish, read.

use std::collections::BTreeMap;
use std::sync::{Arc, Weak};
use std::time::Duration;

use crate::error::{Error, Result};
use crate::pool::{WakeOptions, World};
use crate::shared::Shared;
use crate::state::State;
use crate::time::Time;
use crate::value::Value;

/// What a schema's callbacks use to act on the runtime: its own handle on the pool.
#[derive(Clone)]
pub struct Context {
    pub(crate) shared: Arc<Shared>,
    pub(crate) id: usize,
}

/// A context that does not keep its runtime alive: what a host object (a Python schema's
/// handle) holds, so that the runtime, which holds that object, is not kept alive in a cycle.
#[derive(Clone)]
pub struct WeakContext {
    shared: Weak<Shared>,
    id: usize,
}

impl WeakContext {
    /// The context, while its runtime exists.
    pub fn upgrade(&self) -> Option<Context> {
        Some(Context {
            shared: self.shared.upgrade()?,
            id: self.id,
        })
    }
}

impl Context {
    fn with<R>(&self, f: impl FnOnce(&mut World) -> R) -> R {
        f(&mut self.shared.lock())
    }

    pub fn downgrade(&self) -> WeakContext {
        WeakContext {
            shared: Arc::downgrade(&self.shared),
            id: self.id,
        }
    }

    pub fn name(&self) -> String {
        self.shared.lock().slots[self.id].name.to_string()
    }

    pub fn now(&self) -> Time {
        self.shared.now()
    }

    pub fn state(&self) -> State {
        self.shared.lock().slots[self.id].state
    }

    pub fn period(&self) -> Duration {
        self.shared.lock().slots[self.id].period
    }

    pub fn params(&self) -> BTreeMap<String, Value> {
        self.shared.lock().slots[self.id].params.clone()
    }

    pub fn param(&self, key: &str) -> Option<Value> {
        self.shared.lock().slots[self.id].params.get(key).cloned()
    }

    /// Wakes `name` as this schema's child (motor) or held input (perceptual), or re-modulates
    /// it when this schema already woke it.
    pub fn wake(&self, name: &str, opts: WakeOptions) -> Result<()> {
        let tr = &self.shared.trace;
        self.with(|w| {
            let target = w.id(name)?;
            w.wake(tr, Some(self.id), target, opts)
        })
    }

    pub fn release(&self, name: &str) -> Result<()> {
        let tr = &self.shared.trace;
        self.with(|w| {
            let target = w.id(name)?;
            let holds = w.slots[self.id].children.contains(&target);
            if !holds {
                return Err(Error::NotAllowed(format!(
                    "{} does not hold {name:?}, so it cannot release it",
                    w.slots[self.id].name
                )));
            }
            w.release(tr, Some(self.id), target);
            Ok(())
        })
    }

    /// Releases every schema this one woke.
    pub fn release_all(&self) {
        let tr = &self.shared.trace;
        self.with(|w| w.release_children(tr, self.id));
    }

    /// Changes the period of a child this schema woke (the period is a modulation parameter).
    pub fn set_period(&self, name: &str, period: Duration) -> Result<()> {
        let tr = &self.shared.trace;
        self.with(|w| {
            let target = w.id(name)?;
            if target != self.id && !w.slots[self.id].children.contains(&target) {
                return Err(Error::NotAllowed(format!(
                    "{} did not wake {name:?}, so it cannot change its period",
                    w.slots[self.id].name
                )));
            }
            w.set_period(tr, Some(self.id), target, period);
            Ok(())
        })
    }

    /// Publishes stimuli, all stamped with the current time (without the pool lock).
    pub fn publish(&self, stimuli: Vec<(String, Value)>) {
        let replaced = self
            .shared
            .board
            .publish(self.id, self.shared.now(), stimuli);
        drop(replaced); // no lock is held here: a finalizer may read stimuli
        let followers = self.shared.follows.of(self.id);
        if !followers.is_empty() {
            let mut w = self.shared.lock();
            for f in followers {
                crate::trigger::due_now(&mut w, f);
            }
        }
    }

    /// A handle that makes this schema's next turn due at once when fired (`crate::trigger`).
    pub fn trigger(&self) -> crate::Trigger {
        crate::trigger::Trigger::new(&self.shared, self.id)
    }

    /// The last value of a stimulus and when it was produced; `None` if never published.
    /// Takes only that schema's stimuli lock, never the pool lock.
    pub fn stimulus(&self, schema: &str, key: &str) -> Result<Option<(Value, Time)>> {
        self.shared.board.get(schema, key)
    }

    /// The state of another schema of the pool.
    pub fn state_of(&self, schema: &str) -> Result<State> {
        let w = self.shared.lock();
        Ok(w.slots[w.id(schema)?].state)
    }
}
