//! A fan of rays from one point (a laser scan) cast target by target: each wall segment, and
//! each other robot's bounding circle, is tested only against the rays whose bearing lies
//! within the angle it subtends. On a map of up to a few hundred segments this is cheaper than
//! walking the grids once per ray (181 walks through mostly empty cells, twice: the walls' grid
//! and the robots'), and it gives the same distances: each hit is the same exact test on the
//! same ray, and the nearest wins. Larger maps keep the grid, whose cost does not grow with
//! the map.

use std::f64::consts::{PI, TAU};

use crate::geometry::Vec2;
use crate::scene::Scene;

/// Most segments for which the fan is cheaper than the grid: the fan's cost grows with the
/// segments in front of the laser, the grid's with the cells a ray crosses. Measured with
/// `dsh bench sim MAP` (laser scans, fan against ray by ray): x2.9 on the built-in office's 44
/// segments, x1.8 on office.map's 101, x1.4 on AMROffice.map's 263, x0.9 on columbia.map's 470.
const MOST_SEGMENTS: usize = 350;

/// Rays within this many steps beyond a target's bearings are tested too, so that rounding in
/// the bearings never drops a ray the target is hit by (the exact test decides).
const SLACK_RAYS: f64 = 1.0;

/// The rays `dirs[k]` from `origin`, at bearings `first + k * step`, out to `max_t`.
pub(crate) struct Fan<'a> {
    pub(crate) origin: Vec2,
    pub(crate) dirs: &'a [Vec2],
    first: f64,
    step: f64,
    pub(crate) max_t: f64,
}

impl<'a> Fan<'a> {
    /// None for fans the bearings cannot sort: fewer than two rays, or wider than half a turn.
    pub(crate) fn new(
        origin: Vec2,
        dirs: &'a [Vec2],
        first: f64,
        step: f64,
        max_t: f64,
    ) -> Option<Fan<'a>> {
        let width = step * dirs.len().saturating_sub(1) as f64;
        (dirs.len() >= 2 && step > 0.0 && width <= PI + 1e-9).then_some(Fan {
            origin,
            dirs,
            first,
            step,
            max_t,
        })
    }

    /// The bearing of `p` from the origin, counted from the first ray, in `[0, 2 pi]`.
    fn bearing(&self, p: Vec2) -> f64 {
        let d = p - self.origin;
        (d.y.atan2(d.x) - self.first).rem_euclid(TAU)
    }

    /// Calls `f` with every ray whose bearing may lie from `lo` over `span` (both relative to
    /// the first ray, `span` at most half a turn), a ray more on either side.
    fn each_ray_within(&self, lo: f64, span: f64, f: &mut impl FnMut(usize)) {
        let n = self.dirs.len();
        let mut rays = |k0: f64, k1: f64| {
            let k0 = (k0 - SLACK_RAYS).ceil().max(0.0) as usize;
            let k1 = ((k1 + SLACK_RAYS).floor().max(-1.0) + 1.0) as usize;
            (k0..k1.min(n)).for_each(&mut *f);
        };
        rays(lo / self.step, (lo + span) / self.step);
        // A span that passes the first ray's bearing (a full turn) goes on from 0.
        if lo + span > TAU - self.step * SLACK_RAYS {
            rays((lo - TAU) / self.step, (lo + span - TAU) / self.step);
        }
    }

    fn each_ray(&self, f: &mut impl FnMut(usize)) {
        (0..self.dirs.len()).for_each(f);
    }

    /// Calls `f` with every ray that may meet the circle at `centre` of radius `r`.
    pub(crate) fn each_ray_near_circle(&self, centre: Vec2, r: f64, mut f: impl FnMut(usize)) {
        let d = (centre - self.origin).length();
        if d <= r * (1.0 + 1e-9) {
            return self.each_ray(&mut f);
        }
        let half = (r / d).asin();
        let lo = (self.bearing(centre) - half).rem_euclid(TAU);
        self.each_ray_within(lo, 2.0 * half, &mut f);
    }

    /// The distance to the nearest wall along each ray, `INFINITY` where none is within
    /// `max_t`; None when the grid is the cheaper way for this scene (cast ray by ray).
    pub(crate) fn walls(&self, scene: &Scene) -> Option<Vec<f64>> {
        if scene.segments.len() > MOST_SEGMENTS {
            return None;
        }
        let n = self.dirs.len();
        let mut nearest = vec![f64::INFINITY; n];
        // The fan's middle bearing: every ray points within a quarter turn of it.
        let middle = Vec2::from_angle(self.first + self.step * (n - 1) as f64 / 2.0);
        for s in &scene.segments {
            let (a, b) = (s.a - self.origin, s.b - self.origin);
            // Wholly behind the fan: no ray can reach it.
            if a.dot(middle) < -1e-9 && b.dot(middle) < -1e-9 {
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
            if a.cross(b).abs() < 1e-12 || span > PI - 1e-9 {
                // Through the origin, or nearly: its bearings say nothing, so every ray.
                self.each_ray(&mut test);
            } else {
                self.each_ray_within(lo, span, &mut test);
            }
        }
        Some(nearest)
    }
}
