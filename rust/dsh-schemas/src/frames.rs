//! Frames: points between the robot's frame and the odometry (or map) frame, and the
//! robot's pose in the map frame as a schema sees it (the localize schema's estimate carried
//! forward by odometry). `dsh.robot` and `dsh.behaviors.localize` have the Python reference.

use dsh_core::{CallbackResult, Context, State};

use crate::commands::wrap;
use crate::guard::Point;
use crate::motion::pose_of;

/// The name of the localize schema the behaviours read when it is in the pool.
pub const LOCALIZE: &str = "localize";

/// `points` (robot frame at `pose`) in the frame of the pose (odometry or map).
pub fn from_robot_frame(points: &[Point], pose: [f64; 3]) -> Vec<Point> {
    let frame = Frame::new(pose);
    points.iter().map(|&p| frame.from_robot(p)).collect()
}

/// `points` (odometry or map frame) in the frame of a robot at `pose`.
pub fn to_robot_frame(points: &[Point], pose: [f64; 3]) -> Vec<Point> {
    let frame = Frame::new(pose);
    points.iter().map(|&p| frame.to_robot(p)).collect()
}

/// A pose's frame: points between the robot's frame at the pose and the pose's own frame.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    x: f64,
    y: f64,
    sin: f64,
    cos: f64,
}

impl Frame {
    pub fn new([x, y, theta]: [f64; 3]) -> Frame {
        let (sin, cos) = theta.sin_cos();
        Frame { x, y, sin, cos }
    }

    /// `[px, py]` (robot frame) in the pose's frame.
    pub fn from_robot(&self, [px, py]: [f64; 2]) -> [f64; 2] {
        let (c, s) = (self.cos, self.sin);
        [self.x + c * px - s * py, self.y + s * px + c * py]
    }

    /// `[wx, wy]` (the pose's frame) in the robot's frame.
    pub fn to_robot(&self, [wx, wy]: [f64; 2]) -> [f64; 2] {
        let (c, s) = (self.cos, self.sin);
        let (dx, dy) = (wx - self.x, wy - self.y);
        [c * dx + s * dy, -s * dx + c * dy]
    }
}

/// `b` in the frame of `a`.
fn relative(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    let (c, s) = (a[2].cos(), a[2].sin());
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    [c * dx + s * dy, -s * dx + c * dy, wrap(b[2] - a[2])]
}

/// The pose `d` (in the frame of `a`) in `a`'s frame's parent.
fn compose(a: [f64; 3], d: [f64; 3]) -> [f64; 3] {
    let (c, s) = (a[2].cos(), a[2].sin());
    [
        a[0] + c * d[0] - s * d[1],
        a[1] + s * d[0] + c * d[1],
        wrap(a[2] + d[2]),
    ]
}

/// The odometry pose the collector `sensors` published last.
pub fn odometry_pose(cx: &Context, sensors: &str) -> CallbackResult<Option<[f64; 3]>> {
    Ok(cx.stimulus(sensors, "pose")?.and_then(|(v, _)| pose_of(&v)))
}

/// Whether the pool has a localize schema (then its readers wake it).
pub fn localized(cx: &Context) -> bool {
    cx.state_of(LOCALIZE).is_ok()
}

/// The robot's pose in the map frame as `cx`'s schema sees it now: the localize schema's
/// estimate carried forward by the odometry since (the collector's `pose`), or the odometry
/// pose when no localize schema is awake with an estimate. None before any pose.
pub fn map_pose(cx: &Context, sensors: &str) -> CallbackResult<Option<[f64; 3]>> {
    let Some(now) = odometry_pose(cx, sensors)? else {
        return Ok(None);
    };
    if cx.state_of(LOCALIZE).map_or(true, |s| s == State::Slept) {
        return Ok(Some(now));
    }
    let read = |key| -> CallbackResult<Option<[f64; 3]>> {
        Ok(cx.stimulus(LOCALIZE, key)?.and_then(|(v, _)| pose_of(&v)))
    };
    Ok(match (read("pose")?, read("odometry")?) {
        (Some(estimate), Some(at)) => Some(compose(estimate, relative(at, now))),
        _ => Some(now),
    })
}

/// A map-frame `heading` in the odometry frame, where the robot's turns are measured; `pose`
/// is the map pose `map_pose` gave this iteration.
pub fn odometry_heading(
    cx: &Context,
    heading: f64,
    pose: [f64; 3],
    sensors: &str,
) -> CallbackResult<f64> {
    Ok(match odometry_pose(cx, sensors)? {
        Some(odo) => wrap(heading + odo[2] - pose[2]),
        None => heading,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn a_frame_takes_points_there_and_back() {
        let f = Frame::new([1.0, 2.0, FRAC_PI_2]);
        let [wx, wy] = f.from_robot([1.0, 0.0]);
        assert!((wx - 1.0).abs() < 1e-12 && (wy - 3.0).abs() < 1e-12);
        let [px, py] = f.to_robot([wx, wy]);
        assert!((px - 1.0).abs() < 1e-12 && py.abs() < 1e-12);
        assert_eq!(
            from_robot_frame(&[[1.0, 0.0]], [1.0, 2.0, FRAC_PI_2]).len(),
            1
        );
    }
}
