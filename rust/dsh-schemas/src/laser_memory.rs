//! What the laser saw near the robot, remembered when it is out of view: a laser sweeps only
//! the half in front (180 degrees), and a robot that creeps back or turns on the spot to get
//! round something moves its rear and its sides into what it saw a moment ago and sees no
//! more (a laser-only robot backed into a wall it had driven past: AMROffice.map, seed 424242,
//! one box, run 53). The points of each scan within `REACH` of the robot are kept in the
//! odometry frame, one per `CELL`, and given back in the robot's current frame; a point is
//! forgotten by motion, not by time: once the robot has moved `memory` m since it was seen (a
//! turn counts as far as the body's corners swing), or once a beam passes through where it lay.
//! Farther points come from the latest scan only: the robot cannot meet them before it sees
//! them again.

use dsh_sim::Pose;

use crate::commands::wrap;
use crate::frames::Frame;
use crate::guard::Point;
use crate::odometer::Odometer;

/// How near the robot's centre (m) the points are remembered: what the body may meet in a
/// creep or a turn before the laser sees it again.
pub const REACH: f64 = 1.0;
/// One point is kept per square of this side (m), the spacing of the scan's points.
const CELL: f64 = 0.05;
/// A beam sees through a remembered point that lies at least this much (m) short of what it met.
const SEE_THROUGH_MARGIN: f64 = 0.1;

/// One laser scan as the memory reads it: the ranges and where they were taken from.
#[derive(Clone, Copy, Debug)]
pub struct Beams<'a> {
    pub ranges: &'a [f64],
    /// The laser's mount in the robot frame.
    pub mount: Pose,
    /// The first beam's bearing (rad, laser frame) and the step between beams.
    pub start: f64,
    pub step: f64,
}

impl Beams<'_> {
    /// Whether the beam nearest to `p` (robot frame) passes through it: it met something
    /// farther (or nothing).
    fn see_through(&self, [px, py]: Point) -> bool {
        let (dx, dy) = (px - self.mount.x, py - self.mount.y);
        let bearing = wrap(dy.atan2(dx) - self.mount.theta);
        let k = ((bearing - self.start) / self.step).round_ties_even();
        if !(k >= 0.0 && (k as usize) < self.ranges.len()) {
            return false; // out of view
        }
        let r = self.ranges[k as usize];
        let r = if r.is_finite() { r } else { f64::INFINITY };
        dx.hypot(dy) < r - SEE_THROUGH_MARGIN
    }
}

/// Laser points near the robot (odometry frame) with how far it had moved when each was seen.
#[derive(Debug, Default)]
pub struct LaserMemory {
    points: Vec<([f64; 2], f64)>,
    odometer: Odometer,
}

impl LaserMemory {
    /// Takes one scan, `seen` its echo points (robot frame at `pose`, odometry) and `beams` the
    /// scan they came from: the remembered points near the robot (the scan's among them), then
    /// the scan's points beyond `REACH`, in the robot frame. `memory` is how far (m) the robot
    /// moves before it forgets a point; 0 remembers nothing.
    pub fn update(
        &mut self,
        pose: [f64; 3],
        seen: &[Point],
        beams: &Beams<'_>,
        memory: f64,
    ) -> Vec<Point> {
        let moved = self.odometer.advance(pose);
        let frame = Frame::new(pose);
        self.points
            .retain(|&(at, when)| moved - when <= memory && !beams.see_through(frame.to_robot(at)));
        let near = |p: &Point| p[0].hypot(p[1]) <= REACH;
        if memory > 0.0 {
            let cell = |p: [f64; 2]| {
                let k = |v: f64| (v / CELL).round_ties_even() as i64; // as Python's round
                (k(p[0]), k(p[1]))
            };
            for &[px, py] in seen.iter().filter(|p| near(p)) {
                let at = frame.from_robot([px, py]);
                self.points.retain(|&(q, _)| cell(q) != cell(at));
                self.points.push((at, moved));
            }
        }
        let mut out: Vec<Point> = self
            .points
            .iter()
            .map(|&(at, _)| frame.to_robot(at))
            .collect();
        let rest = seen.iter().filter(|p| memory <= 0.0 || !near(p));
        out.extend(rest.copied());
        out
    }

    /// How many points it remembers.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 181 beams over 180 degrees from the centre, every range `r`.
    fn scan(r: f64) -> Vec<f64> {
        vec![r; 181]
    }

    fn beams(ranges: &[f64]) -> Beams<'_> {
        Beams {
            ranges,
            mount: Pose::new(0.0, 0.0, 0.0),
            start: -std::f64::consts::FRAC_PI_2,
            step: std::f64::consts::PI / 180.0,
        }
    }

    #[test]
    fn a_point_beside_the_robot_is_kept_out_of_view_until_the_robot_moves_on() {
        let mut m = LaserMemory::default();
        let ranges = scan(f64::INFINITY);
        // Something 0.5 m to the left, seen once.
        let out = m.update([0.0; 3], &[[0.0, 0.5]], &beams(&ranges), 1.0);
        assert_eq!(out, vec![[0.0, 0.5]]);
        // Turned right by 90 degrees: it is behind the robot now, out of the laser's view.
        let right = [0.0, 0.0, -std::f64::consts::FRAC_PI_2];
        for _ in 0..50 {
            let out = m.update(right, &[], &beams(&ranges), 1.0);
            assert_eq!(
                out.len(),
                1,
                "out of view, it is kept while the robot stands"
            );
            assert!((out[0][0] + 0.5).abs() < 1e-9 && out[0][1].abs() < 1e-9);
        }
        // Driven 1 m on: forgotten.
        assert!(
            m.update([0.0, -1.0, right[2]], &[], &beams(&ranges), 1.0)
                .is_empty()
        );
    }

    #[test]
    fn a_point_a_beam_now_passes_through_is_forgotten_and_far_ones_are_not_kept() {
        let mut m = LaserMemory::default();
        let near = scan(0.8);
        m.update([0.0; 3], &[[0.8, 0.0]], &beams(&near), 1.0);
        assert_eq!(m.len(), 1);
        // The beam ahead now meets a wall at 3 m: what was at 0.8 m has gone.
        let far = scan(3.0);
        let out = m.update([0.0; 3], &[[3.0, 0.0]], &beams(&far), 1.0);
        assert_eq!(out, vec![[3.0, 0.0]]);
        assert!(m.is_empty(), "3 m is beyond the reach: given, not kept");
    }

    #[test]
    fn one_point_is_kept_per_cell() {
        let mut m = LaserMemory::default();
        let ranges = scan(0.5);
        for k in 0..100 {
            let d = 0.001 * f64::from(k % 7);
            m.update(
                [0.0; 3],
                &[[0.5 + d, 0.0], [0.5, 0.2]],
                &beams(&ranges),
                1.0,
            );
        }
        assert!(m.len() <= 3, "{}", m.len());
    }
}
