//! The paper's `gotopoint` (section 4.1) in Rust: reach a point, making detours around
//! obstacles. A parent motor schema that wakes the collector and obstacle distance in the
//! goal angle, and its level, with activation regions as areas of the stimulus space:
//! obstacle closer than `follow_distance` -> followwall; closer than `stop_distance` -> stop
//! (the default on absence); otherwise advance; after a touch, the backoff reflex; and stop
//! alone while the robot's readings are older than `stale_after` (its link is down).
//! `dsh.behaviors.gotopoint` has the Python reference, operation for operation, and the
//! documentation of every parameter.

use std::sync::{Arc, Mutex};

use dsh_base::lock_ignoring_poison;
use dsh_core::{
    Area, CallbackError, CallbackResult, Conflict, Context, Decision, Error, Region, Situation,
    State, Stimulus, Value, WakeOptions,
};

use crate::commands::wrap;
use crate::drive::Drive;
use crate::frames::{LOCALIZE, localized, map_pose, odometry_heading};
use crate::param_f64;

/// gotopoint's level and its inputs: what it lets go of while over the target (the
/// collector aside, which it keeps so the pose stays fresh).
/// How old (s) the robot's last reading may be before gotopoint's level stops it: the otos
/// server sends encoders at 10 Hz, a ROS 2 robot its odometry at 10-50 Hz.
pub const STALE_AFTER: f64 = 0.5;

const LEVEL_AND_INPUTS: [&str; 6] = [
    "stop",
    "followwall",
    "advance",
    "backoff",
    "obstacle",
    "bumpers",
];

/// Publishes `done`, `distance` (to the target, m) and `stuck`.
pub struct GoToPoint {
    drive: Arc<dyn Drive>,
    sensors: String,
    progress: Mutex<Progress>,
    regions: Mutex<Option<Regions>>,
}

/// The level's activation regions for one set of its limits. gotopoint wakes its level every
/// iteration, nearly always with the limits of the last: it gives the regions the children
/// already have (which the runtime knows at a glance) rather than building and dropping new
/// ones each time.
struct Regions {
    /// stop_distance, follow_distance (as this iteration has it) and stale_after.
    limits: [f64; 3],
    stop: Arc<dyn Region>,
    followwall: Arc<dyn Region>,
    advance: Arc<dyn Region>,
    backoff: Arc<dyn Region>,
}

impl Regions {
    fn new(sensors: &str, limits: [f64; 3]) -> Regions {
        let [stop, follow, stale_after] = limits;
        let distance = || Stimulus::new("obstacle", "distance");
        // While the robot's readings are stale (its link is down), control goes to stop by
        // the regions themselves, and back when they are fresh: nobody drives on old news.
        let stale = || Area::Above(Stimulus::new(sensors, "link_age"), stale_after);
        let fresh = || stale().not();
        let region = |a: Area| Arc::new(a) as Arc<dyn Region>;
        Regions {
            limits,
            stop: region(Area::Below(distance(), stop).or(stale())),
            followwall: region(Area::Below(distance(), follow).and(fresh())),
            advance: region(Area::Above(distance(), follow).and(fresh())),
            // The reflex: after a touch, back away and turn, whatever the others want.
            backoff: region(Area::Holds(Stimulus::new("bumpers", "recent")).and(fresh())),
        }
    }
}

/// What gotopoint remembers between iterations.
struct Progress {
    target: Option<(f64, f64)>,
    /// The parent's plan (navigate's replans): a new one starts the watch for being stuck
    /// again, even towards the same point.
    plan: f64,
    /// The closest distance to the target so far, and when it was reached.
    best: f64,
    best_at: f64,
    stopped_since: Option<f64>,
    detour_ended: f64,
    side: &'static str,
    resting: bool,
    stuck: bool,
}

