//! The bridge to parry2d: the world's f64 geometry as parry's shapes (robot bodies as convex
//! polygons, boxes as cuboids, walls as segments) and parry's isometries for poses.
//!
//! parry2d 0.31 works in f32 (glam) and has no nalgebra any more, so every query is posed in a
//! frame whose origin is a world point near it (the moving robot's position): the f64
//! differences are taken first, and f32 then keeps well under a micrometre over a robot's
//! reach anywhere on a large map.

use parry2d::bounding_volume::Aabb as ParryAabb;
use parry2d::math::{Pose as Isometry, Vector};
use parry2d::shape::{Ball, ConvexPolygon, Cuboid, Segment as ParrySegment, Shape, SupportMap};

use crate::geometry::{Aabb, Pose, Segment, Vec2};

/// The f32 vector of `v` relative to `origin`.
pub(crate) fn vector(v: Vec2, origin: Vec2) -> Vector {
    let d = v - origin;
    Vector::new(d.x as f32, d.y as f32)
}

/// `pose` as a parry isometry in the frame whose origin is the world point `origin`.
pub(crate) fn isometry(pose: &Pose, origin: Vec2) -> Isometry {
    Isometry::new(vector(pose.position(), origin), pose.theta as f32)
}

/// The convex hull of `points` as a parry polygon (None for fewer than three distinct points).
pub(crate) fn polygon(points: &[Vec2], origin: Vec2) -> Option<ConvexPolygon> {
    let pts: Vec<Vector> = points.iter().map(|p| vector(*p, origin)).collect();
    ConvexPolygon::from_convex_hull(&pts)
}

/// A robot body outline (robot frame, convex) as a parry polygon. The models' outlines are
/// octagons; a degenerate one falls back to a 1 mm square so the robot still collides.
pub(crate) fn body_polygon(body: &[Vec2]) -> ConvexPolygon {
    polygon(body, Vec2::default()).unwrap_or_else(|| {
        let h = 0.0005;
        let square = [(-h, -h), (h, -h), (h, h), (-h, h)].map(|(x, y)| Vector::new(x, y));
        ConvexPolygon::from_convex_polyline_unmodified(square.to_vec())
            .expect("a square is a convex polygon")
    })
}

/// The world box `b` as a parry box, in world coordinates, grown by a little more than f32's
/// rounding at that distance from the origin so no BVH query misses what the f64 tests meet.
pub(crate) fn parry_aabb(b: &Aabb) -> ParryAabb {
    let scale = [b.min.x, b.min.y, b.max.x, b.max.y]
        .iter()
        .fold(1.0_f64, |m, v| m.max(v.abs()));
    let pad = 1e-4 + 4.0 * f64::from(f32::EPSILON) * scale;
    let g = b.inflated(pad);
    ParryAabb::new(
        Vector::new(g.min.x as f32, g.min.y as f32),
        Vector::new(g.max.x as f32, g.max.y as f32),
    )
}

/// A static obstacle: what the robots collide with (the sensors see the same things as the
/// scene's segments).
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Solid {
    /// A wall: a map line, or a stroke of a DATA point's cross.
    Wall(Segment),
    /// A solid box (`Sim.BoxObstacle` and solid sectors): a cuboid, so it is solid inside too.
    Box {
        /// Centre (m).
        centre: Vec2,
        /// Heading of its x side (rad).
        theta: f64,
        /// Half width and half depth (m).
        half: Vec2,
    },
}

/// A solid as a parry shape placed in a query's frame.
pub(crate) enum Placed {
    Segment(ParrySegment),
    Cuboid(Cuboid),
}

impl Placed {
    pub(crate) fn shape(&self) -> &dyn Shape {
        match self {
            Placed::Segment(s) => s,
            Placed::Cuboid(c) => c,
        }
    }

    pub(crate) fn convex(&self) -> Convex<'_> {
        match self {
            Placed::Segment(s) => Convex::Segment(s),
            Placed::Cuboid(c) => Convex::Cuboid(c),
        }
    }
}

