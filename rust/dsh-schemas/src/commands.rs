//! The commands of the paper's motor schemas, pure functions of what they read: advance's
//! towards a heading, followwall's along the nearest obstacle. `dsh.behaviors.motion` has the
//! Python reference of each, operation for operation.

use crate::guard::{BODY, Point};

/// followwall goes through no gap narrower than this (m, the ranges of the nearest echoes on
/// each side, beside or ahead): twice the planner's clearance.
pub const NARROW: f64 = 0.6;

/// An angle in (-pi, pi], as Python's `atan2(sin(a), cos(a))`.
pub fn wrap(angle: f64) -> f64 {
    angle.sin().atan2(angle.cos())
}

/// `x` within [-limit, limit].
pub fn clamp(x: f64, limit: f64) -> f64 {
    (-limit).max(limit.min(x))
}

/// (v, w) towards `heading` from `theta`: faster when the way is clear (`free` m ahead; top
/// `speed` at `clear` m or more), turning on the spot when facing away.
pub fn advance_command(theta: f64, heading: f64, free: f64, speed: f64, clear: f64) -> (f64, f64) {
    let error = wrap(heading - theta);
    let facing = 0.0_f64.max(error.cos());
    let v = speed * 1.0_f64.min(0.0_f64.max(free / clear)) * (facing * facing);
    (v, clamp(1.5 * error, 1.2))
}

/// followwall turns away from an inside corner when the speed its rule gives falls under the
/// first (m/s), and goes on turning until that speed comes over the second: the band keeps
/// a creep of the guard's from ending the turn (`dsh.behaviors.motion` says why).
pub const CORNER_SPEEDS: (f64, f64) = (0.05, 0.1);

