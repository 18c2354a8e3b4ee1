//! Sonar geometry: echo points in the robot frame, and the free distance along a direction.

use dsh_sim::Pose;

/// Beyond this range a sonar reading means no echo (the Python version's default).
pub const NO_ECHO: f64 = 4.9;

/// The echo point (x, y) in the robot frame of one reading `r` of the disc at `mount`; None
/// without an echo (at or beyond `max_range`, or not finite).
pub fn sonar_point(r: f64, mount: &Pose, max_range: f64) -> Option<[f64; 2]> {
    (r.is_finite() && r < max_range).then(|| {
        [
            mount.x + r * mount.theta.cos(),
            mount.y + r * mount.theta.sin(),
        ]
    })
}

/// The echo point of each reading of a scan, `ranges[i]` from the disc at `mounts[i]` (None
/// without an echo), as the collector and its echo memory take them.
pub fn sonar_scan(ranges: &[f64], mounts: &[Pose]) -> Vec<Option<[f64; 2]>> {
    (ranges.iter().zip(mounts))
        .map(|(&r, m)| sonar_point(r, m, NO_ECHO))
        .collect()
}

/// How far apart (m) the laser's echo points are kept, at least: a laser's beams are dense
/// (1 degree: 1.7 cm at 1 m) and the guard tests every point against every pose it drives.
pub const LASER_SPACING: f64 = 0.05;

/// The echo points (robot frame) of a laser scan from `mount`: `ranges` from `start` (rad, in
/// the laser's frame) every `step`; those at or beyond `max_range`, or not finite, have none,
/// and a point within `LASER_SPACING` of the last one kept is left out.
pub fn laser_points(
    ranges: &[f64],
    mount: &Pose,
    start: f64,
    step: f64,
    max_range: f64,
) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::new();
    for (i, &r) in ranges.iter().enumerate() {
        if !(r.is_finite() && r < max_range) {
            continue;
        }
        let a = mount.theta + start + step * i as f64;
        let p = [mount.x + r * a.cos(), mount.y + r * a.sin()];
        if out
            .last()
            .is_some_and(|q| (p[0] - q[0]).hypot(p[1] - q[1]) < LASER_SPACING)
        {
            continue;
        }
        out.push(p);
    }
    out
}

/// Free distance (m) from the robot's body along `direction` (robot frame, rad) within a
/// corridor of `half_width`: how far the robot could drive that way; infinite when clear.
pub fn distance_in_direction(
    points: &[[f64; 2]],
    direction: f64,
    half_width: f64,
    body_radius: f64,
) -> f64 {
    let (s, c) = direction.sin_cos();
    let nearest = points
        .iter()
        .filter_map(|&[x, y]| {
            let forward = x * c + y * s;
            let lateral = -x * s + y * c;
            (forward > 0.0 && lateral.abs() < half_width).then_some(forward)
        })
        .fold(f64::INFINITY, f64::min);
    if nearest.is_infinite() {
        nearest
    } else {
        (nearest - body_radius).max(0.0)
    }
}

/// How far round from a direction an echo counts as being on its left or right (rad).
pub const SIDE_SPREAD: f64 = 1.6;
/// The clearance of a side with no echo on it (m).
pub const NO_ECHO_CLEARANCE: f64 = 5.0;

/// (left, right): the range (m, from the robot's centre) of the nearest echo on each side of
/// `direction`, within `SIDE_SPREAD` of it; `NO_ECHO_CLEARANCE` for a side with none. A detour
/// goes round by the freer side.
pub fn side_clearances(points: &[[f64; 2]], direction: f64) -> (f64, f64) {
    let (mut left, mut right) = (NO_ECHO_CLEARANCE, NO_ECHO_CLEARANCE);
    let turned = direction.sin_cos();
    // An echo no nearer than a side's nearest changes neither, and its range (a hypot) is left
    // untaken; the squared tests have a margin far above their rounding.
    let nearer = |r2: f64, than: f64| r2 <= (than * (1.0 + 1e-9)).powi(2);
    for &[x, y] in points {
        let r2 = x * x + y * y;
        if !nearer(r2, left.max(right)) {
            continue;
        }
        match side_of(x, y, r2, direction, turned) {
            Some(Side::Left) if nearer(r2, left) => left = left.min(x.hypot(y)),
            Some(Side::Right) if nearer(r2, right) => right = right.min(x.hypot(y)),
            _ => {}
        }
    }
    (left, right)
}

enum Side {
    Left,
    Right,
}

