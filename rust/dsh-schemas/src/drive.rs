//! Where the native motor schemas send their commands: the robot's motors, through one
//! [`Drive`] whatever the robot (the in-process simulator now; a robot over the network the
//! same way), so a schema never needs the interpreter to move the robot.

use std::sync::Arc;

use dsh_core::CallbackError;
use dsh_sim::RobotId;

use dsh_sim::SimWorld;

/// A robot's motors.
pub trait Drive: Send + Sync + 'static {
    /// Commands the translational (m/s) and rotational (rad/s, CCW positive) velocity.
    fn set_velocity(&self, v: f64, w: f64) -> Result<(), CallbackError>;
}

/// Robot `robot` of a simulated world shared with its other users.
pub struct SimDrive {
    sim: Arc<dyn SimWorld>,
    robot: RobotId,
}

impl SimDrive {
    pub fn new(sim: Arc<dyn SimWorld>, robot: RobotId) -> SimDrive {
        SimDrive { sim, robot }
    }
}

impl Drive for SimDrive {
    fn set_velocity(&self, v: f64, w: f64) -> Result<(), CallbackError> {
        let mut result = Err(format!("no robot {} in the world", self.robot.0));
        self.sim.with_world(&mut |world| {
            result = world
                .set_velocity(self.robot, v, w)
                .map_err(|e| e.to_string());
        });
        result.map_err(CallbackError::new)
    }
}

/// A robot behind an otos robot server: the command goes through its client, which keeps it
/// for the resends otos needs.
pub struct OtosDrive {
    client: Arc<dsh_net::client::OtosClient>,
}

impl OtosDrive {
    pub fn new(client: Arc<dsh_net::client::OtosClient>) -> OtosDrive {
        OtosDrive { client }
    }
}

impl Drive for OtosDrive {
    fn set_velocity(&self, v: f64, w: f64) -> Result<(), CallbackError> {
        (self.client.drive(v * 1000.0, w.to_degrees()))
            .map_err(|e| CallbackError::new(format!("cannot command the robot server (otos): {e}")))
    }
}
