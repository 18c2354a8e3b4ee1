//! The stimuli each schema published, kept apart from the pool: reading or publishing one takes
//! that schema's own lock, never the pool lock, so perception and the regions that read it do
//! not wait for the hierarchy's bookkeeping (nor it for them).

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, RwLock};

use dsh_base::{ignoring_poison, lock_ignoring_poison};

use crate::error::{Error, Result};
use crate::names::ByName;
use crate::time::Time;
use crate::trace::Name;
use crate::value::Value;

/// One schema's stimuli: the last value of each key, and when it was published.
pub(crate) type Stimuli = BTreeMap<String, (Value, Time)>;

#[derive(Default)]
struct Index {
    by_name: ByName,
    boards: Vec<Arc<Mutex<Stimuli>>>,
}

/// Every schema's stimuli, by schema id and by name. Lock order: the pool lock (if held),
/// then this index, then one schema's stimuli.
#[derive(Default)]
pub(crate) struct Board(RwLock<Index>);

impl Board {
    fn index(&self) -> std::sync::RwLockReadGuard<'_, Index> {
        ignoring_poison(self.0.read())
    }

    fn of(&self, id: usize) -> Option<Arc<Mutex<Stimuli>>> {
        self.index().boards.get(id).cloned()
    }

    /// Makes room for the stimuli of the schema added as `id`.
    pub fn add(&self, id: usize, name: Name) {
        let mut index = ignoring_poison(self.0.write());
        debug_assert_eq!(index.boards.len(), id);
        index.by_name.insert(name, id);
        index.boards.push(Arc::default());
    }

    /// Publishes stimuli of `id` stamped `t`; returns the values they replace, for the caller
    /// to drop once no lock is held (a host object's finalizer may read stimuli).
    pub fn publish(&self, id: usize, t: Time, stimuli: Vec<(String, Value)>) -> Vec<(Value, Time)> {
        let Some(board) = self.of(id) else {
            return Vec::new();
        };
        let mut board = lock_ignoring_poison(&board);
        stimuli
            .into_iter()
            .filter_map(|(key, value)| board.insert(key, (value, t)))
            .collect()
    }

    /// The last value of stimulus `key` of `schema`, and when it was published.
    pub fn get(&self, schema: &str, key: &str) -> Result<Option<(Value, Time)>> {
        let board = {
            let index = self.index();
            let id = *index
                .by_name
                .get(schema)
                .ok_or_else(|| Error::UnknownSchema(schema.to_string()))?;
            index.boards[id].clone()
        };
        let board = lock_ignoring_poison(&board);
        Ok(board.get(key).cloned())
    }

    /// The stimuli of `id` that the trace can show in an arbitration: scalars only.
    pub fn scalars(&self, id: usize) -> Vec<(String, Value)> {
        let Some(board) = self.of(id) else {
            return Vec::new();
        };
        let board = lock_ignoring_poison(&board);
        board
            .iter()
            .filter(|(_, (v, _))| {
                matches!(
                    v,
                    Value::Bool(_) | Value::Int(_) | Value::Float(_) | Value::Str(_)
                )
            })
            .map(|(k, (v, _))| (k.clone(), v.clone()))
            .collect()
    }

    /// Takes every schema's stimuli out (the runtime stopped), for the caller to drop.
    pub fn take_all(&self) -> Vec<Stimuli> {
        let boards: Vec<_> = self.index().boards.clone();
        boards
            .iter()
            .map(|b| std::mem::take(&mut *lock_ignoring_poison(b)))
            .collect()
    }
}