/// A convex parry2d shape, for the separating axis test.
#[derive(Clone, Copy)]
pub(crate) enum Convex<'a> {
    Polygon(&'a ConvexPolygon),
    Segment(&'a ParrySegment),
    Cuboid(&'a Cuboid),
    /// A disc (a ball; a point when its radius is 0).
    Disc(&'a Ball),
}

impl Convex<'_> {
    /// The point of the shape at `pose` farthest along the world direction `dir`.
    fn support(&self, pose: &Isometry, dir: Vector) -> Vector {
        match self {
            Convex::Polygon(p) => p.support_point_toward(pose, dir),
            Convex::Segment(s) => s.support_point_toward(pose, dir),
            Convex::Cuboid(c) => c.support_point_toward(pose, dir),
            Convex::Disc(b) => b.support_point_toward(pose, dir),
        }
    }

    /// Calls `f` with each outward edge normal (shape frame) that can separate the shape.
    fn for_each_normal(&self, mut f: impl FnMut(Vector)) {
        match self {
            Convex::Polygon(p) => p.normals().iter().copied().for_each(f),
            Convex::Segment(s) => {
                let e = s.b - s.a;
                if let Some(n) = Vector::new(-e.y, e.x).try_normalize() {
                    f(n);
                    f(-n);
                }
            }
            Convex::Cuboid(_) => [Vector::X, Vector::Y, -Vector::X, -Vector::Y]
                .into_iter()
                .for_each(f),
            Convex::Disc(_) => {}
        }
    }
}

/// The separation (m) of two convex shapes by the separating axis test on parry2d's support
/// maps: the largest gap along an edge normal of either, negative when they overlap. In 2D it
/// meets the true distance except between two corners, where it is less (so it errs toward
/// contact). Preferred to parry's GJK distance and intersection test, which in f32 can be off by
/// a few tenths of a millimetre for a body's side running along a long wall.
pub(crate) fn separation(pos1: &Isometry, a: Convex<'_>, pos2: &Isometry, b: Convex<'_>) -> f64 {
    separation_beyond(pos1, a, pos2, b, f64::INFINITY)
}

/// [`separation`], stopping at the first axis that shows a gap over `enough` (then some gap
/// over `enough` is returned): most shapes a broad phase finds are that far apart, and the
/// second shape's normals (a wall's two) are tried first, as they usually show it at once.
pub(crate) fn separation_beyond(
    pos1: &Isometry,
    a: Convex<'_>,
    pos2: &Isometry,
    b: Convex<'_>,
    enough: f64,
) -> f64 {
    let enough = enough as f32;
    let mut best = f32::NEG_INFINITY;
    let mut axis =
        |pos: &Isometry, n: Vector, from: Convex<'_>, to: Convex<'_>, to_pos: &Isometry| {
            if best > enough {
                return;
            }
            let d = pos.rotation * n;
            let gap = (to.support(to_pos, -d) - from.support(pos, d)).dot(d);
            best = best.max(gap);
        };
    b.for_each_normal(|n| axis(pos2, n, b, a, pos1));
    a.for_each_normal(|n| axis(pos1, n, a, b, pos2));
    if best == f32::NEG_INFINITY {
        // Two points: their distance.
        return f64::from((pos1.translation - pos2.translation).length());
    }
    f64::from(best)
}

impl Solid {
    /// The box of the map rectangle `quad` (corners in order, as `MapObject::rectangle` gives).
    pub(crate) fn from_quad(quad: &[Vec2; 4]) -> Self {
        let centre = (quad[0] + quad[2]) * 0.5;
        let x_side = quad[1] - quad[0];
        let y_side = quad[3] - quad[0];
        Solid::Box {
            centre,
            theta: x_side.y.atan2(x_side.x),
            half: Vec2::new(x_side.length() / 2.0, y_side.length() / 2.0),
        }
    }

    /// The world-frame box around the solid.
    pub(crate) fn aabb(&self) -> Aabb {
        match self {
            Solid::Wall(s) => s.aabb(),
            Solid::Box {
                centre,
                theta,
                half,
            } => {
                let (s, c) = theta.sin_cos();
                let ex = (c * half.x).abs() + (s * half.y).abs();
                let ey = (s * half.x).abs() + (c * half.y).abs();
                Aabb {
                    min: *centre - Vec2::new(ex, ey),
                    max: *centre + Vec2::new(ex, ey),
                }
            }
        }
    }

    /// The distance from `p` to the solid's outline or inside, at most (a cheap bound for
    /// rejecting solids far from a robot before the exact test).
    pub(crate) fn distance_bound(&self, p: Vec2) -> f64 {
        match self {
            Solid::Wall(s) => (s.closest_point(p) - p).length(),
            Solid::Box { centre, half, .. } => ((*centre - p).length() - half.length()).max(0.0),
        }
    }

    /// The solid as a parry shape and isometry in the frame whose origin is `origin`.
    pub(crate) fn placed(&self, origin: Vec2) -> (Isometry, Placed) {
        match self {
            Solid::Wall(s) => (
                Isometry::IDENTITY,
                Placed::Segment(ParrySegment::new(vector(s.a, origin), vector(s.b, origin))),
            ),
            Solid::Box {
                centre,
                theta,
                half,
            } => (
                isometry(&Pose::new(centre.x, centre.y, *theta), origin),
                Placed::Cuboid(Cuboid::new(Vector::new(half.x as f32, half.y as f32))),
            ),
        }
    }
}

/// True when two convex outlines (world frame) overlap or touch (within a micrometre, f32's
/// rounding there): polygons of three or more vertices (any orientation), segments as their two
/// end points, points as one (or two equal) points. By the separating axis test on parry2d's
/// shapes, posed near the first outline.
pub fn convex_overlap(a: &[Vec2], b: &[Vec2]) -> bool {
    let Some(origin) = a.first().or(b.first()).copied() else {
        return false;
    };
    match (outline(a, origin), outline(b, origin)) {
        (Some((pa, sa)), Some((pb, sb))) => separation(&pa, sa.convex(), &pb, sb.convex()) <= 1e-6,
        _ => false,
    }
}

/// An outline as the parry shape it is.
enum Outline {
    Point(Ball),
    Segment(ParrySegment),
    Polygon(ConvexPolygon),
}

impl Outline {
    fn convex(&self) -> Convex<'_> {
        match self {
            Outline::Point(b) => Convex::Disc(b),
            Outline::Segment(s) => Convex::Segment(s),
            Outline::Polygon(p) => Convex::Polygon(p),
        }
    }
}

/// The outline's shape and where it sits in the frame whose origin is `origin` (a point is a
/// ball of radius zero, centred by its isometry).
fn outline(points: &[Vec2], origin: Vec2) -> Option<(Isometry, Outline)> {
    let point = |p: Vec2| {
        (
            Isometry::from_translation(vector(p, origin)),
            Outline::Point(Ball::new(0.0)),
        )
    };
    match points {
        [] => None,
        [p] => Some(point(*p)),
        [p, q] if p == q => Some(point(*p)),
        [p, q] => Some((
            Isometry::IDENTITY,
            Outline::Segment(ParrySegment::new(vector(*p, origin), vector(*q, origin))),
        )),
        _ => polygon(points, origin).map(|poly| (Isometry::IDENTITY, Outline::Polygon(poly))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn overlap_detects_contact_and_separation() {
        let square = [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ];
        let crossing = [Vec2::new(0.5, -1.0), Vec2::new(0.5, 2.0)];
        let apart = [Vec2::new(1.5, -1.0), Vec2::new(1.5, 2.0)];
        let diagonal_miss = [Vec2::new(1.2, 0.0), Vec2::new(2.0, 0.8)];
        assert!(convex_overlap(&square, &crossing));
        assert!(!convex_overlap(&square, &apart));
        assert!(!convex_overlap(&square, &diagonal_miss));
    }

    /// Independent overlap check: an edge crossing, or a vertex of one inside the other.
    fn overlap_by_edges(a: &[Vec2], b: &[Vec2]) -> bool {
        let edges = |p: &[Vec2]| -> Vec<Segment> {
            (0..p.len())
                .map(|i| Segment::new(p[i], p[(i + 1) % p.len()]))
                .collect()
        };
        let crosses = |s: &Segment, t: &Segment| {
            let side = |o: Vec2, x: Vec2, y: Vec2| (x - o).cross(y - o);
            side(s.a, s.b, t.a) * side(s.a, s.b, t.b) <= 0.0
                && side(t.a, t.b, s.a) * side(t.a, t.b, s.b) <= 0.0
        };
        let inside = |p: Vec2, poly: &[Vec2]| {
            poly.len() >= 3
                && (0..poly.len())
                    .all(|i| (poly[(i + 1) % poly.len()] - poly[i]).cross(p - poly[i]) >= 0.0)
        };
        edges(a)
            .iter()
            .any(|s| edges(b).iter().any(|t| crosses(s, t)))
            || a.iter().any(|p| inside(*p, b))
            || b.iter().any(|p| inside(*p, a))
    }

    #[test]
    fn overlap_agrees_with_an_edge_crossing_check_on_random_shapes() {
        let mut rng = crate::rng::Rng::new(9);
        let octagon: Vec<Vec2> = (0..8)
            .map(|k| Vec2::from_angle(k as f64 * PI / 4.0 + 0.3))
            .collect();
        let mut disagreements = 0;
        for _ in 0..5000 {
            let pose = Pose::new(
                rng.uniform(-2.5, 2.5),
                rng.uniform(-2.5, 2.5),
                rng.uniform(-PI, PI),
            );
            let a: Vec<Vec2> = pose.transform_points(&octagon).collect();
            let b: Vec<Vec2> = if rng.next_f64() < 0.5 {
                let p = Vec2::new(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
                vec![
                    p,
                    p + Vec2::new(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)),
                ]
            } else {
                let q = Pose::new(
                    rng.uniform(-2.0, 2.0),
                    rng.uniform(-2.0, 2.0),
                    rng.uniform(-PI, PI),
                );
                q.transform_points(&octagon).collect()
            };
            if convex_overlap(&a, &b) != overlap_by_edges(&a, &b) {
                disagreements += 1;
            }
        }
        assert_eq!(disagreements, 0);
    }

    #[test]
    fn a_box_is_solid_inside_and_a_point_inside_a_polygon_meets_it() {
        let quad = [
            Vec2::new(1.0, 1.0),
            Vec2::new(3.0, 1.0),
            Vec2::new(3.0, 2.0),
            Vec2::new(1.0, 2.0),
        ];
        let solid = Solid::from_quad(&quad);
        let (pose, placed) = solid.placed(Vec2::new(2.0, 1.5));
        // A tiny square well inside the box, away from its sides, meets the cuboid.
        let speck = polygon(
            &[
                Vec2::new(-0.01, -0.01),
                Vec2::new(0.01, -0.01),
                Vec2::new(0.01, 0.01),
                Vec2::new(-0.01, 0.01),
            ],
            Vec2::default(),
        )
        .unwrap();
        let gap = separation(
            &Isometry::IDENTITY,
            Convex::Polygon(&speck),
            &pose,
            placed.convex(),
        );
        assert!(gap < 0.0, "{gap}");
        assert_eq!(solid.aabb(), Aabb::from_points(&quad));
        assert!(convex_overlap(&quad, &[Vec2::new(2.0, 1.5)]));
        assert!(!convex_overlap(&quad, &[Vec2::new(3.5, 1.5)]));
    }
}
