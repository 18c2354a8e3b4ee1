//! The guard against exhaustive versions of what it does with less work, and its rules.

use super::*;

#[test]
fn the_arc_ahead_is_free_up_to_the_first_echo_that_enters_the_body() {
    // A wall 1 m ahead: the body's front (0.25 m) meets it after 0.75 m of travel.
    let wall: Vec<Point> = (-5..=5).map(|i| [1.0, f64::from(i) * 0.05]).collect();
    let free = free_arc(&wall, 0.5, 0.0, &BODY, 2.0);
    assert!((free - 0.7).abs() < 1e-9, "{free}");
    assert_eq!(free_arc(&wall, 0.0, 0.0, &BODY, 2.0), f64::INFINITY);
    assert_eq!(free_arc(&[], 0.5, 0.0, &BODY, 2.0), f64::INFINITY);
    // Beyond the horizon: nothing met.
    assert_eq!(free_arc(&[[3.0, 0.0]], 0.5, 0.0, &BODY, 2.0), f64::INFINITY);
}

#[test]
fn the_echoes_each_step_tests_give_what_testing_every_echo_does() {
    // Free arc tests, at each step, only the echoes near the arc's path and, of those,
    // the ring around the pose: both must leave out only echoes that cannot be met.
    let mut uniform = crate::uniform(12345);
    for cloud in 0..800 {
        let (v, w) = match cloud % 4 {
            0 => (uniform(0.05, 0.6), uniform(-1.5, 1.5)),
            1 => (uniform(0.05, 0.6), uniform(-1e-6, 1e-6)), // about straight
            2 => (uniform(0.05, 0.2), uniform(-3.0, 3.0)),   // tight
            _ => (
                uniform(0.002, 0.02),
                uniform(1.0, 3.0) * uniform(-1.0, 1.0).signum(),
            ),
        };
        let k = w / v;
        let corners = cloud % 4 == 3;
        let n = if corners {
            uniform(1.0, 4.0)
        } else {
            uniform(1.0, 80.0)
        } as usize;
        let points: Vec<Point> = (0..n)
            .map(|i| {
                if corners {
                    // Just inside a corner of the body at one of its poses on an arc turning
                    // almost on the spot: as far from the path as an echo that is met can be.
                    let ((x, y, phi), _) = arc_pose(k, 0.05 * uniform(1.0, 41.0).floor());
                    let (lx, ly) = (
                        BODY.half_length * (1.0 - 1e-7) * uniform(-1.0, 1.0).signum(),
                        BODY.half_width * (1.0 - 1e-7) * uniform(-1.0, 1.0).signum(),
                    );
                    let (sin, cos) = phi.sin_cos();
                    [x + cos * lx - sin * ly, y + sin * lx + cos * ly]
                } else if i % 2 == 0 {
                    [uniform(-1.0, 2.5), uniform(-1.5, 1.5)]
                } else {
                    // Around the edge of the band the body sweeps.
                    let ((x, y, _), _) = arc_pose(k, uniform(0.0, 2.2));
                    let (a, r) = (uniform(-3.2, 3.2), uniform(0.3, 0.34));
                    [x + r * a.cos(), y + r * a.sin()]
                }
            })
            .collect();
        let every = (0..40)
            .map(|i| 0.05 + f64::from(i) * 0.05)
            .find(|&s| met(&points, [arc_pose(w / v, s).0], &BODY))
            .map_or(f64::INFINITY, |s| s - 0.05);
        assert_eq!(
            free_arc(&points, v, w, &BODY, 2.0),
            every,
            "v {v} w {w} {points:?}"
        );
    }
}

#[test]
fn speed_is_capped_to_stop_short_of_an_echo() {
    let wall: Vec<Point> = (-5..=5).map(|i| [0.6, f64::from(i) * 0.05]).collect();
    let creep = Creep {
        prefer: -1.0,
        keep: false,
    };
    let (v, w) = guarded(0.5, 0.0, &wall, &[], &BODY, creep);
    // Free 0.3 m: sqrt(2 * 0.4 * 0.25).
    assert!((v - (2.0 * DECEL * 0.25_f64).sqrt()).abs() < 1e-9, "{v}");
    assert_eq!(w, 0.0);
    // Nothing around: as asked.
    assert_eq!(guarded(0.5, 0.3, &[], &[], &BODY, creep), (0.5, 0.3));
}

#[test]
fn a_turn_that_swings_a_corner_into_an_echo_creeps_first() {
    // An echo just beside the front of the left side: turning left swings the corner into it.
    let echo = [[0.2, 0.24]];
    let creep = Creep {
        prefer: -1.0,
        keep: false,
    };
    let (v, w) = guarded(0.0, 0.8, &echo, &[], &BODY, creep);
    assert_eq!((v, w), (-CREEP, 0.0));
    // The guard remembers the way it crept.
    let mut g = Guard::default();
    assert_eq!(g.command(0.0, 0.8, &echo, &[]), (-CREEP, 0.0));
    assert!(g.creeping && g.prefer == -1.0);
}

