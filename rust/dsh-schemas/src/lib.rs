//! Library schemas written in plain Rust, run by `dsh-core` with no interpreter: the paper's
//! sonar and encoder collector and obstacle distance in a direction (section 4.1), bumper
//! contact, and the stepper that advances an in-process simulated world with the runtime's
//! clock.
//!
//! They publish the same stimuli, with the same meaning, as the Python versions in
//! `dsh.behaviors.perception` (which stay as examples of perception written by a user).

mod bumpers;
mod collector;
mod obstacle;
pub mod points;
mod stepper;

pub use bumpers::BumperContact;
pub use collector::SonarEncoders;
pub use obstacle::ObstacleDistance;
pub use stepper::Stepper;

/// Access to a simulated world shared with its other users (the Python API, the viewer).
pub trait SimWorld: Send + Sync + 'static {
    /// Runs `f` with the world locked.
    fn with_world(&self, f: &mut dyn FnMut(&mut dsh_sim::World));
}
