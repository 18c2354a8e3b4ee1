//! Plain f64 2D geometry: vectors, poses, segments, boxes and the ray tests the sensors need
//! (kept in f64 so readings are exact to the nanometre). Shapes and contacts are parry2d's
//! ([`crate::shapes`]); [`convex_overlap`] is re-exported from there.

use std::ops::{Add, Mul, Neg, Sub};

/// A 2D vector or point in metres (x forward/right, y left/up).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec2 {
    /// x coordinate.
    pub x: f64,
    /// y coordinate.
    pub y: f64,
}

impl Vec2 {
    /// Builds a vector from its coordinates.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// The unit vector at angle `theta` (radians, counter-clockwise from +x).
    pub fn from_angle(theta: f64) -> Self {
        let (s, c) = theta.sin_cos();
        Self::new(c, s)
    }

    /// Dot product.
    pub fn dot(self, o: Self) -> f64 {
        self.x * o.x + self.y * o.y
    }

    /// The z component of the 3D cross product (positive when `o` is counter-clockwise of `self`).
    pub fn cross(self, o: Self) -> f64 {
        self.x * o.y - self.y * o.x
    }

    /// Euclidean length.
    pub fn length(self) -> f64 {
        self.x.hypot(self.y)
    }

    /// This vector rotated counter-clockwise by `theta` radians.
    pub fn rotated(self, theta: f64) -> Self {
        let (s, c) = theta.sin_cos();
        Self::new(c * self.x - s * self.y, s * self.x + c * self.y)
    }

    /// The vector turned a quarter turn counter-clockwise.
    pub fn perp(self) -> Self {
        Self::new(-self.y, self.x)
    }
}

impl Add for Vec2 {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y)
    }
}

impl Sub for Vec2 {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y)
    }
}

impl Mul<f64> for Vec2 {
    type Output = Self;
    fn mul(self, k: f64) -> Self {
        Self::new(self.x * k, self.y * k)
    }
}

impl Neg for Vec2 {
    type Output = Self;
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y)
    }
}

/// A planar pose: position in metres and heading in radians (counter-clockwise from +x).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    /// x position (m).
    pub x: f64,
    /// y position (m).
    pub y: f64,
    /// Heading (rad), kept in (-pi, pi] by the simulator.
    pub theta: f64,
}

impl Pose {
    /// Builds a pose from position and heading.
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// The position part.
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }

    /// Maps a point given in this pose's frame into the parent frame.
    pub fn transform_point(&self, p: Vec2) -> Vec2 {
        self.position() + p.rotated(self.theta)
    }

    /// Maps many points given in this pose's frame into the parent frame, computing the
    /// rotation once.
    pub fn transform_points<'a>(
        &self,
        points: impl IntoIterator<Item = &'a Vec2>,
    ) -> impl Iterator<Item = Vec2> {
        let placement = self.placement();
        points.into_iter().map(move |p| placement.apply(*p))
    }

    /// This pose as a precomputed rotation and translation, for placing many points.
    pub fn placement(&self) -> Placement {
        let (sin, cos) = self.theta.sin_cos();
        Placement {
            origin: self.position(),
            cos,
            sin,
        }
    }

    /// Composes `self` with a pose given in its frame (e.g. a sensor mount).
    pub fn compose(&self, local: &Pose) -> Pose {
        let p = self.transform_point(local.position());
        Pose::new(p.x, p.y, normalize_angle(self.theta + local.theta))
    }
}

/// A pose with its sine and cosine computed, for placing many points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    origin: Vec2,
    cos: f64,
    sin: f64,
}

impl Placement {
    /// Maps a point of the posed frame into the parent frame.
    pub fn apply(&self, p: Vec2) -> Vec2 {
        self.origin
            + Vec2::new(
                self.cos * p.x - self.sin * p.y,
                self.sin * p.x + self.cos * p.y,
            )
    }
}

/// Wraps an angle into (-pi, pi] (the one wrap, shared with the otos client's odometry).
pub use dsh_base::normalize_angle;

/// A line segment from `a` to `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// First end point.
    pub a: Vec2,
    /// Second end point.
    pub b: Vec2,
}

impl Segment {
    /// Builds a segment from its end points.
    pub const fn new(a: Vec2, b: Vec2) -> Self {
        Self { a, b }
    }

    /// Distance along the unit ray `origin + t * dir` to this segment, if it is hit at t >= 0.
    ///
    /// Rays parallel to the segment never hit it: a grazing ray along a wall sees past it, which
    /// is what a sonar or laser beam does too.
    pub fn ray_hit(&self, origin: Vec2, dir: Vec2) -> Option<f64> {
        let e = self.b - self.a;
        let denom = dir.cross(e);
        if denom.abs() < 1e-12 {
            return None;
        }
        let ao = self.a - origin;
        let t = ao.cross(e) / denom;
        let s = ao.cross(dir) / denom;
        (t >= 0.0 && (0.0..=1.0).contains(&s)).then_some(t)
    }

    /// The point of this segment closest to `p`.
    pub fn closest_point(&self, p: Vec2) -> Vec2 {
        let e = self.b - self.a;
        let len2 = e.dot(e);
        if len2 <= 0.0 {
            return self.a;
        }
        let s = ((p - self.a).dot(e) / len2).clamp(0.0, 1.0);
        self.a + e * s
    }

