//! The motor schemas that command the robot: stop, advance, followwall (the paper's
//! gotopoint level, section 4.1) and the backoff reflex, in Rust. Advance and followwall
//! drive through the body's motion guard ([`crate::guard`]), which the three share with stop.
//! They publish nothing; they read the collector's `pose` and `points`, the obstacle
//! schema's `distance`, the bumper schema's latch and, while it is awake, the known walls'
//! `points`. `dsh.behaviors.motion` has the Python reference of each.

use std::sync::{Arc, Mutex};

use dsh_base::lock_ignoring_poison;
use dsh_core::{CallbackResult, Context, Schema, State, Value};

use crate::commands::{advance_command, followwall_command};
use crate::drive::Drive;
use crate::guard::{Guard, Point, REACH, continued};
use crate::param_f64;

/// The guard of one body, shared by the motor schemas that drive it.
pub type SharedGuard = Arc<Mutex<Guard>>;

/// How far apart (m) two echoes may be for the guard to continue the face through them.
const FACE: f64 = 0.3;

/// The names of the perceptual schemas a motor schema reads.
#[derive(Clone, Debug)]
pub struct Inputs {
    /// The collector: `pose` (odometry) and `points` (echo points, robot frame).
    pub sensors: String,
    /// Obstacle distance along the goal's way: `distance`.
    pub obstacle: String,
    /// The known walls near the robot (`points`), counted while someone keeps them awake.
    pub walls: String,
    /// Bumper contact: `front` and `left` of the latest touch.
    pub bumpers: String,
}

impl Default for Inputs {
    fn default() -> Inputs {
        Inputs {
            sensors: "sensors".into(),
            obstacle: "obstacle".into(),
            walls: "walls".into(),
            bumpers: "bumpers".into(),
        }
    }
}

/// Echo points from a stimulus value: an M x 2 array, or anything with an even count of
/// numbers (a list of pairs, a flat list), as the Python version's `reshape(-1, 2)`.
pub fn points_of(value: &Value) -> Option<Vec<Point>> {
    let pairs = |flat: &[f64]| {
        (flat.len().is_multiple_of(2)).then(|| flat.chunks_exact(2).map(|p| [p[0], p[1]]).collect())
    };
    match value {
        // The common case, every cycle: read in place, not copied first.
        Value::Array(a) => pairs(&a.data),
        Value::List(items) => {
            let mut flat = Vec::with_capacity(items.len() * 2);
            for item in items.iter() {
                match item {
                    Value::List(pair) => flat.extend(pair.iter().filter_map(Value::as_f64)),
                    other => flat.push(other.as_f64()?),
                }
            }
            pairs(&flat)
        }
        _ => None,
    }
}

/// A pose [x, y, theta] from a stimulus value (a list or an array of three numbers).
pub fn pose_of(value: &Value) -> Option<[f64; 3]> {
    let numbers: Vec<f64> = match value {
        Value::Array(a) => a.data.clone(),
        Value::List(items) => items.iter().map(Value::as_f64).collect::<Option<_>>()?,
        _ => return None,
    };
    <[f64; 3]>::try_from(numbers).ok()
}

impl Inputs {
    fn pose(&self, cx: &Context) -> CallbackResult<Option<[f64; 3]>> {
        Ok(cx
            .stimulus(&self.sensors, "pose")?
            .and_then(|(v, _)| pose_of(&v)))
    }

    fn points(&self, cx: &Context, schema: &str) -> CallbackResult<Vec<Point>> {
        Ok(self.points_named(cx, schema, "points")?.unwrap_or_default())
    }

    fn points_named(
        &self,
        cx: &Context,
        schema: &str,
        key: &str,
    ) -> CallbackResult<Option<Vec<Point>>> {
        Ok(cx.stimulus(schema, key)?.and_then(|(v, _)| points_of(&v)))
    }

    /// The faces the guard expects beyond the echoes heard: continued from the sonar's points
    /// (`sonar_points`, or all of them from a collector that does not tell them apart).
    fn expected(&self, cx: &Context, points: &[Point]) -> CallbackResult<Vec<Point>> {
        Ok(
            match self.points_named(cx, &self.sensors, "sonar_points")? {
                Some(sonar) => continued(&sonar, REACH, FACE),
                None => continued(points, REACH, FACE),
            },
        )
    }

    /// The echoes the guard counts: `held` and the known walls' while someone keeps them
    /// awake (the map's walls, exact).
    fn with_walls(&self, cx: &Context, mut held: Vec<Point>) -> CallbackResult<Vec<Point>> {
        if cx.state_of(&self.walls).is_ok_and(|s| s != State::Slept) {
            held.extend(self.points(cx, &self.walls)?);
        }
        Ok(held)
    }
}

/// Stops the robot: the default of gotopoint's level on control absence. It gives the guard
/// the collector's echoes while the robot stands ([`Guard::hold`]).
pub struct Stop {
    drive: Arc<dyn Drive>,
    inputs: Inputs,
    guard: Option<SharedGuard>,
}

impl Stop {
    pub fn new(drive: Arc<dyn Drive>, inputs: Inputs, guard: Option<SharedGuard>) -> Stop {
        Stop {
            drive,
            inputs,
            guard,
        }
    }
}

impl Schema for Stop {
    fn on_activate(&self, _cx: &Context) -> CallbackResult<()> {
        self.drive.set_velocity(0.0, 0.0)
    }

    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        self.drive.set_velocity(0.0, 0.0)?;
        if let (Some(guard), Some(pose)) = (&self.guard, self.inputs.pose(cx)?) {
            let points = self.inputs.points(cx, &self.inputs.sensors)?;
            lock_ignoring_poison(guard).hold(&points, pose);
        }
        Ok(())
    }
}

