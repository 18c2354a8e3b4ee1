//! One simulated robot: its model, true pose, drive commands, odometry and latest sensor state,
//! with the accessors and commands a client (the Pioneer port, Python) uses.

use crate::bumpers::{BumperRing, Bumpers};
use crate::drive::{Drive, RotCommand, TransCommand};
use crate::error::{SimError, checked_pose, finite};
use crate::geometry::{Pose, normalize_angle};
use crate::model::{MotionLimits, RobotModel};
use crate::odometry::{Odometry, OdometryConfig};
use crate::rng::Rng;
use crate::sonar::{SonarCursor, SonarReading, SonarState};

/// Which wheels are stalled. The simulator stalls both when a move is blocked (as MobileSim).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stall {
    /// Left wheel stalled.
    pub left: bool,
    /// Right wheel stalled.
    pub right: bool,
}

impl Stall {
    /// True when either wheel is stalled.
    pub fn any(&self) -> bool {
        self.left || self.right
    }
}

/// A robot in a [`crate::World`]; get one with `World::robot` / `World::robot_mut`.
#[derive(Clone, Debug)]
pub struct Robot {
    pub(crate) model: RobotModel,
    pub(crate) limits: MotionLimits,
    pub(crate) pose: Pose,
    pub(crate) start_pose: Pose,
    pub(crate) drive: Drive,
    pub(crate) odometry: Odometry,
    pub(crate) stall: Stall,
    pub(crate) bumpers: Bumpers,
    pub(crate) sonar: SonarState,
    pub(crate) bumper_ring: BumperRing,
    pub(crate) rng: Rng,
    /// The model's bounding radius, cached because every step needs it.
    pub(crate) radius: f64,
}

impl Robot {
    pub(crate) fn new(
        model: RobotModel,
        pose: Pose,
        odometry: &OdometryConfig,
        mut rng: Rng,
    ) -> Self {
        let odo = Odometry::new(odometry, &mut rng);
        Self {
            limits: model.limits,
            sonar: SonarState::new(model.sonar.len()),
            bumper_ring: BumperRing::new(&model.body),
            radius: model.bounding_radius(),
            model,
            pose,
            start_pose: pose,
            drive: Drive::stopped(),
            odometry: odo,
            stall: Stall::default(),
            bumpers: Bumpers::default(),
            rng,
        }
    }

    /// The robot's model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The true pose in the world (ground truth, not what the robot believes).
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// The pose where the robot was added (where `World::reset_robot` puts it back).
    pub fn start_pose(&self) -> Pose {
        self.start_pose
    }

    /// The dead-reckoned pose, with odometry error, in the robot's odometry frame.
    pub fn odometry(&self) -> Pose {
        self.odometry.pose()
    }

    /// Sets the odometry pose (e.g. the Pioneer SETO / SIM_SET_POSE commands).
    pub fn set_odometry(&mut self, pose: Pose) -> Result<(), SimError> {
        self.odometry.set_pose(checked_pose(pose)?);
        Ok(())
    }

    /// Sets the odometry pose to zero.
    pub fn reset_odometry(&mut self) {
        self.odometry.set_pose(Pose::default());
    }

    /// The actual translational (m/s) and rotational (rad/s) speeds.
    pub fn velocity(&self) -> (f64, f64) {
        (self.drive.v, self.drive.w)
    }

    /// The actual left and right wheel speeds (m/s).
    pub fn wheel_velocities(&self) -> (f64, f64) {
        let turn = self.drive.w * self.model.half_track;
        (self.drive.v - turn, self.drive.v + turn)
    }

    /// The current translational and rotational commands.
    pub fn commands(&self) -> (TransCommand, RotCommand) {
        (self.drive.trans, self.drive.rot)
    }

    /// Commands translational (m/s) and rotational (rad/s) speeds; they are clamped to the limits
    /// and reached at the acceleration limits.
    pub fn set_velocity(&mut self, v: f64, w: f64) -> Result<(), SimError> {
        self.set_trans_velocity(v)?;
        self.set_rot_velocity(w)
    }

    /// Commands the translational speed (m/s) and cancels a distance target.
    pub fn set_trans_velocity(&mut self, v: f64) -> Result<(), SimError> {
        self.drive.trans = TransCommand::Velocity(finite("translational velocity", v)?);
        Ok(())
    }

    /// Commands the rotational speed (rad/s) and cancels a heading target.
    pub fn set_rot_velocity(&mut self, w: f64) -> Result<(), SimError> {
        self.drive.rot = RotCommand::Velocity(finite("rotational velocity", w)?);
        Ok(())
    }

    /// Turns to an absolute heading of the odometry frame (rad), like the Pioneer HEAD command.
    pub fn set_heading(&mut self, theta: f64) -> Result<(), SimError> {
        self.drive.rot = RotCommand::Heading(normalize_angle(finite("heading", theta)?));
        Ok(())
    }

    /// Turns by `dtheta` radians from the current odometry heading (Pioneer DHEAD).
    pub fn turn_by(&mut self, dtheta: f64) -> Result<(), SimError> {
        self.set_heading(self.odometry.pose().theta + finite("heading change", dtheta)?)
    }

    /// Drives `distance` metres forward (negative: backward), then stops (Pioneer MOVE).
    pub fn move_by(&mut self, distance: f64) -> Result<(), SimError> {
        self.drive.trans = TransCommand::Distance(finite("distance", distance)?);
        Ok(())
    }

    /// Commands zero speeds; the robot decelerates at its limits.
    pub fn stop(&mut self) {
        self.drive.trans = TransCommand::Velocity(0.0);
        self.drive.rot = RotCommand::Velocity(0.0);
    }

    /// The speed and acceleration limits in force.
    pub fn limits(&self) -> MotionLimits {
        self.limits
    }

    /// Replaces the limits (e.g. the Pioneer SETV, SETA, SETRV, SETRA commands); every value must
    /// be positive and finite.
    pub fn set_limits(&mut self, limits: MotionLimits) -> Result<(), SimError> {
        for (what, v) in [
            ("max translational velocity", limits.max_trans_vel),
            ("max rotational velocity", limits.max_rot_vel),
            ("translational acceleration", limits.trans_accel),
            ("translational deceleration", limits.trans_decel),
            ("rotational acceleration", limits.rot_accel),
            ("rotational deceleration", limits.rot_decel),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SimError::BadValue { what, value: v });
            }
        }
        self.limits = limits;
        Ok(())
    }

    /// Wheel stall flags from the last step: set while a commanded move is blocked.
    pub fn stall(&self) -> Stall {
        self.stall
    }

    /// Bumper segments touching something after the last step.
    pub fn bumpers(&self) -> Bumpers {
        self.bumpers
    }

    /// The latest reading of each disc (None for a disc that has not fired yet).
    pub fn sonar(&self) -> &[Option<SonarReading>] {
        self.sonar.latest()
    }

    /// The latest range of each disc (m), the maximum range for discs that have not fired.
    pub fn sonar_ranges(&self) -> Vec<f64> {
        self.sonar
            .latest()
            .iter()
            .map(|r| r.map_or(self.model.sonar_max_range, |r| r.range))
            .collect()
    }

    /// The readings that came in since `cursor` (one per disc, the newest), moving the cursor on;
    /// each consumer keeps its own cursor.
    pub fn fresh_sonar(&self, cursor: &mut SonarCursor) -> Vec<SonarReading> {
        self.sonar.fresh_since(cursor)
    }

    /// The battery voltage (V); constant, the battery does not drain.
    pub fn battery_voltage(&self) -> f64 {
        self.model.battery_voltage
    }
}
