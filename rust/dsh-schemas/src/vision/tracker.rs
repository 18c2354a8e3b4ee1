//! The ball tracker: a perceptual schema on a perceptual schema (the paper's compound
//! stimuli), which keeps where the colour blob last put the ball, in the odometry frame, so
//! the ball has a place while it is out of view.

use std::sync::Mutex;

use dsh_base::lock_ignoring_poison;
use dsh_core::{CallbackError, CallbackResult, Context, Schema, Value, WakeOptions};
use dsh_sim::Pose;
use dsh_sim::geometry::normalize_angle;

use super::blob::floats;

/// Where and when the ball was last seen: odometry frame, runtime seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LastSeen {
    at: [f64; 2],
    time: f64,
}

/// Publishes `known` (the ball was seen once at least), `seen` (in the blob's latest frame) and,
/// once known, `position` ([x, y], odometry frame), `age` (s since it was last seen whole: a
/// blob cut by the image's side is seen, but its distance is no place to keep), and
/// `bearing` and `distance` of that place from where the robot is now (rad, m, robot frame),
/// which the odometry carries on while the ball is out of view. Holds the blob schema
/// (`blob`), and takes a turn as soon as the blob publishes (it follows it).
pub struct BallTracker {
    blob: String,
    last: Mutex<Option<LastSeen>>,
}

impl BallTracker {
    pub fn new(blob: impl Into<String>) -> BallTracker {
        BallTracker {
            blob: blob.into(),
            last: Mutex::default(),
        }
    }

    /// The blob's stimulus `key` as numbers, with its time; None before it was published.
    fn numbers(&self, cx: &Context, key: &str) -> CallbackResult<Option<(Vec<f64>, f64)>> {
        let Some((value, time)) = cx.stimulus(&self.blob, key)? else {
            return Ok(None);
        };
        let numbers = match &value {
            Value::Array(a) => a.data.clone(),
            Value::List(l) => l.iter().filter_map(Value::as_f64).collect(),
            _ => Vec::new(),
        };
        if numbers.len() < 2 {
            return Err(CallbackError::new(format!(
                "{}.{key} is not a list of numbers (got {value:?})",
                self.blob
            )));
        }
        Ok(Some((numbers, time.as_secs_f64())))
    }
}

impl Schema for BallTracker {
    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        cx.wake(&self.blob, WakeOptions::default())?;
        let Some((pose, pose_time)) = self.numbers(cx, "pose")? else {
            return Ok(()); // no frame yet
        };
        let pose = Pose::new(pose[0], pose[1], pose.get(2).copied().unwrap_or(0.0));
        let flag = |key| -> CallbackResult<bool> {
            Ok(
                matches!(cx.stimulus(&self.blob, key)?, Some((Value::Bool(true), t)) if t.as_secs_f64() == pose_time),
            )
        };
        let seen = flag("seen")?;
        let mut last = lock_ignoring_poison(&self.last);
        if seen
            && !flag("cut")?
            && let Some((p, time)) = self.numbers(cx, "position")?
        {
            // The sighting is of the frame the pose was read with: the same publication.
            if time == pose_time {
                let at = pose.transform_point(dsh_sim::Vec2::new(p[0], p[1]));
                *last = Some(LastSeen {
                    at: [at.x, at.y],
                    time,
                });
            }
        }
        let mut stimuli = vec![
            ("known".into(), Value::Bool(last.is_some())),
            ("seen".into(), Value::Bool(seen)),
        ];
        if let Some(l) = *last {
            let (dx, dy) = (l.at[0] - pose.x, l.at[1] - pose.y);
            stimuli.extend([
                ("position".into(), floats(&l.at)),
                ("age".into(), Value::Float(cx.now().as_secs_f64() - l.time)),
                (
                    "bearing".into(),
                    Value::Float(normalize_angle(dy.atan2(dx) - pose.theta)),
                ),
                ("distance".into(), Value::Float(dx.hypot(dy))),
            ]);
        }
        cx.publish(stimuli);
        Ok(())
    }
}
