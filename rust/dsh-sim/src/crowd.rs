//! The robots as obstacles. Each step starts by boxing every robot padded by how far it can move
//! in the step, so later moves within the step stay inside its box. The boxes go into parry2d's
//! BVH, whose traversal against itself and against the static BVH gives each robot the robots
//! and solids it may touch in the step (usually none); and into a uniform grid for rays, which
//! `dsh bench sim` measures against the BVH.

use parry2d::bounding_volume::Aabb as ParryAabb;
use parry2d::partitioning::{Bvh, BvhBuildStrategy, BvhWorkspace};
use parry2d::shape::ConvexPolygon;

use crate::geometry::{Aabb, Pose, Vec2, bounding_circle, ray_convex_hit};
use crate::grid::Grid;
use crate::scene::Scene;
use crate::shapes::{body_polygon, parry_aabb};

/// Grid cell size for robots: larger than a padded robot box (about 0.65 m), so each box meets
/// at most four cells.
const CELL: f64 = 1.0;

/// Up to this many robots their grid has no cells, and a ray tests each robot (`Grid::uncelled`).
const FEW: usize = 4;

/// Steps between full BVH rebuilds; in between the tree is only refitted to the moved boxes,
/// which is cheap but slowly loosens the tree as robots wander.
const REBUILD_EVERY: u32 = 50;

/// World-frame robot bodies, their parry2d shapes, a BVH and a grid over them.
#[derive(Clone, Debug)]
pub(crate) struct Crowd {
    /// World-frame outlines, for the rays.
    bodies: Vec<Vec<Vec2>>,
    /// Bounding circle of each body, for cheap rejection before the exact tests.
    circles: Vec<(Vec2, f64)>,
    /// True pose and body shape (robot frame) of each robot, for the contact queries.
    poses: Vec<Pose>,
    shapes: Vec<ConvexPolygon>,
    grid: Grid,
    /// The boxes and the pairs found of the last regrid: kept for their buffers, as are the
    /// grid's.
    boxes: Vec<Aabb>,
    pairs: Vec<(usize, Near)>,
    bvh: Bvh,
    workspace: Workspace,
    steps_since_rebuild: u32,
    /// What each robot may touch this step: robot i's are `near[near_starts[i]..near_starts[i+1]]`.
    near: Vec<Near>,
    near_starts: Vec<usize>,
    brute_force: bool,
}

/// A robot's body in the world frame, with its bounding circle (centre, radius).
#[derive(Clone, Debug)]
pub(crate) struct Body {
    pub(crate) circle: (Vec2, f64),
    pub(crate) outline: Vec<Vec2>,
}

/// The f64 distance along the unit ray to the convex `outline` bounded by `circle`, within
/// `max_t`.
pub(crate) fn body_ray_hit(
    (c, r): (Vec2, f64),
    outline: &[Vec2],
    origin: Vec2,
    dir: Vec2,
    max_t: f64,
) -> Option<f64> {
    let off = c - origin;
    // Skip bodies whose bounding circle the ray's line misses or that lie behind.
    if off.cross(dir).abs() > r || off.dot(dir) < -r {
        None
    } else {
        ray_convex_hit(outline, origin, dir, max_t).filter(|t| *t <= max_t)
    }
}

/// Something a robot may touch in the coming step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Near {
    /// Another robot, by index.
    Robot(usize),
    /// A solid of the scene, by index.
    Solid(usize),
}

/// parry's reusable BVH buffers (not `Debug`).
#[derive(Clone, Default)]
struct Workspace(BvhWorkspace);

impl std::fmt::Debug for Workspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("BvhWorkspace")
    }
}

impl Crowd {
    pub(crate) fn empty() -> Self {
        Self {
            bodies: Vec::new(),
            circles: Vec::new(),
            poses: Vec::new(),
            shapes: Vec::new(),
            grid: Grid::build(&[], CELL, |_, _| true),
            boxes: Vec::new(),
            pairs: Vec::new(),
            bvh: Bvh::new(),
            workspace: Workspace::default(),
            steps_since_rebuild: 0,
            near: Vec::new(),
            near_starts: vec![0],
            brute_force: false,
        }
    }