impl GoToPoint {
    pub fn new(drive: Arc<dyn Drive>, sensors: impl Into<String>) -> GoToPoint {
        GoToPoint {
            drive,
            sensors: sensors.into(),
            progress: Mutex::new(Progress {
                target: None,
                plan: 0.0,
                best: f64::INFINITY,
                best_at: 0.0,
                stopped_since: None,
                detour_ended: f64::NEG_INFINITY,
                side: "left",
                resting: false,
                stuck: false,
            }),
            regions: Mutex::new(None),
        }
    }
}

fn target_of(value: &Value) -> CallbackResult<(f64, f64)> {
    let xy = match value {
        Value::List(items) if items.len() >= 2 => items[0].as_f64().zip(items[1].as_f64()),
        Value::Array(a) if a.data.len() >= 2 => Some((a.data[0], a.data[1])),
        _ => None,
    };
    xy.ok_or_else(|| {
        CallbackError::new(format!("gotopoint's target must be [x, y], not {value:?}"))
    })
}

fn wake(
    cx: &Context,
    name: &str,
    region: Option<&Arc<dyn Region>>,
    params: Vec<(&str, Value)>,
) -> CallbackResult<()> {
    let opts = WakeOptions {
        region: region.cloned(),
        params: params.into_iter().map(|(k, v)| (k.to_owned(), v)).collect(),
        ..WakeOptions::default()
    };
    Ok(cx.wake(name, opts)?)
}

fn publish(cx: &Context, done: bool, distance: f64, stuck: bool) {
    cx.publish(vec![
        ("done".into(), Value::Bool(done)),
        ("distance".into(), Value::Float(distance)),
        ("stuck".into(), Value::Bool(stuck)),
    ]);
}

fn in_pool(cx: &Context, name: &str) -> bool {
    cx.state_of(name).is_ok()
}