/// Moves towards `heading` (rad, odometry frame): faster when the way is clear (top `speed`,
/// 0.5 m/s, at `clear`, 1.5 m, free or more), turning to get it if needed.
pub struct Advance {
    drive: Arc<dyn Drive>,
    inputs: Inputs,
    guard: SharedGuard,
}

impl Advance {
    pub fn new(drive: Arc<dyn Drive>, inputs: Inputs, guard: SharedGuard) -> Advance {
        Advance {
            drive,
            inputs,
            guard,
        }
    }
}

impl Schema for Advance {
    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        let Some(pose) = self.inputs.pose(cx)? else {
            return Ok(());
        };
        let theta = pose[2];
        let free = (cx.stimulus(&self.inputs.obstacle, "distance")?)
            .and_then(|(v, _)| v.as_f64())
            .unwrap_or(f64::INFINITY);
        let (v, w) = advance_command(
            theta,
            param_f64(cx, "heading", theta),
            free,
            param_f64(cx, "speed", 0.5),
            param_f64(cx, "clear", 1.5),
        );
        let sensed = self.inputs.points(cx, &self.inputs.sensors)?;
        // Faces are continued from what the collector gives, not from the echoes held by the
        // body too: continued, those of a face the body has come along lie on beyond its end.
        let expected = self.inputs.expected(cx, &sensed)?;
        let mut guard = lock_ignoring_poison(&self.guard);
        let echoes = self.inputs.with_walls(cx, guard.hold(&sensed, pose))?;
        let (v, w) = guard.command(v, w, &echoes, &expected);
        drop(guard);
        self.drive.set_velocity(v, w)
    }
}

/// Moves the robot parallel to the closest obstacle, keeping it on one `side` ("left" or
/// "right") `distance` m (0.5) away, at `speed` (0.3 m/s). Under gotopoint it makes detours.
pub struct FollowWall {
    drive: Arc<dyn Drive>,
    inputs: Inputs,
    guard: SharedGuard,
    /// Turning away from an inside corner (`followwall_command`'s `cornering`).
    cornering: Mutex<bool>,
}

impl FollowWall {
    pub fn new(drive: Arc<dyn Drive>, inputs: Inputs, guard: SharedGuard) -> FollowWall {
        FollowWall {
            drive,
            inputs,
            guard,
            cornering: Mutex::new(false),
        }
    }
}

impl Schema for FollowWall {
    fn on_activate(&self, _cx: &Context) -> CallbackResult<()> {
        *lock_ignoring_poison(&self.cornering) = false;
        Ok(())
    }

    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        let points = self.inputs.points(cx, &self.inputs.sensors)?;
        let left = match cx.param("side") {
            None => true,
            Some(Value::Str(side)) => &*side == "left",
            Some(_) => false,
        };
        let expected = self.inputs.expected(cx, &points)?;
        let mut guard = lock_ignoring_poison(&self.guard);
        let held = match self.inputs.pose(cx)? {
            Some(pose) => guard.hold(&points, pose),
            None => points,
        };
        let echoes = self.inputs.with_walls(cx, held)?;
        // Along what the guard keeps the body off: an echo it holds, or a known wall, that
        // followwall did not see stood the robot before it for good.
        let mut cornering = lock_ignoring_poison(&self.cornering);
        let (v, w, turning) = followwall_command(
            &echoes,
            left,
            param_f64(cx, "distance", 0.5),
            param_f64(cx, "speed", 0.3),
            *cornering,
        );
        *cornering = turning;
        drop(cornering);
        let (v, w) = guard.command(v, w, &echoes, &expected);
        drop(guard);
        self.drive.set_velocity(v, w)
    }
}

/// The reflex after a touch (as ARIA's bumper action): back away from the contact for
/// `reverse_time` (0.8 s) at `speed` (0.15 m/s), then turn away from its side at `turn`
/// (0.8 rad/s), for as long as the contact is recent.
pub struct BackOff {
    drive: Arc<dyn Drive>,
    inputs: Inputs,
    /// When it became ACTIVE (s), and whether the touch was in front and on the left.
    touch: Mutex<(f64, bool, bool)>,
}

impl BackOff {
    pub fn new(drive: Arc<dyn Drive>, inputs: Inputs) -> BackOff {
        BackOff {
            drive,
            inputs,
            touch: Mutex::new((0.0, true, false)),
        }
    }
}

impl Schema for BackOff {
    fn on_activate(&self, cx: &Context) -> CallbackResult<()> {
        let flag = |key: &str, default: bool| -> CallbackResult<bool> {
            Ok(match cx.stimulus(&self.inputs.bumpers, key)? {
                Some((Value::Bool(b), _)) => b,
                Some((v, _)) => v.as_f64().map_or(default, |x| x != 0.0),
                None => default,
            })
        };
        let touch = (
            cx.now().as_secs_f64(),
            flag("front", true)?,
            flag("left", false)?,
        );
        *lock_ignoring_poison(&self.touch) = touch;
        Ok(())
    }

    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        let (since, front, left) = *lock_ignoring_poison(&self.touch);
        let speed = param_f64(cx, "speed", 0.15);
        let turn = param_f64(cx, "turn", 0.8);
        if cx.now().as_secs_f64() - since < param_f64(cx, "reverse_time", 0.8) {
            self.drive
                .set_velocity(if front { -speed } else { speed }, 0.0)
        } else {
            // Turn the contact's side away: a touch on the left turns right (clockwise).
            self.drive
                .set_velocity(0.0, if left { -turn } else { turn })
        }
    }

    fn on_deactivate(&self, _cx: &Context) -> CallbackResult<()> {
        self.drive.set_velocity(0.0, 0.0)
    }
}