#[test]
fn an_echo_deep_in_the_body_is_eased_off() {
    // 5 cm inside the front face: backing off takes it out.
    let (v, w) = guarded(
        0.3,
        0.0,
        &[[0.2, 0.0]],
        &[],
        &BODY,
        Creep {
            prefer: 1.0,
            keep: false,
        },
    );
    assert_eq!((v, w), (-CREEP, 0.0));
}

#[test]
fn echoes_by_the_body_are_held_until_it_leaves_them() {
    let mut g = Guard::default();
    let beside = [[0.0, 0.3]];
    assert_eq!(g.hold(&beside, [0.0, 0.0, 0.0]), beside.to_vec());
    assert_eq!(g.held(), 1);
    // Not heard again, the robot 1 cm on: still there, where it was.
    let out = g.hold(&[], [0.01, 0.0, 0.0]);
    assert_eq!(out.len(), 1);
    assert!((out[0][0] + 0.01).abs() < 1e-12 && (out[0][1] - 0.3).abs() < 1e-12);
    // Heard again: one echo a centimetre.
    g.hold(&[[-0.01, 0.3]], [0.01, 0.0, 0.0]);
    assert_eq!(g.held(), 1);
    // Driven away 1 m: let go.
    assert!(g.hold(&[], [1.0, 0.0, 0.0]).is_empty());
    assert_eq!(g.held(), 0);
}

#[test]
fn the_window_of_pairs_continues_what_every_pair_does() {
    // Every ordered pair, as the Python reference takes them, against the window.
    let every = |points: &[Point], reach: f64| {
        let ahead: Vec<&Point> = points.iter().filter(|p| p[0] > -BODY.half_length).collect();
        let mut out = Vec::new();
        for pi in &ahead {
            for pj in &ahead {
                let (dx, dy) = (pj[0] - pi[0], pj[1] - pi[1]);
                let r = dx.hypot(dy);
                let p = [pj[0] + dx / r * reach, pj[1] + dy / r * reach];
                if r > 0.04 && r < 0.3 && p[1].abs() < pj[1].abs() - 0.5 * reach && p[0] > 0.0 {
                    out.push(p);
                }
            }
        }
        out
    };
    let sorted = |mut v: Vec<Point>| {
        v.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        v
    };
    let mut uniform = crate::uniform(777);
    let mut continued_any = 0;
    for cloud in 0..600 {
        let n = uniform(2.0, 60.0) as usize;
        let mut points: Vec<Point> = (0..n)
            .map(|_| [uniform(-0.5, 1.5), uniform(-1.0, 1.0)])
            .collect();
        if cloud % 2 == 1 {
            // Pairs whose line heads towards the way at about 30 degrees, the edge of what
            // comes in: within a degree, within a microradian, and (sin a = 1/2 + 10 d) beyond
            // a `pj` d over reach / 2 from the way, the corner of what comes in.
            for k in 0..12 {
                let d = 10f64.powf(uniform(-7.0, -4.0));
                let off = [uniform(0.06, 0.6), uniform(0.06, 0.6), 0.5 * REACH + d][k % 3];
                let pj = [uniform(0.0, 1.5), off * uniform(-1.0, 1.0).signum()];
                let a = [
                    (30.0 + uniform(-1.0, 1.0)).to_radians(),
                    30f64.to_radians() + uniform(-1e-6, 1e-6),
                    (0.5 + 10.0 * d).asin(),
                ][k % 3];
                let (r, side) = (uniform(0.05, 0.29), pj[1].signum());
                points.push(pj);
                points.push([pj[0] - r * a.cos(), pj[1] + side * r * a.sin()]);
            }
        }
        let got = continued(&points, REACH, 0.3);
        continued_any += usize::from(!got.is_empty());
        assert_eq!(sorted(got), sorted(every(&points, REACH)), "{points:?}");
        // A reach backwards has nothing left out.
        let back = continued(&points, -REACH, 0.3);
        assert_eq!(sorted(back), sorted(every(&points, -REACH)), "{points:?}");
    }
    assert!(continued_any > 300, "the clouds have faces to continue");
}

#[test]
fn faces_are_continued_only_where_they_come_in_towards_the_way() {
    // A face slanting in from the left towards the path ahead.
    let slant = [[1.0, 0.5], [1.1, 0.4]];
    let out = continued(&slant, REACH, 0.3);
    assert_eq!(out.len(), 1);
    assert!(out[0][1] < 0.4 - 0.05);
    // A wall alongside does not come in.
    assert!(continued(&[[0.5, 0.5], [0.7, 0.5]], REACH, 0.3).is_empty());
}
