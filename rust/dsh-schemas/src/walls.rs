//! The walls of navigate's map around the robot, as echo points: a Pioneer's sixteen
//! single-ray sonars miss what lies between their rays (the end of a thin partition pointing
//! at the robot, a corner met at an angle), and navigate has the map, so it wakes
//! [`KnownWalls`] and the motion guard counts the map's walls near the robot as echoes too.
//! `dsh.behaviors.walls` has the Python reference; `dsh.behaviors.planner.GridPlanner` keeps
//! the points ([`WallPoints`]) and adds what navigate marks on its map.

use std::sync::{Arc, Mutex};

use dsh_base::lock_ignoring_poison;

use dsh_core::{CallbackResult, Context, FloatArray, Schema, Value, WakeOptions};

use crate::frames::{LOCALIZE, localized, map_pose, to_robot_frame};
use crate::guard::Point;
use crate::param_f64;

/// The map's geometry as points 5 cm apart, sorted by x, and the obstacles added since.
#[derive(Debug, Default)]
pub struct WallPoints {
    map: Vec<Point>,
    added: Vec<Point>,
}

impl WallPoints {
    /// `map` sorted by x (a stable sort: points of one x keep their order).
    pub fn new(mut map: Vec<Point>) -> WallPoints {
        map.sort_by(|a, b| a[0].total_cmp(&b[0]));
        WallPoints {
            map,
            added: Vec::new(),
        }
    }

    pub fn add(&mut self, points: &[Point]) {
        self.added.extend_from_slice(points);
    }

    /// Back to the map's own walls.
    pub fn forget(&mut self) {
        self.added.clear();
    }

    /// The points within `radius` of (`x`, `y`): the map's (found by their x, as numpy's
    /// searchsorted finds them), then the added ones.
    pub fn near(&self, x: f64, y: f64, radius: f64) -> Vec<Point> {
        let lo = self.map.partition_point(|p| p[0] < x - radius);
        let hi = self.map.partition_point(|p| p[0] < x + radius);
        (self.map[lo..hi.max(lo)].iter())
            .chain(&self.added)
            .filter(|p| (p[0] - x).hypot(p[1] - y) <= radius)
            .copied()
            .collect()
    }
}

/// Shared between the planner that adds to it and the schema that reads it.
pub type SharedWalls = Arc<Mutex<WallPoints>>;

/// Publishes `points`: the wall points within `radius` (1.2 m) of the robot, in the robot
/// frame (an M x 2 array). Reads the collector's `pose` (and the localized pose), and holds
/// the collector.
pub struct KnownWalls {
    walls: SharedWalls,
    sensors: String,
}

impl KnownWalls {
    pub fn new(walls: SharedWalls, sensors: impl Into<String>) -> KnownWalls {
        KnownWalls {
            walls,
            sensors: sensors.into(),
        }
    }
}

impl Schema for KnownWalls {
    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        cx.wake(&self.sensors, WakeOptions::default())?;
        if localized(cx) {
            cx.wake(LOCALIZE, WakeOptions::default())?;
        }
        let Some(pose) = map_pose(cx, &self.sensors)? else {
            return Ok(());
        };
        let radius = param_f64(cx, "radius", 1.2);
        let near = lock_ignoring_poison(&self.walls).near(pose[0], pose[1], radius);
        let points = to_robot_frame(&near, pose);
        let array = FloatArray::matrix(points.len(), 2, points.into_iter().flatten().collect())
            .expect("two columns per point");
        cx.publish(vec![("points".into(), Value::Array(array.into()))]);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_finds_the_map_points_and_the_added_ones_within_the_radius() {
        let mut w = WallPoints::new(vec![[3.0, 0.0], [0.5, 0.0], [1.0, 1.0], [0.9, 0.0]]);
        assert_eq!(w.near(0.0, 0.0, 1.0), vec![[0.5, 0.0], [0.9, 0.0]]);
        w.add(&[[0.0, 0.2], [5.0, 5.0]]);
        assert_eq!(
            w.near(0.0, 0.0, 1.0),
            vec![[0.5, 0.0], [0.9, 0.0], [0.0, 0.2]]
        );
        w.forget();
        assert!(w.near(10.0, 0.0, 1.0).is_empty());
    }
}