    /// The axis-aligned box around the segment.
    pub fn aabb(&self) -> Aabb {
        Aabb::from_points(&[self.a, self.b])
    }
}

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vec2,
    /// Upper corner.
    pub max: Vec2,
}

impl Aabb {
    /// The smallest box holding all `points` (an inverted empty box when there are none).
    pub fn from_points(points: &[Vec2]) -> Self {
        let mut b = Self::empty();
        for p in points {
            b.include(*p);
        }
        b
    }

    /// A box that contains nothing; `include` grows it.
    pub fn empty() -> Self {
        Self {
            min: Vec2::new(f64::INFINITY, f64::INFINITY),
            max: Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        }
    }

    /// Grows the box to hold `p`.
    pub fn include(&mut self, p: Vec2) {
        self.min = Vec2::new(self.min.x.min(p.x), self.min.y.min(p.y));
        self.max = Vec2::new(self.max.x.max(p.x), self.max.y.max(p.y));
    }

    /// Grows the box to hold `o`.
    pub fn union(&mut self, o: &Aabb) {
        self.include(o.min);
        self.include(o.max);
    }

    /// The box grown by `m` on every side.
    pub fn inflated(&self, m: f64) -> Self {
        Self {
            min: Vec2::new(self.min.x - m, self.min.y - m),
            max: Vec2::new(self.max.x + m, self.max.y + m),
        }
    }

    /// True when the box holds at least one point.
    pub fn is_valid(&self) -> bool {
        self.min.x <= self.max.x && self.min.y <= self.max.y
    }

    /// True when the boxes share at least one point.
    pub fn overlaps(&self, o: &Aabb) -> bool {
        self.min.x <= o.max.x
            && o.min.x <= self.max.x
            && self.min.y <= o.max.y
            && o.min.y <= self.max.y
    }

    /// The parameter interval `[t0, t1]` of the ray `origin + t * dir` inside the box, clipped to
    /// `[0, max_t]`, or None when the ray misses it.
    pub fn clip_ray(&self, origin: Vec2, dir: Vec2, max_t: f64) -> Option<(f64, f64)> {
        let (mut t0, mut t1) = (0.0_f64, max_t);
        for (o, d, lo, hi) in [
            (origin.x, dir.x, self.min.x, self.max.x),
            (origin.y, dir.y, self.min.y, self.max.y),
        ] {
            if d.abs() < 1e-300 {
                if o < lo || o > hi {
                    return None;
                }
            } else {
                let (a, b) = ((lo - o) / d, (hi - o) / d);
                let (a, b) = if a < b { (a, b) } else { (b, a) };
                t0 = t0.max(a);
                t1 = t1.min(b);
                if t0 > t1 {
                    return None;
                }
            }
        }
        Some((t0, t1))
    }
}

/// The centroid of `points` and the largest distance from it: a circle holding them all.
pub fn bounding_circle(points: &[Vec2]) -> (Vec2, f64) {
    let n = points.len().max(1) as f64;
    let sum = points.iter().fold(Vec2::default(), |a, p| a + *p);
    let c = sum * (1.0 / n);
    let r2 = points
        .iter()
        .map(|p| (*p - c).dot(*p - c))
        .fold(0.0, f64::max);
    (c, r2.sqrt())
}

pub use crate::shapes::convex_overlap;

/// Distance along the unit ray to a convex polygon given counter-clockwise (0 when the origin is
/// inside it), by clipping the ray against each edge's half-plane.
pub fn ray_convex_hit(poly: &[Vec2], origin: Vec2, dir: Vec2, max_t: f64) -> Option<f64> {
    let (mut t_in, mut t_out) = (0.0_f64, max_t);
    let n = poly.len();
    for i in 0..n {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        // Outward normal of a counter-clockwise edge.
        let normal = Vec2::new((q - p).y, -(q - p).x);
        let num = normal.dot(p - origin);
        let den = normal.dot(dir);
        if den.abs() < 1e-15 {
            if num < 0.0 {
                return None;
            }
        } else {
            let t = num / den;
            if den < 0.0 {
                t_in = t_in.max(t);
            } else {
                t_out = t_out.min(t);
            }
            if t_in > t_out {
                return None;
            }
        }
    }
    Some(t_in)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_hits_segment_at_expected_distance() {
        let s = Segment::new(Vec2::new(2.0, -1.0), Vec2::new(2.0, 1.0));
        let t = s.ray_hit(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0));
        assert!((t.unwrap() - 2.0).abs() < 1e-12);
        assert!(
            s.ray_hit(Vec2::new(0.0, 0.0), Vec2::new(-1.0, 0.0))
                .is_none()
        );
        assert!(
            s.ray_hit(Vec2::new(0.0, 1.5), Vec2::new(1.0, 0.0))
                .is_none()
        );
    }

    #[test]
    fn ray_enters_convex_polygon() {
        let square = [
            Vec2::new(1.0, -0.5),
            Vec2::new(2.0, -0.5),
            Vec2::new(2.0, 0.5),
            Vec2::new(1.0, 0.5),
        ];
        let t = ray_convex_hit(&square, Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), 10.0);
        assert!((t.unwrap() - 1.0).abs() < 1e-12);
        assert!(ray_convex_hit(&square, Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), 0.5).is_none());
        assert!(ray_convex_hit(&square, Vec2::new(0.0, 1.0), Vec2::new(1.0, 0.0), 10.0).is_none());
    }
}