/// Which side of `direction` (whose sine and cosine are `turned`) the echo (`x`, `y`), its
/// range squared `r2`, is on, within `SIDE_SPREAD` of it: its bearing wrapped to (-pi, pi]
/// over (0, SIDE_SPREAD) is left, over (-SIDE_SPREAD, 0] right. The bearing (two atan2s) is taken only of an echo within a
/// nanoradian of an edge: the rest are told apart by the echo turned into the direction's frame.
/// Not so an echo too near for its squares (under 1e-150 m), nor for a direction beyond a
/// million radians, where the bearing's own rounding (of `atan2 - direction`) nears the margin.
fn side_of(x: f64, y: f64, r2: f64, direction: f64, (s, c): (f64, f64)) -> Option<Side> {
    let (ahead, leftwards) = (x * c + y * s, -x * s + y * c);
    let r = r2.sqrt();
    let (margin, edge) = (1e-9 * r, SIDE_SPREAD.cos() * r);
    let quick = r > 1e-150 && direction.abs() <= 1e6;
    if quick && ahead > edge + margin {
        if leftwards > margin {
            return Some(Side::Left);
        }
        if leftwards < -margin {
            return Some(Side::Right);
        }
    } else if quick && ahead < edge - margin {
        return None;
    }
    let b = y.atan2(x) - direction;
    let bearing = b.sin().atan2(b.cos());
    if bearing > 0.0 && bearing < SIDE_SPREAD {
        Some(Side::Left)
    } else if bearing <= 0.0 && bearing > -SIDE_SPREAD {
        Some(Side::Right)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn echo_points_leave_out_the_readings_without_echo() {
        let mounts = [
            Pose::new(0.1, 0.0, 0.0),
            Pose::new(0.0, 0.1, std::f64::consts::FRAC_PI_2),
            Pose::new(-0.1, 0.0, std::f64::consts::PI),
        ];
        let points: Vec<_> = [1.0, 5.0, f64::NAN]
            .iter()
            .zip(&mounts)
            .map(|(&r, m)| sonar_point(r, m, 4.9))
            .collect();
        assert!(points[1].is_none() && points[2].is_none());
        let [x, y] = points[0].expect("an echo at 1 m");
        assert!((x - 1.1).abs() < 1e-12 && y.abs() < 1e-12);
    }

    #[test]
    fn laser_points_leave_out_no_echo_and_keep_their_spacing() {
        let mount = Pose::new(0.1, 0.0, 0.0);
        // A wall 1 m ahead, seen by 11 beams 1 degree apart, and one beam with nothing.
        let step = 1f64.to_radians();
        let mut ranges: Vec<f64> = (-5..=5)
            .map(|k: i32| 1.0 / (f64::from(k) * step).cos())
            .collect();
        ranges.push(f64::INFINITY);
        let points = laser_points(&ranges, &mount, -5.0 * step, step, 4.9);
        assert!(points.len() < 11 && points.len() >= 3, "{points:?}");
        assert!(points.iter().all(|p| (p[0] - 1.1).abs() < 1e-9));
        assert!(
            points
                .windows(2)
                .all(|w| (w[0][1] - w[1][1]).abs() >= LASER_SPACING)
        );
        assert!(laser_points(&[5.0, f64::NAN], &mount, 0.0, step, 4.9).is_empty());
    }

    #[test]
    fn side_clearances_told_apart_in_the_direction_frame_give_what_bearings_do() {
        let every = |points: &[[f64; 2]], direction: f64| {
            let (mut left, mut right) = (NO_ECHO_CLEARANCE, NO_ECHO_CLEARANCE);
            for &[x, y] in points {
                let b = y.atan2(x) - direction;
                let (bearing, r) = (b.sin().atan2(b.cos()), x.hypot(y));
                if bearing > 0.0 && bearing < SIDE_SPREAD {
                    left = left.min(r);
                } else if bearing <= 0.0 && bearing > -SIDE_SPREAD {
                    right = right.min(r);
                }
            }
            (left, right)
        };
        let mut uniform = crate::uniform(99);
        for cloud in 0..1000 {
            let n = uniform(0.0, 50.0) as usize;
            let direction = match cloud % 5 {
                // Beyond the quick test's reach.
                4 => uniform(-1.0, 1.0).signum() * [1e6, 1e7, 1e8][cloud % 3],
                _ => uniform(-4.0, 4.0),
            };
            let points: Vec<[f64; 2]> = (0..n)
                .map(|i| {
                    if cloud % 2 == 0 || i % 3 == 0 {
                        return [uniform(-6.0, 6.0), uniform(-6.0, 6.0)];
                    }
                    // On an edge (ahead, either spread, abeam), or within rounding of it.
                    let edges = [0.0, SIDE_SPREAD, -SIDE_SPREAD, std::f64::consts::FRAC_PI_2];
                    let a =
                        direction + edges[i % 4] + uniform(-1e-12, 1e-12) * f64::from(i % 2 == 0);
                    // Some too near for their squares.
                    let r = uniform(0.0, 6.0) * if i % 7 == 0 { 1e-170 } else { 1.0 };
                    [r * a.cos(), r * a.sin()]
                })
                .collect();
            assert_eq!(
                side_clearances(&points, direction),
                every(&points, direction)
            );
        }
    }

    #[test]
    fn side_clearances_split_the_echoes_by_the_direction() {
        let points = [[1.0, 1.0], [1.0, -2.0], [-3.0, 0.1]];
        let (left, right) = side_clearances(&points, 0.0);
        assert!((left - 2f64.sqrt()).abs() < 1e-12);
        assert!((right - 5f64.sqrt()).abs() < 1e-12);
        // Facing left (pi/2), the point at 45 degrees is on the right and nothing is left.
        let (left, right) = side_clearances(&points, std::f64::consts::FRAC_PI_2);
        assert_eq!(left, 3.0f64.hypot(0.1).min(NO_ECHO_CLEARANCE));
        assert!((right - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(
            side_clearances(&[], 0.0),
            (NO_ECHO_CLEARANCE, NO_ECHO_CLEARANCE)
        );
    }

    #[test]
    fn free_distance_counts_only_the_corridor_ahead() {
        let points = [[2.0, 0.1], [1.0, 0.5], [-1.0, 0.0], [3.0, -0.2]];
        // Straight ahead: [2.0, 0.1] is the nearest inside the 0.3 m corridor.
        assert!((distance_in_direction(&points, 0.0, 0.3, 0.25) - 1.75).abs() < 1e-12);
        // Towards the left: [1.0, 0.5] lies at about 63 degrees, outside a narrow corridor.
        assert_eq!(
            distance_in_direction(&points, 1.5, 0.1, 0.25),
            f64::INFINITY
        );
        assert_eq!(distance_in_direction(&[], 0.0, 0.3, 0.25), f64::INFINITY);
        // An obstacle inside the body is at distance zero, never negative.
        assert_eq!(distance_in_direction(&[[0.1, 0.0]], 0.0, 0.3, 0.25), 0.0);
    }
}
