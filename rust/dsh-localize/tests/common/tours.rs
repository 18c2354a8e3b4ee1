//! The tours the tests drive, the kidnappings, and the checks of a run.

use dsh_localize::Tracker;
use dsh_sim::{Pose, RobotId, World};

use super::{Outcome, Sample, distance};

/// Home, east along the corridor, once round the pillar anticlockwise (so the turns add up:
/// 5% of them is what makes odometry drift), then the far office: 26 m.
pub const OFFICE_TOUR: &[(f64, f64)] = &[
    (4.00, 6.60),
    (15.00, 6.60),
    (15.00, 5.40),
    (17.00, 5.40),
    (17.00, 6.60),
    (15.20, 6.60),
    (15.00, 5.40),
    (17.00, 5.40),
    (18.30, 6.50),
    (18.30, 7.20),
    (18.00, 10.50),
];

/// RobotHome, Outside, room1: 21.7 m with 466 degrees of turns.
pub const AMROFFICE_TOUR: &[(f64, f64)] = &[
    (-4.38, -0.68),
    (-6.58, 1.42),
    (-6.88, 1.62),
    (-6.98, 1.82),
    (-7.18, 5.12),
    (-6.78, 5.72),
    (-6.08, 6.12),
    (-5.16, 8.73),
    (-6.29, 5.92),
    (-7.18, 5.32),
    (-7.38, 4.42),
    (-7.78, 3.52),
    (-8.97, 2.27),
];

pub fn no_event(_: &mut World, _: &mut usize, _: &Tracker) {}

pub fn check(name: &str, o: &Outcome) {
    eprintln!(
        "{name}: worst {:.3} m {:.3} rad, last {:.3} m {:.3} rad, raw odometry {:.2} m off, \
         {:.1} m driven in {:.0} s, particles {:?} (last, fewest, most), confidence {:.2}, \
         lowest w_fast / w_slow {:.2}",
        o.worst.0,
        o.worst.1,
        o.last.0,
        o.last.1,
        o.odometry,
        o.driven,
        o.seconds,
        o.particles,
        o.confidence,
        o.trace.iter().skip(10).map(|s| s.ratio).fold(1.0, f64::min)
    );
    assert!(o.driven > 18.0, "{name}: drove only {:.1} m", o.driven);
    assert!(
        o.odometry > 1.0,
        "{name}: raw odometry only {:.2} m off: the drift is too weak",
        o.odometry
    );
    assert!(
        o.worst.0 < 0.3 && o.worst.1 < 0.1,
        "{name}: the estimate strayed {:?}",
        o.worst
    );
}

/// Teleports the robot once, when `when(pose)` first holds, to `to`, and carries on from
/// waypoint `next`; records the time.
pub fn kidnap(
    id: RobotId,
    when: impl Fn(&Pose) -> bool + 'static,
    to: Pose,
    next: usize,
    at: &mut Option<f64>,
) -> impl FnMut(&mut World, &mut usize, &Tracker) + '_ {
    move |world, n, _| {
        let pose = world.robot(id).unwrap().pose();
        if at.is_none() && when(&pose) {
            assert!(distance(&pose, &to) > 4.9, "a kidnapping of 5 m");
            world.teleport(id, to).unwrap();
            *n = next;
            *at = Some(world.time());
        }
    }
}

/// After a kidnapping at `at`: how long until the estimate is within 0.3 m and 0.1 rad again
/// and stays there; and the lowest confidence meanwhile.
pub fn recovery(o: &Outcome, at: f64) -> (Option<f64>, f64) {
    let after: Vec<&Sample> = o.trace.iter().filter(|s| s.t > at).collect();
    let lowest = after.iter().map(|s| s.confidence).fold(1.0, f64::min);
    let last_bad = after.iter().rposition(|s| s.err.0 >= 0.3 || s.err.1 >= 0.1);
    let found = match last_bad {
        None => Some(0.0),
        Some(i) if i + 1 < after.len() => Some(after[i + 1].t - at),
        Some(_) => None,
    };
    (found, lowest)
}

pub fn check_kidnap(name: &str, o: &Outcome, at: Option<f64>, within: f64) {
    let at = at.expect("the robot was kidnapped");
    let (found, lowest) = recovery(o, at);
    let before = o
        .trace
        .iter()
        .filter(|s| s.t < at)
        .map(|s| s.err.0)
        .fold(0.0, f64::max);
    eprintln!(
        "{name}: kidnapped at {at:.1} s, found again after {found:?} s (of {:.0} s left), \
         lowest confidence meanwhile {lowest:.2}, most particles {}, worst before {before:.3} m",
        o.seconds - at,
        o.particles.2
    );
    assert!(before < 0.3, "{name}: lost before the kidnapping");
    let found = found.unwrap_or_else(|| panic!("{name}: never found again"));
    assert!(found > 0.0, "{name}: the kidnapping went unnoticed?");
    assert!(
        found < within,
        "{name}: found again only after {found:.1} s"
    );
    assert!(
        lowest < 0.5,
        "{name}: the confidence stayed at {lowest:.2} while lost"
    );
    assert!(
        o.confidence > 0.8,
        "{name}: confidence {:.2} at the end",
        o.confidence
    );
}

/// East along the corridor until kidnapped into the room south of it, then out of its door
/// and on as `OFFICE_TOUR`.
pub fn office_kidnap_tour() -> Vec<(f64, f64)> {
    let mut tour = vec![(4.0, 6.6), (7.0, 6.6), (7.5, 3.5), (7.5, 6.6)];
    tour.extend_from_slice(&OFFICE_TOUR[1..]);
    tour
}

/// From the corridor at x = 5.5 into the middle south room, 5.3 m away.
pub const OFFICE_KIDNAP: Pose = Pose::new(8.5, 2.0, std::f64::consts::FRAC_PI_2);
