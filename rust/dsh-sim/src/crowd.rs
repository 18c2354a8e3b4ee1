//! The robots as obstacles: their world-frame bodies in a grid rebuilt once per step, with boxes
//! padded by how far each robot can move in that step, so later moves within the step stay inside.

use crate::geometry::{Aabb, Pose, Probe, Vec2, bounding_circle, convex_overlap, ray_convex_hit};
use crate::grid::Grid;

/// Grid cell size for robots: larger than a padded robot box (about 0.65 m), so each box meets
/// at most four cells.
const CELL: f64 = 1.0;

/// World-frame robot bodies and a grid over them.
#[derive(Clone, Debug)]
pub(crate) struct Crowd {
    bodies: Vec<Vec<Vec2>>,
    /// Bounding circle of each body, for cheap rejection before the exact tests.
    circles: Vec<(Vec2, f64)>,
    grid: Grid,
    brute_force: bool,
}

impl Crowd {
    pub(crate) fn empty() -> Self {
        Self {
            bodies: Vec::new(),
            circles: Vec::new(),
            grid: Grid::build(&[], CELL, |_, _| true),
            brute_force: false,
        }
    }

    /// Places every robot's body from `(pose, local body)`, in id order.
    pub(crate) fn place_all<'a>(&mut self, robots: impl Iterator<Item = (Pose, &'a [Vec2])>) {
        let mut n = 0;
        for (pose, body) in robots {
            if n == self.bodies.len() {
                self.bodies.push(Vec::new());
                self.circles.push((Vec2::default(), 0.0));
            }
            self.update(n, &pose, body);
            n += 1;
        }
        self.bodies.truncate(n);
        self.circles.truncate(n);
    }

    /// Rebuilds the grid from `(position, reach)` per robot, where `reach` bounds the body
    /// around the position including the coming step's motion.
    pub(crate) fn regrid(&mut self, robots: impl Iterator<Item = (Vec2, f64)>) {
        let boxes: Vec<Aabb> = robots
            .map(|(c, reach)| Aabb {
                min: c - Vec2::new(reach, reach),
                max: c + Vec2::new(reach, reach),
            })
            .collect();
        self.grid = Grid::build(&boxes, CELL, |_, _| true);
        self.grid.set_brute_force(self.brute_force);
    }

    /// Switches between the grid and a loop over every robot (the benchmark baseline).
    pub(crate) fn set_brute_force(&mut self, on: bool) {
        self.brute_force = on;
        self.grid.set_brute_force(on);
    }

    /// Moves robot `i`'s body to `pose` (which must be within the reach given at rebuild).
    pub(crate) fn update(&mut self, i: usize, pose: &Pose, body: &[Vec2]) {
        if let (Some(b), Some(c)) = (self.bodies.get_mut(i), self.circles.get_mut(i)) {
            b.clear();
            b.extend(pose.transform_points(body));
            *c = bounding_circle(b);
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
            let (c, r) = self.circles[i];
            let off = c - origin;
            // Skip bodies whose bounding circle the ray's line misses or that lie behind.
            if Some(i) == exclude || off.cross(dir).abs() > r || off.dot(dir) < -r {
                None
            } else {
                ray_convex_hit(&self.bodies[i], origin, dir, max_t)
            }
        })
    }

    /// The edge of robot `i`'s body nearest to `point` (e.g. a ray's hit point).
    pub(crate) fn edge_near(&self, i: usize, point: Vec2) -> Option<(Vec2, Vec2)> {
        let body = self.bodies.get(i)?;
        let n = body.len();
        (0..n).map(|k| (body[k], body[(k + 1) % n])).min_by(|x, y| {
            let d = |(a, b): &(Vec2, Vec2)| {
                let q = crate::geometry::Segment::new(*a, *b).closest_point(point) - point;
                q.dot(q)
            };
            d(x).total_cmp(&d(y))
        })
    }

    /// True when the probed polygon meets the body of a robot other than `exclude`.
    pub(crate) fn overlaps(&self, probe: &Probe<'_>, exclude: usize) -> bool {
        let mut hit = false;
        self.grid.query(&probe.bounds, |i| {
            hit = hit || (i != exclude && self.meets(i, probe))
        });
        hit
    }

    /// Collects into `out` the robots other than `exclude` whose bodies meet the probed polygon
    /// (each once).
    pub(crate) fn touching(&self, probe: &Probe<'_>, exclude: usize, out: &mut Vec<usize>) {
        self.grid.query(&probe.bounds, |i| {
            if i != exclude && !out.contains(&i) && self.meets(i, probe) {
                out.push(i);
            }
        });
    }

    /// True when robot `i`'s body meets the probed polygon.
    pub(crate) fn meets(&self, i: usize, probe: &Probe<'_>) -> bool {
        let (c, r) = self.circles[i];
        let d = c - probe.centre;
        let reach = r + probe.radius;
        d.dot(d) <= reach * reach && convex_overlap(probe.poly, &self.bodies[i])
    }
}
