//! A fan of rays from one point (a laser scan) cast target by target: each wall segment, and
//! each other robot's bounding circle, is tested only against the rays whose bearing lies
//! within the angle it subtends. On a map of up to a few hundred segments this is cheaper than
//! walking the grids once per ray (181 walks through mostly empty cells, twice: the walls' grid
//! and the robots'), and it gives the same distances: each hit is the same exact test on the
//! same ray, and the nearest wins. Larger maps keep the grid, whose cost does not grow with
//! the map.

use std::f64::consts::{PI, TAU};

use crate::crowd::{Body, body_ray_hit};
use crate::geometry::Vec2;
use crate::scene::Scene;

/// Most segments for which the fan is cheaper than the grid: the fan's cost grows with the
/// segments in front of the laser, the grid's with the cells a ray crosses. Measured with
/// `dsh bench sim MAP` (laser scans, fan against ray by ray): x2.9 on the built-in office's 44
/// segments, x1.8 on office.map's 101, x1.4 on AMROffice.map's 263, x0.9 on columbia.map's 470.
const MOST_SEGMENTS: usize = 350;

/// How far (rad) beyond a target's bearings rays are tested too: far more than `atan2`'s error
/// (1e-5) and rounding, so no ray the target is hit by is left out (the exact test decides).
const SLACK: f64 = 1e-3;

/// The rays `dirs[k]` from `origin`, at bearings `first + k * step`, out to `max_t`.
pub(crate) struct Fan<'a> {
    pub(crate) origin: Vec2,
    pub(crate) dirs: &'a [Vec2],
    first: f64,
    step: f64,
    pub(crate) max_t: f64,
    /// Whether the bearings sort the rays: at least two, over at most half a turn. When not,
    /// every target is tested on every ray (and the walls are left to the grid).
    sorted: bool,
}

impl<'a> Fan<'a> {
    pub(crate) fn new(origin: Vec2, dirs: &'a [Vec2], first: f64, step: f64, max_t: f64) -> Self {
        let width = step * dirs.len().saturating_sub(1) as f64;
        Fan {
            origin,
            dirs,
            first,
            step,
            max_t,
            sorted: dirs.len() >= 2 && step > 0.0 && width <= PI + 1e-9,
        }
    }

    /// The bearing of `p` from the origin, counted from the first ray, in `[0, 2 pi]`, to
    /// within 1e-5 rad.
    fn bearing(&self, p: Vec2) -> f64 {
        let d = p - self.origin;
        (atan2(d.y, d.x) - self.first).rem_euclid(TAU)
    }

    /// Calls `f` with every ray whose bearing may lie from `lo` over `span` (both relative to
    /// the first ray, `span` at most half a turn), give or take `SLACK`.
    fn each_ray_within(&self, lo: f64, span: f64, f: &mut impl FnMut(usize)) {
        let n = self.dirs.len();
        let mut rays = |a: f64, b: f64| {
            let k0 = ((a - SLACK) / self.step).ceil().max(0.0) as usize;
            let k1 = (((b + SLACK) / self.step).floor().max(-1.0) + 1.0) as usize;
            (k0..k1.min(n)).for_each(&mut *f);
        };
        rays(lo, lo + span);
        // A span that passes the first ray's bearing (a full turn) goes on from 0.
        if lo + span > TAU - SLACK {
            rays(lo - TAU, lo + span - TAU);
        }
    }

    /// For each ray, the nearest of `bodies` nearer than the wall it meets (`walls[k]`, the
    /// limit `Crowd::cast` is given), `INFINITY` where none is: what casting the ray against
    /// the robots gives, each body tested only on the rays that pass near it.
    pub(crate) fn bodies(&self, bodies: &[Body], walls: &[f64]) -> Vec<f64> {
        let mut nearest = vec![f64::INFINITY; self.dirs.len()];
        for body in bodies {
            let (centre, r) = body.circle;
            self.each_ray_near_circle(centre, r, |k| {
                let limit = walls[k].min(self.max_t);
                if let Some(t) =
                    body_ray_hit(body.circle, &body.outline, self.origin, self.dirs[k], limit)
                    && t < nearest[k]
                {
                    nearest[k] = t;
                }
            });
        }
        nearest
    }