    /// Places every robot's body from `(pose, local body)`, in id order. A robot's model never
    /// changes, so its parry shape is made once, when it first appears.
    pub(crate) fn place_all<'a>(&mut self, robots: impl Iterator<Item = (Pose, &'a [Vec2])>) {
        let mut n = 0;
        for (pose, body) in robots {
            if n == self.bodies.len() {
                self.bodies.push(Vec::new());
                self.circles.push((Vec2::default(), 0.0));
                self.poses.push(pose);
                self.shapes.push(body_polygon(body));
            }
            self.update(n, &pose, body);
            n += 1;
        }
        self.bodies.truncate(n);
        self.circles.truncate(n);
        self.poses.truncate(n);
        self.shapes.truncate(n);
        // The leaves no longer match the robots: the next regrid rebuilds the tree.
        self.steps_since_rebuild = REBUILD_EVERY;
    }

    /// Re-boxes the robots for the coming step from `(position, reach)` per robot, where `reach`
    /// bounds the body around the position including the step's motion, and finds what each
    /// may touch in the step: robots whose boxes meet, solids of `scene` whose boxes meet.
    pub(crate) fn regrid(&mut self, robots: impl Iterator<Item = (Vec2, f64)>, scene: &Scene) {
        let mut boxes = std::mem::take(&mut self.boxes);
        boxes.clear();
        boxes.extend(robots.map(|(c, reach)| Aabb {
            min: c - Vec2::new(reach, reach),
            max: c + Vec2::new(reach, reach),
        }));
        if boxes.len() <= FEW {
            self.grid.uncelled(boxes.len());
        } else {
            self.grid.rebuild(&boxes, CELL, |_, _| true);
        }
        if self.steps_since_rebuild >= REBUILD_EVERY
            || self.bvh.leaf_count() as usize != boxes.len()
        {
            let leaves: Vec<ParryAabb> = boxes.iter().map(parry_aabb).collect();
            self.bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves);
            self.steps_since_rebuild = 0;
        } else {
            for (i, b) in boxes.iter().enumerate() {
                self.bvh
                    .insert_or_update_partially(parry_aabb(b), i as u32, 0.0);
            }
            self.bvh.refit_without_opt();
            self.steps_since_rebuild += 1;
        }
        self.boxes = boxes;
        self.find_near(scene);
    }

    /// Fills the per-robot lists of what may be touched this step.
    fn find_near(&mut self, scene: &Scene) {
        let n = self.bodies.len();
        let mut pairs = std::mem::take(&mut self.pairs);
        pairs.clear();
        if self.brute_force {
            for i in 0..n {
                pairs.extend((0..n).filter(|j| *j != i).map(|j| (i, Near::Robot(j))));
                pairs.extend((0..scene.solids.len()).map(|s| (i, Near::Solid(s))));
            }
        } else {
            self.bvh
                .traverse_bvtt_single_tree::<false>(&mut self.workspace.0, &mut |a, b| {
                    let (a, b) = (a as usize, b as usize);
                    pairs.push((a, Near::Robot(b)));
                    pairs.push((b, Near::Robot(a)));
                });
            // The first pair of roots comes unchecked from parry: test every pair's boxes.
            pairs.extend(
                self.bvh
                    .leaf_pairs(&scene.bvh, |a, b| a.intersects(b))
                    .filter(|(r, s)| {
                        let (Some(a), Some(b)) = (self.bvh.leaf_node(*r), scene.bvh.leaf_node(*s))
                        else {
                            return false;
                        };
                        a.intersects(b)
                    })
                    .map(|(r, s)| (r as usize, Near::Solid(s as usize))),
            );
            pairs.sort_unstable();
            pairs.dedup();
        }
        self.near.clear();
        self.near_starts.clear();
        self.near_starts.push(0);
        let mut k = 0;
        for i in 0..n {
            while k < pairs.len() && pairs[k].0 == i {
                self.near.push(pairs[k].1);
                k += 1;
            }
            self.near_starts.push(self.near.len());
        }
        self.pairs = pairs;
    }

    /// What robot `i` may touch in this step (robots and solids).
    pub(crate) fn near(&self, i: usize) -> &[Near] {
        match (self.near_starts.get(i), self.near_starts.get(i + 1)) {
            (Some(&a), Some(&b)) => &self.near[a..b],
            _ => &[],
        }
    }

    /// Switches between the grid and BVH and a loop over every robot (the benchmark baseline).
    pub(crate) fn set_brute_force(&mut self, on: bool) {
        self.brute_force = on;
        self.grid.set_brute_force(on);
    }

    /// Moves robot `i`'s body to `pose` (which must be within the reach given at regrid).
    pub(crate) fn update(&mut self, i: usize, pose: &Pose, body: &[Vec2]) {
        if let (Some(b), Some(c), Some(p)) = (
            self.bodies.get_mut(i),
            self.circles.get_mut(i),
            self.poses.get_mut(i),
        ) {
            b.clear();
            b.extend(pose.transform_points(body));
            *c = bounding_circle(b);
            *p = *pose;
        }
    }

    /// Robot `i`'s true pose, its body shape (robot frame) and bounding circle (world frame).
    pub(crate) fn body(&self, i: usize) -> (&Pose, &ConvexPolygon, (Vec2, f64)) {
        (&self.poses[i], &self.shapes[i], self.circles[i])
    }

    /// The bodies of the robots other than `exclude` that come within `reach` of `point`, as
    /// copies (for a laser shot, cast after the world has moved on).
    pub(crate) fn bodies_near(&self, point: Vec2, reach: f64, exclude: usize) -> Vec<Body> {
        self.circles
            .iter()
            .zip(&self.bodies)
            .enumerate()
            .filter(|&(i, ((c, r), _))| i != exclude && (*c - point).length() - r <= reach)
            .map(|(_, (&circle, outline))| Body {
                circle,
                outline: outline.clone(),
            })
            .collect()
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
            self.ray_hit(i, origin, dir, max_t, exclude)
        })
    }

    /// The same cast through the BVH over the robots' boxes (for the benchmark).
    #[cfg(feature = "bench_hooks")]
    pub(crate) fn cast_bvh(
        &self,
        origin: Vec2,
        dir: Vec2,
        max_t: f64,
        exclude: Option<usize>,
    ) -> Option<(usize, f64)> {
        let ray = parry2d::query::Ray::new(
            parry2d::math::Vector::new(origin.x as f32, origin.y as f32),
            parry2d::math::Vector::new(dir.x as f32, dir.y as f32),
        );
        // f32 box tests, so the limit is loosened a little; the f64 test decides.
        let slack = 1e-3 + 1e-6 * origin.length();
        self.bvh
            .cast_ray(&ray, (max_t + slack) as f32, |i, _| {
                self.ray_hit(i as usize, origin, dir, max_t, exclude)
                    .map(|t| t as f32)
            })
            .and_then(|(i, _)| {
                let t = self.ray_hit(i as usize, origin, dir, max_t, exclude)?;
                Some((i as usize, t))
            })
    }

    /// The f64 distance along the unit ray to robot `i`'s body, unless it is `exclude`.
    fn ray_hit(
        &self,
        i: usize,
        origin: Vec2,
        dir: Vec2,
        max_t: f64,
        exclude: Option<usize>,
    ) -> Option<f64> {
        if Some(i) == exclude {
            return None;
        }
        body_ray_hit(*self.circles.get(i)?, &self.bodies[i], origin, dir, max_t)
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
}