/// (v, w) along the closest obstacle among the echo `points` (robot frame) on the left (or
/// right) side, keeping it `keep` m away there: less in a gap narrower than twice `keep`,
/// whose middle it takes. The guard keeps the body off everything. `cornering`: it was turning
/// away from an inside corner last time (`CORNER_SPEEDS`); the third value says whether it
/// turns so now.
pub fn followwall_command(
    points: &[Point],
    left: bool,
    keep: f64,
    speed: f64,
    cornering: bool,
) -> (f64, f64, bool) {
    let sign = if left { 1.0 } else { -1.0 };
    // Each echo's range once (it is compared again and again below).
    let ranged: Vec<(Point, f64)> = (points.iter()).map(|&p| (p, p[0].hypot(p[1]))).collect();
    // The first of the nearest, as numpy's argmin.
    let closest_of = |ps: &mut dyn Iterator<Item = &(Point, f64)>| {
        ps.fold(None, |best: Option<(Point, f64)>, &(p, r)| match best {
            Some(b) if b.1 <= r => Some(b),
            _ => Some((p, r)),
        })
    };
    let beside = |p: Option<(Point, f64)>| p.is_some_and(|(p, _)| p[0].abs() <= BODY.half_length);
    let mut keep = keep;
    // The nearest echo within 0.5 rad of the heading, either side: the bearing (an atan2) is
    // taken only of an echo nearer than the nearest so far.
    let front = (ranged.iter()).fold(9.0, |front: f64, &(p, r)| {
        if r < front && p[1].atan2(p[0]).abs() < 0.5 {
            r
        } else {
            front
        }
    });
    let mut followed = ranged.clone();
    if !points.is_empty() {
        // Follow the chosen side, and in a gap narrower than twice `keep` take its middle;
        // only where the other side comes within 0.4 m in a gap too narrow to go through does
        // it steer by the nearest echo of either side (dsh.behaviors.motion says why).
        let own = |p: &&(Point, f64)| p.0[1] * sign > -0.05;
        let other = |p: &&(Point, f64)| !own(p) && p.0[0] > -0.1;
        let (closest_own, closest_other) = (
            closest_of(&mut ranged.iter().filter(own)),
            closest_of(&mut ranged.iter().filter(other)),
        );
        let near = |p: Option<(Point, f64)>| p.map_or(9.0, |(_, r)| r.min(9.0));
        let (near_own, near_other) = (near(closest_own), near(closest_other));
        // Already inside a gap that narrow (the nearest echo of each side beside the body),
        // it goes on along its side.
        let inside = beside(closest_own) && beside(closest_other);
        if closest_own.is_some() && (near_other > 0.4 || near_own + near_other > NARROW || inside) {
            keep = keep.min((near_own + near_other) / 2.0);
            followed.retain(|p| own(&p));
        }
    }
    let Some((closest, closest_range)) = closest_of(&mut followed.iter()) else {
        // Nothing around: curve gently towards the side the wall was on to find it.
        return (speed, if left { 0.3 } else { -0.3 }, false);
    };
    let bearing = closest[1].atan2(closest[0]);
    let gap = closest_range - keep;
    // The wall runs perpendicular to the bearing of its closest point: steer along it, and
    // towards or away from it to hold the distance.
    let quarter = std::f64::consts::FRAC_PI_2;
    let along = if left {
        wrap(bearing - quarter)
    } else {
        wrap(bearing + quarter)
    };
    let correction = clamp(0.8 * gap, 0.6) * sign;
    let mut w = clamp(1.5 * wrap(along + correction), 1.0);
    let mut v = speed * 1.0_f64.min(0.0_f64.max((front - 0.3) / 0.5)) * 0.0_f64.max(along.cos());
    let blocked = front < 0.5 && v < CORNER_SPEEDS.0;
    let turning = blocked || (cornering && front < 0.5 && v < CORNER_SPEEDS.1);
    if turning {
        // Blocked ahead (an inside corner): turn away from the followed side, always, until
        // the rule's speed comes over the band's top (dsh.behaviors.motion says why).
        w = -sign * w.abs().max(0.5);
        if !blocked {
            v = 0.0;
        }
    }
    (v, w, turning)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advance_turns_on_the_spot_when_facing_away_and_speeds_up_when_clear() {
        let (v, w) = advance_command(0.0, std::f64::consts::PI, 5.0, 0.5, 1.5);
        assert!(v.abs() < 1e-12 && w == 1.2);
        assert_eq!(advance_command(0.0, 0.0, 5.0, 0.5, 1.5), (0.5, 0.0));
        assert_eq!(advance_command(0.0, 0.0, 0.75, 0.5, 1.5), (0.25, 0.0));
        assert_eq!(advance_command(0.0, 0.0, f64::INFINITY, 0.5, 1.5).0, 0.5);
    }

    #[test]
    fn followwall_goes_along_a_wall_on_its_left() {
        // A wall 0.5 m to the left, parallel: straight on.
        let wall: Vec<Point> = (-3..=3).map(|i| [f64::from(i) * 0.2, 0.5]).collect();
        let (v, w, cornering) = followwall_command(&wall, true, 0.5, 0.3, false);
        assert!(v > 0.25 && w.abs() < 1e-9 && !cornering, "{v} {w}");
        // Closer than it keeps: it steers away (right, negative).
        let near: Vec<Point> = wall.iter().map(|p| [p[0], 0.3]).collect();
        assert!(followwall_command(&near, true, 0.5, 0.3, false).1 < 0.0);
        // Nothing around: it curves towards the side to find it.
        assert_eq!(
            followwall_command(&[], false, 0.5, 0.3, false),
            (0.3, -0.3, false)
        );
        // Blocked ahead: it turns away from the followed side.
        let corner = [[0.4, 0.0], [0.3, 0.4]];
        let (v, w, cornering) = followwall_command(&corner, true, 0.5, 0.3, false);
        assert!(v < 0.05 && w <= -0.5 && cornering, "{v} {w}");
    }

    #[test]
    fn followwall_turning_out_of_a_corner_goes_on_until_the_way_opens() {
        // A wall 0.5 m to the left and an echo 0.4 m ahead: not blocked enough to begin a
        // turn (the rule's speed 0.06 m/s)...
        let wall = (-3..=3).map(|i| [f64::from(i) * 0.2, 0.5]);
        let corner: Vec<Point> = wall.clone().chain([[0.4, -0.1]]).collect();
        let (v, _, cornering) = followwall_command(&corner, true, 0.5, 0.3, false);
        assert!(
            v >= CORNER_SPEEDS.0 && v < CORNER_SPEEDS.1 && !cornering,
            "{v}"
        );
        // ...but one begun goes on (a creep back of the guard's had ended it, rocking).
        let (v, w, cornering) = followwall_command(&corner, true, 0.5, 0.3, true);
        assert!(v == 0.0 && w <= -0.5 && cornering, "{v} {w}");
        // Open enough for the band's top speed: it drives on.
        let open: Vec<Point> = wall.chain([[0.49, -0.1]]).collect();
        let (v, _, cornering) = followwall_command(&open, true, 0.5, 0.3, true);
        assert!(v > CORNER_SPEEDS.1 && !cornering, "{v}");
    }

    #[test]
    fn followwall_goes_on_through_a_narrow_gap_it_is_already_inside() {
        // 0.59 m between the two sides, the other 4 mm nearer (tests/test_behaviors.py).
        let xs = (0..6).map(|i| -0.25 + 0.1 * f64::from(i));
        let gap: Vec<Point> = (xs.clone().map(|x| [x, 0.297]))
            .chain(xs.map(|x| [x, -0.293]))
            .collect();
        let (v, w, _) = followwall_command(&gap, true, 0.5, 0.3, false);
        assert!(v > 0.1 && w.abs() < 0.3, "{v} {w}");
        // Not yet inside: not straight in.
        let ahead: Vec<Point> = gap.iter().map(|p| [p[0] + 0.6, p[1]]).collect();
        assert!(followwall_command(&ahead, true, 0.5, 0.3, false).1.abs() >= 0.5);
    }
}
