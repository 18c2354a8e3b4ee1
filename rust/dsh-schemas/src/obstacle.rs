//! The paper's second perceptual schema: distance to the closest obstacle in a direction.

use dsh_core::{CallbackError, CallbackResult, Context, Schema, Value, WakeOptions};

use crate::param_f64;
use crate::points::{distance_in_direction, side_clearances};

/// Publishes `distance` (m, infinite when clear), `direction`, and `left` and `right`: the
/// range of the nearest echo on each side of the direction (see `side_clearances`), which a
/// detour uses to go round by the freer side. Its parent modulates
/// `direction` (robot frame, rad; 0) and `half_width` (the corridor the robot needs; 0.3 m),
/// as gotopoint sets it to the goal angle. Reads the collector's `recent_points` (or `points`
/// from a collector without them), and holds it.
pub struct ObstacleDistance {
    sensors: String,
    body_radius: f64,
}

impl ObstacleDistance {
    pub fn new(sensors: impl Into<String>, body_radius: f64) -> ObstacleDistance {
        ObstacleDistance {
            sensors: sensors.into(),
            body_radius,
        }
    }
}

impl Schema for ObstacleDistance {
    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        cx.wake(&self.sensors, WakeOptions::default())?;
        // What the robot senses now: the regions of gotopoint's level follow it, so a detour
        // ends when the way is clear (the guard keeps the body off what the memory holds).
        let recent = cx.stimulus(&self.sensors, "recent_points")?;
        let got = match recent {
            Some(r) => Some(r),
            None => cx.stimulus(&self.sensors, "points")?, // a collector that has no such key
        };
        let points = match got {
            None => return Ok(()), // the collector has not iterated yet
            Some((Value::Array(a), _)) if a.shape.len() == 2 && a.shape[1] == 2 => a,
            Some((other, _)) => {
                return Err(CallbackError::new(format!(
                    "{}.points is not an M x 2 array of echo points published by a Rust \
                     collector (got {other:?}); use the Python ObstacleDistance with a Python one",
                    self.sensors
                )));
            }
        };
        let points: Vec<[f64; 2]> = points.rows().map(|p| [p[0], p[1]]).collect();
        let direction = param_f64(cx, "direction", 0.0);
        let half_width = param_f64(cx, "half_width", 0.3);
        let d = distance_in_direction(&points, direction, half_width, self.body_radius);
        let (left, right) = side_clearances(&points, direction);
        cx.publish(vec![
            ("distance".into(), Value::Float(d)),
            ("direction".into(), Value::Float(direction)),
            ("left".into(), Value::Float(left)),
            ("right".into(), Value::Float(right)),
        ]);
        Ok(())
    }
}
