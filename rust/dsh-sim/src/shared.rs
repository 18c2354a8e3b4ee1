//! A world shared by its users: the schemas that read and step it, the recorder, and the
//! Python API and viewer, each taking the lock for one look.

use crate::World;

/// Access to a simulated world shared with its other users (the Python API, the viewer).
pub trait SimWorld: Send + Sync + 'static {
    /// Runs `f` with the world locked.
    fn with_world(&self, f: &mut dyn FnMut(&mut World));
}
