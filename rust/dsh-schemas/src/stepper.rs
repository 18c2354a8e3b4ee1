//! Advances an in-process simulated world with the runtime's clock: one periodic schema per
//! world, so that under the virtual clock the robot and its schemas move in lockstep.

use std::sync::Arc;

use dsh_core::{CallbackResult, Context, Schema};

use dsh_sim::SimWorld;

/// Steps the world `steps` fixed simulator steps per iteration.
pub struct Stepper {
    sim: Arc<dyn SimWorld>,
    steps: u64,
}

impl Stepper {
    pub fn new(sim: Arc<dyn SimWorld>, steps: u64) -> Stepper {
        Stepper {
            sim,
            steps: steps.max(1),
        }
    }
}

impl Schema for Stepper {
    fn iteration(&self, _cx: &Context) -> CallbackResult<()> {
        self.sim.with_world(&mut |w| w.step_n(self.steps));
        Ok(())
    }
}
