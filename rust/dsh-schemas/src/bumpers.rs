//! Bumper contact of a simulated robot, with the latch a reflex backs off on.

use std::sync::{Arc, Mutex};

use dsh_base::lock_ignoring_poison;
use dsh_core::{CallbackResult, Context, Schema, Time, Value};
use dsh_sim::RobotId;

use dsh_sim::SimWorld;

use crate::{param_f64, read_robot};

/// Segments per bumper ring (front, rear), as ARIA numbers them.
const SEGMENTS: usize = 5;

/// The same stimuli as the Python `BumperContact`: `contact` (a bumper pressed, or a wheel
/// stalled for `stall_time` s, 0.5), `segments` (5 front then 5 rear), `front`, `left`, and
/// `recent` (a contact within the last `memory` s, 1.5).
pub struct BumperContact {
    sim: Arc<dyn SimWorld>,
    robot: RobotId,
    latch: Mutex<Latch>,
}

struct Latch {
    last: Option<Time>,
    stalled_since: Option<Time>,
    front: bool,
    left: bool,
}

impl BumperContact {
    pub fn new(sim: Arc<dyn SimWorld>, robot: RobotId) -> BumperContact {
        BumperContact {
            sim,
            robot,
            latch: Mutex::new(Latch {
                last: None,
                stalled_since: None,
                front: true,
                left: false,
            }),
        }
    }
}

fn seconds(cx: &Context, key: &str, default: f64) -> std::time::Duration {
    let secs = param_f64(cx, key, default);
    std::time::Duration::from_secs_f64(if secs.is_finite() {
        secs.max(0.0)
    } else {
        default
    })
}

impl Schema for BumperContact {
    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        let (bumpers, stall) = read_robot(&*self.sim, self.robot, |r| (r.bumpers(), r.stall()))?;
        let bit = |bits: u8, i: usize| bits >> i & 1 == 1;
        let front: Vec<bool> = (0..SEGMENTS).map(|i| bit(bumpers.front, i)).collect();
        let rear: Vec<bool> = (0..SEGMENTS).map(|i| bit(bumpers.rear, i)).collect();
        let now = cx.now();
        let mut latch = lock_ignoring_poison(&self.latch);
        if !(stall.left || stall.right) {
            latch.stalled_since = None;
        } else if latch.stalled_since.is_none() {
            latch.stalled_since = Some(now);
        }
        let stall_time = seconds(cx, "stall_time", 0.5);
        let stalled = latch
            .stalled_since
            .is_some_and(|t| now.since(t) >= stall_time);
        let pressed = front.iter().chain(&rear).any(|&b| b);
        if pressed || stalled {
            latch.last = Some(now);
            if pressed {
                // Front segments count from the left, rear ones from the right.
                latch.front = front.iter().any(|&b| b);
                latch.left = if latch.front {
                    front[..2].iter().any(|&b| b)
                } else {
                    rear[3..].iter().any(|&b| b)
                };
            }
        }
        let recent = latch
            .last
            .is_some_and(|t| now.since(t) <= seconds(cx, "memory", 1.5));
        let segments: Vec<Value> = front.iter().chain(&rear).map(|&b| Value::Bool(b)).collect();
        let stimuli = vec![
            ("contact".into(), Value::Bool(pressed || stalled)),
            ("segments".into(), Value::List(segments.into())),
            ("front".into(), Value::Bool(latch.front)),
            ("left".into(), Value::Bool(latch.left)),
            ("recent".into(), Value::Bool(recent)),
        ];
        drop(latch);
        cx.publish(stimuli);
        Ok(())
    }
}
