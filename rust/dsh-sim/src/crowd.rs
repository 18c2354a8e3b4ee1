//! The robots as obstacles: their world-frame bodies in a grid rebuilt once per step, with boxes
//! padded by how far each robot can move in that step, so later moves within the step stay inside.

use crate::geometry::{Aabb, Pose, Vec2, convex_overlap, ray_convex_hit};
use crate::grid::Grid;

/// Grid cell size for robots: about one robot diameter.
const CELL: f64 = 0.6;

/// World-frame robot bodies and a grid over them.
#[derive(Clone, Debug)]
pub(crate) struct Crowd {
    bodies: Vec<Vec<Vec2>>,
    grid: Grid,
}

impl Crowd {
    pub(crate) fn empty() -> Self {
        Self {
            bodies: Vec::new(),
            grid: Grid::build(&[], CELL, |_, _| true),
        }
    }

    /// Rebuilds from `(pose, local body, reach)` per robot, where `reach` bounds the body around
    /// the pose including this step's motion.
    pub(crate) fn rebuild<'a>(&mut self, robots: impl Iterator<Item = (Pose, &'a [Vec2], f64)>) {
        let mut boxes = Vec::new();
        let mut n = 0;
        for (pose, body, reach) in robots {
            if n < self.bodies.len() {
                set_world_body(&mut self.bodies[n], &pose, body);
            } else {
                let mut b = Vec::new();
                set_world_body(&mut b, &pose, body);
                self.bodies.push(b);
            }
            let c = pose.position();
            boxes.push(Aabb {
                min: c - Vec2::new(reach, reach),
                max: c + Vec2::new(reach, reach),
            });
            n += 1;
        }
        self.bodies.truncate(n);
        self.grid = Grid::build(&boxes, CELL, |_, _| true);
    }

    /// Moves robot `i`'s body to `pose` (which must be within the reach given at rebuild).
    pub(crate) fn update(&mut self, i: usize, pose: &Pose, body: &[Vec2]) {
        if let Some(b) = self.bodies.get_mut(i) {
            set_world_body(b, pose, body);
        }
    }

    /// The nearest robot other than `exclude` hit by the unit ray within `max_t`.
    pub(crate) fn cast(
        &self,
        origin: Vec2,
        dir: Vec2,
        max_t: f64,
        exclude: Option<usize>,
    ) -> Option<(usize, f64)> {
        self.grid.cast(origin, dir, max_t, |i| {
            if Some(i) == exclude {
                None
            } else {
                ray_convex_hit(&self.bodies[i], origin, dir, max_t)
            }
        })
    }

    /// True when `poly` meets the body of a robot other than `exclude`.
    pub(crate) fn overlaps(&self, poly: &[Vec2], exclude: usize) -> bool {
        let bounds = Aabb::from_points(poly);
        let mut hit = false;
        self.grid.query(&bounds, |i| {
            if !hit && i != exclude {
                hit = convex_overlap(poly, &self.bodies[i]);
            }
        });
        hit
    }
}

/// Writes `body` placed at `pose` into `out`.
pub(crate) fn set_world_body(out: &mut Vec<Vec2>, pose: &Pose, body: &[Vec2]) {
    out.clear();
    out.extend(body.iter().map(|p| pose.transform_point(*p)));
}
