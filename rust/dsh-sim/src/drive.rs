//! The differential drive controller: commanded velocities or position targets (heading, distance)
//! turned into actual speeds under the model's velocity and acceleration limits.

use crate::geometry::normalize_angle;
use crate::model::MotionLimits;

/// What the translational axis is asked to do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TransCommand {
    /// Hold this speed (m/s, clamped to the limit).
    Velocity(f64),
    /// Drive this much farther (m, negative backwards), then stop.
    Distance(f64),
}

/// What the rotational axis is asked to do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RotCommand {
    /// Hold this turn rate (rad/s, clamped to the limit).
    Velocity(f64),
    /// Turn to this heading of the odometry frame (rad), then stop turning.
    Heading(f64),
}

/// The drive state of one robot: commands and actual speeds.
#[derive(Clone, Debug)]
pub(crate) struct Drive {
    pub(crate) trans: TransCommand,
    pub(crate) rot: RotCommand,
    pub(crate) v: f64,
    pub(crate) w: f64,
}

impl Drive {
    pub(crate) fn stopped() -> Self {
        Self {
            trans: TransCommand::Velocity(0.0),
            rot: RotCommand::Velocity(0.0),
            v: 0.0,
            w: 0.0,
        }
    }

    /// Advances the actual speeds by one step of `dt` toward the commands and returns them.
    pub(crate) fn update(
        &mut self,
        limits: &MotionLimits,
        odom_heading: f64,
        dt: f64,
    ) -> (f64, f64) {
        let v_target = match self.trans {
            TransCommand::Velocity(v) => v,
            TransCommand::Distance(d) => toward(d, limits.trans_decel, dt),
        };
        let w_target = match self.rot {
            RotCommand::Velocity(w) => w,
            RotCommand::Heading(h) => {
                toward(normalize_angle(h - odom_heading), limits.rot_decel, dt)
            }
        };
        let v_target = v_target.clamp(-limits.max_trans_vel, limits.max_trans_vel);
        let w_target = w_target.clamp(-limits.max_rot_vel, limits.max_rot_vel);
        self.v = ramp(self.v, v_target, limits.trans_accel, limits.trans_decel, dt);
        self.w = ramp(self.w, w_target, limits.rot_accel, limits.rot_decel, dt);
        (self.v, self.w)
    }

    /// Books `ds` metres of achieved travel against a distance target.
    pub(crate) fn travelled(&mut self, ds: f64) {
        if let TransCommand::Distance(d) = self.trans {
            let left = d - ds;
            // Done once the target is passed or reached within a millimetre.
            self.trans = if left * d <= 0.0 || left.abs() < 1e-3 {
                TransCommand::Velocity(0.0)
            } else {
                TransCommand::Distance(left)
            };
        }
    }

    /// Stops turning once a heading target is reached within about a tenth of a degree.
    pub(crate) fn check_heading(&mut self, odom_heading: f64) {
        if let RotCommand::Heading(h) = self.rot
            && normalize_angle(h - odom_heading).abs() < 2e-3
        {
            self.rot = RotCommand::Velocity(0.0);
        }
    }
}

/// The speed that covers `remaining` without overshoot: the largest speed from which the axis
/// can still stop in time, and no more than the remainder in one step.
fn toward(remaining: f64, decel: f64, dt: f64) -> f64 {
    let stop_speed = (2.0 * decel * remaining.abs()).sqrt();
    remaining.signum() * stop_speed.min(remaining.abs() / dt)
}

/// One step of speed change: `accel` while speeding up, `decel` while slowing or reversing.
fn ramp(current: f64, target: f64, accel: f64, decel: f64, dt: f64) -> f64 {
    let speeding_up = target.abs() > current.abs() && target * current >= 0.0;
    let rate = if speeding_up { accel } else { decel };
    let max_change = rate * dt;
    current + (target - current).clamp(-max_change, max_change)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> MotionLimits {
        MotionLimits {
            max_trans_vel: 1.0,
            max_rot_vel: 2.0,
            trans_accel: 0.5,
            trans_decel: 1.0,
            rot_accel: 1.0,
            rot_decel: 1.0,
        }
    }

    #[test]
    fn speed_ramps_at_accel_and_is_clamped() {
        let mut d = Drive::stopped();
        d.trans = TransCommand::Velocity(5.0);
        let (v, _) = d.update(&limits(), 0.0, 0.1);
        assert!((v - 0.05).abs() < 1e-12);
        for _ in 0..100 {
            d.update(&limits(), 0.0, 0.1);
        }
        assert!((d.v - 1.0).abs() < 1e-12);
        d.trans = TransCommand::Velocity(0.0);
        d.update(&limits(), 0.0, 0.1);
        assert!((d.v - 0.9).abs() < 1e-12, "slows at decel");
    }

    #[test]
    fn distance_target_stops_near_the_goal() {
        let mut d = Drive::stopped();
        d.trans = TransCommand::Distance(0.5);
        let mut travelled = 0.0;
        for _ in 0..200 {
            let (v, _) = d.update(&limits(), 0.0, 0.01);
            travelled += v * 0.01;
            d.travelled(v * 0.01);
        }
        assert!((travelled - 0.5).abs() < 0.01, "travelled {travelled}");
        assert_eq!(d.trans, TransCommand::Velocity(0.0));
    }
}