impl dsh_core::Schema for GoToPoint {
    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        let Some(target) = cx.param("target") else {
            return self.drive.set_velocity(0.0, 0.0);
        };
        let target = target_of(&target)?;
        let now = cx.now().as_secs_f64();
        let mut p = lock_ignoring_poison(&self.progress);
        let plan = param_f64(cx, "plan", 0.0);
        if p.target != Some(target) || p.plan != plan {
            (p.target, p.best, p.best_at, p.stuck) = (Some(target), f64::INFINITY, now, false);
            p.plan = plan;
        }
        wake(cx, &self.sensors, None, vec![])?;
        if localized(cx) {
            wake(cx, LOCALIZE, None, vec![])?;
        }
        let Some(pose) = map_pose(cx, &self.sensors)? else {
            return Ok(());
        };
        let [x, y, theta] = pose;
        let distance = (target.0 - x).hypot(target.1 - y);
        if distance < param_f64(cx, "tolerance", 0.15) {
            // Over the target: suspend the level and stand still, once.
            if !p.resting {
                p.resting = true;
                for child in LEVEL_AND_INPUTS {
                    if cx.state_of(child).is_ok_and(|s| s != State::Slept) {
                        match cx.release(child) {
                            Ok(()) | Err(Error::NotAllowed(_)) => {} // woken by another
                            Err(e) => return Err(e.into()),
                        }
                    }
                }
                self.drive.set_velocity(0.0, 0.0)?;
            }
            publish(cx, true, distance, false);
            return Ok(());
        }
        p.resting = false;
        track_progress(cx, &mut p, distance, now, param_f64(cx, "stuck_time", 15.0))?;
        let goal_angle = (target.1 - y).atan2(target.0 - x);
        let relative = wrap(goal_angle - theta);
        let mut follow = param_f64(cx, "follow_distance", 1.0);
        let stop = param_f64(cx, "stop_distance", 0.2);
        if cx.state_of("followwall")? == State::Active {
            // Hysteresis: a detour lasts until the way is clear by a margin.
            follow += param_f64(cx, "hysteresis", 0.3);
            p.detour_ended = now;
        } else {
            p.side = detour_side(cx)?;
            if now - p.detour_ended < param_f64(cx, "rejoin_time", 2.0) {
                // Just past a detour only a nearer obstacle starts a new one.
                follow = follow.min(param_f64(cx, "rejoin_distance", 0.25));
            }
        }
        let (side, stuck) = (p.side, p.stuck);
        drop(p);
        let corridor = param_f64(cx, "corridor", 0.25);
        let params = vec![
            ("direction", Value::Float(relative)),
            ("half_width", Value::Float(corridor)),
        ];
        wake(cx, "obstacle", None, params)?;
        let limits = [stop, follow, param_f64(cx, "stale_after", STALE_AFTER)];
        let [stop_region, followwall, advance, backoff] = {
            let mut regions = lock_ignoring_poison(&self.regions);
            let r = match &mut *regions {
                Some(r) if r.limits == limits => r,
                other => other.insert(Regions::new(&self.sensors, limits)),
            };
            [&r.stop, &r.followwall, &r.advance, &r.backoff].map(Arc::clone)
        };
        let opts = WakeOptions {
            region: Some(stop_region),
            default: Some(true),
            ..WakeOptions::default()
        };
        cx.wake("stop", opts)?;
        let side = vec![("side", Value::Str(side.into()))];
        wake(cx, "followwall", Some(&followwall), side)?;
        let heading = odometry_heading(cx, goal_angle, pose, &self.sensors)?;
        let params = vec![
            ("heading", Value::Float(heading)),
            ("speed", Value::Float(param_f64(cx, "speed", 0.5))),
        ];
        wake(cx, "advance", Some(&advance), params)?;
        if in_pool(cx, "backoff") && in_pool(cx, "bumpers") {
            wake(cx, "bumpers", None, vec![])?;
            wake(cx, "backoff", Some(&backoff), vec![])?;
        }
        publish(cx, false, distance, stuck);
        Ok(())
    }

    fn arbitrate(&self, cx: &Context, conflict: &Conflict) -> CallbackResult<Decision> {
        let has = |name: &str| conflict.candidates.iter().any(|c| c == name);
        let winner = |name: &str| Ok(Decision::Winner(name.into()));
        let p = lock_ignoring_poison(&self.progress);
        if has("backoff") {
            return winner("backoff"); // a touch comes first
        }
        if p.stuck {
            return Ok(Decision::Escalate); // the level cannot solve it: reconfigure from above
        }
        if conflict.situation == Situation::Absence {
            return winner("stop");
        }
        let active = conflict.active.as_deref();
        if has("stop") && has("followwall") {
            let settle = param_f64(cx, "settle_time", 0.5);
            let now = cx.now().as_secs_f64();
            let settled = p.stopped_since.is_some_and(|t| now - t > settle);
            return winner(if active == Some("followwall") || settled {
                "followwall"
            } else {
                "stop"
            });
        }
        match active {
            Some(a) if has(a) => winner(a),
            _ => winner(&conflict.candidates[0]),
        }
    }

    fn on_deactivate(&self, _cx: &Context) -> CallbackResult<()> {
        self.drive.set_velocity(0.0, 0.0)
    }
}

fn track_progress(
    cx: &Context,
    p: &mut Progress,
    distance: f64,
    now: f64,
    stuck_time: f64,
) -> CallbackResult<()> {
    if distance < p.best - 0.3 {
        (p.best, p.best_at) = (distance, now);
    }
    p.stuck = now - p.best_at > stuck_time;
    if cx.state_of("stop")? != State::Active {
        p.stopped_since = None;
    } else if p.stopped_since.is_none() {
        p.stopped_since = Some(now);
    }
    Ok(())
}

/// Go round by the freer side: keep the obstacle on the other one.
fn detour_side(cx: &Context) -> CallbackResult<&'static str> {
    let side = |key| -> CallbackResult<Option<f64>> {
        Ok(cx.stimulus("obstacle", key)?.and_then(|(v, _)| v.as_f64()))
    };
    Ok(match (side("left")?, side("right")?) {
        // As the reference's `right >= left`: a NaN goes round by the right.
        (Some(left), Some(right)) => match right.partial_cmp(&left) {
            Some(std::cmp::Ordering::Less) | None => "right",
            _ => "left",
        },
        _ => "left",
    })
}