    fn each_ray(&self, f: &mut impl FnMut(usize)) {
        (0..self.dirs.len()).for_each(f);
    }

    /// Calls `f` with every ray that may meet the circle at `centre` of radius `r`.
    fn each_ray_near_circle(&self, centre: Vec2, r: f64, mut f: impl FnMut(usize)) {
        let d = (centre - self.origin).length();
        if !self.sorted || d <= r * (1.0 + 1e-9) {
            return self.each_ray(&mut f);
        }
        let half = atan2(r, (d * d - r * r).sqrt());
        let lo = (self.bearing(centre) - half).rem_euclid(TAU);
        self.each_ray_within(lo, 2.0 * half, &mut f);
    }

    /// The distance to the nearest wall along each ray, `INFINITY` where none is within
    /// `max_t`; None when the grid is the cheaper way for this scene or fan (cast ray by ray).
    pub(crate) fn walls(&self, scene: &Scene) -> Option<Vec<f64>> {
        if !self.sorted || scene.segments.len() > MOST_SEGMENTS {
            return None;
        }
        let n = self.dirs.len();
        let mut nearest = vec![f64::INFINITY; n];
        // The fan's middle bearing: every ray points within a quarter turn of it (and the
        // 1e-9 rad `new` allows), so no point of a ray within `max_t` lies further behind it
        // than `behind`.
        let middle = Vec2::from_angle(self.first + self.step * (n - 1) as f64 / 2.0);
        let behind = -1e-9 * (1.0 + self.max_t);
        for s in &scene.segments {
            let (a, b) = (s.a - self.origin, s.b - self.origin);
            // Wholly behind the fan: no ray can reach it.
            if a.dot(middle) < behind && b.dot(middle) < behind {
                continue;
            }
            let mut test = |k: usize| {
                if let Some(t) = s.ray_hit(self.origin, self.dirs[k])
                    && t <= self.max_t
                    && t < nearest[k]
                {
                    nearest[k] = t;
                }
            };
            let (ua, ub) = (self.bearing(s.a), self.bearing(s.b));
            // The bearings the segment subtends: from `lo` over `span` (at most half a turn).
            let turn = (ub - ua).rem_euclid(TAU);
            let (lo, span) = if turn <= PI {
                (ua, turn)
            } else {
                (ub, TAU - turn)
            };
            if a.cross(b).abs() < 1e-12 || span > PI - 2.0 * SLACK {
                // Through the origin, or nearly: its side is too close to call, so every ray.
                self.each_ray(&mut test);
            } else {
                self.each_ray_within(lo, span, &mut test);
            }
        }
        Some(nearest)
    }
}

/// `y.atan2(x)` to within 1e-5 rad, inline: a fan computes two bearings per segment, and the
/// scan runs between schema turns that leave libm's code out of the caches (a minimax
/// polynomial for atan on [-1, 1], then the octant).
fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    if ax == 0.0 && ay == 0.0 {
        return 0.0;
    }
    let z = ax.min(ay) / ax.max(ay);
    let z2 = z * z;
    let mut a = z
        * (0.999_977_26
            + z2 * (-0.332_623_47
                + z2 * (0.193_543_46
                    + z2 * (-0.116_432_87 + z2 * (0.052_653_32 - z2 * 0.011_721_20)))));
    if ay > ax {
        a = std::f64::consts::FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = PI - a;
    }
    if y < 0.0 { -a } else { a }
}

#[cfg(test)]
mod tests {
    #[test]
    fn atan2_is_within_its_bound_all_round() {
        let mut worst: f64 = 0.0;
        for i in 0..100_000 {
            let t = i as f64 / 100_000.0 * std::f64::consts::TAU;
            for r in [1e-3, 1.0, 1e3] {
                let (y, x) = (r * t.sin(), r * t.cos());
                let d = (super::atan2(y, x) - y.atan2(x)).abs();
                worst = worst.max(d.min(std::f64::consts::TAU - d));
            }
        }
        assert!(worst < 1e-5, "{worst}");
        assert!(worst * 10.0 < super::SLACK);
    }
}
