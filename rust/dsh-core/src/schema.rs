//! The user's side of a schema: the callbacks the runtime calls, and activation regions.

use std::any::Any;

use crate::conflict::Situation;
use crate::context::Context;
use crate::error::CallbackError;

/// The result of a user callback.
pub type CallbackResult<T> = std::result::Result<T, CallbackError>;

/// A schema's behaviour. The runtime calls these in the schema's own turns, except
/// `arbitrate`, which runs in the turn of the child that met the conflict.
///
/// Methods take `&self` because a parent's `arbitrate` may run while the parent iterates; keep
/// mutable state behind interior mutability.
pub trait Schema: Any + Send + Sync {
    /// One iteration: for a perceptual schema, update stimuli; for a motor schema, the body that
    /// wakes and modulates children or commands the robot (only run while ACTIVE).
    fn iteration(&self, cx: &Context) -> CallbackResult<()>;

    /// The schema's own activation region, used when its parent gives none.
    fn precondition(&self, _cx: &Context) -> CallbackResult<bool> {
        Ok(true)
    }

    /// Called in the schema's thread before its first body run after it becomes ACTIVE.
    fn on_activate(&self, _cx: &Context) -> CallbackResult<()> {
        Ok(())
    }

    /// Called in the schema's thread after it stops being ACTIVE (its subtree is already released).
    fn on_deactivate(&self, _cx: &Context) -> CallbackResult<()> {
        Ok(())
    }

    /// Fine-grained arbitration among this schema's children. `cx` is this schema's context.
    fn arbitrate(&self, _cx: &Context, _conflict: &Conflict) -> CallbackResult<Decision> {
        Ok(Decision::Default)
    }
}

/// An activation region given by a parent: a predicate over the situation, evaluated each
/// iteration of the child with the child's context.
pub trait Region: Any + Send + Sync {
    fn matches(&self, cx: &Context) -> CallbackResult<bool>;

    /// The region as readable text, for the trace and the viewer (declarative areas have one;
    /// a callable has none).
    fn describe(&self) -> Option<String> {
        None
    }
}

impl<F> Region for F
where
    F: Fn(&Context) -> CallbackResult<bool> + Send + Sync + 'static,
{
    fn matches(&self, cx: &Context) -> CallbackResult<bool> {
        self(cx)
    }
}

/// A control conflict in a level, as handed to the parent's `arbitrate`.
#[derive(Clone, Debug, PartialEq)]
pub struct Conflict {
    /// The parent whose children conflict.
    pub level: String,
    pub situation: Situation,
    /// Children whose activation region matches, in wake order (empty on absence).
    pub candidates: Vec<String>,
    /// Every child of the level with its last activation-region value, in wake order.
    pub regions: Vec<(String, bool)>,
    /// The child that is ACTIVE now, if any.
    pub active: Option<String>,
    /// The child whose iteration detected the conflict.
    pub reporter: String,
    /// Set when a child of this schema escalated its own children's conflict upwards: its name.
    pub escalated_from: Option<String>,
}

/// What a parent's arbitration decided.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Decision {
    /// This child of the level gets control.
    Winner(String),
    /// No child gets control.
    NoWinner,
    /// Pass the conflict to this schema's own parent.
    Escalate,
    /// The schema defines no arbitration: apply the default rules.
    Default,
}
